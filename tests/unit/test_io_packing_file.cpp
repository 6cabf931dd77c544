// Packing files: parse with comments and optional velocities, exact write/read round trip,
// line-numbered errors, and adding a packing to a scene with both mass conventions.
#include <doctest/doctest.h>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/io/packing_file.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

namespace {

fs::path out_dir() {
  const fs::path d = fs::path(LITHODEM_TEST_OUTPUT_DIR) / "io_packing";
  fs::create_directories(d);
  return d;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

using scene = simulation<dim2, detect::brute_force, contact::linear>;

std::string error_of(std::string_view text) {
  try {
    io::parse_packing(text, "p.txt");
  } catch (const io_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("parse: comments, blank lines, 4 or 7 fields, CRLF") {
  const auto recs = io::parse_packing("# benchmark packing\n"
                                      "\n"
                                      "   # indented comment\n"
                                      "0 0.001 0.002 0.0005\r\n"
                                      "7\t-1e-3  2.5e-3 1e-3 0.1 -0.2 30\n"
                                      "3 0 0 2e-3");
  REQUIRE(recs.size() == 3);
  CHECK(recs[0].id == 0);
  CHECK(recs[0].x == 0.001);
  CHECK(recs[0].y == 0.002);
  CHECK(recs[0].radius == 0.0005);
  CHECK_FALSE(recs[0].has_velocity);
  CHECK(recs[0].vx == 0);
  CHECK(recs[1].id == 7);
  CHECK(recs[1].has_velocity);
  CHECK(recs[1].vx == 0.1);
  CHECK(recs[1].vy == -0.2);
  CHECK(recs[1].omega == 30);
  CHECK(recs[2].id == 3);
  CHECK(recs[2].radius == 2e-3);
}

TEST_CASE("malformed lines are reported with their line number and what is wrong") {
  CHECK(error_of("# c\n1 0 0\n") ==
        "lithodem: p.txt:2: expected 4 fields (id x y r) or 7 (id x y r vx vy omega), found 3");
  CHECK(error_of("1 0 0 1e-3 0 0\n").find("p.txt:1: expected 4 fields") != std::string::npos);
  CHECK(error_of("1 0 0 1e-3 0 0 0 0 0 0\n").find("found 10") != std::string::npos);
  CHECK(error_of("\n\n-1 0 0 1e-3\n") ==
        "lithodem: p.txt:3: field 1 (id) '-1' is not a non-negative integer");
  CHECK(error_of("1.5 0 0 1e-3\n").find("field 1 (id) '1.5'") != std::string::npos);
  CHECK(error_of("1 0 abc 1e-3\n") == "lithodem: p.txt:1: field 3 (y) 'abc' is not a number");
  CHECK(error_of("1 0 0 1e-3 0 nan 0\n") ==
        "lithodem: p.txt:1: field 6 (vy) is nan, it must be finite");
  CHECK(error_of("1 0 0 0\n") == "lithodem: p.txt:1: field 4 (r) is 0: the radius must be > 0 (m)");
  CHECK(error_of("1 0 0 -2e-3\n").find("the radius must be > 0") != std::string::npos);
  CHECK(error_of("4 0 0 1e-3\n5 1 1 1e-3\n4 2 2 1e-3\n") ==
        "lithodem: p.txt:3: id 4 was already used on line 1");
  CHECK(error_of("1 0 0 1e-3 # trailing\n").find("expected 4 fields") != std::string::npos);
  CHECK_THROWS_WITH_AS(io::read_packing(out_dir() / "missing.txt"),
                       doctest::Contains("cannot open packing file"), io_error);
}

TEST_CASE("write and read back is bit-identical, with and without velocities") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<io::packing_record> recs;
  for (std::uint64_t k = 0; k < 300; ++k) {
    io::packing_record r;
    r.id = 1000 + 3 * k;
    r.x = u(rng) * 0.1;
    r.y = u(rng) * 1e-7;
    r.radius = 1e-3 * (1.5 + u(rng));
    r.has_velocity = true;
    r.vx = u(rng);
    r.vy = u(rng) * 1e-12;
    r.omega = u(rng) * 1e3;
    recs.push_back(r);
  }
  const fs::path f = out_dir() / "round_trip.txt";
  io::write_packing(f, recs, {.velocities = true, .comment = "seed 5\nsecond line"});
  const auto back = io::read_packing(f);
  REQUIRE(back.size() == recs.size());
  for (std::size_t k = 0; k < recs.size(); ++k) {
    CHECK(back[k].id == recs[k].id);
    CHECK(same_bits(back[k].x, recs[k].x));
    CHECK(same_bits(back[k].y, recs[k].y));
    CHECK(same_bits(back[k].radius, recs[k].radius));
    CHECK(back[k].has_velocity);
    CHECK(same_bits(back[k].vx, recs[k].vx));
    CHECK(same_bits(back[k].vy, recs[k].vy));
    CHECK(same_bits(back[k].omega, recs[k].omega));
  }
  io::write_packing(f, recs, {.velocities = false, .comment = ""});
  const auto bare = io::read_packing(f);
  REQUIRE(bare.size() == recs.size());
  CHECK_FALSE(bare[0].has_velocity);
  CHECK(same_bits(bare[7].radius, recs[7].radius));
}

TEST_CASE("add_packing: disc masses per unit thickness, or the LAMMPS sphere convention") {
  const auto recs = io::parse_packing("10 0 0 1e-3\n20 0.01 0 2e-3 0.5 -0.25 12\n");
  const double rho = 2700;
  scene disc;
  const auto ids = io::add_packing(disc, recs, rho);
  REQUIRE(ids.size() == 2);
  const auto& p = disc.particles();
  const double m1 = rho * std::numbers::pi * 4e-6;  // rho pi r^2 (1 m)
  CHECK(p.masses()[p.slot_of(ids[1])] == doctest::Approx(m1).epsilon(1e-14));
  CHECK(p.inertias()[p.slot_of(ids[1])] == doctest::Approx(0.5 * m1 * 4e-6).epsilon(1e-14));
  CHECK(p.velocities()[p.slot_of(ids[1])][0] == 0.5);
  CHECK(p.velocities()[p.slot_of(ids[1])][1] == -0.25);
  CHECK(p.omegas()[p.slot_of(ids[1])] == 12);
  CHECK(p.velocities()[p.slot_of(ids[0])].norm() == 0);
  CHECK(p.positions()[p.slot_of(ids[1])][0] == 0.01);

  scene lammps;
  const auto lids = io::add_packing(lammps, recs, rho, io::packing_mass::lammps_sphere);
  const auto& q = lammps.particles();
  const double ms = 4.0 / 3.0 * std::numbers::pi * 8e-9 * rho;  // 4/3 pi r^3 rho
  CHECK(q.masses()[q.slot_of(lids[1])] == doctest::Approx(ms).epsilon(1e-14));
  CHECK(q.inertias()[q.slot_of(lids[1])] == doctest::Approx(0.4 * ms * 4e-6).epsilon(1e-14));
  CHECK(q.radii()[q.slot_of(lids[0])] == 1e-3);

  CHECK_THROWS_WITH_AS(io::add_packing(disc, recs, 0.0), doctest::Contains("add_packing.density"),
                       invalid_parameter);
  CHECK(disc.particles().size() == 2);  // nothing was added by the failed call
}

TEST_CASE("a scene written as a packing file and read into a new scene has the same particles") {
  scene a;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 50; ++k) {
    // Drawn omega, velocity, radius, position (a braced list left to right): one order on any
    // compiler.
    const double w = u(rng) * 10;
    const dim2::vec v{u(rng) - 0.5, u(rng) - 0.5};
    const double r = 1e-3 * (0.5 + u(rng));
    const dim2::vec x{u(rng), u(rng)};
    a.add_particle(x, r, 2500.0, v, w);
  }
  const fs::path f = out_dir() / "scene.txt";
  io::write_packing(a, f);
  scene b;
  io::add_packing(b, io::read_packing(f), 2500.0);
  const auto& pa = a.particles();
  const auto& pb = b.particles();
  REQUIRE(pb.size() == pa.size());
  CHECK(std::memcmp(pa.positions().data(), pb.positions().data(), pa.size() * sizeof(dim2::vec)) ==
        0);
  CHECK(std::memcmp(pa.velocities().data(), pb.velocities().data(),
                    pa.size() * sizeof(dim2::vec)) == 0);
  CHECK(pa.radii() == pb.radii());
  CHECK(pa.omegas() == pb.omegas());
  CHECK(pa.masses() == pb.masses());
}
