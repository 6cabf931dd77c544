/// \file particle_store.hpp
/// \brief Structure-of-arrays store of discs (2D) or spheres (3D) with stable ids.
#ifndef LITHODEM_CORE_PARTICLE_STORE_HPP
#define LITHODEM_CORE_PARTICLE_STORE_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/core/units.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace lithodem {

/// Degrees of freedom held at their current (prescribed) velocity. A fixed component keeps
/// its velocity: the particle still moves if that velocity is not zero (gripped ends, platens
/// made of particles).
enum fixity : std::uint8_t {
  fix_none = 0,
  fix_x = 1u << 0,         ///< x velocity prescribed
  fix_y = 1u << 1,         ///< y velocity prescribed
  fix_z = 1u << 2,         ///< z velocity prescribed (3D)
  fix_rotation = 1u << 3,  ///< angular velocity prescribed
  fix_translation = fix_x | fix_y | fix_z,
  fix_all = fix_translation | fix_rotation,
};

/// Particle data in structure-of-arrays layout. Slots are dense [0, size()); ids are stable.
/// Masses are physical (they weigh under gravity); the inertial masses used by the integrator
/// may be scaled (density scaling for quasi-static runs, see set_mass_scale()).
template <class Space>
class particle_store {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using orientation = typename Space::orientation;

  /// Mass of a disc (2D, per unit thickness) or sphere (3D) of radius r and density rho.
  static scalar mass_of(scalar radius, scalar density) {
    if constexpr (Space::dim == 2) {
      return density * std::numbers::pi_v<scalar> * radius * radius *
             static_cast<scalar>(units::unit_thickness);
    } else {
      return density * scalar(4) / scalar(3) * std::numbers::pi_v<scalar> * radius * radius *
             radius;
    }
  }
  /// Moment of inertia of a uniform disc (m r^2/2) or sphere (2 m r^2/5).
  static scalar inertia_of(scalar radius, scalar mass) {
    if constexpr (Space::dim == 2) {
      return mass * radius * radius / scalar(2);
    } else {
      return scalar(2) * mass * radius * radius / scalar(5);
    }
  }

  /// Adds a particle with explicit mass and moment of inertia; returns its stable id.
  /// \throws invalid_parameter for a non-positive radius, mass or inertia or a non-finite state.
  particle_id add(const vec& x, scalar radius, scalar mass, scalar inertia, const vec& v,
                  const angvel& w) {
    check::finite_vector("particle.position", x);
    check::finite_vector("particle.velocity", v);
    check::finite_vector("particle.angular_velocity", w);
    check::positive("particle.radius", radius);
    check::positive("particle.mass", mass);
    check::positive("particle.inertia", inertia);
    const particle_id id = m_next_id++;
    m_position.push_back(x);
    m_velocity.push_back(v);
    m_force.push_back(vec::Zero());
    m_rotation.push_back(geom::identity_orientation<Space>());
    m_omega.push_back(w);
    m_torque.push_back(geom::zero_angvel<Space>());
    m_radius.push_back(radius);
    m_mass.push_back(mass);
    m_inertia.push_back(inertia);
    m_inv_mass.push_back(scalar(1) / (m_mass_scale * mass));
    m_inv_inertia.push_back(scalar(1) / (m_mass_scale * inertia));
    m_fixity.push_back(fix_none);
    m_id.push_back(id);
    m_slot_of_id.push_back(static_cast<slot_index>(m_id.size() - 1));
    return id;
  }

  /// Number of particles.
  std::size_t size() const noexcept { return m_id.size(); }
  /// True if the store is empty.
  bool empty() const noexcept { return m_id.empty(); }

  /// Positions (m).
  std::vector<vec>& positions() noexcept { return m_position; }
  const std::vector<vec>& positions() const noexcept { return m_position; }
  /// Velocities (m/s).
  std::vector<vec>& velocities() noexcept { return m_velocity; }
  const std::vector<vec>& velocities() const noexcept { return m_velocity; }
  /// Resultant forces of the last force evaluation (N).
  std::vector<vec>& forces() noexcept { return m_force; }
  const std::vector<vec>& forces() const noexcept { return m_force; }
  /// Orientations (angle in 2D, quaternion in 3D).
  std::vector<orientation>& rotations() noexcept { return m_rotation; }
  const std::vector<orientation>& rotations() const noexcept { return m_rotation; }
  /// Angular velocities (rad/s).
  std::vector<angvel>& omegas() noexcept { return m_omega; }
  const std::vector<angvel>& omegas() const noexcept { return m_omega; }
  /// Resultant torques of the last force evaluation (N m).
  std::vector<angvel>& torques() noexcept { return m_torque; }
  const std::vector<angvel>& torques() const noexcept { return m_torque; }
  /// Radii (m).
  const std::vector<scalar>& radii() const noexcept { return m_radius; }
  /// Physical masses (kg).
  const std::vector<scalar>& masses() const noexcept { return m_mass; }
  /// Physical moments of inertia (kg m^2).
  const std::vector<scalar>& inertias() const noexcept { return m_inertia; }
  /// 1 / (mass scale * mass), used by the integrator.
  const std::vector<scalar>& inverse_inertial_masses() const noexcept { return m_inv_mass; }
  /// 1 / (mass scale * inertia), used by the integrator.
  const std::vector<scalar>& inverse_inertial_inertias() const noexcept { return m_inv_inertia; }
  /// Fixity bit masks (see lithodem::fixity).
  std::vector<std::uint8_t>& fixities() noexcept { return m_fixity; }
  const std::vector<std::uint8_t>& fixities() const noexcept { return m_fixity; }
  /// Stable ids by slot.
  const std::vector<particle_id>& ids() const noexcept { return m_id; }

