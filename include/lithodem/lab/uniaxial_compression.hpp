/// \file uniaxial_compression.hpp
/// \brief The uniaxial (unconfined) compression test of a consolidated 2D sample: lateral
/// walls removed, rigid platens driven towards each other at a controlled strain rate, until
/// the stress has dropped after the peak.
///
///     lab::uniaxial_compression test(sim, consolidation.walls, params);  // set-up
///     while (!test.finished()) test.advance(10000);                   // loading
///     const lab::test_summary s = test.summary();                     // E, nu, peak, ...
///
/// Procedure (the weathering paper, sections 3.2 and 4.1; docs/lab-tests.md):
/// 1. Set-up (constructor). The lateral walls of sample::consolidate() are removed; the top
///    and bottom walls become the platens. They are servo-controlled to a small seating
///    stress while the sample comes to rest (sample::equilibrate): the stress locked in by
///    the consolidation is released and balances through the bonds, and the platens stay in
///    contact. Gauges are chosen (lab/gauges.hpp), the failure counter is zeroed and the
///    first record is taken.
/// 2. Loading (advance()). Both platens move under velocity control at
///    v = eps_dot H0 / 2 each, reached by a linear ramp over the first ramp_strain. A record is
///    taken every record_strain of axial strain, the stop rule is checked after each record
///    (lab/measurements.hpp), and the time step is re-estimated every time_step_every records (new
///    contacts stiffen the packing).
/// 3. Evaluation (summary()): E, nu, peak, bond failures by mode, quasi-static checks.
///
/// The axial strain is (H0 - H)/H0 from the platen positions, the stress the mean of the two
/// platen stresses (wall force over the sample width W, the distance between the lateral
/// walls before they were removed). save() writes the scene's checkpoint and the test's own
/// state; resume() continues a saved test, bit-identically to an uninterrupted run. The
/// loading loop, save/resume and the accessors both lab tests share are lab/loading_test.hpp.
#ifndef LITHODEM_LAB_UNIAXIAL_COMPRESSION_HPP
#define LITHODEM_LAB_UNIAXIAL_COMPRESSION_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/core/box.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/lab/gauges.hpp>
#include <lithodem/lab/loading_test.hpp>
#include <lithodem/lab/measurements.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/sample/consolidation.hpp>
#include <lithodem/sample/equilibrate.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Settings of the uniaxial compression test.
struct compression_params {
  double strain_rate = 5.0;       ///< axial strain rate eps_dot (1/s), > 0
  double seating_stress = 5.0e3;  ///< platen stress while the sample comes to rest (Pa), >= 0
  double record_strain = 1.0e-5;  ///< axial strain between records (-), > 0
  /// The platen speed rises linearly from 0 to its full value while the axial strain grows
  /// by this much (-), >= 0 (0: full speed at once). A sudden start sends a stress wave
  /// through the sample that unbalances the two platens for the first few 1e-5 of strain.
  double ramp_strain = 2.0e-5;
  stop_rule stop{0.7, 10, 0.02};  ///< stop after the post-peak drop to 70 % of the peak
  fit_range fit{0.1, 0.5};        ///< stress window of E and nu (fractions of the peak)
  quasi_static_limits limits;     ///< quasi-static acceptance
  double time_step_safety = 0.5;  ///< time step / critical-step estimate, (0, 1]
  std::uint64_t time_step_every =
      50;  ///< re-estimate the time step every this many records (0: never)
  double max_platen_step =
      1.0e-5;  ///< seating servo speed limit: platen advance per step / smallest radius, > 0
  sample::rest_criterion rest{1e-3, 200, 400000};  ///< when the seated sample is at rest
  double gauge_fraction = 0.5;    ///< gauge bands at heights (1 -/+ f)/2 of the sample, (0, 1)
  double lateral_fraction = 0.8;  ///< side markers over the middle f of the height, (0, 1]

  /// \throws invalid_parameter naming the first bad field.
  void validate() const {
    check::positive("compression.strain_rate", strain_rate);
    check::non_negative("compression.seating_stress", seating_stress);
    check::positive("compression.record_strain", record_strain);
    check::non_negative("compression.ramp_strain", ramp_strain);
    stop.validate();
    fit.validate();
    check::in_closed("compression.time_step_safety", time_step_safety, 1e-6, 1.0);
    check::positive("compression.max_platen_step", max_platen_step);
    if (rest.check_every == 0) throw invalid_parameter("compression.rest.check_every", 0, ">= 1");
    check::positive("compression.rest.mechanical_ratio", rest.mechanical_ratio);
    check::in_open("compression.gauge_fraction", gauge_fraction, 0.0, 1.0);
    check::in_closed("compression.lateral_fraction", lateral_fraction, 1e-6, 1.0);
    if (record_strain > stop.max_strain)
      throw invalid_parameter("compression.record_strain", record_strain,
                              "<= stop.max_strain (" + std::to_string(stop.max_strain) + ")");
  }
};

