// The Jiang bond strength envelope (contact/bond_envelope.hpp): shape policies, cut-offs,
// shear-rolling interaction policies and parameter validation.
#include <doctest/doctest.h>

#include <lithodem/contact/bond_envelope.hpp>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

using namespace lithodem;
using namespace lithodem::contact;

namespace {

// doctest::Approx adds an absolute slack of epsilon (its default scale is 1): every comparison
// here is relative.
inline doctest::Approx rel(double v) { return doctest::Approx(v).scale(0.0); }
constexpr double Rt = 2.0e3, Rc = 3.0e4;
const bond_strength strength{Rt, Rc, 0.5, 0.5};

template <class Shape>
void check_peak(double where, double value) {
  // Sample the shape densely: its maximum sits where and is worth value.
  double best = -1, at = 0;
  const int n = 200000;
  for (int k = 1; k < n; ++k) {
    const double fn = -Rt + (Rc + Rt) * k / n;
    const double s = Shape::strength(fn, Rt, Rc);
    if (s > best) {
      best = s;
      at = fn;
    }
  }
  CHECK(best == rel(value).epsilon(1e-9));
  CHECK(at == rel(where).epsilon(1e-4));
}
}  // namespace

static_assert(envelope_shape<envelope::logarithmic> && envelope_shape<envelope::parabolic>);
static_assert(shear_rolling_interaction<interaction::separate> &&
              shear_rolling_interaction<interaction::elliptical>);
static_assert(!envelope_shape<interaction::separate>);

TEST_CASE("logarithmic shape: zero at both cut-offs, peak (R_c + R_t)/e at F_n + R_t = (R_c + "
          "R_t)/e") {
  using S = envelope::logarithmic;
  CHECK(S::strength(-Rt, Rt, Rc) == 0.0);
  CHECK(S::strength(Rc, Rt, Rc) == 0.0);
  CHECK(S::strength(-Rt - 1, Rt, Rc) == 0.0);
  CHECK(S::strength(Rc + 1, Rt, Rc) == 0.0);
  check_peak<S>((Rc + Rt) / std::numbers::e - Rt, (Rc + Rt) / std::numbers::e);
  // At zero normal force: R_t ln(1 + R_c/R_t), the ln(R_t/R_c) dependence behind Eqs. (8)-(10)
  // of the weathering paper.
  CHECK(S::strength(0.0, Rt, Rc) == rel(Rt * std::log(1 + Rc / Rt)).epsilon(1e-14));
  // Near the tension cut-off the strength vanishes like x ln(1/x).
  CHECK(S::strength(-Rt + 1e-9 * Rt, Rt, Rc) < 1e-6 * Rt);
}

TEST_CASE("parabolic shape: zero at both cut-offs, same peak value at the mid-point") {
  using S = envelope::parabolic;
  CHECK(S::strength(-Rt, Rt, Rc) == 0.0);
  CHECK(S::strength(Rc, Rt, Rc) == 0.0);
  check_peak<S>((Rc - Rt) / 2, (Rc + Rt) / std::numbers::e);
  const double fn = 0.3 * Rc;
  CHECK(S::strength(fn, Rt, Rc) ==
        rel(4 * (Rc + Rt) / std::numbers::e * (fn + Rt) * (Rc - fn) / ((Rc + Rt) * (Rc + Rt))));
}

TEST_CASE_TEMPLATE("envelope check: cut-offs, shear and rolling sections, interaction", Shape,
                   envelope::logarithmic, envelope::parabolic) {
  const bond_envelope<Shape, interaction::separate> sep(strength);
  const bond_envelope<Shape, interaction::elliptical> ell(strength);
  const double rc = 1e-3;  // common radius (m)
  CHECK(sep.check(-Rt, 0, 0, rc).mode == failure_mode::tension);
  CHECK(sep.check(-Rt * (1 - 1e-12), 0, 0, rc).mode == failure_mode::none);
  CHECK(sep.check(Rc, 0, 0, rc).mode == failure_mode::compression);
  CHECK(sep.check(Rc * (1 - 1e-12), 0, 0, rc).mode == failure_mode::none);
  for (double fn : {-0.5 * Rt, 0.0, 0.2 * Rc, 0.8 * Rc}) {
    CAPTURE(fn);
    const double s = Shape::strength(fn, Rt, Rc);
    CHECK(sep.shear_strength(fn) == rel(0.5 * s));
    CHECK(sep.rolling_strength(fn, rc) == rel(0.5 * rc * s / 6));
    const double rs = sep.shear_strength(fn), rr = sep.rolling_strength(fn, rc);
    // On the peak section a bond under tension fails in tension; under compression the mode
    // is the larger of the shear and rolling ratios.
    const auto shear_mode = fn < 0 ? failure_mode::tension : failure_mode::shear;
    const auto rolling_mode = fn < 0 ? failure_mode::tension : failure_mode::rolling;
    CHECK(sep.check(fn, 0.999 * rs, 0, rc).mode == failure_mode::none);
    CHECK(sep.check(fn, -rs, 0, rc).mode == shear_mode);
    CHECK(sep.check(fn, 0, 0.999 * rr, rc).mode == failure_mode::none);
    CHECK(sep.check(fn, 0, -rr, rc).mode == rolling_mode);
    // (0.8, 0.7): inside both separate checks, outside the ellipse (0.64 + 0.49 > 1).
    CHECK(sep.check(fn, 0.8 * rs, 0.7 * rr, rc).mode == failure_mode::none);
    CHECK(ell.check(fn, 0.8 * rs, 0.7 * rr, rc).mode == shear_mode);
    CHECK(ell.check(fn, 0.7 * rs, -0.8 * rr, rc).mode == rolling_mode);
    CHECK(ell.check(fn, 0.7 * rs, 0.7 * rr, rc).mode == failure_mode::none);  // 0.98 < 1
    CHECK(ell.check(fn, 0.6 * rs, 0.8 * rr, rc).utilisation == rel(1.0));
  }
}

