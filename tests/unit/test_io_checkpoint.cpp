// Checkpoints: a run resumed from a checkpoint ends bit-identical to the uninterrupted run
// (2D with walls, friction and rolling resistance; 3D; a bonded law with breakage), into the
// same object or a freshly constructed one; wrong, truncated and corrupted files are refused
// with io_error and leave the scene untouched.
#include <doctest/doctest.h>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/io/checkpoint.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

namespace {

fs::path out_dir() {
  const fs::path d = fs::path(LITHODEM_TEST_OUTPUT_DIR) / "io_checkpoint";
  fs::create_directories(d);
  return d;
}

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Everything that must agree bit for bit between a resumed and an uninterrupted run.
template <class Sim>
void require_identical(const Sim& a, const Sim& b) {
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  CHECK(a.step_count() == b.step_count());
  const double ta = a.time(), tb = b.time();
  CHECK(std::memcmp(&ta, &tb, sizeof(double)) == 0);
  CHECK(same_bytes(pa.ids(), pb.ids()));
  CHECK(same_bytes(pa.positions(), pb.positions()));
  CHECK(same_bytes(pa.velocities(), pb.velocities()));
  CHECK(same_bytes(pa.rotations(), pb.rotations()));
  CHECK(same_bytes(pa.omegas(), pb.omegas()));
  CHECK(same_bytes(pa.forces(), pb.forces()));
  CHECK(same_bytes(pa.torques(), pb.torques()));
  CHECK(same_bytes(a.contacts().keys(), b.contacts().keys()));
  CHECK(same_bytes(a.contacts().states(), b.contacts().states()));
  CHECK(a.touching_contacts() == b.touching_contacts());
  CHECK(a.rebuild_count() == b.rebuild_count());
  if constexpr (Sim::has_walls) {
    CHECK(same_bytes(a.wall_contacts().keys(), b.wall_contacts().keys()));
    CHECK(same_bytes(a.wall_contacts().states(), b.wall_contacts().states()));
    REQUIRE(a.walls().size() == b.walls().size());
    for (std::size_t k = 0; k < a.walls().size(); ++k) {
      const auto& wa = a.walls()[k];
      const auto& wb = b.walls()[k];
      CHECK(std::memcmp(wa.point.data(), wb.point.data(), sizeof(wa.point)) == 0);
      CHECK(std::memcmp(wa.velocity.data(), wb.velocity.data(), sizeof(wa.velocity)) == 0);
      CHECK(std::memcmp(wa.force.data(), wb.force.data(), sizeof(wa.force)) == 0);
      CHECK(std::memcmp(wa.displacement.data(), wb.displacement.data(), sizeof(wa.displacement)) ==
            0);
      CHECK(std::memcmp(&wa.stiffness, &wb.stiffness, sizeof(wa.stiffness)) == 0);
      CHECK(wa.contacts == wb.contacts);
    }
  }
  if constexpr (Sim::has_bonds) {
    CHECK(same_bytes(a.bonds().keys(), b.bonds().keys()));
    CHECK(same_bytes(a.bonds().states(), b.bonds().states()));
    REQUIRE(a.events().size() == b.events().size());
    for (std::size_t k = 0; k < a.events().size(); ++k) {
      CHECK(a.events().events()[k].step == b.events().events()[k].step);
      CHECK(a.events().events()[k].id_i == b.events().events()[k].id_i);
      CHECK(a.events().events()[k].id_j == b.events().events()[k].id_j);
      CHECK(a.events().events()[k].released_energy == b.events().events()[k].released_energy);
    }
  }
}

// ---------------------------------------------------------------- 2D: walls, friction, rolling

using scene2 = simulation<dim2, detect::cell_grid, contact::linear_rolling,
                          integrate::velocity_verlet, damping::local>;

contact::linear_rolling_params params2() {
  contact::linear_rolling_params p;
  p.kn = 2.0e6;
  p.ks = 1.0e6;
  p.friction = 0.4;
  p.normal_damping = 0.05;
  p.tangential_damping = 0.02;
  p.rolling_coefficient = 0.4;
  return p;
}

// ~120 polydisperse discs dropped into a box whose lid descends and whose right wall is
// servo-controlled: every kind of state (sliding, rolling springs, wall contacts, servo
// velocity, rebuilds) changes during the run.
void build2(scene2& sim) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(0.6e-3, 1.4e-3), jitter(-0.3, 0.3);
  // Cells barely wider than the largest disc: collisions start at once.
  const double cell = 2.9e-3, width = 12 * cell, height = 11 * cell;
  for (int k = 0; k < 120; ++k) {
    const int ix = k % 12, iy = k / 12;
    // One draw per statement (omega, vy, vx, radius), the same on any compiler.
    const double w = jitter(rng);
    const double vy = jitter(rng);
    const double vx = jitter(rng);
    const double r = radius(rng);
    sim.add_particle(dim2::vec((ix + 0.5) * cell, (iy + 0.5) * cell + 0.5e-3), r, 2600.0,
                     dim2::vec(vx, vy), 50.0 * w);
  }
  using wall = boundary::wall<dim2>;
  sim.add_wall(wall::plane({0, 0}, {0, 1}));
  sim.add_wall(wall::plane({0, 0}, {1, 0}));
  wall right = wall::plane({width, 0}, {-1, 0});
  right.control = boundary::wall_control::servo;
  right.target_stress = 2.0e3;
  right.area = height;
  right.max_speed = 0.05;
  sim.add_wall(right);
  sim.add_wall(wall::plane({0, height}, {0, -1}, {0, -0.2}));
  sim.set_domain(box<dim2>{dim2::vec(-0.01, -0.01), dim2::vec(width + 0.02, height + 0.01)});
  sim.set_gravity({0, -9.81});
  sim.set_time_step_from_critical(0.4);
  sim.enable_energy_ledger();
}