/// The state of a uniaxial compression test (what save() writes besides the scene).
struct compression_state {
  compression_params params;                   ///< the settings it runs with
  std::uint64_t bottom = 0;                    ///< wall index of the bottom platen
  std::uint64_t top = 1;                       ///< wall index of the top platen
  test_setup setup;                            ///< geometry and loading
  double bottom0 = 0, top0 = 0;                ///< platen heights when loading began (m)
  double time0 = 0;                            ///< simulated time when loading began (s)
  double ramp_time = 0;                        ///< duration of the speed ramp (s)
  failure_counter failures;                    ///< failure counts at the start of loading
  std::uint64_t bonds0 = 0;                    ///< intact bonds when loading began
  double next_record = 0;                      ///< axial strain of the next record
  std::uint64_t records_since_dt = 0;          ///< records since the last time-step estimate
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
  side_gauge lateral;                          ///< markers on the sides
  axial_gauge gauge;                           ///< gauge bands
  std::vector<test_record> records;            ///< the record so far

  /// Visits every field (lab/state_archive.hpp).
  template <class V>
  void visit(V& v) {
    v.value("params", params);
    v.value("bottom", bottom);
    v.value("top", top);
    v.value("setup", setup);
    v.value("bottom0", bottom0);
    v.value("top0", top0);
    v.value("time0", time0);
    v.value("ramp_time", ramp_time);
    v.value("failures", failures);
    v.value("bonds0", bonds0);
    v.value("next_record", next_record);
    v.value("records_since_dt", records_since_dt);
    v.value("stopped", stopped);
    lateral.visit(v, "lateral");
    gauge.visit(v, "gauge");
    v.array("records", records);
  }
};

