// The loose placement of the multilayer under-compaction (sample/undercompaction.hpp) is the
// same on every compiler and standard library: its random draws are sequenced and specified
// (sample/random.hpp), so a seed gives one packing. The pinned checksum was computed with GCC
// and libstdc++ and with Clang 14 and libc++ (the same value); tests/portable/ pins a whole
// under-compaction sample the same way.
#include <doctest/doctest.h>

#include <lithodem/sample/undercompaction.hpp>

#include <cstdint>
#include <cstring>
#include <random>

using namespace lithodem;

TEST_CASE("the under-compaction's loose placement is the same on every compiler") {
  std::mt19937_64 rng(3);
  const auto radii = sample::psd::paper_rock().sample_radii(300, 2, rng);
  const double x1 = 0.03;  // m, strip width
  double h = 0.01;         // m, strip height (grows by 10 % when a disc finds no place)
  const auto pos = sample::detail::place_loose(radii, 0.0, x1, 0.0, h, rng);
  REQUIRE(pos.size() == radii.size());

  // What the placement promises: inside the strip, no two discs overlapping.
  std::size_t outside = 0, overlapping = 0;
  for (std::size_t a = 0; a < pos.size(); ++a) {
    if (pos[a][0] - radii[a] < 0.0 || pos[a][0] + radii[a] > x1 || pos[a][1] - radii[a] < 0.0 ||
        pos[a][1] + radii[a] > h)
      ++outside;
    for (std::size_t b = a + 1; b < pos.size(); ++b)
      if ((pos[a] - pos[b]).norm() < radii[a] + radii[b]) ++overlapping;
  }
  CHECK(outside == 0);
  CHECK(overlapping == 0);

  // FNV-1a over the centres' bytes.
  std::uint64_t hash = 1469598103934665603ull;
  for (const auto& p : pos)
    for (int d = 0; d < 2; ++d) {
      unsigned char bytes[sizeof(double)];
      std::memcpy(bytes, &p[d], sizeof(double));
      for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
    }
  CHECK(hash == 0xa0c749fbebf31373ull);
}
