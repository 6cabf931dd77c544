/// \file particle_pass.hpp
/// \brief lithodem::particle_pass: the scene's per-particle passes (kick, drift, kick-drift,
/// damping, the force initialisation) and how they split over the threads. The integrator
/// protocol's kick and drift (scene/step_view.hpp) run here; the force pass
/// (scene/force_pass.hpp) reuses the blocks for a team's fused kick.
#ifndef LITHODEM_SCENE_PARTICLE_PASS_HPP
#define LITHODEM_SCENE_PARTICLE_PASS_HPP

#include <lithodem/core/config.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/scene/detection_refresh.hpp>
#include <lithodem/scene/instability_guard.hpp>
#include <lithodem/scene/wall_motion.hpp>

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>

namespace lithodem {

/// One thread's partial results of a drift: fastest translation squared, fastest surface
/// speed of a rotation squared, and a sum that a NaN or infinity anywhere poisons.
template <class Scalar>
struct motion_partial {
  Scalar vmax2 = 0, spin2 = 0, sum = 0;
};

// The bodies differ with OpenMP: the scene's inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// The per-particle passes of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct particle_pass {
  using Space = typename Scene::space_type;
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  using angvel = typename Scene::angvel;
  using orientation = typename Scene::orientation;
  using damping_type = typename Scene::damping_type;
  using motion_partial = lithodem::motion_partial<scalar>;
  static constexpr int dim = Scene::dim;
  /// True when the damping policy can damp a range of slots (apply(particles, begin, end)),
  /// so that the threads damp their own blocks.
  static constexpr bool ranged_damping = requires(damping_type & d, particle_store<Space>& p) {
    { d.apply(p, std::size_t(0), std::size_t(0)) } -> std::convertible_to<scalar>;
  };

  /// v += h F / m and omega += h T / I on the free degrees of freedom.
  static void kick(Scene& self, scalar h) {
    // Raw pointers: Eigen's vector stores may alias anything, so the std::vector data
    // pointers would otherwise be reloaded at every particle.
    vec* const v = self.m_particles.velocities().data();
    angvel* const w = self.m_particles.omegas().data();
    const vec* const f = self.m_particles.forces().data();
    const angvel* const t = self.m_particles.torques().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const scalar* const ii = self.m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = self.m_particles.fixities().data();
    for_particles(self, [=](int, std::size_t begin, std::size_t end) {
      kick_block(v, w, f, t, im, ii, fx, h, begin, end);
    });
  }
  /// x += h v, rotation += h omega, walls move; checks the state (instability guard) and
  /// schedules a detection rebuild when needed.
  static void drift(Scene& self, scalar h) {
    vec* const x = self.m_particles.positions().data();
    orientation* const q = self.m_particles.rotations().data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const scalar* const r = self.m_particles.radii().data();
    // vmax2: fastest translation; spin2: fastest surface speed of a rotation (omega r)^2;
    // sum: a NaN or infinity anywhere poisons it (std::max would silently drop a NaN).
    // One partial per thread, combined in thread order (max is exact; the sum only feeds
    // the finiteness test).
    motion_partial* const part = motion_partials(self);
    for_particles(self, [=](int k, std::size_t begin, std::size_t end) {
      part[k] = drift_block(x, q, v, w, r, h, begin, end);
    });
    finish_drift(self, h);
  }
  /// kick(hk) followed by drift(hd) in one pass over the particles (the same operations on
  /// each particle in the same order, so the same bits; velocity Verlet's first half-step).
  static void kick_drift(Scene& self, scalar hk, scalar hd) {
    vec* const x = self.m_particles.positions().data();
    orientation* const q = self.m_particles.rotations().data();
    vec* const v = self.m_particles.velocities().data();
    angvel* const w = self.m_particles.omegas().data();
    const vec* const f = self.m_particles.forces().data();
    const angvel* const t = self.m_particles.torques().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const scalar* const ii = self.m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = self.m_particles.fixities().data();
    const scalar* const r = self.m_particles.radii().data();
    motion_partial* const part = motion_partials(self);
    for_particles(self, [=](int k, std::size_t begin, std::size_t end) {
      part[k] = kick_drift_block(x, q, v, w, f, t, im, ii, fx, r, hk, hd, begin, end);
    });
    finish_drift(self, hd);
  }

