/// \file loading_test.hpp
/// \brief The loading stage that the lab tests share: the speed ramp, the record every
/// record_strain, the stop rule, the time-step re-estimate, save/resume and the accessors.
///
/// lab::uniaxial_compression and lab::direct_tension derive from loading_test (CRTP) and
/// supply what differs between them: what they drive (platens, grips), how they measure a
/// record, and which strain triggers one. Both load a 2D sample at both ends, symmetrically,
/// at v = eps_dot L0 / 2 each, reached by a linear ramp over the first ramp_strain; a ramp
/// over t_r strains the sample by eps_dot t_r / 2, so t_r = 2 ramp_strain / eps_dot.
///
/// What the derived test provides (it befriends its base, which calls these):
///
///     static constexpr const char* test_name;   // archive kind and messages
///     void set_loading_speed();                 // ends at ramp_fraction() x full speed
///     double loading_strain() const;            // strain that triggers a record (every step)
///     void measure(test_record& r) const;       // axial, gauge and lateral strains,
///                                               // stress_bottom and stress_top
///     void stop_loading();                      // halts the ends once the test has stopped
///     Derived(Sim& sim, State st);              // resume(): the test from a saved state
///     static void check_resumed_state(const Sim&, const State&, const std::string& file);
///                                               // resume(): the derived state fits the scene
///
/// \p State holds at least the fields of compression_state / tension_state that the loop
/// uses (params, setup, failures, bonds0, time0, ramp_time, next_record, records_since_dt,
/// stopped, lateral, gauge, records) and visit() for lab/state_archive.hpp.
#ifndef LITHODEM_LAB_LOADING_TEST_HPP
#define LITHODEM_LAB_LOADING_TEST_HPP

#include <lithodem/io/checkpoint.hpp>
#include <lithodem/lab/gauges.hpp>
#include <lithodem/lab/measurements.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/sample/equilibrate.hpp>

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace lithodem::lab {

namespace detail {

// What save() writes into <path>.lab: the pairing with the checkpoint, the caller's note,
// then the test's state.
template <class State>
struct saved_test {
  std::uint64_t step = 0;
  double time = 0;
  std::uint64_t run_id = 0;
  std::uint64_t checkpoint_hash = 0;
  std::vector<char> note;
  State state;
  template <class V>
  void visit(V& v) {
    v.value("pair_step", step);
    v.value("pair_time", time);
    v.value("run_id", run_id);
    v.value("checkpoint_hash", checkpoint_hash);
    v.array("note", note);
    state.visit(v);
  }
};

// The hash in a checkpoint's trailer (its last 8 bytes; load_checkpoint() checks it against
// the content).
inline std::uint64_t checkpoint_trailer_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t h = 0;
  if (in) in.seekg(-static_cast<std::streamoff>(sizeof h), std::ios::end);
  if (!in || !in.read(reinterpret_cast<char*>(&h), sizeof h))
    throw io_error("lithodem: cannot read the trailer of checkpoint '" + path.string() + "'");
  return h;
}

// A run id: the clock and the address space mixed (not a secret, only distinct per test).
inline std::uint64_t new_run_id() {
  std::uint64_t h =
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  h ^= std::random_device{}() + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  return h;
}

}  // namespace detail

/// The loading stage of a lab test on scene \p Sim with saved state \p State; \p Derived is
/// the test (see the file comment for what it supplies).
template <class Derived, class Sim, class State>
class loading_test {
 public:
  /// The test's state (what save() writes besides the scene).
  using state_type = State;

