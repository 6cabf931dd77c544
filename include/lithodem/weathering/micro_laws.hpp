/// \file micro_laws.hpp
/// \brief Micro weathering laws, Eqs. (11)-(14) of the seed paper, derived in code from the macro
/// laws (1)-(4) and the macro-micro relations (5)-(10): micro-parameters of the Jiang bond model
/// against weathering time, and the range of time where they hold.
///
/// The derivation is the composition the paper describes ("substituting Eqs. (5), (6) and (7)
/// into Eqs. (3), (4) and (2)", then (1) and (11) into (10)):
///   (12) ks/kn(t) = Eq. (6) inverted at nu(t) of Eq. (4);
///   (13) kn(t)    = Eq. (5) inverted at E(t) = E0 x Eq. (3) and ks/kn(t);
///   (11) Rt(t)    = Eq. (7) inverted at sigma_t(t) = sigma_t0 x Eq. (2);
///   (14) Rt/Rc(t) = Eq. (10) inverted at sigma_c(t) = sigma_c0 x Eq. (1) and Rt(t);
/// so that the forward relations (5)-(10) return the macro laws (1)-(4) exactly (to rounding).
/// For the paper's law forms the composition also has a closed form,
/// derive_micro_constants(), which is what the printed (11)-(14) transcribe;
/// printed_micro_laws.hpp compares the two.
#ifndef LITHODEM_WEATHERING_MICRO_LAWS_HPP
#define LITHODEM_WEATHERING_MICRO_LAWS_HPP

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/weathering/jiang_micro_parameters.hpp>
#include <lithodem/weathering/macro_laws.hpp>
#include <lithodem/weathering/macro_micro_relations.hpp>
#include <lithodem/weathering/validity.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace lithodem::weathering {

/// Constants of the closed forms of Eqs. (11)-(14) for the paper's law forms (SI):
///   (11) Rt = rt_coefficient sigma_t0 exp(-tensile_rate t)
///   (12) ks/kn = (ratio_a - ratio_b t)/(ratio_c + ratio_d t)
///   (13) kn = d50 E0 exp(-modulus_rate t)(ks/kn - kn_zero)/(kn_coefficient (ks/kn - kn_pole))
///   (14) Rt/Rc = exp(strength_offset - strength_factor (sigma_c0 e^{-compressive_rate t})
///                                                    /(sigma_t0 e^{-tensile_rate t}))
struct derived_micro_constants {
  double rt_coefficient = 0.0;    ///< (11): c_t d50^2 (m^2)
  double tensile_rate = 0.0;      ///< (11), (14): b of Eq. (2) (1/s)
  double ratio_a = 0.0;           ///< (12): a_nu - nu(0) (-)
  double ratio_b = 0.0;           ///< (12): slope of Eq. (4) (1/s)
  double ratio_c = 0.0;           ///< (12): b_nu + c_nu nu(0) (-)
  double ratio_d = 0.0;           ///< (12): c_nu x slope of Eq. (4) (1/s)
  double kn_coefficient = 0.0;    ///< (13): c_E (-)
  double modulus_rate = 0.0;      ///< (13): b of Eq. (3) (1/s)
  double kn_zero = 0.0;           ///< (13): p_E, kn = 0 at this ks/kn (-)
  double kn_pole = 0.0;           ///< (13): q_E, kn is infinite at this ks/kn (-)
  double strength_offset = 0.0;   ///< (14): k_0/k_1 (-)
  double strength_factor = 0.0;   ///< (14): 1/(c_t k_1) (-)
  double compressive_rate = 0.0;  ///< (14): b of Eq. (1) (1/s)
};