/// A uniaxial compression test on a scene consolidated by sample::consolidate(). The loading
/// loop, save/resume and the common accessors are those of loading_test.
template <class Sim>
class uniaxial_compression
    : public loading_test<uniaxial_compression<Sim>, Sim, compression_state> {
  static_assert(Sim::dim == 2, "uniaxial_compression: 2D samples");
  static_assert(Sim::has_walls, "uniaxial_compression: the scene needs walls (the platens)");
  using base = loading_test<uniaxial_compression<Sim>, Sim, compression_state>;
  friend base;

 public:
  /// Archive kind of the saved state, and the name in messages.
  static constexpr const char* test_name = "uniaxial_compression";

  /// Sets the test up on \p sim, whose walls are those of sample::consolidate() (\p walls):
  /// removes the lateral walls, seats the sample and takes the first record.
  /// \throws invalid_parameter for bad settings or wall indices.
  uniaxial_compression(Sim& sim, const sample::box_walls& walls,
                       const compression_params& params = {})
      : base(sim) {
    params.validate();
    const std::size_t nw = sim.walls().size();
    for (std::size_t k : {walls.bottom, walls.top, walls.left, walls.right})
      if (k >= nw)
        throw invalid_parameter("uniaxial_compression: wall index", static_cast<double>(k),
                                "< number of walls (" + std::to_string(nw) + ")");
    auto& st = this->m_state;
    st.params = params;
    st.setup.width = sim.wall(walls.right).point[0] - sim.wall(walls.left).point[0];
    check::positive("uniaxial_compression: sample width", st.setup.width);
    // Without the lateral walls the sample bulges, and a violent failure (weak bonds, small
    // R_t/R_c) throws fragments sideways; the consolidation's detection domain ends two radii
    // beyond the walls, and the next rebuild would refuse a fragment outside it. Widen the
    // domain by one sample width on each side (the cell grid grows, its cost per step not).
    // The box is built from the walls (a scene whose domain was never fixed or computed, a
    // sample copied into a fresh scene, has an empty one) and never shrinks a larger domain.
    {
      using scalar = typename Sim::scalar;
      using vec = typename Sim::vec;
      const auto w = static_cast<scalar>(st.setup.width);
      const scalar y0 = sim.wall(walls.bottom).point[1], y1 = sim.wall(walls.top).point[1];
      const scalar h = y1 - y0;
      check::positive("uniaxial_compression: sample height", static_cast<double>(h));
      box<typename Sim::space_type> d{vec(sim.wall(walls.left).point[0] - w, y0 - scalar(0.5) * h),
                                      vec(sim.wall(walls.right).point[0] + w,
                                          y1 + scalar(0.5) * h)};
      const auto& old = sim.domain();
      if (old.valid()) {
        d.lo = d.lo.cwiseMin(old.lo);
        d.hi = d.hi.cwiseMax(old.hi);
      }
      sim.set_domain(d);
    }
    // Remove the lateral walls, the later index first so that the earlier keeps its index.
    const std::size_t hi = std::max(walls.left, walls.right),
                      lo = std::min(walls.left, walls.right);
    sim.remove_wall(hi);
    sim.remove_wall(lo);
    auto shifted = [&](std::size_t k) { return k - (k > hi ? 1 : 0) - (k > lo ? 1 : 0); };
    st.bottom = shifted(walls.bottom);
    st.top = shifted(walls.top);
    const particle_scales sc = this->take_scales();
    sim.set_time_step_from_critical(params.time_step_safety);
    const double r_min = static_cast<double>(sim.particles().min_radius());
    for (std::size_t k : {st.bottom, st.top}) {
      auto& w = sim.wall(k);
      w.area = st.setup.width;
      w.control = boundary::wall_control::servo;
      w.target_stress = params.seating_stress;
      w.relaxation = 0.2;
      w.max_speed = params.max_platen_step * r_min / static_cast<double>(sim.time_step());
      w.velocity.setZero();
    }
    this->come_to_rest();
    // Loading: velocity control, each platen at eps_dot H0 / 2.
    st.bottom0 = sim.wall(st.bottom).point[1];
    st.top0 = sim.wall(st.top).point[1];
    st.setup.length = st.top0 - st.bottom0;
    st.setup.strain_rate = params.strain_rate;
    st.setup.end_velocity = 0.5 * params.strain_rate * st.setup.length;
    sim.wall(st.bottom).control = boundary::wall_control::velocity;
    sim.wall(st.top).control = boundary::wall_control::velocity;
    this->start_ramp();
    const double H = st.setup.length, y0 = st.bottom0;
    st.gauge = axial_gauge::select(sim, y0 + 0.5 * (1 - params.gauge_fraction) * H,
                                   y0 + 0.5 * (1 + params.gauge_fraction) * H, sc.max_radius);
    const double lat = params.lateral_fraction * H;
    st.lateral = side_gauge::select(sim, y0 + 0.5 * (H - lat), y0 + 0.5 * (H + lat),
                                    std::max<std::size_t>(1, static_cast<std::size_t>(
                                                                 lat / (2 * sc.max_radius))));
    this->start_loading();
  }

  /// Axial strain now, from the platen positions (-), compression positive.
  double axial_strain() const {
    const auto& st = this->m_state;
    const double h = this->m_sim->wall(st.top).point[1] - this->m_sim->wall(st.bottom).point[1];
    return (st.setup.length - h) / st.setup.length;
  }
  /// Wall indices of the platens.
  std::size_t bottom_platen() const noexcept {
    return static_cast<std::size_t>(this->m_state.bottom);
  }
  std::size_t top_platen() const noexcept { return static_cast<std::size_t>(this->m_state.top); }

 private:
  uniaxial_compression(Sim& sim, compression_state st) : base(sim, std::move(st)) {}

  // resume(): the platens are two distinct walls of the loaded scene.
  static void check_resumed_state(const Sim& sim, const compression_state& st,
                                  const std::string& file) {
    const auto n = sim.walls().size();
    if (st.bottom >= n || st.top >= n || st.bottom == st.top)
      throw io_error("lithodem: the test state '" + file +
                     "' is inconsistent: platen walls bottom = " + std::to_string(st.bottom) +
                     ", top = " + std::to_string(st.top) + ", valid: two distinct indices in [0, " +
                     std::to_string(n) + ") (the checkpoint's walls)");
    if (!(std::isfinite(st.bottom0) && std::isfinite(st.top0) && st.top0 > st.bottom0))
      throw io_error("lithodem: the test state '" + file +
                     "' is inconsistent: platen heights bottom0 = " + std::to_string(st.bottom0) +
                     " m, top0 = " + std::to_string(st.top0) + " m, valid: finite, top0 > bottom0");
  }

  // Platen speed: the full speed, scaled down linearly during the ramp.
  void set_loading_speed() {
    const auto& st = this->m_state;
    const double f = this->ramp_fraction();
    this->m_sim->wall(st.bottom).velocity = typename Sim::vec(0, f * st.setup.end_velocity);
    this->m_sim->wall(st.top).velocity = typename Sim::vec(0, -f * st.setup.end_velocity);
  }

  // A record is taken at every record_strain of the platen strain.
  double loading_strain() const { return axial_strain(); }

  void measure(test_record& r) const {
    const auto& st = this->m_state;
    const Sim& sim = *this->m_sim;
    r.axial_strain = axial_strain();
    r.gauge_strain = -st.gauge.extension(sim);
    r.lateral_strain = -st.lateral.extension(sim);
    r.stress_bottom = static_cast<double>(sim.wall(st.bottom).stress());
    r.stress_top = static_cast<double>(sim.wall(st.top).stress());
  }

  void stop_loading() {
    this->m_sim->wall(this->m_state.bottom).velocity.setZero();
    this->m_sim->wall(this->m_state.top).velocity.setZero();
  }
};

}  // namespace lithodem::lab

#endif
