/// \file direct_tension.hpp
/// \brief The direct tension test of a 2D specimen (lab/specimen.hpp): the gripped ends are
/// pulled apart at a controlled strain rate until the specimen fails.
///
///     auto spec = lab::make_tension_specimen(sim, region);       // cut and grips
///     lab::direct_tension test(sim, spec, params);                // set-up
///     while (!test.finished()) test.advance(10000);               // loading
///     const lab::test_summary s = test.summary();
///
/// Procedure (docs/lab-tests.md):
/// 1. Set-up (constructor). The specimen, without walls and without grips yet, comes to rest
///    (sample::equilibrate): the stress locked in by the consolidation is released by the
///    cut and by the removal of the walls and balances through the bonds. Then every grip
///    particle gets fix_all with the prescribed velocity of its grip: (0, -v) at the bottom,
///    (0, +v) at the top, no rotation, v = eps_dot L0 / 2 with L0 the free length between the
///    grips, reached by a linear ramp over the first ramp_strain. Gauges are chosen in the neck and
///    the first record is taken.
/// 2. Loading (advance()): records every record_strain of axial strain, stop rule after each.
/// 3. Evaluation (summary()).
///
/// Measurements (tension positive): the grip force is the constraint reaction of the grip,
/// i.e. the sum of the forces the specimen exerts on the gripped particles (local damping
/// does not act on prescribed components, integrate/damping.hpp), so the bottom stress is
/// sum F_y / B and the top one -sum F_y / B with B the narrowest (neck) width; the axial
/// strain is the change of the distance between the grips' mean heights over L0; the gauge
/// and lateral strains are measured in the neck.
#ifndef LITHODEM_LAB_DIRECT_TENSION_HPP
#define LITHODEM_LAB_DIRECT_TENSION_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/lab/gauges.hpp>
#include <lithodem/lab/loading_test.hpp>
#include <lithodem/lab/measurements.hpp>
#include <lithodem/lab/specimen.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/sample/equilibrate.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Settings of the direct tension test.
struct tension_params {
  double strain_rate = 5.0;       ///< axial strain rate eps_dot (1/s), > 0
  double record_strain = 5.0e-6;  ///< axial strain between records (-), > 0
  /// The grip speed rises linearly from 0 to its full value while the axial strain grows by
  /// this much (-), >= 0 (0: full speed at once; see compression_params::ramp_strain).
  double ramp_strain = 1.0e-5;
  stop_rule stop{
      0.3, 10, 0.01};  ///< stop once the stress fell to 30 % of the peak (a crack across the neck)
  fit_range fit{0.1, 0.5};        ///< stress window of E and nu (fractions of the peak)
  quasi_static_limits limits;     ///< quasi-static acceptance
  double time_step_safety = 0.5;  ///< time step / critical-step estimate, (0, 1]
  std::uint64_t time_step_every =
      50;  ///< re-estimate the time step every this many records (0: never)
  sample::rest_criterion rest{1e-3, 200, 400000};  ///< when the released specimen is at rest
  double gauge_fraction = 0.8;    ///< gauge bands at mid-height -/+ f/2 x neck length, (0, 1]
  double lateral_fraction = 1.0;  ///< side markers over the middle f of the neck, (0, 1]

  /// \throws invalid_parameter naming the first bad field.
  void validate() const {
    check::positive("tension.strain_rate", strain_rate);
    check::positive("tension.record_strain", record_strain);
    check::non_negative("tension.ramp_strain", ramp_strain);
    stop.validate();
    fit.validate();
    check::in_closed("tension.time_step_safety", time_step_safety, 1e-6, 1.0);
    if (rest.check_every == 0) throw invalid_parameter("tension.rest.check_every", 0, ">= 1");
    check::positive("tension.rest.mechanical_ratio", rest.mechanical_ratio);
    check::in_closed("tension.gauge_fraction", gauge_fraction, 1e-6, 1.0);
    check::in_closed("tension.lateral_fraction", lateral_fraction, 1e-6, 1.0);
    if (record_strain > stop.max_strain)
      throw invalid_parameter("tension.record_strain", record_strain,
                              "<= stop.max_strain (" + std::to_string(stop.max_strain) + ")");
  }
};