  /// Slot of a stable id, or npos32 if the particle was removed or never existed.
  slot_index slot_of(particle_id id) const noexcept {
    return id < m_slot_of_id.size() ? m_slot_of_id[id] : npos32;
  }
  /// One more than the largest id ever assigned.
  particle_id id_bound() const noexcept { return m_next_id; }

  /// Changes the radius of a particle, keeping its mass and inertia (use set_mass to update).
  void set_radius(slot_index s, scalar radius) {
    check::positive("particle.radius", radius);
    m_radius[s] = radius;
  }
  /// Changes the mass and inertia of a particle.
  void set_mass(slot_index s, scalar mass, scalar inertia) {
    check::positive("particle.mass", mass);
    check::positive("particle.inertia", inertia);
    m_mass[s] = mass;
    m_inertia[s] = inertia;
    m_inv_mass[s] = scalar(1) / (m_mass_scale * mass);
    m_inv_inertia[s] = scalar(1) / (m_mass_scale * inertia);
  }

  /// Density scaling: the inertial mass and inertia become factor times the physical ones
  /// (the time step may grow by sqrt(factor)); gravity still acts on the physical mass.
  void set_mass_scale(scalar factor) {
    check::positive("density_scaling", factor);
    m_mass_scale = factor;
    for (std::size_t s = 0; s < size(); ++s) {
      m_inv_mass[s] = scalar(1) / (factor * m_mass[s]);
      m_inv_inertia[s] = scalar(1) / (factor * m_inertia[s]);
    }
  }
  /// Current density-scaling factor (1 = physical).
  scalar mass_scale() const noexcept { return m_mass_scale; }

  /// Removes every particle for which pred(slot) is true, keeping the order of the others.
  /// Ids of the kept particles do not change. Returns the number removed.
  template <class Pred>
  std::size_t remove_if(Pred&& pred) {
    const std::size_t n = size();
    std::vector<char> drop(n, 0);
    std::size_t count = 0;
    for (std::size_t s = 0; s < n; ++s) {
      if (pred(static_cast<slot_index>(s))) {
        drop[s] = 1;
        ++count;
      }
    }
    if (count == 0) return 0;
    auto compact = [&](auto& v) {
      std::size_t w = 0;
      for (std::size_t s = 0; s < n; ++s) {
        if (!drop[s]) v[w++] = v[s];
      }
      v.resize(w);
    };
    compact(m_position);
    compact(m_velocity);
    compact(m_force);
    compact(m_rotation);
    compact(m_omega);
    compact(m_torque);
    compact(m_radius);
    compact(m_mass);
    compact(m_inertia);
    compact(m_inv_mass);
    compact(m_inv_inertia);
    compact(m_fixity);
    compact(m_id);
    rebuild_slot_map();
    return count;
  }

  /// Smallest radius (m), 0 if empty.
  scalar min_radius() const {
    return m_radius.empty() ? scalar(0) : *std::min_element(m_radius.begin(), m_radius.end());
  }
  /// Largest radius (m), 0 if empty.
  scalar max_radius() const {
    return m_radius.empty() ? scalar(0) : *std::max_element(m_radius.begin(), m_radius.end());
  }

  /// Visits every stored array with its name (checkpointing). The visitor receives
  /// (const char* name, std::vector<T>&) and may resize the vectors when reading.
  template <class Visitor>
  void visit_arrays(Visitor&& visit) {
    visit("position", m_position);
    visit("velocity", m_velocity);
    visit("force", m_force);
    visit("rotation", m_rotation);
    visit("omega", m_omega);
    visit("torque", m_torque);
    visit("radius", m_radius);
    visit("mass", m_mass);
    visit("inertia", m_inertia);
    visit("inv_mass", m_inv_mass);
    visit("inv_inertia", m_inv_inertia);
    visit("fixity", m_fixity);
    visit("id", m_id);
  }
  /// Restores the scalar bookkeeping after visit_arrays() has read the arrays.
  void restore_after_read(particle_id next_id, scalar mass_scale) {
    m_next_id = next_id;
    m_mass_scale = mass_scale;
    rebuild_slot_map();
  }

 private:
  void rebuild_slot_map() {
    m_slot_of_id.assign(m_next_id, npos32);
    for (std::size_t s = 0; s < m_id.size(); ++s)
      m_slot_of_id[m_id[s]] = static_cast<slot_index>(s);
  }

  std::vector<vec> m_position, m_velocity, m_force;
  std::vector<orientation> m_rotation;
  std::vector<angvel> m_omega, m_torque;
  std::vector<scalar> m_radius, m_mass, m_inertia, m_inv_mass, m_inv_inertia;
  std::vector<std::uint8_t> m_fixity;
  std::vector<particle_id> m_id;
  std::vector<slot_index> m_slot_of_id;
  particle_id m_next_id = 0;
  scalar m_mass_scale = 1;
};

}  // namespace lithodem

#endif
