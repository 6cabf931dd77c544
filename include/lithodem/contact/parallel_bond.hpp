/// \file parallel_bond.hpp
/// \brief The bonded-particle model of Potyondy & Cundall (2004): a parallel bond (an elastic
/// beam of radius R_bar = lambda min(R_i, R_j) across the contact) in parallel with the linear
/// contact (contact::linear), in 2D and 3D.
///
/// Equations (Potyondy & Cundall 2004, Int. J. Rock Mech. Min. Sci. 41, section 2.2, as
/// reconstructed in docs/reconstructions.md, 'Parallel-bond equations'; conventions of
/// contact/pair.hpp):
/// - Section: 2D (thickness t = units::unit_thickness) A = 2 R_bar t, I = (2/3) t R_bar^3;
///   3D A = pi R_bar^2, I = pi R_bar^4 / 4, J = pi R_bar^4 / 2.
/// - Bond springs with normal and shear stiffness per area k_n_bar, k_s_bar (Pa/m).
///   Normal force from the stress-free reference distance d_0 of installation,
///   F_n = k_n_bar A (d_0 - d) (absolute form; equal to P&C's increments
///   dF_n = k_n_bar A dU_n for constant stiffness, without drift), compression positive.
///   Shear force dF_s = -k_s_bar A v_s dt, bending moment dM_b = -k_n_bar I dtheta_b and, in
///   3D, twisting moment dM_t = -k_s_bar J dtheta_t, with dtheta = (omega_j - omega_i) dt split
///   into its twist (along n) and bending parts (P&C Eq. 5 ff.).
/// - Frame: in 2D F_s and M_b are scalars of the co-rotating (n, t) frame. In 3D the stored
///   shear force and bending moment are rotated every step by the rotation that takes the
///   normal of the previous step to the current one (no spurious forces under a rigid
///   rotation); the twist
///   moment is a scalar along n. The spin of the pair about n itself does not rotate them
///   (the kinematics handed to a law carry the relative rotation only).
/// - Maximum stresses at the bond periphery (P&C Eqs. 11-12, moment-contribution factor
///   beta_bar of PFC 5 "linearpbond", 1 in P&C 2004):
///   sigma_max = -F_n/A + beta_bar |M_b| R_bar / I   (tension positive),
///   tau_max   = |F_s|/A + beta_bar |M_t| R_bar / J  (no twist term in 2D).
///   The bond breaks in tension when sigma_max >= sigma_c and in shear when
///   tau_max >= tau_c = c - sigma tan(phi), sigma = -F_n/A (PFC 5 "linearpbond" shear
///   strength; phi = 0 gives P&C 2004's constant tau_c = c). Where both are reached the mode
///   is the larger ratio. On breakage the bond part is excluded from that step's force and its
///   strain energy F_n^2/(2 k_n A) + |F_s|^2/(2 k_s A) + |M_b|^2/(2 k_n I) + M_t^2/(2 k_s J)
///   is released; the linear contact (no tension, Coulomb friction) remains.
#ifndef LITHODEM_CONTACT_PARALLEL_BOND_HPP
#define LITHODEM_CONTACT_PARALLEL_BOND_HPP

#include <lithodem/contact/bonded_law.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/core/units.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