/// The state of a direct tension test (what save() writes besides the scene).
struct tension_state {
  tension_params params;                           ///< the settings it runs with
  test_setup setup;                                ///< geometry and loading
  std::vector<particle_id> bottom_grip, top_grip;  ///< grip particles
  double grip_distance0 = 0;  ///< distance of the grips' mean heights when loading began (m)
  double neck_width = 0;      ///< narrowest width (m)
  failure_counter failures;   ///< failure counts at the start of loading
  std::uint64_t bonds0 = 0;   ///< intact bonds when loading began
  double time0 = 0;           ///< simulated time when loading began (s)
  double ramp_time = 0;       ///< duration of the speed ramp (s)
  double next_record = 0;     ///< axial strain of the next record
  std::uint64_t records_since_dt = 0;          ///< records since the last time-step estimate
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
  side_gauge lateral;                          ///< markers on the sides of the neck
  axial_gauge gauge;                           ///< gauge bands in the neck
  std::vector<test_record> records;            ///< the record so far

  /// Visits every field (lab/state_archive.hpp).
  template <class V>
  void visit(V& v) {
    v.value("params", params);
    v.value("setup", setup);
    v.array("bottom_grip", bottom_grip);
    v.array("top_grip", top_grip);
    v.value("grip_distance0", grip_distance0);
    v.value("neck_width", neck_width);
    v.value("failures", failures);
    v.value("bonds0", bonds0);
    v.value("time0", time0);
    v.value("ramp_time", ramp_time);
    v.value("next_record", next_record);
    v.value("records_since_dt", records_since_dt);
    v.value("stopped", stopped);
    lateral.visit(v, "lateral");
    gauge.visit(v, "gauge");
    v.array("records", records);
  }
};

/// A direct tension test on a specimen made by make_tension_specimen(). The loading loop,
/// save/resume and the common accessors are those of loading_test.
template <class Sim>
class direct_tension : public loading_test<direct_tension<Sim>, Sim, tension_state> {
  static_assert(Sim::dim == 2, "direct_tension: 2D samples");
  using base = loading_test<direct_tension<Sim>, Sim, tension_state>;
  friend base;

 public:
  /// Archive kind of the saved state, and the name in messages.
  static constexpr const char* test_name = "direct_tension";

  /// Sets the test up: the specimen comes to rest, the grips are fixed and set moving, the
  /// gauges are chosen in the neck and the first record is taken.
  /// \throws invalid_parameter for bad settings, or a neck too short for the gauge bands.
  direct_tension(Sim& sim, const tension_specimen& specimen, const tension_params& params = {})
      : base(sim) {
    params.validate();
    auto& st = this->m_state;
    st.params = params;
    st.neck_width = specimen.neck_width;
    check::positive("direct_tension: neck width", st.neck_width);
    st.bottom_grip = specimen.bottom_grip;
    st.top_grip = specimen.top_grip;
    const particle_scales sc = this->take_scales();
    st.setup.width = specimen.neck_width;
    sim.set_time_step_from_critical(params.time_step_safety);
    this->come_to_rest();
    st.setup.length = specimen.free_length;
    st.setup.strain_rate = params.strain_rate;
    st.setup.end_velocity = 0.5 * params.strain_rate * specimen.free_length;
    this->start_ramp();
    st.grip_distance0 = grip_distance();
    // Gauges in the neck, centred at mid-height.
    const double ym = 0.5 * (specimen.neck_lo + specimen.neck_hi),
                 L = specimen.neck_hi - specimen.neck_lo;
    const double ya = ym - 0.5 * params.gauge_fraction * L,
                 yb = ym + 0.5 * params.gauge_fraction * L;
    if (!(yb - ya > 2 * sc.max_radius))
      throw invalid_parameter("direct_tension: gauge length (gauge_fraction x neck length, m)",
                              yb - ya,
                              "> 2 x the largest radius (" + std::to_string(2 * sc.max_radius) +
                                  " m): lengthen the neck or raise gauge_fraction");
    st.gauge = axial_gauge::select(sim, ya, yb, sc.max_radius);
    const double lat = params.lateral_fraction * L;
    st.lateral = side_gauge::select(sim, ym - 0.5 * lat, ym + 0.5 * lat,
                                    std::max<std::size_t>(1, static_cast<std::size_t>(
                                                                 lat / (2 * sc.max_radius))));
    sim.invalidate();  // velocities of the grips changed by hand
    this->start_loading();
  }