  /// Continues the test saved by save() at \p path: loads the scene's checkpoint into \p sim
  /// (built with the same type, law and damping) and the test's state from <path>.lab.
  /// The two files are one unit: the state records the step, the time and the content hash
  /// of the checkpoint it was saved with, and a pair that disagrees (a save interrupted
  /// between its two renames, or files of two saves) is refused naming both files and steps.
  /// The state's content is checked before the checkpoint is read (settings that
  /// validate(), finite and positive measures, records and counts not beyond the checkpoint's
  /// step and time, a known stop reason) and against the loaded scene (failure counts not
  /// above the scene's event log, gauge particles present, the test's walls or grips).
  /// \throws io_error if either file is missing, damaged, does not fit, the two are not one
  /// pair, or the content is inconsistent (the message names the field, its value and what is
  /// valid); \p sim is unchanged unless the error is found against the loaded scene, when it
  /// holds the checkpoint's scene and no test is made.
  static Derived resume(Sim& sim, const std::filesystem::path& path) {
    detail::saved_test<State> saved;
    load_state(saved, Derived::test_name, state_path(path));
    check_pair(saved, path);
    const std::string lab = state_path(path).string();
    check_saved_state(saved.state, saved.step, saved.time, lab);
    io::load_checkpoint(sim, path);
    check_state_against_scene(sim, saved.state, lab);
    Derived::check_resumed_state(sim, saved.state, lab);
    Derived d(sim, std::move(saved.state));
    loading_test& base = d;
    base.m_run_id = saved.run_id;
    base.m_note.assign(saved.note.begin(), saved.note.end());
    return d;
  }

  /// Saves the scene (checkpoint at \p path) and the test's state (<path>.lab) as one unit,
  /// with \p note (any text, e.g. the options of the program that runs the test; note()
  /// after resume()). The checkpoint is written to <path>.new, then the state (through
  /// <path>.lab.tmp, renamed into place), then <path>.new is renamed to \p path: a kill at any
  /// point leaves either the previous pair, or a pair that resume() refuses (the complete new
  /// checkpoint then lies in <path>.new).
  /// \throws io_error if a file cannot be written.
  void save(const std::filesystem::path& path, std::string_view note = {}) {
    const std::filesystem::path fresh = path.string() + ".new";
    io::save_checkpoint(*m_sim, fresh);
    detail::saved_test<State> s;
    s.step = m_sim->step_count();
    s.time = static_cast<double>(m_sim->time());
    s.run_id = m_run_id;
    s.checkpoint_hash = detail::checkpoint_trailer_hash(fresh);
    s.note.assign(note.begin(), note.end());
    s.state = m_state;
    save_state(s, Derived::test_name, state_path(path));
    std::error_code ec;
    std::filesystem::rename(fresh, path, ec);
    if (ec)
      throw io_error("lithodem: cannot move checkpoint '" + fresh.string() + "' to '" +
                     path.string() + "': " + ec.message());
  }

  /// The note given to the save() this test was resumed from (empty for a new test).
  const std::string& note() const noexcept { return m_note; }
  /// An identifier of this test drawn when it was set up, kept over save() and resume().
  std::uint64_t run_id() const noexcept { return m_run_id; }

  /// Advances the loading by at most \p max_steps steps, stopping early when the test has
  /// finished. Returns finished().
  bool advance(std::uint64_t max_steps = std::numeric_limits<std::uint64_t>::max()) {
    auto& st = m_state;
    Sim& sim = *m_sim;
    for (std::uint64_t k = 0; k < max_steps && st.stopped == stop_reason::running; ++k) {
      if (st.setup.loading_steps >= st.params.stop.max_steps)
        throw error(
            "lithodem: " + std::string(Derived::test_name) +
            ": the loading did not reach its stop rule (a post-peak drop to " +
            std::to_string(st.params.stop.post_peak_fraction) +
            " of the peak, or the axial strain " + std::to_string(st.params.stop.max_strain) +
            ") within stop.max_steps = " + std::to_string(st.params.stop.max_steps) +
            " steps (the time step is now " + std::to_string(static_cast<double>(sim.time_step())) +
            " s): raise the strain rate or stop.max_steps");
      // The speed follows the ramp and is set at full speed at the first steps past its end:
      // the last step inside the ramp leaves the ends at a fraction below 1 (the applied rate
      // fell short of the requested one), and a ramp shorter than one step leaves them at rest.
      if (sim.time() - st.time0 < st.ramp_time + 2 * static_cast<double>(sim.time_step()))
        derived().set_loading_speed();
      sim.step();
      ++st.setup.loading_steps;
      if (derived().loading_strain() >= st.next_record) {
        record();
        st.next_record += st.params.record_strain;
        st.stopped = check_stop(st.records, st.params.stop);
        if (st.params.time_step_every > 0 && ++st.records_since_dt >= st.params.time_step_every) {
          st.records_since_dt = 0;
          sim.set_time_step_from_critical(st.params.time_step_safety);
        }
      }
    }
    if (st.stopped != stop_reason::running) derived().stop_loading();
    return finished();
  }

