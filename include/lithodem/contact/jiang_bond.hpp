/// \file jiang_bond.hpp
/// \brief The Jiang bond contact model for rock (2D): a breakable elastic bond of width B_b in
/// parallel with the unbonded Jiang contact (contact::linear_rolling), after Jiang, Chen &
/// Crosta (2015, IJRMMS 78) as recapped by Jiang et al., "DEM investigation of weathered rocks
/// using a novel bond contact model" (section 3.1, Figs. 4-6, Table 3).
///
///     using scene = simulation<dim2, detect::cell_grid,
///                              contact::jiang_bond<envelope::logarithmic,
///                              interaction::elliptical>, integrate::velocity_verlet,
///                              damping::local>;
///
/// Equations (conventions of contact/pair.hpp; 2D per unit thickness; the reconstruction
/// status of each item is given in docs/contact-laws.md, the reasoning behind each
/// reconstructed item in docs/reconstructions.md):
/// - Particle part: the unbonded Jiang, Yu & Harris (2005) contact, reused from
///   contact/linear.hpp with k_n, k_s, friction mu_p, contact width beta_p r_common, rolling
///   limit F_n beta_p r_common / 6 and the rolling-angle convention of that header. It carries
///   no tension and acts only while the discs overlap.
/// - Bond part (elastic-bond variant; docs/reconstructions.md, 'Jiang bond structure'):
///   normal force F_n^b = k_n^b (d_0 - d) from the stress-free reference distance d_0 stored at
///   installation (absolute, no drift; compression positive), shear force
///   F_s^b <- F_s^b - k_s^b v_s dt and rolling moment M^b <- M^b - k_r^b omega_rel dt, both as
///   scalars of the co-rotating (n, t) frame. k_n^b = bond_normal_stiffness_ratio k_n,
///   k_s^b = bond_shear_stiffness_ratio k_s, bond width B_b = bond_width_ratio r_common and
///   k_r^b = k_n^b B_b^2 / 12 per rad of Jiang rolling angle (uniform normal elements over
///   the width; docs/reconstructions.md, 'Bond and contact springs'), i.e. k_n^b B_b^2/24
///   per rad of relative rotation with rolling_angle::jiang and k_n^b B_b^2/12 with
///   rolling_angle::relative_rotation.
/// - Strength (bond_envelope.hpp): tension cut-off R_t, compression cut-off R_c and, between
///   them, R_s = mu_b S(F_n), R_r = beta_b r_common S(F_n)/6 with the Shape policy S and the
///   Interaction policy for shear and rolling. The bond breaks, irreversibly, in the first
///   step its action reaches the envelope; the bond part is then excluded from that step's
///   force and its strain energy 1/2 (F_n^2/k_n^b + F_s^2/k_s^b + M^2/k_r^b) is released.
/// - Total action on j: particle part + bond part. After breakage only the particle part
///   remains (no tension, Coulomb mu_p, rolling limit); the pair never re-bonds.
/// - Which action enters the envelope (docs/reconstructions.md, 'Which force enters the
///   envelope'): by default the bond part alone (envelope_force::bond). The particle part keeps
///   its own residual limits, so in total-force space the pair's strength is the residual
///   frictional plane plus the bond's peak section on top of it ("above the residual planar
///   envelope the peak section is the bond's"), and the cut-offs R_t, R_c are properties of the
///   cement that do not depend on the particle stiffness or on an overlap present at
///   installation. envelope_force::total evaluates the envelope with the total action instead
///   (closer to the glued-rod tests the envelope was measured on, where only the total force is
///   observable).
#ifndef LITHODEM_CONTACT_JIANG_BOND_HPP
#define LITHODEM_CONTACT_JIANG_BOND_HPP

#include <lithodem/contact/bond_envelope.hpp>
#include <lithodem/contact/bonded_law.hpp>
#include <lithodem/contact/jiang_bond_simd.hpp>
#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>

#include <cstdint>
#include <string>
#include <type_traits>