// ---------------------------------------------------------------- 3D

using scene3 = simulation<dim3, detect::cell_grid, contact::linear_rolling,
                          integrate::velocity_verlet, damping::local>;

contact::linear_rolling_params params3() {
  contact::linear_rolling_params p = params2();
  p.kn = 2.0e4;  // N/m: millimetre spheres
  p.ks = 1.0e4;
  return p;
}

// 96 spheres on a grid slightly tighter than their diameters, in a closed box whose lid
// descends: a confined packing with sustained, sliding and rolling contacts from the start.
void build3(scene3& sim) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> radius(0.97e-3, 1.0e-3), jitter(-0.05, 0.05);
  const double cell = 1.97e-3;
  for (int k = 0; k < 96; ++k) {
    const int ix = k % 4, iy = (k / 4) % 4, iz = k / 16;
    // One draw per statement (omega z, y, x, then v z, y, x, then the radius), the same on any
    // compiler.
    dim3::vec w, v;
    for (int d = 2; d >= 0; --d) w[d] = 300 * jitter(rng);
    for (int d = 2; d >= 0; --d) v[d] = jitter(rng);
    const double r = radius(rng);
    sim.add_particle(dim3::vec((ix + 0.5) * cell, (iy + 0.5) * cell, (iz + 0.5) * cell), r, 2600.0,
                     v, w);
  }
  using wall = boundary::wall<dim3>;
  const double w = 4 * cell;
  sim.add_wall(wall::plane({0, 0, 0}, {0, 0, 1}));
  sim.add_wall(wall::plane({0, 0, 0}, {1, 0, 0}));
  sim.add_wall(wall::plane({w, 0, 0}, {-1, 0, 0}));
  sim.add_wall(wall::plane({0, 0, 0}, {0, 1, 0}));
  sim.add_wall(wall::plane({0, w, 0}, {0, -1, 0}));
  sim.add_wall(wall::plane({0, 0, 6 * cell}, {0, 0, -1}, {0, 0, -0.05}));
  sim.set_domain(
      box<dim3>{dim3::vec(-0.01, -0.01, -0.01), dim3::vec(w + 0.01, w + 0.01, 7 * cell + 0.01)});
  sim.set_gravity({0, 0, -9.81});
  sim.set_time_step_from_critical(0.4);
}

// ---------------------------------------------------------------- 2D bonded, with breakage

using scene_bonded = simulation<dim2, detect::cell_grid, contact::parallel_bond,
                                integrate::velocity_verlet, damping::none>;

contact::parallel_bond_params bonded_params() {
  contact::parallel_bond_params p;
  p.kn = 1.0e7;
  p.ks = 4.0e6;
  p.bond_normal_stiffness = 5.0e9;
  p.bond_shear_stiffness = 2.0e9;
  p.tensile_strength = 2.0e5;
  p.shear_strength = 4.0e5;
  return p;
}

// A bonded 10 x 6 block of touching discs, the two end columns pulled apart: bonds break in
// the course of the run.
void build_bonded(scene_bonded& sim) {
  const double r = 1.0e-3;
  for (int iy = 0; iy < 6; ++iy)
    for (int ix = 0; ix < 10; ++ix)
      sim.add_particle(dim2::vec((2 * ix + 1) * r, (2 * iy + 1) * r), r, 2600.0);
  sim.install_bonds(1e-9);
  auto& p = sim.particles();
  for (std::size_t s = 0; s < p.size(); ++s) {
    const double x = p.positions()[s][0];
    if (x < 2 * r || x > 18 * r) {
      p.fixities()[s] = fix_all;
      p.velocities()[s] = dim2::vec(x < 2 * r ? -0.05 : 0.05, 0.0);
    }
  }
  sim.set_time_step_from_critical(0.4);
}

