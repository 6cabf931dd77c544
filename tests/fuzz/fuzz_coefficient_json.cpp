// Fuzz harness of the JSON coefficient format (examples/common/coefficient_json.hpp, read by
// weathering_params --coefficients FILE.json). An accepted set must be finite.
#include "fuzz_support.hpp"

#include <coefficient_json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  return fz::run_reader([&] {
    const std::string text(fz::as_text(data, size));
    const auto c = examples::coefficients_from_json(text, "fuzz input");
    for (const auto& [key, member] : lithodem::weathering::coefficient_fields())
      fz::expect_finite(&(c.*member), 1, "coefficient " + std::string(key));
    if (c.has_strength_ratio_range())
      for (const auto& [key, member] : lithodem::weathering::optional_coefficient_fields())
        fz::expect_finite(&(c.*member), 1, "coefficient " + std::string(key));
  });
}
