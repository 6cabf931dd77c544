// Saving and loading prepared samples and running tests (io/checkpoint.hpp,
// lab/state_archive.hpp): a prepared bonded sample saved and loaded is the same sample (every
// particle, bond and bond state, bit for bit), and a test run from the loaded sample, or
// resumed from a checkpoint taken in the middle of the loading, ends bit-identical to an
// uninterrupted one.
#include <doctest/doctest.h>

#include "lab_samples.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <type_traits>

using namespace lithodem;
using lab_samples::bonded_scene;

namespace {

const bonded_scene& sample_300() {
  static const bonded_scene s = [] {
    bonded_scene sim(lab_samples::basalt(), damping::local{0.7});
    lab_samples::prepare(sim, 300, 7);
    return sim;
  }();
  return s;
}

std::filesystem::path out(const std::string& name) {
  return std::filesystem::path(LITHODEM_TEST_OUTPUT_DIR) / ("lab_checkpoint_" + name);
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <class Sim>
void check_identical(const Sim& a, const Sim& b) {
  CHECK(a.step_count() == b.step_count());
  CHECK(a.time() == b.time());
  CHECK(same_bits(a.particles().positions(), b.particles().positions()));
  CHECK(same_bits(a.particles().velocities(), b.particles().velocities()));
  CHECK(same_bits(a.particles().rotations(), b.particles().rotations()));
  CHECK(same_bits(a.particles().ids(), b.particles().ids()));
  CHECK(same_bits(a.bonds().keys(), b.bonds().keys()));
  CHECK(same_bits(a.bonds().states(), b.bonds().states()));
  // Events field by field (the struct has padding bytes).
  REQUIRE(a.events().size() == b.events().size());
  for (std::size_t k = 0; k < a.events().size(); ++k) {
    const auto& e = a.events().events()[k];
    const auto& f = b.events().events()[k];
    CHECK(e.step == f.step);
    CHECK(e.time == f.time);
    CHECK(e.id_i == f.id_i);
    CHECK(e.id_j == f.id_j);
    CHECK(e.position == f.position);
    CHECK(e.mode == f.mode);
    CHECK(e.released_energy == f.released_energy);
  }
  REQUIRE(a.walls().size() == b.walls().size());
  for (std::size_t k = 0; k < a.walls().size(); ++k) {
    CHECK(a.wall(k).point == b.wall(k).point);
    CHECK(a.wall(k).force == b.wall(k).force);
  }
}

bool same_records(const std::vector<lab::test_record>& a, const std::vector<lab::test_record>& b) {
  return same_bits(a, b);
}

}  // namespace

TEST_CASE("a prepared sample saved and loaded is the same sample and gives the same test") {
  const auto file = out("sample.ckpt");
  bonded_scene original = sample_300();
  io::save_checkpoint(original, file);
  bonded_scene loaded(lab_samples::basalt(), damping::local{0.7});
  io::load_checkpoint(loaded, file);
  REQUIRE(loaded.bond_count() == original.bond_count());
  REQUIRE(loaded.bond_count() > 300);
  check_identical(original, loaded);
  // The walls of the consolidation come back, so the tests find their platens.
  const auto w = lab::sample_walls(loaded);
  const box<dim2> r0 = lab::sample_region(original, w), r1 = lab::sample_region(loaded, w);
  CHECK(r0.lo == r1.lo);
  CHECK(r0.hi == r1.hi);

  lab::compression_params p;
  p.stop.max_strain = 1e-3;  // through the peak: bonds break
  lab::uniaxial_compression<bonded_scene> a(original, lab::sample_walls(original), p);
  lab::uniaxial_compression<bonded_scene> b(loaded, lab::sample_walls(loaded), p);
  a.advance();
  b.advance();
  CHECK(same_records(a.records(), b.records()));
  check_identical(original, loaded);
  CHECK(original.events().size() > 0);
}

TEST_CASE("a uniaxial compression test resumed from a checkpoint ends bit-identical to an "
          "uninterrupted one") {
  const auto file = out("ucs_run.ckpt");
  lab::compression_params p;
  // Through the peak and the post-peak drop: bonds break on both sides of the checkpoint.
  bonded_scene whole = sample_300();
  lab::uniaxial_compression<bonded_scene> uninterrupted(whole, lab::sample_walls(whole), p);
  uninterrupted.advance();
  REQUIRE(uninterrupted.stopped() == lab::stop_reason::post_peak_drop);

  bonded_scene first = sample_300();
  lab::uniaxial_compression<bonded_scene> part(first, lab::sample_walls(first), p);
  const std::uint64_t half = uninterrupted.setup().loading_steps / 2;
  part.advance(half);
  REQUIRE(!part.finished());
  const std::size_t breaks_before = first.events().size();
  part.save(file);

  bonded_scene second(lab_samples::basalt(), damping::local{0.7});  // a fresh scene, same law
  auto resumed = lab::uniaxial_compression<bonded_scene>::resume(second, file);
  CHECK(resumed.records().size() == part.records().size());
  resumed.advance();
  CHECK(resumed.stopped() == uninterrupted.stopped());
  CHECK(resumed.setup().loading_steps == uninterrupted.setup().loading_steps);
  CHECK(same_records(resumed.records(), uninterrupted.records()));
  check_identical(whole, second);
  CHECK(second.events().size() > breaks_before);  // the resumed part broke bonds too
  const lab::test_summary a = uninterrupted.summary(), b = resumed.summary();
  CHECK(a.elastic.E == b.elastic.E);
  CHECK(a.peak.stress == b.peak.stress);
  CHECK(a.peak.strain == b.peak.strain);
}

TEST_CASE("a direct tension test resumed from a checkpoint ends bit-identical to an uninterrupted "
          "one") {
  const auto file = out("dt_run.ckpt");
  auto make = [](bonded_scene& sim) {
    return lab::make_tension_specimen(sim, lab::sample_region(sim, lab::sample_walls(sim)));
  };
  bonded_scene whole = sample_300();
  lab::direct_tension<bonded_scene> uninterrupted(whole, make(whole), lab::tension_params{});
  uninterrupted.advance();
  REQUIRE(uninterrupted.stopped() == lab::stop_reason::post_peak_drop);

  bonded_scene first = sample_300();
  lab::direct_tension<bonded_scene> part(first, make(first), lab::tension_params{});
  part.advance(uninterrupted.setup().loading_steps * 3 / 4);
  REQUIRE(!part.finished());
  part.save(file);
  bonded_scene second(lab_samples::basalt(), damping::local{0.7});
  auto resumed = lab::direct_tension<bonded_scene>::resume(second, file);
  resumed.advance();
  CHECK(same_records(resumed.records(), uninterrupted.records()));
  check_identical(whole, second);
}

TEST_CASE("a damaged or mismatched test state is refused and leaves the scene unchanged") {
  const auto file = out("refuse.ckpt");
  bonded_scene sim = sample_300();
  lab::compression_params p;
  lab::uniaxial_compression<bonded_scene> t(sim, lab::sample_walls(sim), p);
  t.advance(500);
  t.save(file);
  const auto lab_file = lab::uniaxial_compression<bonded_scene>::state_path(file);
  // A compression state is not a tension state.
  bonded_scene other(lab_samples::basalt(), damping::local{0.7});
  CHECK_THROWS_AS(lab::direct_tension<bonded_scene>::resume(other, file), io_error);
  CHECK(other.particles().size() == 0);
  // One flipped byte in the middle of the records is caught by the hash.
  {
    std::fstream f(lab_file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(f.tellg());
    f.seekp(size / 2);
    char c = 0;
    f.seekg(size / 2);
    f.get(c);
    f.seekp(size / 2);
    f.put(static_cast<char>(c ^ 0x5a));
  }
  CHECK_THROWS_WITH_AS(lab::uniaxial_compression<bonded_scene>::resume(other, file),
                       doctest::Contains("hash"), io_error);
  CHECK(other.particles().size() == 0);
  // A missing state file.
  std::filesystem::remove(lab_file);
  CHECK_THROWS_AS(lab::uniaxial_compression<bonded_scene>::resume(other, file), io_error);
}

TEST_CASE("a checkpoint and its test state are one unit: a pair from two saves is refused") {
  const auto file = out("pair.ckpt");
  const auto other_file = out("pair_other.ckpt");
  using test_type = lab::uniaxial_compression<bonded_scene>;
  const auto lab_of = [](const std::filesystem::path& f) { return test_type::state_path(f); };
  bonded_scene sim = sample_300();
  lab::compression_params p;
  test_type t(sim, lab::sample_walls(sim), p);
  t.advance(300);
  t.save(file, "note of the first save");
  const std::uint64_t first_step = sim.step_count();
  // A save leaves exactly the pair: no temporary or half-renamed file.
  CHECK(std::filesystem::exists(file));
  CHECK(std::filesystem::exists(lab_of(file)));
  CHECK_FALSE(std::filesystem::exists(file.string() + ".new"));
  CHECK_FALSE(std::filesystem::exists(lab_of(file).string() + ".tmp"));
  {
    bonded_scene back(lab_samples::basalt(), damping::local{0.7});
    auto r = test_type::resume(back, file);
    CHECK(r.note() == "note of the first save");
    CHECK(r.run_id() == t.run_id());
    CHECK(back.step_count() == first_step);
  }
  // What a kill between the two renames of the next save leaves: that save's test state
  // beside this save's checkpoint.
  std::filesystem::copy_file(file, other_file, std::filesystem::copy_options::overwrite_existing);
  t.advance(200);
  t.save(file);
  const std::uint64_t second_step = sim.step_count();
  REQUIRE(second_step == first_step + 200);
  std::filesystem::copy_file(lab_of(file), lab_of(other_file),
                             std::filesystem::copy_options::overwrite_existing);
  bonded_scene fresh(lab_samples::basalt(), damping::local{0.7});
  std::string message;
  try {
    (void)test_type::resume(fresh, other_file);
  } catch (const io_error& e) {
    message = e.what();
  }
  CHECK(message.find(lab_of(other_file).string() + "' (step " + std::to_string(second_step)) !=
        std::string::npos);
  CHECK(message.find(other_file.string() + "' (step " + std::to_string(first_step)) !=
        std::string::npos);
  CHECK(fresh.particles().size() == 0);
  // Same step and time, another test (another strain rate): the checkpoint's hash differs.
  bonded_scene sim2 = sample_300();
  lab::compression_params p2;
  p2.strain_rate = 2 * p.strain_rate;
  test_type t2(sim2, lab::sample_walls(sim2), p2);
  t2.advance(500);
  REQUIRE(sim2.step_count() == second_step);
  REQUIRE(sim2.time() == sim.time());
  t2.save(other_file);
  CHECK(t2.run_id() != t.run_id());
  std::filesystem::copy_file(lab_of(file), lab_of(other_file),
                             std::filesystem::copy_options::overwrite_existing);
  CHECK_THROWS_WITH_AS(test_type::resume(fresh, other_file),
                       doctest::Contains("the checkpoint is not the one saved with the state"),
                       io_error);
  CHECK(fresh.particles().size() == 0);
}

namespace {

using compression = lab::uniaxial_compression<bonded_scene>;

// A visitor of a gauge's state that replaces the first id of its left side by 999999.
struct first_id_edit {
  template <class T>
  void value(const std::string&, T&) {}
  template <class T>
  void array(const std::string& n, std::vector<T>& v) {
    if constexpr (std::is_same_v<T, particle_id>)
      if (n == "lateral.left" && !v.empty()) v[0] = 999999;
  }
};

// The state saved with \p file, changed by \p damage and written back re-hashed (as someone
// who edits the file would: the hash then matches and the content checks must find it).
template <class State, class Damage>
void damage_state(const std::filesystem::path& file, const char* kind, Damage&& damage) {
  lab::detail::saved_test<State> s;
  const auto lab_file = std::filesystem::path(file.string() + ".lab");
  lab::load_state(s, kind, lab_file);
  damage(s);
  lab::save_state(s, kind, lab_file);
}

// The message of the refusal of resuming \p file into a fresh scene, after \p damage.
template <class Damage>
std::string refusal_of(const std::filesystem::path& saved, const std::string& name, Damage&& damage,
                       bool* scene_untouched = nullptr) {
  const auto file = out(name);
  std::filesystem::copy_file(saved, file, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(saved.string() + ".lab", file.string() + ".lab",
                             std::filesystem::copy_options::overwrite_existing);
  damage_state<lab::compression_state>(file, "uniaxial_compression", damage);
  bonded_scene fresh(lab_samples::basalt(), damping::local{0.7});
  std::string message;
  try {
    (void)compression::resume(fresh, file);
  } catch (const io_error& e) {
    message = e.what();
  }
  if (scene_untouched) *scene_untouched = fresh.particles().size() == 0;
  return message;
}

}  // namespace

TEST_CASE("a re-hashed test state with inconsistent content is refused with a message") {
  const auto file = out("content.ckpt");
  bonded_scene sim = sample_300();
  compression t(sim, lab::sample_walls(sim), lab::compression_params{});
  while (t.records().size() < 3 && !t.finished()) t.advance(200);
  REQUIRE(t.records().size() >= 3);
  REQUIRE(!t.finished());
  t.save(file);
  const std::uint64_t step = sim.step_count();
  {  // A second save of the same test writes the same bytes (no padding left uninitialised).
    const auto again = out("content_again.ckpt");
    t.save(again);
    auto bytes = [](const std::filesystem::path& f) {
      std::ifstream in(f, std::ios::binary);
      return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    };
    CHECK(bytes(file.string() + ".lab") == bytes(again.string() + ".lab"));
    CHECK(bytes(file) == bytes(again));
  }
  using saved = lab::detail::saved_test<lab::compression_state>;
  {  // The undamaged pair resumes (the checks refuse only what is wrong).
    bonded_scene fresh(lab_samples::basalt(), damping::local{0.7});
    CHECK_NOTHROW((void)compression::resume(fresh, file));
  }
  bool untouched = false;
  CHECK(refusal_of(
            file, "c_rate.ckpt", [](saved& s) { s.state.params.strain_rate = -5; }, &untouched)
            .find("compression.strain_rate") != std::string::npos);
  CHECK(untouched);
  CHECK(refusal_of(file, "c_setup_rate.ckpt", [](saved& s) {
          s.state.setup.strain_rate = -5;
        }).find("setup.strain_rate = -5") != std::string::npos);
  CHECK(refusal_of(file, "c_nan.ckpt", [](saved& s) {
          s.state.records[1].axial_stress = std::numeric_limits<double>::quiet_NaN();
        }).find("records[1]") != std::string::npos);
  CHECK(refusal_of(file, "c_dt.ckpt", [](saved& s) {
          s.state.setup.time_step = std::numeric_limits<double>::infinity();
        }).find("setup.time_step = inf") != std::string::npos);
  CHECK(refusal_of(file, "c_step.ckpt", [&](saved& s) {
          s.state.records.back().step = step + 10;
        }).find("not after the checkpoint") != std::string::npos);
  CHECK(refusal_of(file, "c_loading.ckpt", [&](saved& s) {
          s.state.setup.loading_steps = step + 1;
        }).find("setup.loading_steps = " + std::to_string(step + 1)) != std::string::npos);
  CHECK(refusal_of(file, "c_stop.ckpt", [](saved& s) {
          s.state.stopped = static_cast<lab::stop_reason>(9);
        }).find("stopped = 9") != std::string::npos);
  CHECK(refusal_of(file, "c_empty.ckpt", [](saved& s) {
          s.state.records.clear();
        }).find("at least the first record") != std::string::npos);
  CHECK(refusal_of(file, "c_time0.ckpt", [](saved& s) {
          s.state.time0 = 1e9;
        }).find("time0 = 1000000000") != std::string::npos);
  // Checked against the loaded scene: counts beyond the checkpoint's, particles and walls
  // that are not in it.
  CHECK(refusal_of(file, "c_events.ckpt", [](saved& s) {
          s.state.failures.events = 1000000;
        }).find("failures.events = 1000000") != std::string::npos);
  CHECK(refusal_of(file, "c_wall.ckpt", [](saved& s) {
          s.state.bottom = 7;
        }).find("platen walls bottom = 7") != std::string::npos);
  CHECK(refusal_of(file, "c_gauge.ckpt", [](saved& s) {
          first_id_edit e;
          s.state.lateral.visit(e, "lateral");
        }).find("lateral gauge particle id = 999999") != std::string::npos);
}

// Every loop of the sample preparation and the loading has a step limit: a plan beyond it is
// refused before the first step, a run that reaches it stops with an error naming what did
// not converge, the limit and the parameter that raises it.
TEST_CASE("loops have step limits: consolidation, pressure matching and loading stop with a "
          "message") {
  {  // Pressure matching (the first stage of the consolidation) within 400 steps: impossible.
    lab::rock_sample_params rp;
    rp.generation = lab::paper_sample(60, 3);
    rp.consolidation.max_steps = 400;
    bonded_scene sim(lab_samples::basalt(), damping::local{0.7});
    CHECK_THROWS_WITH_AS(lab::prepare_rock_sample(sim, rp),
                         doctest::Contains("within max_steps = 400 steps"), error);
  }
  {  // The consolidation's stage 1, without the pressure matching.
    lab::rock_sample_params rp;
    rp.generation = lab::paper_sample(60, 3);
    rp.consolidation.max_steps = 400;
    rp.consolidation.match_pressure = false;
    bonded_scene sim(lab_samples::basalt(), damping::local{0.7});
    std::string message;
    try {
      lab::prepare_rock_sample(sim, rp);
    } catch (const error& e) {
      message = e.what();
    }
    CHECK(message.find("consolidation stage 1 did not reach") != std::string::npos);
    CHECK(message.find("within 400 steps") != std::string::npos);
    CHECK(message.find("raise consolidation.max_steps") != std::string::npos);
  }
  {  // A loading plan beyond stop.max_steps: refused when the test is set up.
    bonded_scene sim = sample_300();
    lab::compression_params p;
    p.stop.max_steps = 50;
    using test_type = lab::uniaxial_compression<bonded_scene>;
    CHECK_THROWS_WITH_AS(test_type(sim, lab::sample_walls(sim), p),
                         doctest::Contains("uniaxial_compression.strain_rate"), invalid_parameter);
    bonded_scene sim2 = sample_300();
    lab::compression_params slow;
    slow.strain_rate = 1e-9;  // 2e7 s of loading
    CHECK_THROWS_WITH_AS(test_type(sim2, lab::sample_walls(sim2), slow),
                         doctest::Contains("raise the strain rate or stop.max_steps"),
                         invalid_parameter);
  }
  {  // A test that reaches stop.max_steps while it runs (here: a saved state whose limit was
     // lowered below the steps already taken) stops with an error, not a loop.
    const auto file = out("limit.ckpt");
    bonded_scene sim = sample_300();
    compression t(sim, lab::sample_walls(sim), lab::compression_params{});
    t.advance(300);
    t.save(file);
    damage_state<lab::compression_state>(file, "uniaxial_compression",
                                         [](lab::detail::saved_test<lab::compression_state>& s) {
      s.state.params.stop.max_steps = 200;
    });
    bonded_scene fresh(lab_samples::basalt(), damping::local{0.7});
    auto resumed = compression::resume(fresh, file);
    const auto before = fresh.step_count();
    CHECK_THROWS_WITH_AS(resumed.advance(),
                         doctest::Contains("did not reach its stop rule (a post-peak drop"), error);
    CHECK(fresh.step_count() == before);
  }
}
