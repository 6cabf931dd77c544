/// \file random.hpp
/// \brief Random draws whose results the code below specifies: uniform doubles in [0, 1),
/// bounded integers and a shuffle, so that a seed gives the same sample with any compiler and
/// any standard library.
///
/// The std engines (std::mt19937, std::mt19937_64) are specified bit for bit by the standard;
/// the std distributions and std::shuffle are not (libstdc++ and libc++ give different
/// numbers from the same engine). Everything here is written out in terms of the engine's raw
/// output and integer or exact floating-point arithmetic only:
///
/// - the engine's output is taken as 64 bits: one call of a 64-bit engine, or two calls of a
///   32-bit engine (the first gives the high half);
/// - uniform_01: the top 53 of those bits times 2^-53, exact in IEEE double (every value is
///   a multiple of 2^-53 in [0, 1 - 2^-53]);
/// - uniform_below(n): rejection of the 64-bit values at or above the largest multiple of n,
///   then the remainder modulo n (no bias, no floating point);
/// - shuffle: Fisher-Yates from the last element down, element i swapped with
///   uniform_below(i + 1).
/// See docs/samples.md, "Random numbers".
#ifndef LITHODEM_SAMPLE_RANDOM_HPP
#define LITHODEM_SAMPLE_RANDOM_HPP

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <utility>

namespace lithodem::sample {

/// 64 random bits from a std-style engine whose outputs span exactly [0, 2^32 - 1] or
/// [0, 2^64 - 1] (std::mt19937, std::mt19937_64).
template <class Rng>
std::uint64_t random_bits64(Rng& rng) {
  using result = typename Rng::result_type;
  static_assert(Rng::min() == 0, "random_bits64: the engine's min() must be 0");
  static_assert(Rng::max() == std::numeric_limits<std::uint64_t>::max() ||
                    Rng::max() == std::numeric_limits<std::uint32_t>::max(),
                "random_bits64: the engine's max() must be 2^32 - 1 or 2^64 - 1 "
                "(e.g. std::mt19937 or std::mt19937_64)");
  if constexpr (static_cast<std::uint64_t>(Rng::max()) ==
                std::numeric_limits<std::uint64_t>::max()) {
    return static_cast<std::uint64_t>(static_cast<result>(rng()));
  } else {
    const auto hi = static_cast<std::uint64_t>(static_cast<result>(rng()));
    const auto lo = static_cast<std::uint64_t>(static_cast<result>(rng()));
    return (hi << 32) | lo;
  }
}

/// A uniform double in [0, 1): the top 53 of 64 random bits times 2^-53 (exact).
template <class Rng>
double uniform_01(Rng& rng) {
  return static_cast<double>(random_bits64(rng) >> 11) * 0x1.0p-53;
}

/// A uniform integer in [0, n), n >= 1, without bias: 64-bit values at or above the largest
/// multiple of n are drawn again (at most half the draws for any n).
template <class Rng>
std::uint64_t uniform_below(Rng& rng, std::uint64_t n) {
  if (n <= 1) return 0;
  // 2^64 mod n, computed in 64 bits: (2^64 - n) mod n.
  const std::uint64_t excess = (std::uint64_t{0} - n) % n;
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - excess;  // inclusive
  std::uint64_t x = random_bits64(rng);
  while (x > limit) x = random_bits64(rng);
  return x % n;
}

/// Fisher-Yates shuffle of [first, last): for i from the last index down to 1, element i is
/// swapped with element uniform_below(i + 1).
template <class RandomIt, class Rng>
void shuffle(RandomIt first, RandomIt last, Rng& rng) {
  const auto n = static_cast<std::uint64_t>(std::distance(first, last));
  for (std::uint64_t i = n; i > 1; --i) {
    const std::uint64_t j = uniform_below(rng, i);
    if (j != i - 1) {
      using std::swap;
      swap(first[static_cast<std::ptrdiff_t>(i - 1)], first[static_cast<std::ptrdiff_t>(j)]);
    }
  }
}

}  // namespace lithodem::sample

#endif  // LITHODEM_SAMPLE_RANDOM_HPP
