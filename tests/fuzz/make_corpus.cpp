// Writes the seed corpora of the fuzz harnesses with lithodem's own writers:
//
//   fuzz_make_corpus OUT_DIR      (tests/fuzz/corpus is the committed copy)
//
// one folder per reader, a few small valid files each, so that mutations start from inputs
// that pass every check and reach the deep ones.
#include "fuzz_scene.hpp"

#include <lithodem/io/bond_events_csv.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/io/csv.hpp>
#include <lithodem/io/packing_file.hpp>
#include <lithodem/io/vtk.hpp>
#include <lithodem/lab/direct_tension.hpp>
#include <lithodem/lab/state_archive.hpp>
#include <lithodem/lab/uniaxial_compression.hpp>
#include <lithodem/weathering/coefficient_file.hpp>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
namespace ld = lithodem;

namespace {

// A bonded 6 x 4 block on a floor, its end columns pulled apart until bonds break.
void build(ld::fuzz::checkpoint_scene& sim) {
  const double r = 1.0e-3;
  for (int iy = 0; iy < 4; ++iy)
    for (int ix = 0; ix < 6; ++ix)
      sim.add_particle(ld::dim2::vec((2 * ix + 1) * r, (2 * iy + 1) * r + 1e-5), r, 2600.0);
  sim.install_bonds(1e-9);
  sim.add_wall(ld::boundary::wall<ld::dim2>::plane({0, 0}, {0, 1}));
  auto& p = sim.particles();
  for (std::size_t s = 0; s < p.size(); ++s) {
    const double x = p.positions()[s][0];
    if (x < 2 * r || x > 10 * r) {
      p.fixities()[s] = ld::fix_all;
      p.velocities()[s] = ld::dim2::vec(x < 2 * r ? -0.05 : 0.05, 0.0);
    }
  }
  sim.set_gravity({0, -9.81});
  sim.set_time_step_from_critical(0.4);
}

std::string json_coefficients(const ld::weathering::macro_micro_coefficients& c) {
  std::string s = "{\n  \"name\": \"" + c.name + "\"";
  for (const auto& [k, member] : ld::weathering::coefficient_fields()) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof(buf), c.*member);
    s += ",\n  \"" + std::string(k) + "\": " + std::string(buf, r.ptr);
  }
  if (c.has_strength_ratio_range())
    for (const auto& [k, member] : ld::weathering::optional_coefficient_fields()) {
      char buf[64];
      const auto r = std::to_chars(buf, buf + sizeof(buf), c.*member);
      s += ",\n  \"" + std::string(k) + "\": " + std::string(buf, r.ptr);
    }
  return s + "\n}\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_corpus OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  auto dir = [&](const char* name) {
    fs::create_directories(out / name);
    return out / name;
  };

  // Checkpoints: bonded, before and after breakage; bond events of the second.
  auto sim = ld::fuzz::make_checkpoint_scene();
  build(sim);
  sim.run(10);
  ld::io::save_checkpoint(sim, dir("checkpoint") / "bonded_intact.ckpt");
  for (int k = 0; k < 200 && sim.events().size() < 3; ++k) sim.run(100);
  ld::io::save_checkpoint(sim, dir("checkpoint") / "bonded_broken.ckpt");
  ld::io::write_bond_events_csv((dir("bond_events") / "events_2d.csv").string(), sim.events());
  ld::event_log<ld::dim3> log3;
  ld::break_event<ld::dim3> e3;
  e3.step = 12;
  e3.time = 3.5e-6;
  e3.id_i = 4;
  e3.id_j = 9;
  e3.position = ld::dim3::vec(1e-3, -2e-3, 0.5e-3);
  e3.mode = ld::contact::failure_mode::shear;
  e3.released_energy = 1.25e-7;
  log3.push(e3);
  ld::io::write_bond_events_csv((dir("bond_events") / "events_3d.csv").string(), log3);

  // Packings: with and without velocities.
  ld::io::write_packing(sim, dir("packing_file") / "block.txt");
  ld::io::packing_write_options nov;
  nov.velocities = false;
  nov.comment = "a packing without velocities";
  ld::io::write_packing(sim, dir("packing_file") / "block_no_velocity.txt", nov);

  // CSV time series with text cells that need quoting.
  {
    ld::io::csv_writer w(dir("csv") / "series.csv", {"time_s", "step", "label"});
    w.row({0.0, 0, "start"});
    w.row({0.25, 10, "a, quoted \"cell\""});
    w.row({1.0, 40, "two\nlines"});
  }

  // PVD collection.
  {
    ld::io::pvd_writer w(dir("pvd") / "particles.pvd");
    w.add(0.0, dir("pvd") / "particles_0000000000.vtp");
    w.add(0.5, dir("pvd") / "particles_0000000100.vtp");
    w.add(1.0, dir("pvd") / "particles_0000000200.vtp", 1);
  }

  // Lab states: a compression and a tension state with two records.
  {
    ld::lab::compression_state c;
    ld::lab::test_record r;
    r.step = 100;
    r.time = 1e-4;
    r.axial_strain = 1e-4;
    r.axial_stress = 2.5e6;
    c.records = {ld::lab::test_record{}, r};
    ld::lab::save_state(c, "uniaxial_compression", dir("state_archive") / "compression.lab");
    ld::lab::tension_state t;
    t.bottom_grip = {0, 1, 2};
    t.top_grip = {20, 21, 22};
    t.records = c.records;
    ld::lab::save_state(t, "direct_tension", dir("state_archive") / "tension.lab");
  }

  // Coefficient sets: the paper's, as key = value text and as JSON, and one with the Rt/Rc range.
  const auto paper = ld::weathering::paper::coefficients();
  {
    std::ofstream f(dir("coefficient_file") / "paper.txt");
    ld::weathering::write_coefficients(f, paper);
  }
  std::ofstream(dir("coefficient_json") / "paper.json") << json_coefficients(paper);
  // A set that records the Rt/Rc range of its Eq. (9) (the optional keys).
  auto ranged = paper;
  ranged.name = "paper-with-rt-rc-range";
  ranged.strength_ratio_min = 1e-4;
  ranged.strength_ratio_max = 0.1;
  {
    std::ofstream f(dir("coefficient_file") / "rt_rc_range.txt");
    ld::weathering::write_coefficients(f, ranged);
  }
  std::ofstream(dir("coefficient_json") / "rt_rc_range.json") << json_coefficients(ranged);
  std::printf("corpus written to %s\n", out.string().c_str());
  return 0;
}