namespace lithodem::contact {

/// Parameters of the parallel-bond model (SI; 2D per unit thickness). The bond defaults are
/// placeholders of consistent magnitude for millimetre discs with the linear defaults
/// (k_n_bar A ~ k_n); calibrate them. P&C 2004 derive k_n_bar = E_c / (R_i + R_j) from a
/// bond modulus E_c and use k_n_bar / k_s_bar = 2.5, lambda = 1.
struct parallel_bond_params {
  // Linear contact (contact::linear).
  double kn = 1.0e8;                ///< contact normal stiffness k_n (N/m), > 0
  double ks = 4.0e7;                ///< contact tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;            ///< contact friction coefficient mu (-), >= 0
  double normal_damping = 0.0;      ///< critical damping ratio of the normal dashpot, [0, 1)
  double tangential_damping = 0.0;  ///< critical damping ratio of the tangential dashpot, [0, 1)
  // Parallel bond.
  double radius_multiplier = 1.0;         ///< lambda_bar: R_bar = lambda_bar min(R_i, R_j) (-), > 0
  double bond_normal_stiffness = 5.0e10;  ///< k_n_bar, normal stiffness per area (Pa/m), > 0
  double bond_shear_stiffness = 2.0e10;   ///< k_s_bar, shear stiffness per area (Pa/m), > 0
  double tensile_strength = 1.0e7;        ///< sigma_c_bar (Pa), > 0
  double shear_strength = 1.0e7;          ///< cohesion c_bar: tau_c at zero normal stress (Pa), > 0
  double friction_angle = 0.0;            ///< phi_bar (rad), [0, pi/2): tau_c = c - sigma tan(phi)
  double moment_factor = 1.0;             ///< beta_bar, moment contribution to the stresses, [0, 1]
};

namespace detail {

template <class Space>
struct parallel_bond_state;

template <class S>
struct parallel_bond_state<space<2, S>> {
  S reference_distance = 0;  ///< centre distance d_0 at installation (m)
  S shear = 0;               ///< bond shear force on j along t = z x n (N)
  S bending = 0;             ///< bond bending moment on j (N m)
};

template <class S>
struct parallel_bond_state<space<3, S>> {
  S reference_distance = 0;        ///< centre distance d_0 at installation (m)
  Eigen::Matrix<S, 3, 1> normal;   ///< contact normal of the last committed step
  Eigen::Matrix<S, 3, 1> shear;    ///< bond shear force on j, tangent to the contact plane (N)
  Eigen::Matrix<S, 3, 1> bending;  ///< bond bending moment on j, in the contact plane (N m)
  S twist = 0;                     ///< bond twisting moment on j along n (N m)
  parallel_bond_state()
      : normal(Eigen::Matrix<S, 3, 1>::UnitX()), shear(Eigen::Matrix<S, 3, 1>::Zero()),
        bending(Eigen::Matrix<S, 3, 1>::Zero()) {}
};

/// Rotates v by the minimal rotation taking unit a to unit b (Rodrigues, axis a x b).
template <class S>
LITHODEM_ALWAYS_INLINE Eigen::Matrix<S, 3, 1> rotate_between(const Eigen::Matrix<S, 3, 1>& v,
                                                             const Eigen::Matrix<S, 3, 1>& a,
                                                             const Eigen::Matrix<S, 3, 1>& b) {
  const Eigen::Matrix<S, 3, 1> w = a.cross(b);
  const S c = a.dot(b);
  if (c <= S(-1) + std::numeric_limits<S>::epsilon()) return v - v.dot(b) * b;  // reversal
  return v + w.cross(v) + w.cross(w.cross(v)) / (S(1) + c);
}

}  // namespace detail

/// Action of a parallel bond on j (compression positive): scalars in 2D, vectors in 3D.
template <class Space>
struct parallel_bond_action {
  using scalar = typename Space::scalar;
  scalar normal = 0;  ///< normal force, compression positive (N)
  std::conditional_t<Space::dim == 2, scalar, typename Space::vec> shear{};  ///< shear force (N)
  typename Space::angvel bending{};  ///< bending moment (N m)
  scalar twist = 0;                  ///< twisting moment about n (N m), 0 in 2D
  parallel_bond_action() {
    if constexpr (Space::dim == 3) {
      shear.setZero();
      bending.setZero();
    }
  }
};

/// Maximum periphery stresses of a parallel bond.
template <class S>
struct parallel_bond_stress {
  S tensile = 0;         ///< sigma_max = -F_n/A + beta |M_b| R/I (Pa), tension positive
  S shear = 0;           ///< tau_max = |F_s|/A + beta |M_t| R/J (Pa)
  S shear_strength = 0;  ///< tau_c = c - sigma tan(phi) at the current normal stress (Pa)
};

/// The parallel-bond law (Potyondy & Cundall 2004) for a 2D or 3D space.
template <class Space>
class parallel_bond_law
    : public bonded_law_base<basic_linear_law<Space, false>, parallel_bond_params> {
  using base = bonded_law_base<basic_linear_law<Space, false>, parallel_bond_params>;

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = parallel_bond_params;
  /// The linear contact that acts in parallel with the bond and survives it.
  using contact_law_type = basic_linear_law<Space, false>;
  using contact_state = typename contact_law_type::contact_state;
  using bond_state = detail::parallel_bond_state<space<Space::dim, scalar>>;
  using action_type = parallel_bond_action<Space>;

  /// Section of a bond: radius, area, second moment, polar moment.
  struct section {
    scalar radius = 0;   ///< R_bar (m)
    scalar area = 0;     ///< A (m^2; 2 R_bar x unit thickness in 2D)
    scalar inertia = 0;  ///< I (m^4)
    scalar polar = 0;    ///< J (m^4), 0 in 2D
  };

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit parallel_bond_law(const params_type& p = {}) : base{validated(p), contact_params(p)} {
    m_knb = static_cast<scalar>(p.bond_normal_stiffness);
    m_ksb = static_cast<scalar>(p.bond_shear_stiffness);
    m_lambda = static_cast<scalar>(p.radius_multiplier);
    m_sigma_c = static_cast<scalar>(p.tensile_strength);
    m_coh = static_cast<scalar>(p.shear_strength);
    m_tan_phi = static_cast<scalar>(std::tan(p.friction_angle));
    m_beta = static_cast<scalar>(p.moment_factor);
  }

  // params() and contact_law() (the linear contact): contact/bonded_law.hpp.

  /// Section of the bond between the discs/spheres of geometry g.
  section bond_section(const pair_geometry<Space>& g) const noexcept {
    section s;
    const scalar r = m_lambda * g.radius_min;
    s.radius = r;
    if constexpr (Space::dim == 2) {
      const scalar th = static_cast<scalar>(units::unit_thickness);
      s.area = scalar(2) * r * th;
      s.inertia = scalar(2) / scalar(3) * th * r * r * r;
    } else {
      const scalar pi = std::numbers::pi_v<scalar>;
      s.area = pi * r * r;
      s.inertia = pi * r * r * r * r / scalar(4);
      s.polar = scalar(2) * s.inertia;
    }
    return s;
  }

  // contact_law: contact(), stiffness() and elastic_energy() are the linear contact's
  // (contact/bonded_law.hpp).

  // ------------------------------------------------------------------ bonded_law

  /// Stress-free bond at the current geometry.
  bond_state install(const pair_geometry<Space>& g) const noexcept {
    bond_state b;
    b.reference_distance = g.distance;
    if constexpr (Space::dim == 3) b.normal = g.normal;
    return b;
  }

  /// The bond's action on j for state b at geometry g (without advancing it).
  action_type bond_forces(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    const section s = bond_section(g);
    action_type a;
    a.normal = m_knb * s.area * (b.reference_distance - g.distance);
    a.shear = b.shear;
    a.bending = b.bending;
    if constexpr (Space::dim == 3) a.twist = b.twist;
    return a;
  }

  /// Maximum periphery stresses for state b at geometry g.
  parallel_bond_stress<scalar> bond_stresses(const pair_geometry<Space>& g,
                                             const bond_state& b) const noexcept {
    return stresses(bond_section(g), bond_forces(g, b));
  }

  /// One step of a bonded pair: linear contact and parallel bond, strength check.
  bonded_result<Space, contact_state, bond_state> bonded(const pair_geometry<Space>& g,
                                                         const pair_kinematics<Space>& k, scalar dt,
                                                         const contact_state& c,
                                                         const bond_state& b) const noexcept {
    bonded_result<Space, contact_state, bond_state> r;
    const auto cr = this->contact_part(r, g, k, dt, c);

    const section s = bond_section(g);
    const vec& n = g.normal;
    const scalar kna = m_knb * s.area, ksa = m_ksb * s.area, kni = m_knb * s.inertia;
    bond_state nb = b;
    action_type a;
    a.normal = kna * (b.reference_distance - g.distance);
    if constexpr (Space::dim == 2) {
      const vec t(-n[1], n[0]);
      nb.shear = b.shear - ksa * k.v_rel.dot(t) * dt;
      nb.bending = b.bending - kni * k.omega_rel * dt;
      a.shear = nb.shear;
      a.bending = nb.bending;
    } else {
      const scalar ksj = m_ksb * s.polar;
      const vec vs = k.v_rel - k.v_rel.dot(n) * n;
      const scalar wt = k.omega_rel.dot(n);
      const vec wb = k.omega_rel - wt * n;
      vec fs = detail::rotate_between(b.shear, b.normal, n);
      vec mb = detail::rotate_between(b.bending, b.normal, n);
      fs -= fs.dot(n) * n;  // keep them exactly in the contact plane
      mb -= mb.dot(n) * n;
      nb.shear = fs - ksa * dt * vs;
      nb.bending = mb - kni * dt * wb;
      nb.twist = b.twist - ksj * wt * dt;
      nb.normal = n;
      a.shear = nb.shear;
      a.bending = nb.bending;
      a.twist = nb.twist;
    }

    const auto st = stresses(s, a);
    const scalar rt = st.tensile / m_sigma_c;
    // A shear strength driven to zero by tension (phi > 0) fails at any shear stress.
    const scalar rs = st.shear_strength > scalar(0) ? st.shear / st.shear_strength : scalar(1);
    if (rt >= scalar(1) || rs >= scalar(1))
      return this->broken_bond(r, cr, b, rt >= rs ? failure_mode::tension : failure_mode::shear,
                               strain_energy(s, a));
    r.next_bond = nb;
    if constexpr (Space::dim == 2) {
      r.f.force = cr.f.force + a.normal * n + a.shear * vec(-n[1], n[0]);
      r.f.moment = cr.f.moment + a.bending;
    } else {
      r.f.force = cr.f.force + a.normal * n + a.shear;
      r.f.moment = cr.f.moment + a.bending + a.twist * n;
    }
    return r;
  }

  /// Bond stiffness for the critical time step: k_n_bar A, k_s_bar A and the bending stiffness
  /// k_n_bar I (the larger of bending and twisting in 3D).
  pair_stiffness<scalar> bond_stiffness(const pair_geometry<Space>& g,
                                        const bond_state&) const noexcept {
    const section s = bond_section(g);
    pair_stiffness<scalar> p;
    p.normal = m_knb * s.area;
    p.tangential = m_ksb * s.area;
    p.rolling = std::max(m_knb * s.inertia, m_ksb * s.polar);
    return p;
  }

  /// Strain energy stored in the bond (J).
  scalar bond_energy(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    return strain_energy(bond_section(g), bond_forces(g, b));
  }

 private:
  static const params_type& validated(const params_type& p) {
    check::positive("parallel_bond.kn", p.kn);
    check::non_negative("parallel_bond.ks", p.ks);
    check::non_negative("parallel_bond.friction", p.friction);
    check::in_half_open("parallel_bond.normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open("parallel_bond.tangential_damping", p.tangential_damping, 0.0, 1.0);
    check::positive("parallel_bond.radius_multiplier", p.radius_multiplier);
    check::positive("parallel_bond.bond_normal_stiffness", p.bond_normal_stiffness);
    check::positive("parallel_bond.bond_shear_stiffness", p.bond_shear_stiffness);
    check::positive("parallel_bond.tensile_strength", p.tensile_strength);
    check::positive("parallel_bond.shear_strength", p.shear_strength);
    check::in_half_open("parallel_bond.friction_angle", p.friction_angle, 0.0,
                        std::numbers::pi / 2);
    check::in_closed("parallel_bond.moment_factor", p.moment_factor, 0.0, 1.0);
    return p;
  }
  static linear_params contact_params(const params_type& p) {
    linear_params c;
    c.kn = p.kn;
    c.ks = p.ks;
    c.friction = p.friction;
    c.normal_damping = p.normal_damping;
    c.tangential_damping = p.tangential_damping;
    c.dashpot_tension = false;
    return c;
  }

  parallel_bond_stress<scalar> stresses(const section& s, const action_type& a) const noexcept {
    parallel_bond_stress<scalar> st;
    const scalar sigma = -a.normal / s.area;  // average normal stress, tension positive
    st.tensile = sigma + m_beta * detail::mag(a.bending) * s.radius / s.inertia;
    st.shear = detail::mag(a.shear) / s.area;
    if constexpr (Space::dim == 3) st.shear += m_beta * std::abs(a.twist) * s.radius / s.polar;
    st.shear_strength = m_coh - sigma * m_tan_phi;
    return st;
  }

  scalar strain_energy(const section& s, const action_type& a) const noexcept {
    scalar e = scalar(0.5) * a.normal * a.normal / (m_knb * s.area);
    e += scalar(0.5) * detail::dotp(a.shear, a.shear) / (m_ksb * s.area);
    e += scalar(0.5) * detail::dotp(a.bending, a.bending) / (m_knb * s.inertia);
    if constexpr (Space::dim == 3) e += scalar(0.5) * a.twist * a.twist / (m_ksb * s.polar);
    return e;
  }

  scalar m_knb = 0, m_ksb = 0, m_lambda = 0, m_sigma_c = 0, m_coh = 0, m_tan_phi = 0, m_beta = 0;
};

/// Policy: the parallel-bond model (2D and 3D).
struct parallel_bond {
  template <class Space>
  using bind = parallel_bond_law<Space>;
};

}  // namespace lithodem::contact

#endif
