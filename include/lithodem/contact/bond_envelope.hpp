/// \file bond_envelope.hpp
/// \brief Peak strength envelope of a Jiang bond: the shape policies (logarithmic, parabolic),
/// the shear-rolling interaction policies (separate, elliptical) and the envelope that
/// combines them with the tension and compression cut-offs.
///
/// The envelope lives in the space (F_n, F_s, M) of a bond's normal force (compression
/// positive), shear force and rolling moment (2D, per unit thickness). Sources and
/// reconstruction status (docs/contact-laws.md; the reasoning: docs/reconstructions.md):
/// - Tension cut-off at F_n = -R_t and compression cut-off at F_n = R_c: Jiang et al. (2015),
///   IJRMMS 78, as summarised by the weathering paper (Jiang et al., "DEM investigation of
///   weathered rocks using a novel bond contact model", section 3.1 and Fig. 6).
/// - Between the cut-offs the peak shear strength R_s and peak rolling strength R_r "increase
///   with the normal force at first, and then decrease" (Jiang, Sun, Li & Zhu 2012, Mech.
///   Mater., abstract). Both are written R_s = mu_b S(F_n), R_r = beta_b r_common S(F_n) / 6
///   with one shape function S (N):
///   * logarithmic (default) [reconstructed, docs/reconstructions.md, 'Envelope shape']:
///       S(F_n) = (F_n + R_t) ln[(R_c + R_t) / (F_n + R_t)],
///     peak (R_c + R_t)/e at F_n + R_t = (R_c + R_t)/e. At F_n = 0 it gives
///     S = R_t ln(1 + R_c/R_t) ~ -R_t ln(R_t/R_c) for R_c >> R_t: the ln(R_t/R_c) dependence
///     of the unconfined strength in Eqs. (8)-(10) of the weathering paper.
///   * parabolic [reconstructed, docs/reconstructions.md, 'Envelope shape']:
///       S(F_n) = 4 S_max (F_n + R_t)(R_c - F_n) / (R_c + R_t)^2,  S_max = (R_c + R_t)/e,
///     i.e. the same peak value as the logarithmic form (so mu_b and beta_b keep their
///     meaning when the shape is swapped), reached at the mid-point (R_c - R_t)/2.
///   The rolling strength carries the same 1/6 as the residual rolling limit of the Jiang
///   contact (M* = F_n beta_p r_common / 6, contact/linear.hpp), so beta_b is a width ratio
///   like beta_p: a bond of width beta_b r_common whose normal capacity is S [reconstructed,
///   docs/reconstructions.md, 'Rolling strength'].
/// - Shear-rolling interaction: either separate checks (|F_s| >= R_s or |M| >= R_r) or the
///   elliptical coupling (F_s/R_s)^2 + (M/R_r)^2 >= 1 which, with a curved S, makes the
///   "elliptical paraboloid" surface of Jiang et al. (2012, abstract) [reconstructed,
///   docs/reconstructions.md, 'Shear-rolling interaction']. The failure mode on the peak
///   section is tension when the bond normal force is tensile, otherwise the larger of the
///   two ratios (shear or rolling).
#ifndef LITHODEM_CONTACT_BOND_ENVELOPE_HPP
#define LITHODEM_CONTACT_BOND_ENVELOPE_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <numbers>
#include <string>

