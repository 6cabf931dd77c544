// Fuzz harness of io/packing_file.hpp: parse_packing() of the input text. Every accepted
// record must be finite with a positive radius.
#include "fuzz_support.hpp"

#include <lithodem/io/packing_file.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  return fz::run_reader([&] {
    const auto records = lithodem::io::parse_packing(fz::as_text(data, size), "fuzz input");
    for (const auto& r : records) {
      const double v[6] = {r.x, r.y, r.radius, r.vx, r.vy, r.omega};
      fz::expect_finite(v, 6, "a packing record");
      fz::expect(r.radius > 0, "a packing record with a radius <= 0");
    }
  });
}
