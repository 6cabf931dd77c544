/// \file linear.hpp
/// \brief Linear spring-dashpot contact with Coulomb friction, and the same with rolling
/// resistance after Jiang, Yu & Harris (2005).
///
/// Equations (conventions of contact/pair.hpp; 2D per unit thickness):
/// - Normal: F_n = k_n u_n - c_n v_n with u_n the overlap, v_n = v_rel . n, and the dashpot
///   c_n = 2 zeta_n sqrt(m_eff k_n) (PFC linear model, Itasca documentation "Linear Model").
///   The contact carries no tension: F_n >= 0 unless params.dashpot_tension is set, in which
///   case the classical spring-dashpot is kept until the overlap vanishes.
/// - Tangential: incremental spring F_s <- F_s - k_s v_s dt, dashpot -c_s v_s with
///   c_s = 2 zeta_s sqrt(m_eff k_s), Coulomb limit |F_s| <= mu max(F_n, 0) (a tensile dashpot
///   force gives no friction). Sliding when the spring force exceeds the limit: the spring is
///   scaled back to it and the dashpot is inactive (PFC linear model). Otherwise the dashpot
///   acts beside the spring, cut back where the total would exceed the limit. In 2D F_s is a
///   scalar along t = z x n, so it rotates with the contact automatically; in 3D the spring
///   vector is projected onto the current tangent plane and rescaled every step (LAMMPS
///   GRANULAR, rotate_rescale).
/// - Rolling (linear_rolling only), Jiang, Yu & Harris (2005), reconstructed as explained in
///   docs/reconstructions.md, 'Rolling resistance': contact width B = beta * r_common with
///   r_common = 2 r_i r_j / (r_i + r_j); rolling stiffness k_r = k_n B^2 / 12; rolling limit
///   M* = F_n B / 6 (2D). In 3D the circular-contact analogues k_r = k_n B^2 / 16 and
///   M* = F_n B / 8 are used (I/A and I/(A B/2) of a disc of diameter B).
///   Rolling angle: with rolling_angle::jiang (default) the rolling angle increment is
///   d theta_r = (omega_j - omega_i) dt / 2, Jiang's geometric rolling displacement divided by
///   r_common; with rolling_angle::relative_rotation it is (omega_j - omega_i) dt (PFC rrlinear,
///   YADE). M <- M - k_r d theta_r, capped at |M| <= M* (with max(F_n, 0)); the rolling dashpot
///   c_r = c_n B^2/12 (2D) follows the rules of the tangential one. Calibrated beta values are
///   only transferable within one convention.
/// - Opening: when the overlap vanishes the history is reset; the energy left in the
///   tangential and rolling springs is reported as friction_work (see contact()).
#ifndef LITHODEM_CONTACT_LINEAR_HPP
#define LITHODEM_CONTACT_LINEAR_HPP

#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/linear_simd.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace lithodem::contact {

/// Definition of the rolling angle (see the file comment).
enum class rolling_angle : std::uint8_t {
  jiang,              ///< (omega_j - omega_i) dt / 2: Jiang's rolling displacement / r_common
  relative_rotation,  ///< (omega_j - omega_i) dt: relative rotation (PFC rrlinear, YADE)
};

/// Parameters of the linear contact (SI; in 2D per unit thickness).
struct linear_params {
  double kn = 1.0e8;            ///< normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;            ///< tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;        ///< Coulomb friction coefficient mu (-), >= 0
  double normal_damping = 0.0;  ///< critical damping ratio zeta_n of the normal dashpot, [0, 1)
  double tangential_damping =
      0.0;  ///< critical damping ratio zeta_s of the tangential dashpot, [0, 1)
  bool dashpot_tension = false;  ///< let the dashpot pull while the discs separate
};

