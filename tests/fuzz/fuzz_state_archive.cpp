// Fuzz harness of lab/state_archive.hpp: load_state() of a uniaxial compression and of a
// direct tension state. The trailer hash is recomputed over the mutated bytes (when the input
// is long enough to have a trailer), so that mutations reach the entry checks.
#include "fuzz_support.hpp"

#include <lithodem/lab/direct_tension.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/lab/uniaxial_compression.hpp>

#include <cstring>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  std::vector<std::uint8_t> bytes(data, data + size);
  if (bytes.size() >= 16) {
    const std::uint64_t h = lithodem::lab::detail::fnv1a(bytes.data(), bytes.size() - 16);
    std::memcpy(bytes.data() + bytes.size() - 8, &h, sizeof(h));
  }
  const auto& path = fz::scratch_file("state.lab");
  fz::write_input(path, bytes.data(), bytes.size());
  fz::run_reader([&] {
    lithodem::lab::compression_state st;
    lithodem::lab::load_state(st, "uniaxial_compression", path);
    fz::expect(st.records.size() * sizeof(st.records[0]) <= size, "more records than bytes");
  });
  return fz::run_reader([&] {
    lithodem::lab::tension_state st;
    lithodem::lab::load_state(st, "direct_tension", path);
  });
}