/// The closed forms of (11)-(14) for the paper's law forms, derived from the law constants and
/// the coefficient set (this is the algebra of section 3.4 of the paper, done here in code).
inline derived_micro_constants derive_micro_constants(const macro_law_set& laws,
                                                      const macro_micro_coefficients& c) {
  c.validate();
  derived_micro_constants d;
  const double nu0 = laws.poisson_ratio.intercept();
  const double s = laws.poisson_ratio.slope();
  // (7) inverted, with (2): Rt = c_t d50^2 sigma_t0 exp(-b_t t).
  d.rt_coefficient = c.tensile_c * c.d50 * c.d50;
  d.tensile_rate = laws.tensile_strength.rate();
  // (6) inverted, r = (a - nu)/(b + c nu), with (4), nu = nu0 + s t:
  // r = (a - nu0 - s t)/(b + c nu0 + c s t).
  d.ratio_a = c.poisson_a - nu0;
  d.ratio_b = s;
  d.ratio_c = c.poisson_b + c.poisson_c * nu0;
  d.ratio_d = c.poisson_c * s;
  // (5) inverted, kn = d50 E (r - p)/(c_E (r - q)), with (3).
  d.kn_coefficient = c.modulus_c;
  d.modulus_rate = laws.elastic_modulus.rate();
  d.kn_zero = c.modulus_p;
  d.kn_pole = c.modulus_q;
  // (10) with (7) inverted: sigma_c = (k0 - k1 ln rho) c_t sigma_t, so
  // ln rho = k0/k1 - (sigma_c/sigma_t)/(c_t k1).
  d.strength_offset = c.compressive_k0 / c.compressive_k1;
  d.strength_factor = 1.0 / (c.tensile_c * c.compressive_k1);
  d.compressive_rate = laws.compressive_strength.rate();
  return d;
}

/// Evaluates closed-form micro laws (derived or printed constants) at t (s), without any range
/// check: for comparisons and plots only; the chain below is the checked, derived path.
inline jiang_micro_parameters evaluate_micro_constants(const derived_micro_constants& d,
                                                       const unweathered_rock& rock, double d50,
                                                       double t) {
  jiang_micro_parameters m;
  m.rt = d.rt_coefficient * rock.sigma_t0 * std::exp(-d.tensile_rate * t);     // Eq. (11)
  const double r = (d.ratio_a - d.ratio_b * t) / (d.ratio_c + d.ratio_d * t);  // Eq. (12)
  m.kn = d50 * rock.E0 * std::exp(-d.modulus_rate * t) * (r - d.kn_zero) /
         (d.kn_coefficient * (r - d.kn_pole));  // Eq. (13)
  m.ks = r * m.kn;
  const double ratio = rock.sigma_c0 * std::exp(-d.compressive_rate * t) /
                       (rock.sigma_t0 * std::exp(-d.tensile_rate * t));
  m.rc = m.rt / std::exp(d.strength_offset - d.strength_factor * ratio);  // Eq. (14)
  return m;
}

/// What the chain does where Rt/Rc of Eq. (14) leaves the range Eq. (9) was fitted on
/// (macro_micro_coefficients::strength_ratio_min/max; a set without the range is not checked).
enum class strength_ratio_domain : std::uint8_t {
  refuse,  ///< the default: such times lie outside supported_range(); micro() throws there
  warn,    ///< extrapolate Eq. (9): the time is supported, domain_warning() names the excursion
};

/// The weathering chain for one rock: macro laws (1)-(4), macro-micro relations (5)-(10) and the
/// micro laws (11)-(14) derived from them, with the range of weathering time they support.
/// \tparam LawSet a basic_macro_law_set (any macro_law types).
template <class LawSet = macro_law_set>
class basic_weathering_chain {
 public:
  /// \param laws      the macro laws (1)-(4).
  /// \param relations the macro-micro relations (5)-(10) with their coefficient set.
  /// \param rock      the unweathered rock (normalisers of (1)-(3)).
  /// \param fixed     the micro-parameters weathering does not change (Table 3 by default).
  /// \param domain    refuse (default) or allow, with domain_warning(), Rt/Rc outside the range
  ///                  the coefficient set's Eq. (9) was fitted on.
  /// \throws invalid_parameter on a bad rock or fixed parameter.
  basic_weathering_chain(LawSet laws, macro_micro_relations relations, unweathered_rock rock,
                         jiang_fixed_parameters fixed = {},
                         strength_ratio_domain domain = strength_ratio_domain::refuse)
      : m_laws(std::move(laws)), m_rel(std::move(relations)), m_rock(rock), m_fixed(fixed),
        m_domain(domain) {
    m_rock.validate();
    m_fixed.validate();
    compute_supported_range();
  }