TEST_CASE("envelope parameters are validated with name, value and range") {
  using E = bond_envelope<envelope::logarithmic, interaction::elliptical>;
  auto message_of = [](bond_strength p) -> std::string {
    try {
      static_cast<void>(E{p, "jiang_bond"});
    } catch (const invalid_parameter& e) {
      return e.what();
    }
    return "";
  };
  const std::string m1 = message_of({-1.0, Rc, 0.5, 0.5});
  CHECK(m1.find("jiang_bond.tensile_strength") != std::string::npos);
  CHECK(m1.find("-1") != std::string::npos);
  CHECK(m1.find("> 0") != std::string::npos);
  const std::string m2 = message_of({Rc, Rt, 0.5, 0.5});  // R_t >= R_c
  CHECK(m2.find("'jiang_bond.tensile_strength' = 30000") != std::string::npos);
  CHECK(m2.find("< jiang_bond.compressive_strength (= 2000)") != std::string::npos);
  CHECK(message_of({Rt, Rc, 0.0, 0.5}).find("jiang_bond.bond_friction") != std::string::npos);
  CHECK(message_of({Rt, Rc, 0.5, -2}).find("jiang_bond.bond_rolling_coefficient") !=
        std::string::npos);
  CHECK(message_of({Rt, Rc, 0.5, 0.5}).empty());
}

TEST_CASE("the envelope works in single precision") {
  const bond_envelope<envelope::logarithmic, interaction::separate, float> e(strength);
  const float rs = e.shear_strength(0.0f);
  CHECK(rs == rel(0.5 * Rt * std::log(1 + Rc / Rt)).epsilon(1e-6));
  CHECK(e.check(0.0f, 1.01f * rs, 0.0f, 1e-3f).mode == failure_mode::shear);
}

TEST_CASE("the logarithmic lower bound is below the shape and tight near the compressive cut-off") {
  for (int k = 1; k < 1000; ++k) {
    const double fn = -Rt + (Rc + Rt) * k / 1000.0;
    const double s = envelope::logarithmic::strength(fn, Rt, Rc),
                 lb = envelope::logarithmic::lower_bound(fn, Rt, Rc);
    CAPTURE(fn);
    CHECK(lb > 0);
    CHECK(lb <= s);
  }
  // ln y = (y - 1) - (y - 1)^2 / 2 + ...: relative gap ~ (1 - x/W) / 2 as x -> W.
  const double fn = Rc - 1e-3 * (Rc + Rt);
  const double s = envelope::logarithmic::strength(fn, Rt, Rc),
               lb = envelope::logarithmic::lower_bound(fn, Rt, Rc);
  CHECK(1 - lb / s == doctest::Approx(5e-4).epsilon(0.01));
}

TEST_CASE_TEMPLATE("mode_of gives exactly the mode of check, near and far from the envelope", Shape,
                   envelope::logarithmic, envelope::parabolic) {
  // mode_of skips the exact check for bonds far inside; it must never disagree with check,
  // also for actions within rounding of the envelope.
  const bond_envelope<Shape, interaction::separate> sep(strength);
  const bond_envelope<Shape, interaction::elliptical> ell(strength);
  const double rc = 1e-3;
  std::uint64_t state = 12345, disagreements = 0, skipped_range = 0, n = 0;
  auto uniform = [&] {  // 64-bit LCG, top 53 bits
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  for (int k = 0; k < 200000; ++k) {
    const double fn = -1.1 * Rt + 1.2 * (Rc + Rt) * uniform();
    const double s = Shape::strength(fn, Rt, Rc);
    // Actions scaled to utilisations spread over [0, 1.5], with a share right at 1.
    const double u = k % 4 == 0 ? 1.0 + (uniform() - 0.5) * 1e-12 : 1.5 * uniform();
    const double phi = 2 * std::numbers::pi * uniform();
    const double fs = u * std::cos(phi) * 0.5 * s, m = u * std::sin(phi) * 0.5 * rc * s / 6;
    for (int which = 0; which < 2; ++which) {
      const failure_mode exact =
          which ? ell.check(fn, fs, m, rc).mode : sep.check(fn, fs, m, rc).mode;
      const failure_mode fast = which ? ell.mode_of(fn, fs, m, rc) : sep.mode_of(fn, fs, m, rc);
      if (exact != fast) ++disagreements;
      ++n;
    }
    if (fn <= -Rt || fn >= Rc) ++skipped_range;
  }
  CHECK(disagreements == 0);
  CHECK(skipped_range > 0);  // the cut-offs were sampled too
  CHECK(n == 400000);
}
