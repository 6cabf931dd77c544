// Fuzz harness of weathering/coefficient_file.hpp: parse_coefficients() of the input (the
// key = value text). An accepted set must pass validate() and be finite.
#include "fuzz_support.hpp"

#include <lithodem/weathering/coefficient_file.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  return fz::run_reader([&] {
    const auto c = lithodem::weathering::parse_coefficients(fz::as_text(data, size), "fuzz input");
    for (const auto& [key, member] : lithodem::weathering::coefficient_fields())
      fz::expect_finite(&(c.*member), 1, "coefficient " + std::string(key));
    if (c.has_strength_ratio_range())
      for (const auto& [key, member] : lithodem::weathering::optional_coefficient_fields())
        fz::expect_finite(&(c.*member), 1, "coefficient " + std::string(key));
  });
}
