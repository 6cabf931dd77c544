/// \file pair_action.hpp
/// \brief lithodem::pair_action: how the scene's pair loops turn two particles into a pair's
/// geometry and kinematics, and where a pair's force and moment go (straight into the force
/// and torque accumulators, or into a thread team's pair records). Static and always inlined:
/// the loops of scene/force_pass.hpp call these with values they hold in registers.
#ifndef LITHODEM_SCENE_PAIR_ACTION_HPP
#define LITHODEM_SCENE_PAIR_ACTION_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/concepts.hpp>
#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace lithodem {

/// The pair arithmetic of a scene of space Space whose contact law is Law (Law decides only
/// whether the law ever applies a pure moment, contact::moment_free).
template <class Space, class Law>
struct pair_action {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using law_type = Law;
  static constexpr int dim = Space::dim;

  LITHODEM_ALWAYS_INLINE static contact::pair_geometry<Space> pair_geometry_of(
      scalar ri, scalar rj, scalar im_i, scalar im_j, const vec& dx, scalar d) {
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = d > 0 ? vec(dx / d) : vec(vec::UnitX());
    g.overlap = ri + rj - d;
    g.radius_i = ri;
    g.radius_j = rj;
    g.radius_common = scalar(2) * ri * rj / (ri + rj);
    g.radius_min = std::min(ri, rj);
    g.lever_i = ri - scalar(0.5) * g.overlap;
    g.lever_j = rj - scalar(0.5) * g.overlap;
    g.mass_eff = scalar(1) / (im_i + im_j);
    g.wall = false;
    return g;
  }

  LITHODEM_ALWAYS_INLINE static contact::pair_kinematics<Space> pair_kinematics_of(
      const vec& vi, const vec& vj, const angvel& wi, const angvel& wj,
      const contact::pair_geometry<Space>& g) {
    contact::pair_kinematics<Space> k;
    // Contact point of i at +lever_i n, of j at -lever_j n.
    if constexpr (dim == 2) {
      // w x (l n) = w l t with t = z x n = (-n_y, n_x): both rotations move the contact
      // points along t only, so v_rel = (v_j - v_i) - (w_i l_i + w_j l_j) t (the same sum,
      // in fewer operations).
      const scalar spin = wi * g.lever_i + wj * g.lever_j;
      k.v_rel = vec(vj[0] - vi[0] + spin * g.normal[1], vj[1] - vi[1] - spin * g.normal[0]);
    } else {
      k.v_rel = (vj + geom::rotational_velocity<Space>(wj, vec(-g.lever_j * g.normal))) -
                (vi + geom::rotational_velocity<Space>(wi, vec(g.lever_i * g.normal)));
    }
    k.omega_rel = wj - wi;
    return k;
  }

  // The geometry of particle i against wall wl displaced by offset x its velocity (the
  // wall takes the role of j: infinite radius, no lever).
  static contact::pair_geometry<Space> wall_geometry(const particle_store<Space>& particles,
                                                     const boundary::wall<Space>& wl, slot_index i,
                                                     scalar offset) {
    const auto& x = particles.positions();
    const auto& r = particles.radii();
    const auto& im = particles.inverse_inertial_masses();
    const vec p = wl.point + offset * wl.velocity;
    const scalar d = (x[i] - p).dot(wl.normal);
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = -wl.normal;
    g.overlap = r[i] - d;
    g.radius_i = r[i];
    g.radius_j = std::numeric_limits<scalar>::infinity();
    g.radius_common = scalar(2) * r[i];
    g.radius_min = r[i];
    g.lever_i = std::max(d, scalar(0));
    g.lever_j = 0;
    g.mass_eff = scalar(1) / im[i];
    g.wall = true;
    return g;
  }

