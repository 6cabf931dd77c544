/// \file macro_micro_relations.hpp
/// \brief Macro-micro relations of the DEM rock model, Eqs. (5)-(10) of the seed paper, with
/// their coefficients as a named set.
///
/// The functional forms are the paper's; the coefficients belong to one DEM model (the paper's
/// sample: 2D, PSD of Jiang et al. 2013, d50 = 1.3 mm, Jiang bond law). paper::coefficients() is
/// the paper's set; a set calibrated on lithodem's own DEM (same forms, other numbers) drops in
/// through macro_micro_coefficients or a coefficient file (coefficient_file.hpp).
///
/// Forms, with r = ks/kn and rho = Rt/Rc (SI, 2D per unit thickness 1 m):
///   (5)  E/ks = (c_E/d50) (1 - q_E kn/ks)/(ks/kn - p_E)  <=>  E = kn (c_E/d50)(r - q_E)/(r - p_E)
///   (6)  nu = (a_nu - b_nu r)/(1 + c_nu r)
///   (7)  sigma_t = Rt/(c_t d50^2)
///   (8)  sigma_c = k Rt
///   (9)  k = (k_0 - k_1 ln rho)/d50^2,  calibrated for r in [r_min, r_max]
///   (10) sigma_c = (k_0 - k_1 ln rho) Rt/d50^2            ((8) with (9))
///
/// Unit reading of the printed constants (docs/weathering.md, "Units"): the printed relations are
/// consistent only with E in GPa in (5), sigma_t in Pa in (7), sigma_c in MPa in (9)-(10), and kn,
/// ks in N/m, Rt, Rc in N, d50 in m, per 1 m of thickness. paper::coefficients() converts them
/// to SI once, with core/units.hpp, so that every coefficient here is dimensionless in SI.
#ifndef LITHODEM_WEATHERING_MACRO_MICRO_RELATIONS_HPP
#define LITHODEM_WEATHERING_MACRO_MICRO_RELATIONS_HPP

#include <algorithm>
#include <cmath>
#include <limits>
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/weathering/jiang_micro_parameters.hpp>
#include <lithodem/weathering/macro_laws.hpp>
#include <sstream>
#include <string>
#include <utility>

namespace lithodem::weathering {

/// Coefficients of Eqs. (5)-(10) in SI (see the file comment for the forms). Every number
/// defaults to NaN so that a hand-filled or fitted set that misses one fails validate().
struct macro_micro_coefficients {
  static constexpr double unset = std::numeric_limits<double>::quiet_NaN();
  std::string name;          ///< name of the set ("paper", or the calibration it came from)
  double d50 = unset;        ///< mean particle diameter d50 of the DEM sample (m), > 0
  double modulus_c = unset;  ///< c_E of Eq. (5) (-), > 0
  double modulus_q = unset;  ///< q_E of Eq. (5): E = 0 at r = q_E; pole of kn in Eq. (13) (-)
  double modulus_p = unset;  ///< p_E of Eq. (5): pole of E at r = p_E; zero of kn in Eq. (13) (-)
  double poisson_a = unset;  ///< a_nu of Eq. (6) (-)
  double poisson_b = unset;  ///< b_nu of Eq. (6) (-)
  double poisson_c = unset;  ///< c_nu of Eq. (6) (-)
  double tensile_c = unset;  ///< c_t of Eq. (7) (-), > 0
  double compressive_k0 = unset;  ///< k_0 of Eq. (9) (-)
  double compressive_k1 = unset;  ///< k_1 of Eq. (9) (-), != 0
  double ratio_min = unset;       ///< lower end of the ks/kn calibration range of Eq. (9) (-), > 0
  double ratio_max = unset;       ///< upper end of the ks/kn calibration range of Eq. (9) (-)
  /// Lower end of the Rt/Rc range Eq. (9) was fitted on (-), in (0, 1); NaN: unknown (a set
  /// from before the range was recorded, or the paper's, which does not print it).
  double strength_ratio_min = unset;
  /// Upper end of the Rt/Rc range Eq. (9) was fitted on (-), > strength_ratio_min; NaN: unknown.
  double strength_ratio_max = unset;

  /// True when the set records the Rt/Rc range it was fitted on.
  bool has_strength_ratio_range() const noexcept {
    return !std::isnan(strength_ratio_min) && !std::isnan(strength_ratio_max);
  }
  /// True when rho = Rt/Rc lies in the fitted range [strength_ratio_min, strength_ratio_max];
  /// false when outside or when the range is unknown.
  bool strength_ratio_fitted(double rho) const noexcept {
    return has_strength_ratio_range() && rho >= strength_ratio_min && rho <= strength_ratio_max;
  }

  /// Bounds (1/m) of the scale checks on modulus_c/d50 and 1/(tensile_c d50) in validate().
  static constexpr double scale_min = 1e-6;
  static constexpr double scale_max = 1e6;

