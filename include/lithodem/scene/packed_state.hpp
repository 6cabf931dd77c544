/// \file packed_state.hpp
/// \brief lithodem::packed_state: the scene's dynamic state as one flat vector, for
/// integrators that step a state vector themselves (multi-stage Runge-Kutta, Boost.Odeint;
/// integrate/odeint.hpp). Per particle: position (dim), orientation (2D: angle; 3D: unit
/// quaternion w, x, y, z), velocity (dim), angular velocity (2D: 1; 3D: 3), in slot order.
/// The integrator protocol's pack_state, unpack_state, state_derivative and
/// finish_external_step (scene/step_view.hpp) run here.
#ifndef LITHODEM_SCENE_PACKED_STATE_HPP
#define LITHODEM_SCENE_PACKED_STATE_HPP

#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/scene/detection_refresh.hpp>
#include <lithodem/scene/instability_guard.hpp>
#include <lithodem/scene/wall_motion.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace lithodem {

/// The packed state of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct packed_state {
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  static constexpr int dim = Scene::dim;

  /// Number of scalars in the packed state (x, rotation, v, omega).
  static std::size_t state_size(const Scene& self) noexcept {
    constexpr std::size_t rot = dim == 2 ? 1 : 4;
    return self.m_particles.size() * (2 * dim + rot + (dim == 2 ? 1 : 3));
  }
  /// Packs positions, orientations, velocities and angular velocities into y.
  template <class Vector>
  static void pack_state(const Scene& self, Vector& y) {
    y.resize(state_size(self));
    std::size_t k = 0;
    const auto& x = self.m_particles.positions();
    const auto& q = self.m_particles.rotations();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) y[k++] = x[s][d];
      if constexpr (dim == 2) {
        y[k++] = q[s];
      } else {
        y[k++] = q[s].w();
        y[k++] = q[s].x();
        y[k++] = q[s].y();
        y[k++] = q[s].z();
      }
      for (int d = 0; d < dim; ++d) y[k++] = v[s][d];
      if constexpr (dim == 2) {
        y[k++] = w[s];
      } else {
        for (int d = 0; d < 3; ++d) y[k++] = w[s][d];
      }
    }
  }
  /// Writes a packed state back into the particle store (quaternions normalised).
  template <class Vector>
  static void unpack_state(Scene& self, const Vector& y) {
    std::size_t k = 0;
    auto& x = self.m_particles.positions();
    auto& q = self.m_particles.rotations();
    auto& v = self.m_particles.velocities();
    auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) x[s][d] = y[k++];
      if constexpr (dim == 2) {
        q[s] = y[k++];
      } else {
        q[s] = Eigen::Quaternion<scalar>(y[k], y[k + 1], y[k + 2], y[k + 3]).normalized();
        k += 4;
      }
      for (int d = 0; d < dim; ++d) v[s][d] = y[k++];
      if constexpr (dim == 2) {
        w[s] = y[k++];
      } else {
        for (int d = 0; d < 3; ++d) w[s][d] = y[k++];
      }
    }
  }
  /// Time derivative of the packed state from the forces in the store.
  template <class Vector>
  static void state_derivative(const Scene& self, Vector& dydt) {
    dydt.resize(state_size(self));
    std::size_t k = 0;
    const auto& q = self.m_particles.rotations();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& f = self.m_particles.forces();
    const auto& t = self.m_particles.torques();
    const auto& im = self.m_particles.inverse_inertial_masses();
    const auto& ii = self.m_particles.inverse_inertial_inertias();
    const auto& fx = self.m_particles.fixities();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) dydt[k++] = v[s][d];
      if constexpr (dim == 2) {
        dydt[k++] = w[s];
      } else {
        const Eigen::Quaternion<scalar> wq(0, w[s][0], w[s][1], w[s][2]);
        const Eigen::Quaternion<scalar> qd = wq * q[s];
        dydt[k++] = scalar(0.5) * qd.w();
        dydt[k++] = scalar(0.5) * qd.x();
        dydt[k++] = scalar(0.5) * qd.y();
        dydt[k++] = scalar(0.5) * qd.z();
      }
      for (int d = 0; d < dim; ++d) dydt[k++] = (fx[s] & (1u << d)) ? scalar(0) : f[s][d] * im[s];
      const bool rot_fixed = fx[s] & fix_rotation;
      if constexpr (dim == 2) {
        dydt[k++] = rot_fixed ? scalar(0) : t[s] * ii[s];
      } else {
        for (int d = 0; d < 3; ++d) dydt[k++] = rot_fixed ? scalar(0) : t[s][d] * ii[s];
      }
    }
  }
  /// Book-keeping after an integrator moved the particles itself from y0 over one step of h:
  /// walls move, displacement is accounted for detection, the instability guard runs.
  template <class Vector>
  static void finish_external_step(Scene& self, const Vector& y0, scalar h) {
    scalar dmax2 = 0, vmax2 = 0, spin2 = 0, sum = 0;
    const auto& x = self.m_particles.positions();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& rad = self.m_particles.radii();
    const std::size_t stride = state_size(self) / std::max<std::size_t>(1, self.m_particles.size());
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      vec x0;
      for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
      dmax2 = std::max(dmax2, (x[s] - x0).squaredNorm());
      const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
      vmax2 = std::max(vmax2, v2);
      spin2 = std::max(spin2, w2 * rad[s] * rad[s]);
      sum += v2 + w2 + (x[s] - x0).squaredNorm();
      if (self.m_track)
        self.m_acc.body_force_work +=
            static_cast<double>(self.m_particles.masses()[s] * self.m_gravity.dot(x[s] - x0));
    }
    if (self.m_track) {
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;
        vec x0;
        for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
        self.m_acc.body_force_work += static_cast<double>(l.force.dot(x[s] - x0));
      }
    }
    instability_guard<Scene>::guard_motion(self, std::max(vmax2, dmax2 / (h * h)), spin2, sum, h);
    wall_motion<Scene>::move_walls(self, h);
    self.m_last_vmax = std::sqrt(vmax2);
    detection_refresh<Scene>::note_displacement(self, std::sqrt(dmax2));
  }
};

}  // namespace lithodem

#endif