  /// True once the stop rule has stopped the test.
  bool finished() const noexcept { return m_state.stopped != stop_reason::running; }
  /// Why the test stopped (stop_reason::running while it runs).
  stop_reason stopped() const noexcept { return m_state.stopped; }
  /// The record so far.
  const std::vector<test_record>& records() const noexcept { return m_state.records; }
  /// How the test was set up.
  const test_setup& setup() const noexcept { return m_state.setup; }
  /// Bonds intact when loading began.
  std::uint64_t bonds_at_start() const noexcept { return m_state.bonds0; }
  /// Index in sim.events() of the first breakage during loading.
  std::size_t first_loading_event() const noexcept {
    return static_cast<std::size_t>(m_state.failures.events);
  }
  /// The gauges.
  const side_gauge& lateral_gauge() const noexcept { return m_state.lateral; }
  const axial_gauge& strain_gauge() const noexcept { return m_state.gauge; }
  /// The full state (what save() writes besides the scene).
  const State& state() const noexcept { return m_state; }

  /// Evaluates the record (E, nu, peak, failures, quasi-static checks).
  test_summary summary() const {
    const auto& st = m_state;
    return summarize(st.records, st.params.fit, st.params.limits, st.params.strain_rate,
                     st.setup.mean_diameter, st.setup.inertial_density, st.bonds0, st.stopped);
  }

  /// Path of the test-state file that accompanies the checkpoint \p path.
  static std::filesystem::path state_path(const std::filesystem::path& path) {
    return std::filesystem::path(path.string() + ".lab");
  }

 protected:
  explicit loading_test(Sim& sim) : m_sim(&sim), m_run_id(detail::new_run_id()) {}
  loading_test(Sim& sim, State st) : m_sim(&sim), m_state(std::move(st)) {}

  // Set-up steps, in the order a test calls them.

  // Particle scales of the sample into the setup (before the rest: the mass scale is the
  // one the sample is loaded with).
  particle_scales take_scales() {
    const particle_scales sc = particle_scales::of(*m_sim);
    m_state.setup.mean_diameter = sc.mean_diameter;
    m_state.setup.inertial_density = sc.inertial_density;
    m_state.setup.mass_scale = static_cast<double>(m_sim->particles().mass_scale());
    return sc;
  }

  // The released sample comes to rest (sample::equilibrate).
  void come_to_rest() {
    const sample::rest_result rest = sample::equilibrate(*m_sim, m_state.params.rest);
    m_state.setup.at_rest = rest.at_rest;
    m_state.setup.rest_steps = rest.steps;
    m_state.setup.rest_mechanical_ratio = rest.mechanical_ratio;
  }

  // Loading begins now: the ramp starts, the ends get their first speed, the time step is
  // estimated for the loaded scene and checked against the end speed. setup.end_velocity
  // must be set.
  void start_ramp() {
    auto& st = m_state;
    st.time0 = m_sim->time();
    st.ramp_time = 2 * st.params.ramp_strain / st.params.strain_rate;
    derived().set_loading_speed();
    m_sim->set_time_step_from_critical(st.params.time_step_safety);
    st.setup.time_step = static_cast<double>(m_sim->time_step());
    // The plan: steps to the maximum strain at full speed. A rate or time step that makes it
    // astronomical (1e-9 /s) is refused now, not found after days.
    const double planned = st.params.stop.max_strain / (st.params.strain_rate * st.setup.time_step);
    if (!(planned <= static_cast<double>(st.params.stop.max_steps)))
      throw invalid_parameter(std::string(Derived::test_name) + ".strain_rate",
                              st.params.strain_rate,
                              "a rate whose loading to the maximum strain " +
                                  std::to_string(st.params.stop.max_strain) +
                                  " takes at most stop.max_steps = " +
                                  std::to_string(st.params.stop.max_steps) + " steps (at the " +
                                  "time step " + std::to_string(st.setup.time_step) + " s it " +
                                  "would take " + std::to_string(planned) +
                                  "): raise the strain rate or stop.max_steps");
    check_motion_resolution<typename Sim::scalar>(st.setup.end_velocity * st.setup.time_step,
                                                  farthest_coordinate(*m_sim), Derived::test_name);
  }

