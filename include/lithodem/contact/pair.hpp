/// \file pair.hpp
/// \brief What the engine hands a contact law for one pair, and what the law hands back.
///
/// Sign conventions (the one place they are stated; docs/conventions.md repeats them):
/// - A pair (i, j) is ordered by stable id: i has the smaller id. For a wall contact, i is the
///   particle and j the wall.
/// - `normal` is the unit vector from the centre of i towards the centre of j (towards the wall
///   for a wall contact).
/// - `overlap` = r_i + r_j - distance: positive when the discs interpenetrate (compression),
///   negative for a gap.
/// - Forces are returned as the force *on j*, in the global frame; i receives the opposite.
///   A normal force component along +normal pushes j away from i: compression is positive
///   when the normal component `force . normal` is positive.
/// - `moment` is a pure moment (rolling or bending resistance) on j; i receives the opposite.
///   The engine adds the moments of the contact force about each centre:
///   torque_i = -lever_i (normal x force) - moment,  torque_j = -lever_j (normal x force) + moment.
/// - Rotations are counter-clockwise positive in 2D (about +z). `omega_rel` = omega_j - omega_i.
/// - `v_rel` is the velocity of j's contact point minus that of i's contact point, where the
///   contact point of each disc lies at its lever arm along the normal (mid-overlap).
#ifndef LITHODEM_CONTACT_PAIR_HPP
#define LITHODEM_CONTACT_PAIR_HPP

#include <lithodem/core/space.hpp>

#include <cstdint>

namespace lithodem::contact {

/// Geometry of one pair at the current positions.
template <class Space>
struct pair_geometry {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  vec normal;            ///< unit vector from i to j (or towards the wall)
  scalar distance;       ///< centre distance (m); centre-to-plane distance for a wall
  scalar overlap;        ///< r_i + r_j - distance (m), > 0 in compression
  scalar radius_i;       ///< radius of i (m)
  scalar radius_j;       ///< radius of j (m); +infinity for a wall
  scalar radius_common;  ///< 2 r_i r_j / (r_i + r_j) (m), Jiang et al. (2005); 2 r_i for a wall
  scalar radius_min;     ///< min(r_i, r_j) (m); r_i for a wall
  scalar lever_i;        ///< centre of i to the contact point (m)
  scalar lever_j;        ///< centre of j to the contact point (m); 0 for a wall
  scalar mass_eff;       ///< m_i m_j / (m_i + m_j) with inertial masses (kg); m_i for a wall
  bool wall = false;     ///< j is a wall
};

/// Relative motion of one pair.
template <class Space>
struct pair_kinematics {
  typename Space::vec v_rel;         ///< velocity of j's contact point minus i's (m/s)
  typename Space::angvel omega_rel;  ///< omega_j - omega_i (rad/s)
};

/// Force and pure moment of one pair, acting on j (i receives the opposite). Both start at
/// zero, so a law that sets only the force applies no moment.
template <class Space>
struct pair_force {
  typename Space::vec force = Space::vec::Zero();              ///< force on j, global frame (N)
  typename Space::angvel moment = geom::zero_angvel<Space>();  ///< pure moment on j (N m)
};

/// Result of one unbonded contact evaluation: force, next state and dissipated energy.
template <class Space, class State>
struct contact_result {
  pair_force<Space> f;                       ///< force and moment on j
  State next;                                ///< the state to commit after this step
  typename Space::scalar friction_work = 0;  ///< energy dissipated by sliding/rolling slip (J)
  typename Space::scalar dashpot_work = 0;   ///< energy dissipated by dashpots this step (J)
};

/// How a bond broke.
enum class failure_mode : std::uint8_t {
  none = 0,     ///< intact
  tension,      ///< tensile cut-off reached
  compression,  ///< compressive cut-off reached
  shear,        ///< peak shear strength reached
  rolling,      ///< peak rolling (bending) strength reached
};

/// Lower-case name of a failure mode ("tension", ...).
inline const char* to_string(failure_mode m) noexcept {
  switch (m) {
    case failure_mode::none: return "none";
    case failure_mode::tension: return "tension";
    case failure_mode::compression: return "compression";
    case failure_mode::shear: return "shear";
    case failure_mode::rolling: return "rolling";
  }
  return "unknown";
}

/// Result of one bonded-pair evaluation: bond and contact part together.
template <class Space, class ContactState, class BondState>
struct bonded_result {
  pair_force<Space> f;                         ///< total force and moment on j
  ContactState next_contact;                   ///< contact part to commit
  BondState next_bond;                         ///< bond part to commit (ignored if broken)
  failure_mode broken = failure_mode::none;    ///< != none: the bond broke this step
  typename Space::scalar released_energy = 0;  ///< bond strain energy released on breakage (J)
  typename Space::scalar friction_work = 0;    ///< sliding dissipation of the contact part (J)
  typename Space::scalar dashpot_work = 0;     ///< dashpot dissipation (J)
};

/// Stiffness of one pair, used by the critical time-step estimate.
template <class S>
struct pair_stiffness {
  S normal = 0;         ///< normal stiffness (N/m)
  S tangential = 0;     ///< tangential stiffness (N/m)
  S rolling = 0;        ///< moment per radian of relative rotation omega_j - omega_i (N m/rad)
  S damping_ratio = 0;  ///< largest critical damping ratio of the dashpots (-)
};

}  // namespace lithodem::contact

#endif