namespace lithodem::contact {

/// Which action of a bonded pair is checked against the Jiang strength envelope.
enum class envelope_force : std::uint8_t {
  bond,   ///< the bond part alone (default; see the file comment)
  total,  ///< bond part plus particle contact part
};

/// Parameters of the Jiang bond model (SI; 2D, per unit thickness). The defaults of the four
/// coefficients are the fixed micro-parameters of Table 3 of the weathering paper
/// (mu_p = 1, beta_p = 1.5, mu_b = 0.5, beta_b = 0.5). The paper's weathering chain
/// (Eqs. 11-14) supplies k_n, k_s, R_t and R_c: assign them to kn, ks, tensile_strength and
/// compressive_strength; with the default stiffness ratios of 1 the bond springs are as stiff
/// as the particle springs (see docs/contact-laws.md for this mapping).
struct jiang_bond_params {
  // Particle contact (the unbonded Jiang contact).
  double kn = 1.0e8;                 ///< particle normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;                 ///< particle tangential stiffness k_s (N/m), >= 0
  double friction = 1.0;             ///< inter-particle friction mu_p (-), >= 0
  double rolling_coefficient = 1.5;  ///< inter-particle rolling coefficient beta_p (-), >= 0
  double normal_damping = 0.0;  ///< critical damping ratio of the particle normal dashpot, [0, 1)
  double tangential_damping = 0.0;  ///< critical damping ratio of the tangential dashpot, [0, 1)
  rolling_angle convention = rolling_angle::jiang;  ///< rolling angle of contact and bond
  // Bond.
  double bond_normal_stiffness_ratio = 1.0;  ///< k_n^b / k_n (-), > 0
  double bond_shear_stiffness_ratio = 1.0;   ///< k_s^b / k_s (-), > 0
  double bond_width_ratio = 1.5;             ///< B_b / r_common (-), > 0
  double tensile_strength = 1.0e4;           ///< tensile cut-off R_t (N), > 0
  double compressive_strength = 1.0e5;       ///< compressive cut-off R_c (N), > R_t
  double bond_friction = 0.5;                ///< inter-bond friction coefficient mu_b (-), > 0
  double bond_rolling_coefficient = 0.5;     ///< inter-bond rolling coefficient beta_b (-), > 0
  envelope_force envelope_input = envelope_force::bond;  ///< action checked against the envelope
};

/// Per-bond state of the Jiang bond (2D).
template <class Space>
struct jiang_bond_state {
  using scalar = typename Space::scalar;
  scalar reference_distance = 0;  ///< centre distance d_0 at installation (m)
  scalar shear = 0;               ///< bond shear force on j along t = z x n (N)
  scalar moment = 0;              ///< bond rolling moment on j (N m)
};

/// Action of a bond on j in the local frame (compression positive).
template <class S>
struct bond_action_2d {
  S normal = 0;  ///< normal force, compression positive (N)
  S shear = 0;   ///< shear force along t = z x n (N)
  S moment = 0;  ///< moment, counter-clockwise positive (N m)
};

/// The Jiang bond law for a 2D space.
/// \tparam Shape       envelope::logarithmic (default) or envelope::parabolic
/// \tparam Interaction interaction::elliptical (default) or interaction::separate
template <class Space, class Shape = envelope::logarithmic,
          class Interaction = interaction::elliptical>
class jiang_bond_law : public bonded_law_base<basic_linear_law<Space, true>, jiang_bond_params> {
  static_assert(Space::dim == 2,
                "contact::jiang_bond is a 2D model (discs, per unit thickness); use "
                "contact::parallel_bond for a 3D scene");
  using base = bonded_law_base<basic_linear_law<Space, true>, jiang_bond_params>;

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = jiang_bond_params;
  /// The unbonded Jiang contact that acts in parallel with the bond and survives it.
  using contact_law_type = basic_linear_law<Space, true>;
  using contact_state = typename contact_law_type::contact_state;
  using bond_state = jiang_bond_state<Space>;
  /// The two-bond SSE2 kernel (contact/jiang_bond_simd.hpp) in 2D, double; none otherwise.
  using bond_kernel = std::conditional_t<std::is_same_v<Space, space<2, double>>,
                                         simd::jiang_bonds_2d_kernel, kernel::none>;
  using envelope_type = bond_envelope<Shape, Interaction, scalar>;

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit jiang_bond_law(const params_type& p = {})
      : base{validated(p), contact_params(p)}, m_envelope(strength_params(p), "jiang_bond") {
    m_kn_b = static_cast<scalar>(p.bond_normal_stiffness_ratio * p.kn);
    m_ks_b = static_cast<scalar>(p.bond_shear_stiffness_ratio * p.ks);
    m_lambda = static_cast<scalar>(p.bond_width_ratio);
    m_angle_factor = p.convention == rolling_angle::jiang ? scalar(0.5) : scalar(1);
    m_kr_b_per_r2 = m_kn_b * m_lambda * m_lambda / scalar(12) * m_angle_factor;
    m_total = p.envelope_input == envelope_force::total;
  }