/// Parameters of the linear contact with Jiang rolling resistance.
struct linear_rolling_params {
  double kn = 1.0e8;                 ///< normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;                 ///< tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;             ///< Coulomb friction coefficient mu (-), >= 0
  double normal_damping = 0.0;       ///< critical damping ratio zeta_n, [0, 1)
  double tangential_damping = 0.0;   ///< critical damping ratio zeta_s, [0, 1)
  bool dashpot_tension = false;      ///< let the dashpot pull while the discs separate
  double rolling_coefficient = 0.5;  ///< beta: contact width B = beta r_common (-), >= 0
  rolling_angle convention = rolling_angle::jiang;  ///< definition of the rolling angle
};

namespace detail {

/// Tangential and rolling history of the linear family.
template <class Space, bool Rolling>
struct linear_state;

template <class Space>
struct linear_state<Space, false> {
  /// Tangential spring force on j: scalar along t in 2D, vector in 3D (N).
  std::conditional_t<Space::dim == 2, typename Space::scalar, typename Space::vec> shear{};
  linear_state() {
    if constexpr (Space::dim == 3) shear.setZero();
  }
};

template <class Space>
struct linear_state<Space, true> {
  /// Tangential spring force on j (N).
  std::conditional_t<Space::dim == 2, typename Space::scalar, typename Space::vec> shear{};
  /// Rolling spring moment on j (N m).
  typename Space::angvel rolling{};
  linear_state() {
    if constexpr (Space::dim == 3) {
      shear.setZero();
      rolling.setZero();
    }
  }
};

/// Signed magnitude helpers so that one code path serves 2D (scalars) and 3D (vectors).
template <class S>
LITHODEM_ALWAYS_INLINE S mag(S v) {
  return std::abs(v);
}
template <class S, int N>
LITHODEM_ALWAYS_INLINE S mag(const Eigen::Matrix<S, N, 1>& v) {
  return v.norm();
}
template <class S>
LITHODEM_ALWAYS_INLINE S dotp(S a, S b) {
  return a * b;
}
template <class S, int N>
LITHODEM_ALWAYS_INLINE S dotp(const Eigen::Matrix<S, N, 1>& a, const Eigen::Matrix<S, N, 1>& b) {
  return a.dot(b);
}

/// The part lambda d (lambda in [0, 1], as large as possible) of a dashpot force d that can act
/// beside a spring force s, |s| <= limit, without |s + lambda d| exceeding the limit.
template <class V, class S>
LITHODEM_ALWAYS_INLINE V limited_dashpot(const V& s, const V& d, S limit) {
  const V total = s + d;
  if (dotp(total, total) <= limit * limit) return d;
  // |s + lambda d|^2 = limit^2: a lambda^2 + 2 b lambda + c = 0 with c = |s|^2 - limit^2 <= 0.
  const S a = dotp(d, d);
  if (!(a > S(0))) return d;
  const S b = dotp(s, d);
  const S c = dotp(s, s) - limit * limit;
  const S lambda = (-b + std::sqrt(std::max(S(0), b * b - a * c))) / a;
  return V(d * std::clamp(lambda, S(0), S(1)));
}

/// Projects a 3D history vector onto the plane normal to n, keeping its magnitude.
template <class S>
LITHODEM_ALWAYS_INLINE Eigen::Matrix<S, 3, 1> rotate_rescale(const Eigen::Matrix<S, 3, 1>& h,
                                                             const Eigen::Matrix<S, 3, 1>& n) {
  const S m2 = h.squaredNorm();
  if (m2 == S(0)) return h;
  Eigen::Matrix<S, 3, 1> p = h - h.dot(n) * n;
  const S p2 = p.squaredNorm();
  if (p2 == S(0)) return Eigen::Matrix<S, 3, 1>::Zero();
  return p * std::sqrt(m2 / p2);
}

}  // namespace detail