  /// The macro laws.
  const LawSet& laws() const noexcept { return m_laws; }
  /// The macro-micro relations.
  const macro_micro_relations& relations() const noexcept { return m_rel; }
  /// The unweathered rock.
  const unweathered_rock& rock() const noexcept { return m_rock; }
  /// The fixed (Table 3) micro-parameters.
  const jiang_fixed_parameters& fixed() const noexcept { return m_fixed; }

  /// Range of weathering time where every law of the chain holds: the first stretch of the
  /// common validity of (1)-(4) on which ks/kn stays inside the calibration range of (9), kn of
  /// (13) stays clear of its pole and its zero, and Rt, Rc stay finite and positive.
  const time_range& supported_range() const noexcept { return m_supported; }
  /// The law that ends supported_range() (for an empty range, the one that fails at its start).
  const std::string& range_limited_by() const noexcept { return m_limited_by; }
  /// How Rt/Rc outside the fitted range of Eq. (9) is treated.
  strength_ratio_domain domain() const noexcept { return m_domain; }

  /// The note a program records beside the micro-parameters at t (s): empty when Rt/Rc of
  /// Eq. (14) lies in the range Eq. (9) was fitted on; otherwise a warning that names Rt/Rc,
  /// its value and the fitted range (only reachable with strength_ratio_domain::warn), or, for
  /// a set that does not record the range, that the range is unknown.
  std::string domain_warning(double t) const {
    const auto& c = m_rel.coefficients();
    if (!c.has_strength_ratio_range())
      return "the Rt/Rc range of coefficient set '" + c.name +
             "' is unknown (the set does not record it): Eq. (9) is not checked against it";
    const double rho = rho_at(t);
    if (c.strength_ratio_fitted(rho)) return {};
    std::ostringstream os;
    os.precision(6);
    os << "WARNING: Rt/Rc = " << rho << " at t = " << units::to_ka(t)
       << " ka lies outside the range [" << c.strength_ratio_min << ", " << c.strength_ratio_max
       << "] Eq. (9) of coefficient set '" << c.name << "' was fitted on: extrapolated";
    return os.str();
  }

  /// \throws out_of_range_error naming the law that fails at t and the supported range;
  ///         invalid_parameter when t is not finite.
  void check(double t) const {
    lithodem::check::finite("weathering time t (s)", t);
    const time_range macro = m_laws.validity();
    if (!macro.contains(t)) {
      // Several laws may fail; name the one that binds on this side: the earliest end beyond
      // the range, the latest start before it.
      const bool after = t > macro.lo;
      std::string law;
      time_range range;
      bool found = false;
      auto consider = [&](const auto& l) {
        const time_range& v = l.validity();
        if (v.contains(t)) return;
        if (!found || (after ? v.hi < range.hi : v.lo > range.lo)) {
          law = std::string(l.label());
          range = v;
          found = true;
        }
      };
      consider(m_laws.compressive_strength);
      consider(m_laws.tensile_strength);
      consider(m_laws.elastic_modulus);
      consider(m_laws.poisson_ratio);
      throw out_of_range_error(law, t, range,
                               "the whole chain supports " + m_supported.to_string_ka());
    }
    if (!m_supported.contains(t)) {
      // Name the condition that fails at t (before the range starts, or after it ends); the
      // end's own condition only when t misses the range by a rounding error.
      const failure f = micro_failure(t);
      throw out_of_range_error(f.law.empty() ? m_limited_by : f.law, t, m_supported, describe(t));
    }
  }