  // params() and contact_law() (the unbonded Jiang contact): contact/bonded_law.hpp.
  /// The strength envelope.
  const envelope_type& envelope() const noexcept { return m_envelope; }

  /// Bond normal stiffness k_n^b (N/m).
  scalar bond_normal_stiffness() const noexcept { return m_kn_b; }
  /// Bond shear stiffness k_s^b (N/m).
  scalar bond_shear_stiffness() const noexcept { return m_ks_b; }
  /// Bond rolling stiffness / r_common^2 (N m/rad/m^2): bond_rolling_stiffness(g) is this x
  /// r_common x r_common.
  scalar bond_rolling_stiffness_per_r2() const noexcept { return m_kr_b_per_r2; }
  /// True when the envelope is checked against the total action (envelope_force::total).
  bool envelope_on_total() const noexcept { return m_total; }
  /// Bond width B_b = bond_width_ratio r_common (m).
  scalar bond_width(const pair_geometry<Space>& g) const noexcept {
    return m_lambda * g.radius_common;
  }
  /// Bond rolling stiffness per rad of relative rotation omega_j - omega_i (N m/rad).
  scalar bond_rolling_stiffness(const pair_geometry<Space>& g) const noexcept {
    // k_n^b B_b^2 / 12 (x 1/2 for Jiang's rolling angle) with B_b = lambda r_common; the
    // factor of r_common^2 is kept from the constructor (no division per bond).
    return m_kr_b_per_r2 * g.radius_common * g.radius_common;
  }

  // contact_law: contact(), stiffness() and elastic_energy() are the particle part's
  // (contact/bonded_law.hpp).

  // ------------------------------------------------------------------ bonded_law

  /// Stress-free bond at the current geometry.
  bond_state install(const pair_geometry<Space>& g) const noexcept {
    bond_state b;
    b.reference_distance = g.distance;
    return b;
  }

  /// The bond's action on j for state b at geometry g (without advancing it).
  bond_action_2d<scalar> bond_forces(const pair_geometry<Space>& g,
                                     const bond_state& b) const noexcept {
    return {m_kn_b * (b.reference_distance - g.distance), b.shear, b.moment};
  }

  /// One step of a bonded pair: particle part and bond part in parallel, envelope check.
  bonded_result<Space, contact_state, bond_state> bonded(const pair_geometry<Space>& g,
                                                         const pair_kinematics<Space>& k, scalar dt,
                                                         const contact_state& c,
                                                         const bond_state& b) const noexcept {
    bonded_result<Space, contact_state, bond_state> r;
    const auto cr = this->contact_part(r, g, k, dt, c);

    const vec& n = g.normal;
    const vec t(-n[1], n[0]);
    const scalar kr = bond_rolling_stiffness(g);
    bond_state nb = b;
    const scalar fn = m_kn_b * (b.reference_distance - g.distance);
    nb.shear = b.shear - m_ks_b * k.v_rel.dot(t) * dt;
    nb.moment = b.moment - kr * k.omega_rel * dt;

    scalar efn = fn, efs = nb.shear, em = nb.moment;
    if (m_total) {
      efn += cr.f.force.dot(n);
      efs += cr.f.force.dot(t);
      em += cr.f.moment;
    }
    const failure_mode mode = m_envelope.mode_of(efn, efs, em, g.radius_common);
    if (mode != failure_mode::none)
      return this->broken_bond(r, cr, b, mode, strain_energy(fn, nb.shear, nb.moment, kr));
    r.next_bond = nb;
    r.f.force = cr.f.force + fn * n + nb.shear * t;
    r.f.moment = cr.f.moment + nb.moment;
    return r;
  }