  // The failure baseline and the first record, once the gauges are chosen.
  void start_loading() {
    auto& st = m_state;
    st.failures = failure_counter::start(*m_sim);
    st.bonds0 = m_sim->bond_count();
    st.setup.loading_steps = 0;
    record();
    st.next_record = st.params.record_strain;
  }

  // Fraction of the full speed at the current time: linear over the ramp, then 1.
  double ramp_fraction() const {
    const double t = m_sim->time() - m_state.time0;
    return m_state.ramp_time > 0 && t < m_state.ramp_time ? t / m_state.ramp_time : 1.0;
  }

  Sim* m_sim;
  State m_state;

 private:
  std::uint64_t m_run_id = 0;
  std::string m_note;

  // Refuses a damaged state: \p what (a field) with \p value and what is valid.
  [[noreturn]] static void refuse(const std::string& lab, const std::string& what,
                                  const std::string& value, const std::string& valid) {
    throw io_error("lithodem: the test state '" + lab + "' is inconsistent: " + what + " = " +
                   value + ", valid: " + valid);
  }
  static std::string number(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  }

  // The content a test can run from, checked before the checkpoint is read: the pair's step
  // and time bound every count and time of the state.
  static void check_saved_state(const State& st, std::uint64_t step, double time,
                                const std::string& lab) {
    try {
      st.params.validate();
    } catch (const invalid_parameter& e) {
      throw io_error("lithodem: the test state '" + lab +
                     "' is inconsistent: its settings: " + e.what());
    }
    const test_setup& su = st.setup;
    auto positive = [&](const char* what, double v) {
      if (!(std::isfinite(v) && v > 0)) refuse(lab, what, number(v), "finite and > 0");
    };
    auto finite = [&](const char* what, double v) {
      if (!std::isfinite(v)) refuse(lab, what, number(v), "a finite number");
    };
    positive("setup.width", su.width);
    positive("setup.length", su.length);
    positive("setup.strain_rate", su.strain_rate);
    if (su.strain_rate != st.params.strain_rate)
      refuse(lab, "setup.strain_rate", number(su.strain_rate),
             "the settings' strain rate " + number(st.params.strain_rate));
    if (!(std::isfinite(su.end_velocity) && su.end_velocity >= 0))
      refuse(lab, "setup.end_velocity", number(su.end_velocity), "finite and >= 0");
    positive("setup.time_step", su.time_step);
    positive("setup.mass_scale", su.mass_scale);
    positive("setup.mean_diameter", su.mean_diameter);
    positive("setup.inertial_density", su.inertial_density);
    finite("setup.rest_mechanical_ratio", su.rest_mechanical_ratio);
    const std::string steps = "[0, " + std::to_string(step) + "] (the checkpoint's step)";
    if (su.loading_steps > step)
      refuse(lab, "setup.loading_steps", std::to_string(su.loading_steps), steps);
    if (!(std::isfinite(st.time0) && st.time0 >= 0 && st.time0 <= time))
      refuse(lab, "time0", number(st.time0), "[0, " + number(time) + "] s (the checkpoint's time)");
    if (!(std::isfinite(st.ramp_time) && st.ramp_time >= 0))
      refuse(lab, "ramp_time", number(st.ramp_time), "finite and >= 0");
    finite("next_record", st.next_record);
    if (static_cast<unsigned>(st.stopped) > static_cast<unsigned>(stop_reason::max_strain))
      refuse(lab, "stopped", std::to_string(static_cast<unsigned>(st.stopped)),
             "0 (running), 1 (post-peak drop) or 2 (maximum strain)");
    if (st.records.empty()) refuse(lab, "records", "0 records", "at least the first record");
    if (st.records_since_dt > st.records.size())
      refuse(lab, "records_since_dt", std::to_string(st.records_since_dt),
             "[0, " + std::to_string(st.records.size()) + "] (the records)");
    std::uint64_t previous = 0;
    for (std::size_t k = 0; k < st.records.size(); ++k) {
      const test_record& r = st.records[k];
      const std::string at = "records[" + std::to_string(k) + "]";
      if (r.step > step || r.step < previous)
        refuse(lab, at + ".step", std::to_string(r.step),
               "[" + std::to_string(previous) + ", " + std::to_string(step) +
                   "] (after the record before it, not after the checkpoint)");
      previous = r.step;
      for (const double v : {r.time, r.axial_strain, r.gauge_strain, r.lateral_strain,
                             r.axial_stress, r.stress_bottom, r.stress_top})
        if (!std::isfinite(v)) refuse(lab, at, "a non-finite value " + number(v), "finite values");
      if (r.time > time)
        refuse(lab, at + ".time", number(r.time), "at most the checkpoint's time " + number(time));
    }
    check_gauge_lists(lab, "lateral", st.lateral.left(), st.lateral.right(),
                      st.lateral.initial_width());
    check_gauge_lists(lab, "gauge", st.gauge.lower(), st.gauge.upper(), st.gauge.initial_length());
  }