  /// \throws invalid_parameter naming the first coefficient out of range.
  void validate() const {
    const std::string n = "macro_micro_coefficients[" + name + "].";
    check::positive(n + "d50 (m)", d50);
    check::positive(n + "modulus_c", modulus_c);
    check::finite(n + "modulus_q", modulus_q);
    check::finite(n + "modulus_p", modulus_p);
    if (modulus_q == modulus_p)
      throw invalid_parameter(n + "modulus_q", modulus_q, "!= modulus_p (Eq. (5) degenerates)");
    check::finite(n + "poisson_a", poisson_a);
    check::finite(n + "poisson_b", poisson_b);
    check::finite(n + "poisson_c", poisson_c);
    check::positive(n + "tensile_c", tensile_c);
    check::finite(n + "compressive_k0", compressive_k0);
    check::finite(n + "compressive_k1", compressive_k1);
    // Eq. (9): sigma_c/sigma_t = c_t (k_0 - k_1 ln(Rt/Rc)) must grow as the bond's tensile
    // strength falls against its compressive one (ln(Rt/Rc) more negative); k_1 <= 0 turns
    // that round and, inverted in Eq. (14), asks for Rt > Rc, which no bond law accepts.
    if (!(compressive_k1 > 0.0))
      throw invalid_parameter(n + "compressive_k1", compressive_k1,
                              "> 0 (Eq. (9): sigma_c/Rt must grow as Rt/Rc falls; k_1 = 0 "
                              "cannot be solved for Rt/Rc, k_1 < 0 asks for Rt > Rc)");
    // Scale checks on the two factors that carry units. A 2D disc packing per unit thickness
    // has E/kn of order 1/m (Eq. (5): E/kn = (c_E/d50) (r - q_E)/(r - p_E)) and sigma_t d50/Rt
    // of order 1/m (Eq. (7): sigma_t d50/Rt = 1/(c_t d50)); six decades either side of 1/m
    // catch a factor given in the wrong units (GPa for Pa, m for mm) without judging a fit.
    check::in_closed(n + "modulus_c/d50 (E/kn scale of Eq. (5), 1/m)", modulus_c / d50, scale_min,
                     scale_max);
    check::in_closed(n + "1/(tensile_c d50) (sigma_t d50/Rt of Eq. (7), 1/m)",
                     1.0 / (tensile_c * d50), scale_min, scale_max);
    check::positive(n + "ratio_min", ratio_min);
    check::finite(n + "ratio_max", ratio_max);
    check::less_than(n + "ratio_min", ratio_min, n + "ratio_max", ratio_max);
    // The Rt/Rc range is optional (unknown for older sets), but both ends or neither.
    if (std::isnan(strength_ratio_min) != std::isnan(strength_ratio_max))
      throw invalid_parameter(std::isnan(strength_ratio_min) ? n + "strength_ratio_min"
                                                             : n + "strength_ratio_max",
                              std::numeric_limits<double>::quiet_NaN(),
                              "given together with the other end of the Rt/Rc range");
    if (has_strength_ratio_range()) {
      // The Jiang bond needs Rt < Rc, so a fitted Rt/Rc lies in (0, 1).
      check::in_open(n + "strength_ratio_min (Rt/Rc)", strength_ratio_min, 0.0, 1.0);
      check::in_open(n + "strength_ratio_max (Rt/Rc)", strength_ratio_max, 0.0, 1.0);
      check::less_than(n + "strength_ratio_min", strength_ratio_min, n + "strength_ratio_max",
                       strength_ratio_max);
    }
  }
};

namespace paper {

/// The paper's coefficient set, Eqs. (5)-(10), converted to SI under the one consistent unit
/// reading: (5) E in GPa, (7) sigma_t in Pa, (9) sigma_c in MPa; kn in N/m, Rt in N, d50 in m.
inline macro_micro_coefficients coefficients() {
  macro_micro_coefficients c;
  c.name = "paper";
  c.d50 = 0.0013;                             // "d50 = 0.0013 m" (printed in m), section 3.3
  c.modulus_c = 5.993e-13 * units::GPa;       // Eq. (5), E printed in GPa
  c.modulus_q = 0.277;                        // Eq. (5)
  c.modulus_p = 0.259;                        // Eq. (5)
  c.poisson_a = 0.78;                         // Eq. (6)
  c.poisson_b = 0.1156;                       // Eq. (6)
  c.poisson_c = 3.80;                         // Eq. (6)
  c.tensile_c = 1716.6;                       // Eq. (7), sigma_t printed in Pa
  c.compressive_k0 = 2.6533e-9 * units::MPa;  // Eq. (9), sigma_c printed in MPa
  c.compressive_k1 = 3.887e-10 * units::MPa;  // Eq. (9)
  c.ratio_min = 0.3;                          // Eq. (9) calibrated for ks/kn in [0.3, 0.9]
  c.ratio_max = 0.9;
  return c;
}

}  // namespace paper

/// Eqs. (5)-(10) for one coefficient set: forward (micro -> macro, what a DEM sample with these
/// micro-parameters shows) and inverted (macro -> micro, what the micro laws are built from).
class macro_micro_relations {
 public:
  /// \throws invalid_parameter when a coefficient is out of range.
  explicit macro_micro_relations(macro_micro_coefficients c) : m_c(std::move(c)) { m_c.validate(); }

