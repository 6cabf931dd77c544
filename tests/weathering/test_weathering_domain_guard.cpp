// The domain guard of the weathering chain (docs/weathering.md, "Domain guard"): a coefficient
// set records the Rt/Rc range its Eq. (9) was fitted on, in both file formats (round trip
// exact); a set without it still loads, with the range unknown; the chain refuses a time where
// Rt/Rc of Eq. (14) leaves the range, naming Rt/Rc, its value and the range, unless asked to
// extrapolate, and then says so in domain_warning().
#include <doctest/doctest.h>
#include <lithodem/lithodem.hpp>

#include "../../examples/common/coefficient_json.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace {

namespace lw = lithodem::weathering;
using lithodem::units::from_ka;
using lithodem::units::to_ka;

lw::macro_micro_coefficients calibrated() {
  // Appended, not concatenated: GCC 12 warns falsely (-Warray-bounds) on string + literal here.
  std::string path = LITHODEM_SOURCE_DIR;
  path += "/examples/calibrate/lithodem_coefficients_10000.txt";
  return lw::load_coefficients(path);
}

}  // namespace

TEST_CASE("domain guard: the Rt/Rc range round-trips in the text and JSON formats") {
  lw::macro_micro_coefficients c = calibrated();
  CHECK_FALSE(c.has_strength_ratio_range());  // the shipped set does not record it
  c.strength_ratio_min = 1.0 / 3.0 * 1e-4;    // no short decimal form
  c.strength_ratio_max = 0.0712;
  std::ostringstream os;
  lw::write_coefficients(os, c);
  CHECK(os.str().find("strength_ratio_min = ") != std::string::npos);
  const lw::macro_micro_coefficients back = lw::parse_coefficients(os.str());
  CHECK(back.strength_ratio_min == c.strength_ratio_min);
  CHECK(back.strength_ratio_max == c.strength_ratio_max);
  const lw::macro_micro_coefficients json =
      examples::coefficients_from_json(examples::coefficients_to_json(c), "<json>");
  CHECK(json.strength_ratio_min == c.strength_ratio_min);
  CHECK(json.strength_ratio_max == c.strength_ratio_max);
  CHECK(json.compressive_k1 == c.compressive_k1);

  // Without the range: both formats load it as unknown, and write no key for it.
  lw::macro_micro_coefficients old = calibrated();
  std::ostringstream os_old;
  lw::write_coefficients(os_old, old);
  CHECK(os_old.str().find("strength_ratio") == std::string::npos);
  CHECK_FALSE(lw::parse_coefficients(os_old.str()).has_strength_ratio_range());
  CHECK_FALSE(examples::coefficients_from_json(examples::coefficients_to_json(old), "<json>")
                  .has_strength_ratio_range());

  // One end alone, a value outside (0, 1), or a reversed range is refused by name.
  CHECK_THROWS_WITH_AS(lw::parse_coefficients(os_old.str() + "strength_ratio_min = 1e-4\n"),
                       doctest::Contains("strength_ratio_max"), lithodem::invalid_parameter);
  CHECK_THROWS_WITH_AS(lw::parse_coefficients(
                           os_old.str() + "strength_ratio_min = 1e-4\nstrength_ratio_max = 2\n"),
                       doctest::Contains("strength_ratio_max (Rt/Rc)"),
                       lithodem::invalid_parameter);
  CHECK_THROWS_AS(lw::parse_coefficients(os_old.str() +
                                         "strength_ratio_min = 1e-2\nstrength_ratio_max = 1e-3\n"),
                  lithodem::invalid_parameter);
}

TEST_CASE("domain guard: the chain refuses Rt/Rc outside the fitted range, or warns") {
  const lw::macro_micro_coefficients base = calibrated();
  const lw::weathering_chain open(lw::paper::macro_laws(), lw::macro_micro_relations(base),
                                  lw::rhyolite_unweathered());
  // The rhyolite chain with this set: Rt/Rc falls with time.
  const double t_hi = open.supported_range().hi;
  const double rho_0 = open.strength_ratio(0.0);
  const double rho_hi = open.strength_ratio(t_hi);
  REQUIRE(rho_hi < rho_0);
  CHECK(open.domain_warning(from_ka(1.0)).find("unknown") != std::string::npos);

  // A range that holds the chain's Rt/Rc up to the middle of its time range only.
  lw::macro_micro_coefficients c = base;
  const double t_mid = 0.5 * t_hi;
  c.strength_ratio_min = open.strength_ratio(t_mid);
  c.strength_ratio_max = 0.5;
  const lw::weathering_chain guarded(lw::paper::macro_laws(), lw::macro_micro_relations(c),
                                     lw::rhyolite_unweathered());
  CHECK(guarded.supported_range().lo == 0.0);
  CHECK(guarded.supported_range().hi == doctest::Approx(t_mid).epsilon(1e-12));
  CHECK(guarded.range_limited_by().find("Rt/Rc") != std::string::npos);
  CHECK(guarded.domain_warning(from_ka(1.0)).empty());
  CHECK_NOTHROW(guarded.micro(0.5 * t_mid));
  const double t_out = 0.5 * (t_mid + t_hi);
  const double rho_out = open.strength_ratio(t_out);
  std::ostringstream rho_text, min_text;
  rho_text.precision(6);
  min_text.precision(6);
  rho_text << "Rt/Rc = " << rho_out;
  min_text << "[" << c.strength_ratio_min << ", 0.5]";
  try {
    (void)guarded.micro(t_out);
    FAIL("the chain accepted Rt/Rc outside the fitted range");
  } catch (const lw::out_of_range_error& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(what.find(rho_text.str()) != std::string::npos);  // the value
    CHECK(what.find(min_text.str()) != std::string::npos);  // the fitted range
  }

  // Allowed: the same time is supported and the warning names Rt/Rc, the value and the range.
  const lw::weathering_chain warned(lw::paper::macro_laws(), lw::macro_micro_relations(c),
                                    lw::rhyolite_unweathered(), {},
                                    lw::strength_ratio_domain::warn);
  CHECK(warned.supported_range().hi == t_hi);
  const lw::jiang_micro_parameters m = warned.micro(t_out);
  CHECK(m.rt_over_rc() == doctest::Approx(rho_out).epsilon(1e-12));
  const std::string w = warned.domain_warning(t_out);
  CAPTURE(w);
  CHECK(w.find("WARNING") == 0);
  CHECK(w.find(rho_text.str()) != std::string::npos);
  CHECK(w.find(min_text.str()) != std::string::npos);
}