namespace lithodem::contact {

/// Shape policies of the peak strength between the tension and compression cut-offs.
namespace envelope {

/// S(F_n) = (F_n + R_t) ln[(R_c + R_t)/(F_n + R_t)] (reconstructed; docs/reconstructions.md,
/// 'Envelope shape').
struct logarithmic {
  /// Name used in messages and tables.
  static constexpr const char* name = "logarithmic";
  /// Shape function S (N) at normal force fn in (-rt, rc); 0 at both ends.
  template <class S>
  static S strength(S fn, S rt, S rc) noexcept {
    const S x = fn + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * std::log((rc + rt) / x);
  }
  /// A lower bound of strength() without a logarithm: ln y >= 1 - 1/y with y = W / x,
  /// W = R_c + R_t, gives S >= x (W - x) / W. Lets mode_of() skip the logarithm for a bond
  /// far inside the envelope (most bonds at most steps).
  template <class S>
  static S lower_bound(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, w = rc + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * (w - x) / w;
  }
  /// The same bound times W, x (W - x): no division either (mode_of() folds W into its
  /// other factors).
  template <class S>
  static S scaled_lower_bound(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, w = rc + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * (w - x);
  }
};

/// S(F_n) = 4 S_max (F_n + R_t)(R_c - F_n)/(R_c + R_t)^2 with S_max = (R_c + R_t)/e, the
/// peak of the logarithmic form (reconstructed; docs/reconstructions.md, 'Envelope shape').
struct parabolic {
  /// Name used in messages and tables.
  static constexpr const char* name = "parabolic";
  /// Shape function S (N) at normal force fn in (-rt, rc); 0 at both ends.
  template <class S>
  static S strength(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, y = rc - fn;
    if (!(x > S(0)) || !(y > S(0))) return S(0);
    const S w = rc + rt;
    return S(4) * (w / std::numbers::e_v<S>)*x * y / (w * w);
  }
};

}  // namespace envelope

/// Policies for the interaction of shear and rolling in the peak envelope.
namespace interaction {

/// Shear and rolling are checked separately: utilisation max(a, b).
struct separate {
  /// Name used in messages and tables.
  static constexpr const char* name = "separate";
  /// Utilisation from the shear ratio a = |F_s|/R_s and rolling ratio b = |M|/R_r (>= 1:
  /// broken).
  template <class S>
  static S utilisation(S a, S b) noexcept {
    return std::max(a, b);
  }
  /// utilisation(a / l, b / l) < u for l > 0, without the divisions.
  template <class S>
  static bool below(S a, S b, S l, S u) noexcept {
    return std::max(a, b) < u * l;
  }
};

/// Elliptical coupling (F_s/R_s)^2 + (M/R_r)^2 >= 1: utilisation sqrt(a^2 + b^2).
struct elliptical {
  /// Name used in messages and tables.
  static constexpr const char* name = "elliptical";
  /// Utilisation from the shear and rolling ratios (>= 1: broken).
  template <class S>
  static S utilisation(S a, S b) noexcept {
    return std::sqrt(a * a + b * b);
  }
  /// utilisation(a / l, b / l) < u for l > 0, without the divisions and the root.
  template <class S>
  static bool below(S a, S b, S l, S u) noexcept {
    const S ul = u * l;
    return a * a + b * b < ul * ul;
  }
};

}  // namespace interaction

/// An envelope shape policy: `static S strength(S fn, S rt, S rc)` and a name.
template <class P>
concept envelope_shape = requires(double fn) {
  { P::strength(fn, fn, fn) } -> std::same_as<double>;
  { P::name } -> std::convertible_to<const char*>;
};

/// A shear-rolling interaction policy: `static S utilisation(S a, S b)` and a name.
template <class P>
concept shear_rolling_interaction = requires(double a) {
  { P::utilisation(a, a) } -> std::same_as<double>;
  { P::name } -> std::convertible_to<const char*>;
};

/// Strength parameters of a Jiang bond envelope (SI; 2D per unit thickness).
struct bond_strength {
  double tensile = 1.0e4;      ///< tensile cut-off R_t (N), > 0
  double compressive = 1.0e5;  ///< compressive cut-off R_c (N), > R_t
  double shear = 0.5;          ///< shear coefficient mu_b (-), > 0
  double rolling = 0.5;        ///< rolling coefficient beta_b (-), > 0
};

/// Result of an envelope check.
template <class S>
struct envelope_check {
  failure_mode mode = failure_mode::none;  ///< none while inside the envelope
  S utilisation = 0;  ///< >= 1 on or outside the envelope; the larger cut-off ratio otherwise
};

/// The full peak envelope: tension and compression cut-offs and the curved shear-rolling
/// section in between.
/// \tparam Shape       envelope::logarithmic or envelope::parabolic
/// \tparam Interaction interaction::separate or interaction::elliptical
/// \tparam S           scalar type
template <class Shape, class Interaction, class S = double>
class bond_envelope {
  static_assert(envelope_shape<Shape>,
                "bond_envelope: Shape needs 'static S strength(S fn, S rt, S rc)' and a name "
                "(use envelope::logarithmic or envelope::parabolic)");
  static_assert(shear_rolling_interaction<Interaction>,
                "bond_envelope: Interaction needs 'static S utilisation(S a, S b)' and a name "
                "(use interaction::separate or interaction::elliptical)");

 public:
  /// Validates and stores the strengths; \p prefix names the law in error messages.
  /// \throws invalid_parameter for non-positive strengths or R_t >= R_c.
  explicit bond_envelope(const bond_strength& p = {}, const std::string& prefix = "bond_envelope")
      : m_params(p) {
    check::positive(prefix + ".tensile_strength", p.tensile);
    check::positive(prefix + ".compressive_strength", p.compressive);
    check::less_than(prefix + ".tensile_strength", p.tensile, prefix + ".compressive_strength",
                     p.compressive);
    check::positive(prefix + ".bond_friction", p.shear);
    check::positive(prefix + ".bond_rolling_coefficient", p.rolling);
    m_rt = static_cast<S>(p.tensile);
    m_rc = static_cast<S>(p.compressive);
    m_mu = static_cast<S>(p.shear);
    m_beta = static_cast<S>(p.rolling);
    m_w_over_mu = static_cast<S>((p.compressive + p.tensile) / p.shear);
    m_6w_over_beta = static_cast<S>(6 * (p.compressive + p.tensile) / p.rolling);
  }