  /// The coefficient set.
  const macro_micro_coefficients& coefficients() const noexcept { return m_c; }

  /// True when r = ks/kn lies in the calibration range [ratio_min, ratio_max] of Eq. (9).
  bool calibrated(double r) const noexcept { return r >= m_c.ratio_min && r <= m_c.ratio_max; }

  /// (r - q_E)/(r - p_E): E/(kn c_E/d50) in Eq. (5).
  double modulus_shape(double r) const noexcept {
    return (r - m_c.modulus_q) / (r - m_c.modulus_p);
  }

  // Forward relations, micro -> macro.

  /// Eq. (5): E (Pa) of a sample with contact stiffnesses kn, ks (N/m).
  /// \throws invalid_parameter when ks/kn is outside the calibration range.
  double elastic_modulus(double kn, double ks) const {
    check::positive("kn (N/m)", kn);
    const double r = checked_ratio(ks / kn);
    // Eq. (5): E/ks = (c_E/d50)(1 - q_E kn/ks)/(ks/kn - p_E)
    const double E =
        ks * (m_c.modulus_c / m_c.d50) * (1.0 - m_c.modulus_q / r) / (r - m_c.modulus_p);
    if (!(std::isfinite(E) && E > 0)) {
      std::ostringstream os;
      os << "outside [" << std::min(m_c.modulus_p, m_c.modulus_q) << ", "
         << std::max(m_c.modulus_p, m_c.modulus_q) << "], where Eq. (5) gives E <= 0 or a pole";
      throw invalid_parameter("ks/kn", r, os.str());
    }
    return E;
  }
  /// Eq. (6): nu of a sample with stiffness ratio r = ks/kn.
  double poisson_ratio(double r) const {
    r = checked_ratio(r);
    return (m_c.poisson_a - m_c.poisson_b * r) / (1.0 + m_c.poisson_c * r);  // Eq. (6)
  }
  /// Eq. (7): sigma_t (Pa) of a sample with bond tensile strength rt (N).
  double tensile_strength(double rt) const {
    check::positive("Rt (N)", rt);
    return rt / (m_c.tensile_c * m_c.d50 * m_c.d50);  // Eq. (7)
  }
  /// Eq. (9): k = sigma_c/Rt (1/m^2) at the strength ratio Rt/Rc.
  double k_factor(double rt_over_rc) const {
    check::positive("Rt/Rc", rt_over_rc);
    return (m_c.compressive_k0 - m_c.compressive_k1 * std::log(rt_over_rc)) /
           (m_c.d50 * m_c.d50);  // Eq. (9)
  }
  /// Eq. (10), i.e. (8) with (9): sigma_c (Pa) of a sample with bond strengths rt, rc (N).
  double compressive_strength(double rt, double rc) const {
    check::positive("Rt (N)", rt);
    check::positive("Rc (N)", rc);
    return k_factor(rt / rc) * rt;  // Eq. (8)
  }
  /// Eqs. (5)-(10): the macro response of a sample with these micro-parameters.
  macro_properties macro(const jiang_micro_parameters& m) const {
    macro_properties p;
    p.E = elastic_modulus(m.kn, m.ks);
    p.nu = poisson_ratio(m.ks / m.kn);
    p.sigma_t = tensile_strength(m.rt);
    p.sigma_c = compressive_strength(m.rt, m.rc);
    return p;
  }

  // Inverted relations, macro -> micro (unchecked against the calibration range: the micro laws
  // check it with the weathering time at hand, to name the time range in the error).

  /// Eq. (6) solved for r = ks/kn: r = (a_nu - nu)/(b_nu + c_nu nu).
  double stiffness_ratio(double nu) const noexcept {
    return (m_c.poisson_a - nu) / (m_c.poisson_b + m_c.poisson_c * nu);
  }
  /// Eq. (5) solved for kn (N/m): kn = d50 E (r - p_E)/(c_E (r - q_E)). Has a pole at r = q_E and
  /// is negative between p_E and q_E.
  double normal_stiffness(double E, double r) const noexcept {
    return m_c.d50 * E / (m_c.modulus_c * modulus_shape(r));
  }
  /// Eq. (7) solved for Rt (N): Rt = c_t d50^2 sigma_t.
  double bond_tensile_strength(double sigma_t) const noexcept {
    return m_c.tensile_c * m_c.d50 * m_c.d50 * sigma_t;
  }
  /// Eq. (10) solved for ln(Rt/Rc): (k_0 - sigma_c d50^2/Rt)/k_1.
  double log_strength_ratio(double sigma_c, double rt) const noexcept {
    return (m_c.compressive_k0 - sigma_c * m_c.d50 * m_c.d50 / rt) / m_c.compressive_k1;
  }

 private:
  double checked_ratio(double r) const {
    if (!calibrated(r)) {
      std::ostringstream os;
      os << "[" << m_c.ratio_min << ", " << m_c.ratio_max
         << "] (calibration range of Eq. (9), coefficient set '" << m_c.name << "')";
      throw invalid_parameter("ks/kn", r, os.str());
    }
    return r;
  }
  macro_micro_coefficients m_c;
};

}  // namespace lithodem::weathering

#endif
