// The specified random draws of the sample pipeline (sample/random.hpp) against their
// definitions: engines whose output is known (a scripted engine, std::mt19937_64's 10000th
// output fixed by the standard) give the values the definitions imply, exactly.
#include <doctest/doctest.h>

#include <lithodem/sample/random.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

using namespace lithodem;

namespace {
// An engine that returns a scripted sequence of outputs (64- or 32-bit).
template <class T>
struct scripted {
  using result_type = T;
  static constexpr T min() { return 0; }
  static constexpr T max() { return std::numeric_limits<T>::max(); }
  std::vector<T> values;
  std::size_t next = 0;
  T operator()() { return values.at(next++); }
};
}  // namespace

TEST_CASE("uniform_01 is the top 53 bits times 2^-53") {
  scripted<std::uint64_t> e64{{0, ~0ull, 1ull << 63, (1ull << 11) - 1, 1ull << 11}};
  CHECK(sample::uniform_01(e64) == 0.0);
  CHECK(sample::uniform_01(e64) == 1.0 - 0x1.0p-53);  // the largest value, below 1
  CHECK(sample::uniform_01(e64) == 0.5);
  CHECK(sample::uniform_01(e64) == 0.0);        // the low 11 bits are dropped
  CHECK(sample::uniform_01(e64) == 0x1.0p-53);  // the smallest step
  // A 32-bit engine: two outputs, the first the high half.
  scripted<std::uint32_t> e32{{0x80000000u, 0u, 0u, 0x800u}};
  CHECK(sample::uniform_01(e32) == 0.5);
  CHECK(sample::uniform_01(e32) == 0x1.0p-53);
  // The standard fixes std::mt19937_64's 10000th output ([rand.predef]).
  std::mt19937_64 mt;
  mt.discard(9999);
  CHECK(sample::uniform_01(mt) == static_cast<double>(9981545732273789042ull >> 11) * 0x1.0p-53);
}

TEST_CASE("uniform_below rejects the incomplete last block and takes the remainder") {
  // n = 3: 2^64 mod 3 = 1, so only 2^64 - 1 (the maximum) is drawn again.
  scripted<std::uint64_t> e{{~0ull, 7, ~0ull - 1}};
  CHECK(sample::uniform_below(e, 3) == 1);  // ~0 rejected, 7 % 3
  CHECK(e.next == 2);
  CHECK(sample::uniform_below(e, 3) == (~0ull - 1) % 3);
  // n a power of two: nothing rejected.
  scripted<std::uint64_t> f{{~0ull}};
  CHECK(sample::uniform_below(f, 8) == 7);
  scripted<std::uint64_t> none{{}};
  CHECK(sample::uniform_below(none, 1) == 0);  // draws nothing
  // Unbiased: 60,000 draws of [0, 6) from std::mt19937, each count within 4.5 sigma of 10,000.
  std::mt19937 mt(11);
  std::array<int, 6> count{};
  for (int k = 0; k < 60000; ++k) ++count[sample::uniform_below(mt, 6)];
  for (int c : count) CHECK(std::abs(c - 10000) < 4.5 * std::sqrt(60000.0 * (1.0 / 6) * (5.0 / 6)));
}

TEST_CASE("shuffle is Fisher-Yates from the last element down") {
  // Four elements, three draws: j = 0 of [0, 4), j = 2 of [0, 3), j = 1 of [0, 2).
  scripted<std::uint64_t> e{{0, 2, 1}};
  std::array<int, 4> a{10, 11, 12, 13};
  sample::shuffle(a.begin(), a.end(), e);
  // Element 3 swapped with 0: 13 11 12 10; elements 2 and 1 stay.
  CHECK(a == std::array<int, 4>{13, 11, 12, 10});
  CHECK(e.next == 3);  // n - 1 draws
  // A permutation: 1000 elements keep their multiset.
  std::vector<int> v(1000);
  std::iota(v.begin(), v.end(), 0);
  std::mt19937_64 mt(5);
  sample::shuffle(v.begin(), v.end(), mt);
  CHECK(!std::is_sorted(v.begin(), v.end()));
  std::sort(v.begin(), v.end());
  for (int k = 0; k < 1000; ++k) CHECK(v[static_cast<std::size_t>(k)] == k);
}
