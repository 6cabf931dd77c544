/// \file step_view.hpp
/// \brief lithodem::step_view: what an integrator sees of a scene. The scene hands one to its
/// integrator's `step(System& sys)` each step; the calls it forwards (the integrator
/// protocol of integrate/concepts.hpp) are private to the scene, so users of the scene do not
/// see them.
///
/// - `begin_step()`: makes the forces of the current state available
/// - `kick(h)`: v += h F/m, omega += h T/I on the free degrees of freedom
/// - `drift(h)`: x += h v, rotation += h omega, walls move; instability guard
/// - `kick_drift(hk, hd)`: kick(hk) then drift(hd), one pass
/// - `evaluate_forces()`: forces at the current state, contact states committed
/// - `evaluate_forces_and_kick(h)`: evaluate_forces() then kick(h), one pass
/// - `end_step()`: time and step counter advance, servo walls update
/// - `state_size()`, `pack_state(y)`, `unpack_state(y)`, `state_derivative(dydt)`: the packed
///   state (x, rotation, v, omega) for multi-stage integrators
/// - `evaluate_trial_forces(offset)`: forces at a trial state, nothing committed
/// - `finish_external_step(y0, h)`: book-keeping after the integrator moved the particles
/// - `time_step()`, `time()`, `scene()`: the step (s), the simulated time (s), the scene (read
///   only)
#ifndef LITHODEM_SCENE_STEP_VIEW_HPP
#define LITHODEM_SCENE_STEP_VIEW_HPP

#include <cstddef>

namespace lithodem {

/// The integrator's view of a scene (see the file comment). Cheap to copy: one reference.
template <class Scene>
class step_view {
 public:
  using scene_type = Scene;
  using scalar = typename Scene::scalar;

  explicit step_view(Scene& scene) noexcept : m_scene(scene) {}

  /// The time step (s).
  scalar time_step() const noexcept { return m_scene.time_step(); }
  /// Simulated time (s).
  double time() const noexcept { return m_scene.time(); }
  /// The scene, read only (particles, contacts, walls, settings).
  const Scene& scene() const noexcept { return m_scene; }

  /// Makes the forces of the current state available (evaluates them, without advancing the
  /// contact history, if the scene changed since the last evaluation).
  void begin_step() { m_scene.begin_step(); }
  /// v += h F / m and omega += h T / I on the free degrees of freedom.
  void kick(scalar h) { m_scene.kick(h); }
  /// x += h v, rotation += h omega, walls move; checks the state (instability guard) and
  /// schedules a detection rebuild when needed.
  void drift(scalar h) { m_scene.drift(h); }
  /// kick(hk) then drift(hd) in one pass (the same bits).
  void kick_drift(scalar hk, scalar hd) { m_scene.kick_drift(hk, hd); }
  /// Forces at the current state; contact states are committed (the step's evaluation).
  void evaluate_forces() { m_scene.evaluate_forces(); }
  /// evaluate_forces() then kick(h) in one pass (the same bits).
  void evaluate_forces_and_kick(scalar h) { m_scene.evaluate_forces_and_kick(h); }
  /// Advances time and the step counter, updates servo walls.
  void end_step() { m_scene.end_step(); }

  /// Number of scalars in the packed state (x, rotation, v, omega).
  std::size_t state_size() const noexcept { return m_scene.state_size(); }
  /// Packs positions, orientations, velocities and angular velocities into y.
  template <class Vector>
  void pack_state(Vector& y) const {
    m_scene.pack_state(y);
  }
  /// Writes a packed state back into the particle store (quaternions normalised).
  template <class Vector>
  void unpack_state(const Vector& y) {
    m_scene.unpack_state(y);
  }
  /// Forces at a trial state without committing contact states: incremental springs see
  /// the motion of the last `offset` seconds, walls sit at their committed position plus
  /// velocity x offset.
  void evaluate_trial_forces(scalar offset) { m_scene.evaluate_trial_forces(offset); }
  /// Time derivative of the packed state from the forces in the store.
  template <class Vector>
  void state_derivative(Vector& dydt) const {
    m_scene.state_derivative(dydt);
  }
  /// Book-keeping after the integrator moved the particles itself from y0 over one step of
  /// h: walls move, displacement is accounted for detection, the instability guard runs.
  template <class Vector>
  void finish_external_step(const Vector& y0, scalar h) {
    m_scene.finish_external_step(y0, h);
  }

 private:
  Scene& m_scene;
};

}  // namespace lithodem

#endif
