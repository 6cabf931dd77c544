// A seed gives the same sample with every compiler and standard library: a 300-disc
// multilayer under-compaction sample (sample/undercompaction.hpp) of the paper's PSD, seed 1,
// its checksum (FNV-1a over the bytes of the centres and radii, in id order) against the
// pinned value. Built with the project's compiler (portable.sample_checksum) and compiled
// again by run_checksum.cmake with clang++ and with clang++ -stdlib=libc++
// (portable.sample_checksum_clang, portable.sample_checksum_libcxx): all three must give the
// same value. The sample depends on the engine's raw output only (sample/random.hpp) and on
// IEEE double arithmetic without contraction into fused multiply-adds (the x86-64 baseline
// has none; with -march=native on an FMA machine the value may differ).
// Exit status: 0 when the checksum matches, 1 when it does not, 2 on an exception.
#include <lithodem/sample/undercompaction.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>

namespace {

constexpr std::uint64_t pinned = 0x35a28e62813b6779ull;

std::uint64_t fnv1a(std::uint64_t hash, double v) {
  unsigned char bytes[sizeof(double)];
  std::memcpy(bytes, &v, sizeof(double));
  for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  return hash;
}

}  // namespace

int main() {
  try {
    using namespace lithodem;
    sample::undercompaction_params p;  // the paper's sample scaled to 300 discs
    const double scale = std::sqrt(300.0 / 10000.0);
    p.width *= scale;
    p.height *= scale;
    p.particles = 300;
    p.seed = 1;
    const auto r = sample::multilayer_undercompaction(p);
    std::uint64_t hash = 1469598103934665603ull;
    for (std::size_t k = 0; k < r.sample.size(); ++k) {
      hash = fnv1a(hash, r.sample.positions[k][0]);
      hash = fnv1a(hash, r.sample.positions[k][1]);
      hash = fnv1a(hash, r.sample.radii[k]);
    }
    std::printf("sample checksum %016llx (pinned %016llx), %zu discs, %llu steps\n",
                static_cast<unsigned long long>(hash), static_cast<unsigned long long>(pinned),
                r.sample.size(), static_cast<unsigned long long>(r.steps));
    return hash == pinned ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sample_checksum: %s\n", e.what());
    return 2;
  }
}