  /// Axial strain now: change of the grip distance over the free length between the grips
  /// (the grips are rigid, so all of it stretches the free part) (-).
  double axial_strain() const {
    return (grip_distance() - this->m_state.grip_distance0) / this->m_state.setup.length;
  }

 private:
  direct_tension(Sim& sim, tension_state st) : base(sim, std::move(st)) {}

  // resume(): both grips hold particles of the loaded scene; the neck and grip distance are
  // finite lengths.
  static void check_resumed_state(const Sim& sim, const tension_state& st,
                                  const std::string& file) {
    auto bad = [&](const std::string& what) {
      throw io_error("lithodem: the test state '" + file + "' is inconsistent: " + what);
    };
    if (st.bottom_grip.empty() || st.top_grip.empty())
      bad("grips of " + std::to_string(st.bottom_grip.size()) + " and " +
          std::to_string(st.top_grip.size()) + " particles, valid: at least one each");
    for (const auto* grip : {&st.bottom_grip, &st.top_grip})
      for (const particle_id id : *grip)
        if (sim.particles().slot_of(id) == npos32)
          bad("grip particle id = " + std::to_string(id) + ", valid: a particle of the checkpoint");
    if (!(std::isfinite(st.neck_width) && st.neck_width > 0))
      bad("neck_width = " + std::to_string(st.neck_width) + " m, valid: finite and > 0");
    if (!std::isfinite(st.grip_distance0))
      bad("grip_distance0 = " + std::to_string(st.grip_distance0) + " m, valid: finite");
  }

  // The grips move at exactly -/+ v(t): the strain that triggers a record follows from the
  // time (cheap, every step); the record takes the measured one.
  double loading_strain() const {
    const auto& st = this->m_state;
    const double t = this->m_sim->time() - st.time0, tr = st.ramp_time;
    const double travel = t < tr ? 0.5 * t * t / tr : t - 0.5 * tr;  // in full-speed seconds
    return travel * 2 * st.setup.end_velocity / st.setup.length;
  }

  // Grip speed: the full speed, scaled down linearly during the ramp.
  void set_loading_speed() {
    const auto& st = this->m_state;
    const double f = this->ramp_fraction();
    set_grips(-f * st.setup.end_velocity, st.bottom_grip);
    set_grips(f * st.setup.end_velocity, st.top_grip);
  }

  void stop_loading() {
    set_grips(0.0, this->m_state.bottom_grip);
    set_grips(0.0, this->m_state.top_grip);
  }

  void set_grips(double vy, const std::vector<particle_id>& grip) {
    auto& p = this->m_sim->particles();
    for (particle_id id : grip) {
      const slot_index s = detail::gauge_slot(*this->m_sim, id, "direct_tension grip");
      p.fixities()[s] = fix_all;
      p.velocities()[s] = typename Sim::vec(0, vy);
      p.omegas()[s] = 0;
    }
  }

  double mean_height(const std::vector<particle_id>& grip) const {
    const Sim& sim = *this->m_sim;
    const auto& x = sim.particles().positions();
    double y = 0;
    for (particle_id id : grip)
      y += static_cast<double>(x[detail::gauge_slot(sim, id, "direct_tension grip")][1]);
    return y / static_cast<double>(grip.size());
  }
  double grip_distance() const {
    return mean_height(this->m_state.top_grip) - mean_height(this->m_state.bottom_grip);
  }

  // Sum of the y forces the specimen exerts on a grip (the constraint reaction).
  double grip_force(const std::vector<particle_id>& grip) const {
    const Sim& sim = *this->m_sim;
    const auto& f = sim.particles().forces();
    double fy = 0;
    for (particle_id id : grip)
      fy += static_cast<double>(f[detail::gauge_slot(sim, id, "direct_tension grip")][1]);
    return fy;
  }

  void measure(test_record& r) const {
    const auto& st = this->m_state;
    const Sim& sim = *this->m_sim;
    r.axial_strain = axial_strain();
    r.gauge_strain = st.gauge.extension(sim);
    r.lateral_strain = st.lateral.extension(sim);
    r.stress_bottom = grip_force(st.bottom_grip) / (st.neck_width * units::unit_thickness);
    r.stress_top = -grip_force(st.top_grip) / (st.neck_width * units::unit_thickness);
  }
};

}  // namespace lithodem::lab

#endif