  /// The strengths as given.
  const bond_strength& params() const noexcept { return m_params; }

  /// Shape function S(F_n) (N).
  S shape(S fn) const noexcept { return Shape::strength(fn, m_rt, m_rc); }
  /// Peak shear strength R_s = mu_b S(F_n) (N).
  S shear_strength(S fn) const noexcept { return m_mu * shape(fn); }
  /// Peak rolling strength R_r = beta_b r_common S(F_n) / 6 (N m).
  S rolling_strength(S fn, S r_common) const noexcept {
    return m_beta * r_common * shape(fn) / S(6);
  }

  /// Checks the action (fn, fs, m) of a bond between discs of common radius r_common.
  envelope_check<S> check(S fn, S fs, S m, S r_common) const noexcept {
    envelope_check<S> c;
    if (fn <= -m_rt) {
      c.mode = failure_mode::tension;
      c.utilisation = -fn / m_rt;
      return c;
    }
    if (fn >= m_rc) {
      c.mode = failure_mode::compression;
      c.utilisation = fn / m_rc;
      return c;
    }
    const S rs = shear_strength(fn), rr = rolling_strength(fn, r_common);
    // Inside (-R_t, R_c) S > 0 up to rounding at the very ends; a vanishing strength with a
    // non-zero action is a failure.
    const S a = ratio(std::abs(fs), rs), b = ratio(std::abs(m), rr);
    c.utilisation = Interaction::utilisation(a, b);
    // Mode label on the peak section: a bond that fails while pulled apart (F_n < 0) is a
    // tension failure, one that fails while pressed a shear or rolling failure (the larger
    // ratio). The paper counts "tension" against "shear-rolling" failures (Fig. 15b); since
    // both peak strengths vanish at -R_t, labelling by the larger ratio alone would call
    // almost every tensile failure a shear failure [reconstructed, docs/contact-laws.md].
    if (c.utilisation >= S(1))
      c.mode = fn < S(0) ? failure_mode::tension
                         : (a >= b ? failure_mode::shear : failure_mode::rolling);
    return c;
  }

  /// The failure mode of the action (fn, fs, m): always check(fn, fs, m, r_common).mode, but
  /// cheaper. With a shape's lower bound of the strength (Shape::lower_bound, where it has
  /// one) the utilisation computed from the bound is an upper bound of the true one (both
  /// interaction policies grow with either ratio); below 0.999, which leaves room for the
  /// rounding of both computations, the bond is inside and the exact check is skipped.
  failure_mode mode_of(S fn, S fs, S m, S r_common) const noexcept {
    if constexpr (requires {
                    Shape::scaled_lower_bound(fn, m_rt, m_rc);
                    { Interaction::below(fn, fn, fn, fn) } -> std::same_as<bool>;
                  }) {
      // The same test without division, logarithm or root: with L = W S_lb (the shape's
      // scaled bound) the ratios |F_s| / (mu_b S_lb) and 6 |M| / (beta_b r_common S_lb) are
      // A / (L r_common) and B / (L r_common) with A = |F_s| r_common W / mu_b and
      // B = |M| 6 W / beta_b (W / mu_b and 6 W / beta_b are kept from the constructor).
      if (fn > -m_rt && fn < m_rc) {
        const S l = Shape::scaled_lower_bound(fn, m_rt, m_rc) * r_common;
        if (l > S(0) && Interaction::below(std::abs(fs) * r_common * m_w_over_mu,
                                           std::abs(m) * m_6w_over_beta, l, S(0.999)))
          return failure_mode::none;
      }
    } else if constexpr (requires { Shape::lower_bound(fn, m_rt, m_rc); }) {
      if (fn > -m_rt && fn < m_rc) {
        const S lb = Shape::lower_bound(fn, m_rt, m_rc);
        if (lb > S(0)) {
          const S a = std::abs(fs) / (m_mu * lb), b = std::abs(m) * S(6) / (m_beta * r_common * lb);
          if (Interaction::utilisation(a, b) < S(0.999)) return failure_mode::none;
        }
      }
    }
    return check(fn, fs, m, r_common).mode;
  }

 private:
  static S ratio(S v, S cap) noexcept {
    if (cap > S(0)) return v / cap;
    return v > S(0) ? S(1) : S(0);
  }

  bond_strength m_params;
  S m_rt = 0, m_rc = 0, m_mu = 0, m_beta = 0;
  S m_w_over_mu = 0, m_6w_over_beta = 0;  // (R_c + R_t) / mu_b and 6 (R_c + R_t) / beta_b (mode_of)
};

}  // namespace lithodem::contact

#endif