  // The bookkeeping of a drift over h after the particle pass: reduction of the thread
  // partials, body-force work, instability guard, walls, rebuild schedule.
  static void finish_drift(Scene& self, scalar h) {
    const motion_partial* const part = self.m_motion_part.data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const std::size_t n = self.m_particles.size();
    scalar vmax2 = 0, spin2 = 0, sum = 0;
    for (int t = 0; t < self.m_particle_team; ++t) {
      vmax2 = std::max(vmax2, part[t].vmax2);
      spin2 = std::max(spin2, part[t].spin2);
      sum += part[t].sum;
    }
    if (self.m_track) {
      const auto& m = self.m_particles.masses();
      double work = 0;
      for (std::size_t s = 0; s < n; ++s)
        work += static_cast<double>(m[s] * self.m_gravity.dot(v[s]));
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;
        work += static_cast<double>(l.force.dot(v[s]));
        if constexpr (dim == 2) {
          work += static_cast<double>(l.torque * w[s]);
        } else {
          work += static_cast<double>(l.torque.dot(w[s]));
        }
      }
      self.m_acc.body_force_work += work * static_cast<double>(h);
    }
    const scalar vmax = std::sqrt(vmax2);
    instability_guard<Scene>::guard_motion(self, vmax2, spin2, sum, h);
    wall_motion<Scene>::move_walls(self, h);
    self.m_last_vmax = vmax;
    detection_refresh<Scene>::note_displacement(self, vmax * h);
  }

  // The per-particle steps and the blocks that loop over them take every array as an
  // argument: locals, which Eigen's stores cannot alias (pointers captured by the lambdas of
  // for_particles would be reloaded after every store).
  LITHODEM_ALWAYS_INLINE static void kick_one(vec* v, angvel* w, const vec* f, const angvel* t,
                                              const scalar* im, const scalar* ii,
                                              const std::uint8_t* fx, scalar h, std::size_t s) {
    if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
      for (int d = 0; d < dim; ++d)
        if (!(fx[s] & (1u << d))) v[s][d] += h * im[s] * f[s][d];
      if (!(fx[s] & fix_rotation)) w[s] += (h * ii[s]) * t[s];
      return;
    }
    v[s] += (h * im[s]) * f[s];
    w[s] += (h * ii[s]) * t[s];
  }
  LITHODEM_ALWAYS_INLINE static void drift_one(vec* x, orientation* q, const vec* v,
                                               const angvel* w, const scalar* r, scalar h,
                                               std::size_t s, motion_partial& m) {
    x[s] += h * v[s];
    if constexpr (dim == 2) {
      q[s] += h * w[s];
    } else {
      const scalar a = w[s].norm() * h;
      if (a > 0)
        q[s] = (Eigen::Quaternion<scalar>(Eigen::AngleAxis<scalar>(a, w[s] / w[s].norm())) * q[s])
                   .normalized();
    }
    const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
    m.vmax2 = std::max(m.vmax2, v2);
    m.spin2 = std::max(m.spin2, w2 * r[s] * r[s]);
    m.sum += v2 + w2;
  }
  LITHODEM_ALWAYS_INLINE static void kick_block(vec* v, angvel* w, const vec* f, const angvel* t,
                                                const scalar* im, const scalar* ii,
                                                const std::uint8_t* fx, scalar h, std::size_t begin,
                                                std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) kick_one(v, w, f, t, im, ii, fx, h, s);
  }
  LITHODEM_ALWAYS_INLINE static motion_partial drift_block(vec* x, orientation* q, const vec* v,
                                                           const angvel* w, const scalar* r,
                                                           scalar h, std::size_t begin,
                                                           std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) drift_one(x, q, v, w, r, h, s, m);
    return m;
  }
  LITHODEM_ALWAYS_INLINE static motion_partial kick_drift_block(
      vec* x, orientation* q, vec* v, angvel* w, const vec* f, const angvel* t, const scalar* im,
      const scalar* ii, const std::uint8_t* fx, const scalar* r, scalar hk, scalar hd,
      std::size_t begin, std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) {
      kick_one(v, w, f, t, im, ii, fx, hk, s);
      drift_one(x, q, v, w, r, hd, s, m);
    }
    return m;
  }
  LITHODEM_ALWAYS_INLINE static void init_force_block(vec* f, angvel* t, const scalar* m, vec g,
                                                      std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) {
      f[s] = m[s] * g;
      t[s] = geom::zero_angvel<Space>();
    }
  }
  static motion_partial* motion_partials(Scene& self) {
    const std::size_t nt = static_cast<std::size_t>(self.m_threads);
    if (self.m_motion_part.size() < nt) self.m_motion_part.resize(nt);
    return self.m_motion_part.data();
  }

  // Below this many particles a per-particle pass runs on one thread: the fork and join of
  // a parallel region (a few microseconds) would cost more than the split saves.
  static constexpr std::size_t parallel_pass_min = 4096;

  // Runs body(thread, begin, end) over the particle slots, split in contiguous blocks over
  // the threads in slot order (static: the same split for the same team, so results are
  // reproducible), or as one block on the calling thread. m_particle_team: the number of
  // blocks of the last pass.
  static bool parallel_pass(const Scene& self) noexcept {
    return LITHODEM_HAS_OPENMP && self.m_threads > 1 &&
           self.m_particles.size() >= parallel_pass_min;
  }
  template <class Body>
  static void for_particles(Scene& self, Body&& body) {
    const std::size_t n = self.m_particles.size();
    body(0, std::size_t(0), n);
    self.m_particle_team = 1;
  }

  // The damping policy on every particle: split over the threads when the policy can damp a
  // range of slots (apply(particles, begin, end)), per-thread powers summed in thread order.
  static scalar apply_damping(Scene& self) {
    // A policy may say it does nothing this time (local damping with alpha = 0).
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      if (!self.m_damping.active()) return scalar(0);
    }
    if constexpr (ranged_damping) {
      if (parallel_pass(self)) {
        motion_partial* const part = motion_partials(self);
        for_particles(self, [&](int t, std::size_t begin, std::size_t end) {
          part[t].sum = static_cast<scalar>(self.m_damping.apply(self.m_particles, begin, end));
        });
        scalar power = 0;
        for (int t = 0; t < self.m_particle_team; ++t) power += part[t].sum;
        return power;
      }
    }
    return static_cast<scalar>(self.m_damping.apply(self.m_particles));
  }

  // The walls move with the particles: by h x their velocity; their largest displacement
  // counts towards the rebuild schedule.
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