template <class Sim, class Build, class... Args>
void check_resume(Build build, std::uint64_t before, std::uint64_t after, const std::string& name,
                  Args... args) {
  const fs::path file = out_dir() / (name + ".ckpt");
  Sim reference(args...);
  build(reference);
  reference.run(before);
  io::save_checkpoint(reference, file);
  const auto info = io::read_checkpoint_info(file);
  CHECK(info.step == before);
  CHECK(info.particles == reference.particles().size());
  CHECK(info.dimension == static_cast<std::uint32_t>(Sim::dim));
  const auto rebuilds_at_checkpoint = reference.rebuild_count();
  reference.run(after);
  // The resumed part must exercise the restored state: detection rebuilds, touching contacts
  // with a tangential history, and (with walls) wall contacts.
  CHECK(reference.rebuild_count() > rebuilds_at_checkpoint);
  CHECK(reference.touching_contacts() > 20);
  if constexpr (Sim::has_walls) {
    std::uint32_t wall_contacts = 0;
    for (const auto& w : reference.walls()) wall_contacts += w.contacts;
    CHECK((reference.walls().empty() || wall_contacts > 5));
  }

  SUBCASE("into a freshly constructed scene") {
    Sim resumed(args...);
    io::load_checkpoint(resumed, file);
    CHECK(resumed.step_count() == before);
    resumed.run(after);
    require_identical(reference, resumed);
  }
  SUBCASE("into a scene built the same way (state replaced)") {
    Sim resumed(args...);
    build(resumed);
    resumed.run(3);
    io::load_checkpoint(resumed, file);
    resumed.run(after);
    require_identical(reference, resumed);
  }
  SUBCASE("into the same object after it ran on (rewind)") {
    io::load_checkpoint(reference, file);
    Sim straight(args...);
    build(straight);
    straight.run(before + after);
    reference.run(after);
    require_identical(straight, reference);
  }
}

}  // namespace

TEST_CASE("2D resume with walls, friction and rolling is bit-identical") {
  check_resume<scene2>(build2, 1500, 1500, "resume2d", params2(), damping::local{0.3});
}

TEST_CASE("3D resume with walls, friction and rolling is bit-identical") {
  check_resume<scene3>(build3, 1500, 1500, "resume3d", params3(), damping::local{0.1});
}

TEST_CASE("bonded resume, with bonds breaking after the checkpoint, is bit-identical") {
  scene_bonded probe(bonded_params());
  build_bonded(probe);
  const std::size_t bonds0 = probe.bond_count();
  REQUIRE(bonds0 > 100);
  // Preconditions of the test: bonds break before the checkpoint (the event log is part of
  // the state) and after it (breakage of restored bonds).
  // The step counts follow from the run itself (the time step is an estimate): checkpoint
  // at the first breakage, while the crack is still running, and resume past its end.
  while (probe.events().size() == 0 && probe.step_count() < 50000) probe.run(1);
  const std::size_t events_at_checkpoint = probe.events().size();
  REQUIRE(events_at_checkpoint > 0);
  const std::uint64_t before = probe.step_count();
  probe.run(before);
  REQUIRE(probe.events().size() > events_at_checkpoint);
  const std::uint64_t after = probe.step_count() - before;
  MESSAGE("checkpoint after " << before << " steps (" << events_at_checkpoint
                              << " events), resume for " << after << " steps ("
                              << probe.events().size() << " events)");
  check_resume<scene_bonded>(build_bonded, before, after, "resume_bonded", bonded_params());
}

TEST_CASE("the bit-identity check is sensitive: a one-ulp perturbation changes the end state") {
  // Without this, identical end states could mean a run that does not depend on its state.
  const fs::path file = out_dir() / "sensitivity.ckpt";
  scene2 a(params2(), damping::local{0.3});
  build2(a);
  a.run(1500);
  io::save_checkpoint(a, file);
  scene2 b(params2(), damping::local{0.3});
  io::load_checkpoint(b, file);
  auto& x = b.particles().positions()[17][0];
  x = std::nextafter(x, 1.0);
  a.run(1500);
  b.run(1500);
  CHECK_FALSE(same_bytes(a.particles().positions(), b.particles().positions()));
}