  /// Eq. (12), derived: ks/kn at t.
  double stiffness_ratio(double t) const {
    check(t);
    return ratio_at(t);
  }
  /// Eq. (13), derived: kn (N/m) at t.
  double normal_stiffness(double t) const {
    check(t);
    return m_rel.normal_stiffness(modulus_at(t), ratio_at(t));
  }
  /// Eq. (11), derived: Rt (N) at t.
  double bond_tensile_strength(double t) const {
    check(t);
    return m_rel.bond_tensile_strength(tensile_at(t));
  }
  /// Eq. (14), derived: Rt/Rc at t.
  double strength_ratio(double t) const {
    check(t);
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    return std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));
  }

  /// Eqs. (11)-(14) at t: the full Jiang bond parameter set, with the fixed Table 3 values.
  /// \throws out_of_range_error outside supported_range().
  jiang_micro_parameters micro(double t) const {
    check(t);
    jiang_micro_parameters m;
    const double r = ratio_at(t);                     // Eq. (12)
    m.kn = m_rel.normal_stiffness(modulus_at(t), r);  // Eq. (13)
    m.ks = r * m.kn;
    m.rt = m_rel.bond_tensile_strength(tensile_at(t));                         // Eq. (11)
    const double log_rho = m_rel.log_strength_ratio(compressive_at(t), m.rt);  // Eq. (14)
    m.rc = m.rt / std::exp(log_rho);
    m.density = m_fixed.density;
    m.mu_p = m_fixed.mu_p;
    m.beta_p = m_fixed.beta_p;
    m.mu_b = m_fixed.mu_b;
    m.beta_b = m_fixed.beta_b;
    return m;
  }

  /// Eqs. (1)-(4) at t (the macro laws' prediction). \throws out_of_range_error as micro().
  macro_properties macro(double t) const {
    check(t);
    return predict_macro(m_laws, m_rock, t);
  }

  /// Eqs. (5)-(10) applied to micro-parameters: what a DEM sample with them shows.
  macro_properties macro_from_micro(const jiang_micro_parameters& m) const {
    return m_rel.macro(m);
  }

  /// The closed forms of (11)-(14) (paper's law forms only).
  derived_micro_constants closed_form() const requires std::same_as<LawSet, macro_law_set> {
    return derive_micro_constants(m_laws, m_rel.coefficients());
  }

 private:
  // Unchecked pieces of the derivation (callers have checked t).
  double compressive_at(double t) const {
    return m_rock.sigma_c0 * m_laws.compressive_strength.extrapolate(t);  // Eq. (1)
  }
  double tensile_at(double t) const {
    return m_rock.sigma_t0 * m_laws.tensile_strength.extrapolate(t);  // Eq. (2)
  }
  double modulus_at(double t) const {
    return m_rock.E0 * m_laws.elastic_modulus.extrapolate(t);  // Eq. (3)
  }
  double ratio_at(double t) const {
    return m_rel.stiffness_ratio(m_laws.poisson_ratio.extrapolate(t));  // (6) inverted at (4)
  }

  /// Labels of the micro conditions; `closed` says whether the end of a range limited by the
  /// condition belongs to it (a calibration bound does, a pole or a zero does not).
  struct failure {
    std::string law;
    bool closed = true;
  };

  std::string ratio_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (9) (calibrated for ks/kn in [" << c.ratio_min << ", " << c.ratio_max
       << "], coefficient set '" << c.name << "'; ks/kn from Eq. (12))";
    return os.str();
  }
  std::string strength_ratio_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (9) (fitted for Rt/Rc in [" << c.strength_ratio_min << ", " << c.strength_ratio_max
       << "], coefficient set '" << c.name << "'; Rt/Rc from Eq. (14))";
    return os.str();
  }
  double rho_at(double t) const {
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    return std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));  // Eq. (14)
  }
  std::string pole_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (13) (kn = d50 E (ks/kn - " << c.modulus_p << ")/(c_E (ks/kn - " << c.modulus_q
       << ")): pole at ks/kn = " << c.modulus_q << ", kn <= 0 between " << c.modulus_p << " and "
       << c.modulus_q << ")";
    return os.str();
  }

  /// The first micro condition that fails at t, or an empty law when all hold.
  failure micro_failure(double t) const {
    const double r = ratio_at(t);
    if (!(std::isfinite(r) && r > 0))
      return {"Eq. (12) (ks/kn from Eqs. (4) and (6) must be finite and > 0)", false};
    if (!m_rel.calibrated(r)) return {ratio_label(), true};
    const double E = modulus_at(t);
    if (!(std::isfinite(E) && E > 0))
      return {"Eq. (3) (E = E0 x the modulus law must be finite and > 0)", false};
    const double kn = m_rel.normal_stiffness(E, r);
    if (!(std::isfinite(kn) && kn > 0)) return {pole_label(), false};
    // A subnormal stiffness has lost its precision (and ks = r kn with it): the bond law and
    // the critical-step estimate would run on noise.
    constexpr double smallest = std::numeric_limits<double>::min();
    if (kn < smallest || r * kn < smallest)
      return {"Eq. (13) (kn and ks = (ks/kn) kn must be normal doubles, >= 2.2e-308 N/m; "
              "check modulus_c of coefficient set '" +
                  m_rel.coefficients().name + "')",
              false};
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    if (!(std::isfinite(rt) && rt > 0))
      return {"Eq. (11) (Rt from Eqs. (2) and (7) must be finite and > 0)", false};
    const double rc = rt / std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));
    if (!(std::isfinite(rc) && rc > 0))
      return {"Eq. (14) (Rt/Rc = exp(...) from Eqs. (1), (10), (11) must be representable: "
              "Rc finite and > 0)",
              false};
    // The Jiang bond law refuses Rt >= Rc (its envelope has no compressive branch then).
    if (!(rt < rc))
      return {"Eq. (14) (Rt/Rc from Eqs. (1), (10), (11) must be < 1, as the bond law "
              "requires; check compressive_k0 and compressive_k1 of coefficient set '" +
                  m_rel.coefficients().name + "')",
              false};
    const auto& c = m_rel.coefficients();
    if (m_domain == strength_ratio_domain::refuse && c.has_strength_ratio_range() &&
        !c.strength_ratio_fitted(rt / rc))
      return {strength_ratio_label(), true};
    return {};
  }

  std::string describe(double t) const {
    std::ostringstream os;
    os.precision(6);
    const double r = ratio_at(t);
    const auto& c = m_rel.coefficients();
    os << "there ks/kn = " << r;
    if (std::isfinite(r))
      os << " and (ks/kn - " << c.modulus_p << ")/(ks/kn - " << c.modulus_q
         << ") = " << 1.0 / m_rel.modulus_shape(r);
    if (c.has_strength_ratio_range()) {
      const double rho = rho_at(t);
      if (!c.strength_ratio_fitted(rho))
        os << "; Rt/Rc = " << rho << " leaves the fitted range [" << c.strength_ratio_min << ", "
           << c.strength_ratio_max
           << "] (strength_ratio_domain::warn extrapolates, with a warning)";
    }
    return os.str();
  }

  bool holds(double t) const { return micro_failure(t).law.empty(); }

  /// Narrows (pass, fail), a time where every condition holds and one where one fails, to two
  /// adjacent doubles by bisection, so that the range and the pointwise conditions agree
  /// exactly (this also locates the conditions without a closed-form crossing: E > 0, Rt > 0,
  /// Rc finite).
  std::pair<double, double> locate(double pass, double fail) const {
    for (int k = 0; k < 4096; ++k) {
      const double m = pass + 0.5 * (fail - pass);
      if (m == pass || m == fail) break;
      if (holds(m)) pass = m;
      else fail = m;
    }
    return {pass, fail};
  }

  /// The supported range is the first stretch of the macro laws' common validity on which every
  /// micro condition holds. ks/kn(t) is (6) inverted at nu(t): it crosses a bound r_b exactly
  /// where nu(t) = (6)(r_b). These crossing times (and where (6) inverted has its own pole) cut
  /// the validity into pieces on which the ks/kn conditions hold or fail throughout; each piece
  /// is probed at its middle and at its end, and a change located by locate(). An end at a
  /// calibration bound belongs to the range; an end at a pole or a zero does not.
  void compute_supported_range() {
    const time_range macro = m_laws.validity();
    m_supported = macro;
    if (macro.empty()) {
      m_limited_by = "Eqs. (1)-(4) (their validity ranges do not overlap)";
      return;
    }
    const auto& c = m_rel.coefficients();
    std::vector<double> pts{macro.lo};
    auto add_nu = [&](double nu) {
      if (!std::isfinite(nu)) return;
      const double tc = m_laws.poisson_ratio.time_at(nu);
      if (std::isfinite(tc) && tc > macro.lo && tc < macro.hi) pts.push_back(tc);
    };
    for (double rb : {c.ratio_min, c.ratio_max, c.modulus_p, c.modulus_q, 0.0})
      add_nu((c.poisson_a - c.poisson_b * rb) / (1.0 + c.poisson_c * rb));  // Eq. (6) at r_b
    if (c.poisson_c != 0.0) add_nu(-c.poisson_b / c.poisson_c);
    std::sort(pts.begin() + 1, pts.end());
    pts.push_back(macro.hi);
    // A probe inside (a, b); b may be infinite when a law holds for ever.
    auto middle = [](double a, double b) {
      return std::isfinite(b) ? a + 0.5 * (b - a) : a + 1.0 + std::abs(a);
    };
    // Probes of the piece (a, b]: its middle, then b (the last piece ends at hi, which belongs
    // to the validity unless open).
    auto probe_end = [&](std::size_t k) {
      return std::isfinite(pts[k + 1]) && (k + 2 < pts.size() || !macro.hi_open);
    };

    // 1. Where the range starts.
    std::size_t k = 0;
    double first = macro.lo;  // first time where every condition holds
    if (holds(macro.lo)) {
      m_supported.lo = macro.lo;
      m_supported.lo_open = macro.lo_open;
    } else {
      bool found = false;
      for (; k + 1 < pts.size(); ++k) {
        if (!(pts[k + 1] > pts[k])) continue;
        double pass = middle(pts[k], pts[k + 1]);
        double fail = pts[k];
        if (!holds(pass)) {
          if (!probe_end(k) || !holds(pts[k + 1])) continue;
          fail = pass;
          pass = pts[k + 1];
        }
        const auto [p, f] = locate(pass, fail);
        const failure why = micro_failure(f);
        first = p;
        m_supported.lo = why.closed ? p : f;
        m_supported.lo_open = !why.closed;
        found = true;
        break;
      }
      if (!found) {
        m_supported = time_range{macro.lo, macro.lo, true, true};
        m_limited_by = micro_failure(macro.lo).law;
        return;
      }
    }

    // 2. Where it ends.
    double prev = first;  // every condition holds at prev
    for (; k + 1 < pts.size(); ++k) {
      const double cut = pts[k + 1];
      if (!(cut > prev)) continue;
      const double mid = middle(prev, cut);
      if (!holds(mid)) {
        end_at(locate(prev, mid));
        return;
      }
      if (!probe_end(k)) break;
      if (!holds(cut)) {
        end_at(locate(mid, cut));
        return;
      }
      prev = cut;
    }
    // The macro laws end the range: name the one(s) whose validity ends there.
    m_limited_by.clear();
    auto name_if_end = [&](const auto& law) {
      if (law.validity().hi == macro.hi) {
        if (!m_limited_by.empty()) m_limited_by += " and ";
        m_limited_by += std::string(law.label());
      }
    };
    name_if_end(m_laws.compressive_strength);
    name_if_end(m_laws.tensile_strength);
    name_if_end(m_laws.elastic_modulus);
    name_if_end(m_laws.poisson_ratio);
  }

  /// Ends the supported range between the adjacent times (pass, fail).
  void end_at(std::pair<double, double> edge) {
    const failure f = micro_failure(edge.second);
    m_limited_by = f.law;
    m_supported.hi = f.closed ? edge.first : edge.second;
    m_supported.hi_open = !f.closed;
  }

  LawSet m_laws;
  macro_micro_relations m_rel;
  unweathered_rock m_rock;
  jiang_fixed_parameters m_fixed;
  strength_ratio_domain m_domain = strength_ratio_domain::refuse;
  time_range m_supported;
  std::string m_limited_by;
};

/// The chain with the paper's law forms.
using weathering_chain = basic_weathering_chain<>;

/// The paper's chain for a rock: Eqs. (1)-(4), the paper's coefficient set, Table 3.
inline weathering_chain paper_chain(const unweathered_rock& rock) {
  return weathering_chain(paper::macro_laws(), macro_micro_relations(paper::coefficients()), rock);
}

}  // namespace lithodem::weathering

#endif