  /// Bond stiffness for the critical time step (added to the particle part by the engine).
  pair_stiffness<scalar> bond_stiffness(const pair_geometry<Space>& g,
                                        const bond_state&) const noexcept {
    pair_stiffness<scalar> s;
    s.normal = m_kn_b;
    s.tangential = m_ks_b;
    s.rolling = bond_rolling_stiffness(g);
    return s;
  }

  /// Strain energy stored in the bond (J).
  scalar bond_energy(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    return strain_energy(m_kn_b * (b.reference_distance - g.distance), b.shear, b.moment,
                         bond_rolling_stiffness(g));
  }

 private:
  // Every check names the jiang_bond parameter (the particle-part law would name its own).
  static const params_type& validated(const params_type& p) {
    check::positive("jiang_bond.kn", p.kn);
    check::non_negative("jiang_bond.ks", p.ks);
    check::non_negative("jiang_bond.friction", p.friction);
    check::non_negative("jiang_bond.rolling_coefficient", p.rolling_coefficient);
    check::in_half_open("jiang_bond.normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open("jiang_bond.tangential_damping", p.tangential_damping, 0.0, 1.0);
    check::positive("jiang_bond.bond_normal_stiffness_ratio", p.bond_normal_stiffness_ratio);
    check::positive("jiang_bond.bond_shear_stiffness_ratio", p.bond_shear_stiffness_ratio);
    check::positive("jiang_bond.bond_width_ratio", p.bond_width_ratio);
    check::positive("jiang_bond.tensile_strength", p.tensile_strength);
    check::positive("jiang_bond.compressive_strength", p.compressive_strength);
    check::less_than("jiang_bond.tensile_strength", p.tensile_strength,
                     "jiang_bond.compressive_strength", p.compressive_strength);
    check::positive("jiang_bond.bond_friction", p.bond_friction);
    check::positive("jiang_bond.bond_rolling_coefficient", p.bond_rolling_coefficient);
    return p;
  }
  static linear_rolling_params contact_params(const params_type& p) {
    linear_rolling_params c;
    c.kn = p.kn;
    c.ks = p.ks;
    c.friction = p.friction;
    c.normal_damping = p.normal_damping;
    c.tangential_damping = p.tangential_damping;
    c.dashpot_tension = false;
    c.rolling_coefficient = p.rolling_coefficient;
    c.convention = p.convention;
    return c;
  }
  static bond_strength strength_params(const params_type& p) {
    return {p.tensile_strength, p.compressive_strength, p.bond_friction,
            p.bond_rolling_coefficient};
  }
  scalar strain_energy(scalar fn, scalar fs, scalar m, scalar kr) const noexcept {
    scalar e = scalar(0.5) * fn * fn / m_kn_b;
    if (m_ks_b > 0) e += scalar(0.5) * fs * fs / m_ks_b;
    if (kr > 0) e += scalar(0.5) * m * m / kr;
    return e;
  }

  envelope_type m_envelope;
  scalar m_kn_b = 0, m_ks_b = 0, m_lambda = 0, m_angle_factor = 1;
  scalar m_kr_b_per_r2 = 0;  // bond rolling stiffness / r_common^2 (N m/rad/m^2)
  bool m_total = false;
};

/// Policy: the Jiang bond model (2D only).
/// \tparam Shape       envelope::logarithmic (default) or envelope::parabolic
/// \tparam Interaction interaction::elliptical (default) or interaction::separate
template <class Shape = envelope::logarithmic, class Interaction = interaction::elliptical>
struct jiang_bond {
  template <class Space>
  using bind = jiang_bond_law<Space, Shape, Interaction>;
};

}  // namespace lithodem::contact

#endif