TEST_CASE("loading refuses a file of another scene type, naming the difference") {
  const fs::path file = out_dir() / "types.ckpt";
  scene2 src(params2(), damping::local{0.3});
  build2(src);
  src.run(10);
  io::save_checkpoint(src, file);

  auto message_of = [&](auto& sim) -> std::string {
    try {
      io::load_checkpoint(sim, file);
    } catch (const io_error& e) {
      return e.what();
    }
    return "";
  };
  scene3 s3(params2(), damping::local{0.3});
  CHECK(message_of(s3).find("dimension is 2 in the file and 3 in this scene") != std::string::npos);
  simulation<dim2f, detect::cell_grid, contact::linear_rolling, integrate::velocity_verlet,
             damping::local>
      sf;
  CHECK(message_of(sf).find("double scalars, this scene uses float") != std::string::npos);
  simulation<dim2, detect::cell_grid, contact::linear> s_lin;
  CHECK(message_of(s_lin).find("sizeof(contact_state)") != std::string::npos);
  simulation<dim2, detect::cell_grid, contact::linear_rolling, integrate::velocity_verlet,
             damping::local, boundary::no_walls>
      s_nowall;
  CHECK(message_of(s_nowall).find("the file has walls") != std::string::npos);
  scene_bonded s_bond(bonded_params());
  CHECK(message_of(s_bond).find("this scene's contact law has bonds") != std::string::npos);
  CHECK(s3.particles().size() == 0);  // nothing was loaded
}

TEST_CASE("truncated, corrupted and foreign files throw io_error and leave the scene unchanged") {
  const fs::path good = out_dir() / "good.ckpt";
  scene2 src(params2(), damping::local{0.3});
  build2(src);
  src.run(200);
  io::save_checkpoint(src, good);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  REQUIRE(bytes.size() > 1000);
  auto write = [&](const std::string& name, const std::string& content) {
    const fs::path p = out_dir() / name;
    std::ofstream(p, std::ios::binary | std::ios::trunc)
        .write(content.data(), static_cast<std::streamsize>(content.size()));
    return p;
  };
  scene2 target(params2(), damping::local{0.3});
  build2(target);
  target.run(5);
  const auto x_before = target.particles().positions();
  const auto step_before = target.step_count();
  auto refused = [&](const fs::path& p, const std::string& needle) {
    bool thrown = false;
    try {
      io::load_checkpoint(target, p);
    } catch (const io_error& e) {
      thrown = true;
      INFO(std::string(e.what()));
      CHECK(std::string(e.what()).find(needle) != std::string::npos);
    }
    CHECK(thrown);
    CHECK(same_bytes(target.particles().positions(), x_before));
    CHECK(target.step_count() == step_before);
  };

  for (std::size_t cut : {std::size_t{0}, std::size_t{5}, std::size_t{40}, std::size_t{100},
                          bytes.size() / 2, bytes.size() - 17, bytes.size() - 1}) {
    CAPTURE(cut);
    refused(write("cut.ckpt", bytes.substr(0, cut)), "truncated");
  }
  refused(write("cut_mid.ckpt", bytes.substr(0, bytes.size() / 2)), "truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x10);
  refused(write("flipped.ckpt", flipped), "corrupted");
  std::string magic = bytes;
  magic[0] = 'X';
  refused(write("magic.ckpt", magic), "not a lithodem checkpoint");
  std::string version = bytes;
  version[8] = static_cast<char>(version[8] + 1);
  refused(write("version.ckpt", version), "format version 2");
  refused(write("extra.ckpt", bytes + "x"), "unexpected bytes after its trailer");
  refused(out_dir() / "does_not_exist.ckpt", "cannot open");
  // A well-formed file (valid hash) whose entries are not this scene's: renamed entry.
  std::string renamed = bytes;
  const std::size_t at = renamed.find("velocity");
  REQUIRE(at != std::string::npos);
  renamed[at] = 'W';
  io::detail::checkpoint_hash h;
  h.update(renamed.data(), renamed.size() - 16);  // the trailer is 8 + 8 bytes
  const std::uint64_t hv = h.value();
  std::memcpy(renamed.data() + renamed.size() - 8, &hv, 8);
  refused(write("renamed.ckpt", renamed),
          "entry 1 is 'Welocity' in the file, 'velocity' in this scene");
  CHECK_THROWS_AS(io::read_checkpoint_info(out_dir() / "does_not_exist.ckpt"), io_error);

  // The good file still loads into the same object afterwards.
  io::load_checkpoint(target, good);
  CHECK(target.step_count() == 200);
}

TEST_CASE("saving replaces an existing checkpoint atomically and leaves no temporary file") {
  const fs::path file = out_dir() / "atomic.ckpt";
  scene2 sim(params2(), damping::local{0.3});
  build2(sim);
  sim.run(20);
  io::save_checkpoint(sim, file);
  sim.run(20);
  io::save_checkpoint(sim, file);
  CHECK(io::read_checkpoint_info(file).step == 40);
  CHECK_FALSE(fs::exists(fs::path(file.string() + ".tmp")));
  CHECK_THROWS_AS(io::save_checkpoint(sim, out_dir() / "no_such_folder" / "x.ckpt"), io_error);
}