/// The linear family. \tparam Rolling adds the Jiang rolling spring and its limit.
template <class Space, bool Rolling>
class basic_linear_law {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = std::conditional_t<Rolling, linear_rolling_params, linear_params>;
  using contact_state = detail::linear_state<Space, Rolling>;
  /// True when the law carries a rolling spring.
  static constexpr bool has_rolling = Rolling;
  /// Without the rolling spring the law applies no pure moment (contact/concepts.hpp).
  static constexpr bool moment_free = !Rolling;
  /// The two-pair SSE2 kernel (contact/linear_simd.hpp) for contact::linear in 2D, double;
  /// none otherwise.
  using pair_kernel = std::conditional_t<!Rolling && std::is_same_v<Space, space<2, double>>,
                                         simd::linear_pairs_2d_kernel, kernel::none>;

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit basic_linear_law(const params_type& p = {}) : m_params(p) {
    const char* law = Rolling ? "linear_rolling" : "linear";
    const std::string n(law);
    check::positive(n + ".kn", p.kn);
    check::non_negative(n + ".ks", p.ks);
    check::non_negative(n + ".friction", p.friction);
    check::in_half_open(n + ".normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open(n + ".tangential_damping", p.tangential_damping, 0.0, 1.0);
    m_kn = static_cast<scalar>(p.kn);
    m_ks = static_cast<scalar>(p.ks);
    m_mu = static_cast<scalar>(p.friction);
    m_zn = static_cast<scalar>(p.normal_damping);
    m_zs = static_cast<scalar>(p.tangential_damping);
    m_damped = m_zn > 0 || m_zs > 0;
    if constexpr (Rolling) {
      check::non_negative(n + ".rolling_coefficient", p.rolling_coefficient);
      m_beta = static_cast<scalar>(p.rolling_coefficient);
      m_angle_factor = p.convention == rolling_angle::jiang ? scalar(0.5) : scalar(1);
      m_kr_per_r2 = m_kn * m_beta * m_beta * inertia_factor() * m_angle_factor;
    }
  }

  /// The parameters as given.
  const params_type& params() const noexcept { return m_params; }
  /// True when a dashpot is on (normal_damping or tangential_damping > 0).
  bool damped() const noexcept { return m_damped; }

  /// Contact width B = beta r_common (m) (rolling law only).
  scalar contact_width(const pair_geometry<Space>& g) const noexcept requires Rolling {
    return m_beta * g.radius_common;
  }

  /// Rolling stiffness per radian of relative rotation omega_j - omega_i (N m/rad).
  scalar rolling_stiffness(const pair_geometry<Space>& g) const noexcept requires Rolling {
    // k_n B^2 I/A (x the angle factor) with B = beta r_common; the factor of r_common^2 is
    // kept from the constructor.
    return m_kr_per_r2 * g.radius_common * g.radius_common;
  }

  /// Rolling stiffness / r_common^2 (N m/rad/m^2) (rolling law only): rolling_stiffness(g) is
  /// this x r_common x r_common (the two-pair kernels form it the same way).
  scalar rolling_stiffness_per_r2() const noexcept requires Rolling { return m_kr_per_r2; }
  /// M* / (F_n B) of the rolling limit: 1/6 in 2D, 1/8 in 3D.
  static constexpr scalar rolling_limit_factor() noexcept { return limit_factor(); }

  /// Rolling moment limit M* for a normal force fn (N m).
  scalar rolling_limit(const pair_geometry<Space>& g, scalar fn) const noexcept requires Rolling {
    return fn * contact_width(g) * limit_factor();
  }

  /// Unbonded contact: force on j, next state and dissipation of one step.
  contact_result<Space, contact_state> contact(const pair_geometry<Space>& g,
                                               const pair_kinematics<Space>& k, scalar dt,
                                               const contact_state& prev) const noexcept {
    contact_result<Space, contact_state> r;
    if (!(g.overlap > scalar(0))) {
      // Open contact: the history is reset (default state). The energy still held by the
      // tangential and rolling springs goes with it. In continuous time the Coulomb and
      // rolling limits, which vanish with F_n, slide the springs off before the discs part;
      // a discrete step can leave up to (mu k_n v_n dt)^2 / (2 k_s) in them. It is booked as
      // slip dissipation, so that the energy ledger closes (it is O(dt^2) per contact).
      r.f.force = vec::Zero();
      r.f.moment = geom::zero_angvel<Space>();
      r.friction_work = history_energy(g, prev);
      return r;
    }
    const vec& n = g.normal;
    const scalar vn = k.v_rel.dot(n);
    const scalar fn_el = m_kn * g.overlap;
    // Undamped contacts (the usual choice beside local damping) skip the dashpot arithmetic;
    // the results are those of a zero dashpot.
    scalar cn = 0;
    scalar fn = fn_el;
    if (LITHODEM_UNLIKELY(m_damped) && m_zn > 0) {
      cn = scalar(2) * m_zn * std::sqrt(g.mass_eff * m_kn);
      fn = fn_el - cn * vn;
      if (!m_params.dashpot_tension && fn < scalar(0)) fn = scalar(0);
      r.dashpot_work = -(fn - fn_el) * vn * dt;
    }

    // Tangential spring (history in the co-rotating frame).
    using shear_t = decltype(prev.shear);
    shear_t vs;
    shear_t spring_prev;
    if constexpr (Space::dim == 2) {
      const vec t(-n[1], n[0]);
      vs = k.v_rel.dot(t);
      spring_prev = prev.shear;
    } else {
      vs = k.v_rel - vn * n;
      spring_prev = detail::rotate_rescale(prev.shear, n);
    }
    shear_t spring = spring_prev - m_ks * dt * vs;
    const scalar cs = LITHODEM_UNLIKELY(m_damped) && m_zs > 0
                          ? scalar(2) * m_zs * std::sqrt(g.mass_eff * m_ks)
                          : scalar(0);
    // A tensile normal force (dashpot_tension) gives no friction capacity: the limit is
    // mu max(F_n, 0), never negative (a negative limit would reverse the friction force).
    const scalar fn_pos = std::max(fn, scalar(0));
    const scalar limit = m_mu * fn_pos;
    shear_t ft;
    const scalar spring_mag = detail::mag(spring);
    if (spring_mag > limit) {
      // Sliding: the spring sits on the Coulomb limit and the dashpot is inactive (PFC linear
      // model: the slip test is made on the spring force).
      spring = spring_mag > scalar(0) ? shear_t(spring * (limit / spring_mag))
                                      : shear_t(spring * scalar(0));
      ft = spring;
    } else {
      // Sticking: spring and dashpot in parallel, the dashpot cut back where it would carry
      // the total past mu F_n. The spring keeps only its own elastic force: storing the
      // capped total in it (dashpot force included) would create elastic energy from nothing.
      if (cs > 0) {
        const shear_t fd = detail::limited_dashpot(spring, shear_t(-cs * vs), limit);
        ft = spring + fd;
        r.dashpot_work -= detail::dotp(fd, vs) * dt;
      } else {
        ft = spring;
      }
    }
    // Energy absorbed by the spring-slider over the step (trapezoid rule; zero in the
    // elastic range) minus the change of stored energy = sliding dissipation.
    if (m_ks > 0) {
      const scalar absorbed = -scalar(0.5) * detail::dotp(shear_t(spring_prev + spring), vs) * dt;
      const scalar stored =
          scalar(0.5) * (detail::dotp(spring, spring) - detail::dotp(spring_prev, spring_prev)) /
          m_ks;
      r.friction_work = std::max(scalar(0), absorbed - stored);
    }
    r.next.shear = spring;

    if constexpr (Space::dim == 2) {
      r.f.force = fn * n + ft * vec(-n[1], n[0]);
    } else {
      r.f.force = fn * n + ft;
    }

    if constexpr (Rolling) {
      const scalar b = contact_width(g);
      const scalar kr = rolling_stiffness(g);
      angvel w_roll;
      angvel m_prev;
      if constexpr (Space::dim == 2) {
        w_roll = k.omega_rel;
        m_prev = prev.rolling;
      } else {
        w_roll = k.omega_rel - k.omega_rel.dot(n) * n;  // bending part only (no twisting)
        m_prev = detail::rotate_rescale(prev.rolling, n);
      }
      angvel m_roll = m_prev - kr * dt * w_roll;
      // Rolling dashpot of the distributed normal dashpots: c_r = c_n B^2/12 (2D).
      const scalar cr =
          LITHODEM_UNLIKELY(m_damped) ? cn * b * b * inertia_factor() * m_angle_factor : scalar(0);
      const scalar mlim = fn_pos * b * limit_factor();
      angvel m_tot;
      const scalar m_mag = detail::mag(m_roll);
      if (m_mag > mlim) {
        // Rolling slip: the spring sits on M*, the dashpot is inactive (as for sliding).
        m_roll = m_mag > scalar(0) ? angvel(m_roll * (mlim / m_mag)) : angvel(m_roll * scalar(0));
        m_tot = m_roll;
      } else {
        if (cr > 0) {
          const angvel md = detail::limited_dashpot(m_roll, angvel(-cr * w_roll), mlim);
          m_tot = m_roll + md;
          r.dashpot_work -= detail::dotp(md, w_roll) * dt;
        } else {
          m_tot = m_roll;
        }
      }
      if (kr > 0) {
        const scalar absorbed = -scalar(0.5) * detail::dotp(angvel(m_prev + m_roll), w_roll) * dt;
        const scalar stored =
            scalar(0.5) * (detail::dotp(m_roll, m_roll) - detail::dotp(m_prev, m_prev)) / kr;
        r.friction_work += std::max(scalar(0), absorbed - stored);
      }
      r.next.rolling = m_roll;
      r.f.moment = m_tot;
    } else {
      r.f.moment = geom::zero_angvel<Space>();
    }
    return r;
  }

  /// Stiffness for the critical time-step estimate.
  pair_stiffness<scalar> stiffness(const pair_geometry<Space>& g) const noexcept {
    pair_stiffness<scalar> s;
    s.normal = m_kn;
    s.tangential = m_ks;
    if constexpr (Rolling) s.rolling = rolling_stiffness(g);
    (void)g;
    s.damping_ratio = std::max(m_zn, m_zs);
    return s;
  }

  /// Elastic energy stored in the contact (J): normal, tangential and rolling springs; 0 for
  /// an open contact (overlap <= 0).
  scalar elastic_energy(const pair_geometry<Space>& g, const contact_state& s) const noexcept {
    if (!(g.overlap > scalar(0))) return scalar(0);
    return scalar(0.5) * m_kn * g.overlap * g.overlap + history_energy(g, s);
  }

 private:
  // Energy of the tangential and rolling springs of state s (J): F_s^2/(2 k_s) + M^2/(2 k_r).
  scalar history_energy(const pair_geometry<Space>& g, const contact_state& s) const noexcept {
    scalar e = 0;
    if (m_ks > 0) e += scalar(0.5) * detail::dotp(s.shear, s.shear) / m_ks;
    if constexpr (Rolling) {
      const scalar kr = rolling_stiffness(g);
      if (kr > 0) e += scalar(0.5) * detail::dotp(s.rolling, s.rolling) / kr;
    } else {
      (void)g;
    }
    return e;
  }

  // I/A of the contact width: B^2/12 (strip, 2D) or B^2/16 (disc, 3D).
  static constexpr scalar inertia_factor() {
    return Space::dim == 2 ? scalar(1) / 12 : scalar(1) / 16;
  }
  // M*/(F_n B): 1/6 (2D) or 1/8 (3D).
  static constexpr scalar limit_factor() { return Space::dim == 2 ? scalar(1) / 6 : scalar(1) / 8; }

  params_type m_params;
  scalar m_kn = 0, m_ks = 0, m_mu = 0, m_zn = 0, m_zs = 0;
  bool m_damped = false;  // a dashpot is on: the undamped contact skips their arithmetic
  scalar m_beta = 0, m_angle_factor = 1;
  scalar m_kr_per_r2 = 0;  // rolling stiffness / r_common^2 (rolling law only)
};

/// Policy: linear spring-dashpot with Coulomb friction, no rolling resistance.
struct linear {
  template <class Space>
  using bind = basic_linear_law<Space, false>;
};

/// Policy: linear spring-dashpot with Coulomb friction and Jiang, Yu & Harris (2005) rolling
/// resistance (the unbonded Jiang contact).
struct linear_rolling {
  template <class Space>
  using bind = basic_linear_law<Space, true>;
};

}  // namespace lithodem::contact

#endif