  // Adds the pair force and moment to the accumulators of i and j.
  LITHODEM_ALWAYS_INLINE static void apply_pair(vec* F, angvel* T, slot_index i, slot_index j,
                                                const contact::pair_geometry<Space>& g,
                                                const contact::pair_force<Space>& f) {
    F[j] += f.force;
    F[i] -= f.force;
    const angvel c = geom::cross<Space>(g.normal, f.force);
    apply_torque_i(T, i, g, f, c);
    apply_torque_j(T, j, g, f, c);
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_i(angvel* T, slot_index i,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      // The law never applies a pure moment: skip the additions of zero (which IEEE
      // arithmetic does not let the compiler drop).
      T[i] -= g.lever_i * c;
    } else {
      T[i] -= g.lever_i * c + f.moment;
    }
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_j(angvel* T, slot_index j,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      T[j] -= g.lever_j * c;
    } else {
      T[j] += f.moment - g.lever_j * c;
    }
  }

  // A team's pair records: per pair the force on j, then the torque terms that apply_pair
  // adds to i and to j, written by whichever thread evaluates the pair and gathered per
  // particle afterwards (thread_team::gather). T_i -= a is recorded as +(-a): IEEE gives
  // x - a and x + (-a) the same bits, so the gather only adds.
  static constexpr std::size_t ang_dim = contact::kernel::pair_record<Space>::ang_dim;
  static constexpr std::size_t record_stride = contact::kernel::pair_record<Space>::stride;
  static_assert(contact::kernel::pair_record<Space>::torque_i == dim &&
                    contact::kernel::pair_record<Space>::torque_j == dim + ang_dim,
                "record_pair writes force, torque_i, torque_j in that order");
  LITHODEM_ALWAYS_INLINE static void put_angvel(scalar* q, const angvel& a) {
    if constexpr (dim == 2) {
      *q = a;
    } else {
      q[0] = a[0], q[1] = a[1], q[2] = a[2];
    }
  }
  LITHODEM_ALWAYS_INLINE static void record_pair(scalar* q, const contact::pair_geometry<Space>& g,
                                                 const contact::pair_force<Space>& f) {
    for (int d = 0; d < dim; ++d) q[d] = f.force[d];
    const angvel c = geom::cross<Space>(g.normal, f.force);
    if constexpr (contact::moment_free<law_type>) {
      put_angvel(q + dim, angvel(-(g.lever_i * c)));
      put_angvel(q + dim + ang_dim, angvel(-(g.lever_j * c)));
    } else {
      put_angvel(q + dim, angvel(-(g.lever_i * c + f.moment)));
      put_angvel(q + dim + ang_dim, angvel(f.moment - g.lever_j * c));
    }
  }
  // Where the pair loops put a pair's action: straight into the accumulators (one thread), or,
  // in a team, straight for the particles whose every pair this thread evaluates and into the
  // pair's record for the shared ones (gathered after the pass). none(k, i, j): pair k acts
  // on nothing this time.
  struct scatter_sink {
    vec* F;
    angvel* T;
    LITHODEM_ALWAYS_INLINE void pair(std::size_t, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      apply_pair(F, T, i, j, g, f);
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t, slot_index, slot_index) const {}
  };
  struct team_sink {
    vec* F;
    angvel* T;
    scalar* rec;                 // record_stride scalars per pair, indexed by the loop's pair index
    const std::uint8_t* shared;  // per slot: 1 where the forces are gathered from the records
    LITHODEM_ALWAYS_INLINE void pair(std::size_t k, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      if (!LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        apply_pair(F, T, i, j, g, f);
        return;
      }
      record_pair(rec + record_stride * k, g, f);
      const angvel c = geom::cross<Space>(g.normal, f.force);
      if (!shared[j]) {
        F[j] += f.force;
        apply_torque_j(T, j, g, f, c);
      }
      if (!shared[i]) {
        F[i] -= f.force;
        apply_torque_i(T, i, g, f, c);
      }
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t k, slot_index i, slot_index j) const {
      if (LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        for (std::size_t d = 0; d < record_stride; ++d) rec[record_stride * k + d] = scalar(0);
      }
    }
  };
  template <class Sink>
  static constexpr bool mixed = std::is_same_v<Sink, team_sink>;
};

}  // namespace lithodem

#endif