  static void check_gauge_lists(const std::string& lab, const std::string& name,
                                const std::vector<particle_id>& a,
                                const std::vector<particle_id>& b, double initial) {
    if (a.empty() || b.empty())
      refuse(lab, name, std::to_string(a.size()) + " and " + std::to_string(b.size()) + " markers",
             "at least one on each side");
    if (!(std::isfinite(initial) && initial > 0))
      refuse(lab, name + " initial length", number(initial), "finite and > 0");
  }

  // What the state says about the scene it was saved with, checked on the loaded scene.
  static void check_state_against_scene(const Sim& sim, const State& st, const std::string& lab) {
    const auto events = sim.events().size();
    if (st.failures.events > events)
      refuse(lab, "failures.events", std::to_string(st.failures.events),
             "[0, " + std::to_string(events) + "] (the checkpoint's bond events)");
    for (int m = 0; m < 5; ++m) {
      const auto n = sim.events().count(static_cast<contact::failure_mode>(m));
      if (st.failures.base[m] > n)
        refuse(lab, "failures.base[" + std::to_string(m) + "]", std::to_string(st.failures.base[m]),
               "[0, " + std::to_string(n) + "] (the checkpoint's breakages of that mode)");
    }
    auto present = [&](const std::string& what, const std::vector<particle_id>& ids) {
      for (const particle_id id : ids)
        if (sim.particles().slot_of(id) == npos32)
          refuse(lab, what + " particle id", std::to_string(id),
                 "a particle of the checkpoint (" + std::to_string(sim.particles().size()) +
                     " particles)");
    };
    present("lateral gauge", st.lateral.left());
    present("lateral gauge", st.lateral.right());
    present("axial gauge", st.gauge.lower());
    present("axial gauge", st.gauge.upper());
  }

  // The state file and the checkpoint must come from the same save().
  static void check_pair(const detail::saved_test<State>& s, const std::filesystem::path& path) {
    const io::checkpoint_info info = io::read_checkpoint_info(path);
    const std::string lab = state_path(path).string();
    if (info.step != s.step || info.time != s.time)
      throw io_error("lithodem: the test state '" + lab + "' (step " + std::to_string(s.step) +
                     ") and the checkpoint '" + path.string() + "' (step " +
                     std::to_string(info.step) +
                     ") are not one pair: a save was interrupted between them or the files come "
                     "from different saves (a complete newer checkpoint may be in '" +
                     path.string() + ".new')");
    if (detail::checkpoint_trailer_hash(path) != s.checkpoint_hash)
      throw io_error("lithodem: the test state '" + lab + "' and the checkpoint '" + path.string() +
                     "' (both at step " + std::to_string(s.step) +
                     ") are not one pair: the checkpoint is not the one saved with the state");
  }

  Derived& derived() noexcept { return static_cast<Derived&>(*this); }
  const Derived& derived() const noexcept { return static_cast<const Derived&>(*this); }

  void record() {
    auto& st = m_state;
    const Sim& sim = *m_sim;
    test_record r;
    r.step = sim.step_count();
    r.time = sim.time();
    derived().measure(r);
    r.axial_stress = 0.5 * (r.stress_bottom + r.stress_top);
    st.failures.fill(sim, r);
    st.records.push_back(r);
  }
};

}  // namespace lithodem::lab

#endif
