// Determinism of the parallel force loop on a few-thousand-particle scene: polydisperse 2D
// discs compressed in a closed box, under gravity, with random initial velocities and spins,
// friction, dashpots, local damping and many detection rebuilds. Repeated runs are
// bit-identical in positions, orientations, velocities, forces, angular velocities, contact
// states and wall sums, and so are runs on one, two and three threads and runs with any
// split of the work: a particle whose pairs all lie in one thread's share gets them straight
// in pair order, a shared particle gets its pairs' records gathered in pair order, and the
// walls' sums are added in store order, so every number is summed in the one-thread order.
// With ids that follow space the shared particles are a thin band at each boundary; with ids
// scattered over space nearly all of them (slower, the same bits). Bonds too, while they
// break.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace lithodem;

namespace {

using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                         damping::local>;
using vec = dim2::vec;

constexpr int per_row = 60;  // 60 x 60 = 3600 particles

// shuffled: the same discs added in a random order, so that ids (and slots) are scattered
// over space instead of following the rows.
scene make_scene(bool shuffled = false) {
  contact::linear_params p;
  p.kn = 1e7;
  p.ks = 5e6;
  p.friction = 0.5;
  p.normal_damping = 0.2;
  scene s(p, damping::local{0.2});
  std::mt19937 gen(2024);
  std::uniform_real_distribution<double> rr(0.95e-3, 1.0e-3), u(-1.0, 1.0);
  // Overlaps of up to 8 % of r at the start: the box stays under pressure and every
  // particle keeps contacts throughout.
  const double pitch = 1.92e-3, side = per_row * pitch;
  struct disc {
    vec x;
    double r;
    vec v;
    double w;
  };
  std::vector<disc> discs;
  for (int iy = 0; iy < per_row; ++iy)
    for (int ix = 0; ix < per_row; ++ix) {
      const double r = rr(gen);
      const double vy = u(gen);  // vy before vx: one draw per statement, the same on any compiler
      const double vx = u(gen);
      const vec v(0.3 * vx, 0.3 * vy);
      discs.push_back({vec((ix + 0.5) * pitch, (iy + 0.5) * pitch), r, v, 100.0 * u(gen)});
    }
  if (shuffled) std::shuffle(discs.begin(), discs.end(), std::mt19937(7));
  for (const disc& d : discs) s.add_particle(d.x, d.r, 2650, d.v, d.w);
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(1, 0)));
  s.add_wall(boundary::wall<dim2>::plane(vec(side, 0), vec(-1, 0)));
  s.add_wall(boundary::wall<dim2>::plane(vec(0, side), vec(0, -1)));
  s.set_gravity(vec(0, -50.0));
  s.set_skin(1e-4);  // 0.1 r: a rebuild about every 20 steps, many store merges
  s.set_time_step_from_critical(0.5);
  return s;
}

struct snapshot {
  std::vector<vec> x, v, f;
  std::vector<double> q, w;
  std::vector<pair_key> keys, wall_keys;
  std::vector<double> shear, wall_shear;
  std::vector<vec> wall_force;
  std::vector<std::size_t> wall_contacts;
  std::uint64_t rebuilds = 0;
  std::size_t touching = 0;
};

// shares: fixed thread shares (empty: the engine's, which follow the threads' speeds).
snapshot run(int threads, std::uint64_t steps, bool shuffled = false, std::size_t* shared = nullptr,
             std::vector<double> shares = {}) {
  scene s = make_scene(shuffled);
  s.set_threads(threads);
  s.set_thread_shares(shares);
  s.run(steps);
  snapshot out;
  out.x = s.particles().positions();
  out.v = s.particles().velocities();
  out.f = s.particles().forces();
  out.q = s.particles().rotations();
  out.w = s.particles().omegas();
  out.keys = s.contacts().keys();
  out.wall_keys = s.wall_contacts().keys();
  for (const auto& st : s.contacts().states()) out.shear.push_back(st.shear);
  for (const auto& st : s.wall_contacts().states()) out.wall_shear.push_back(st.shear);
  for (const auto& wl : s.walls()) {
    out.wall_force.push_back(wl.force);
    out.wall_contacts.push_back(wl.contacts);
  }
  out.rebuilds = s.rebuild_count();
  out.touching = s.touching_contacts();
  if (shared) *shared = s.shared_particles();
  return out;
}

void check_identical(const snapshot& a, const snapshot& b) {
  // operator== on the vectors compares every component bitwise-equal as a value.
  CHECK(a.x == b.x);
  CHECK(a.v == b.v);
  CHECK(a.f == b.f);
  CHECK(a.q == b.q);
  CHECK(a.w == b.w);
  CHECK(a.keys == b.keys);
  CHECK(a.shear == b.shear);
  CHECK(a.wall_keys == b.wall_keys);
  CHECK(a.wall_shear == b.wall_shear);
  CHECK(a.wall_force == b.wall_force);
  CHECK(a.wall_contacts == b.wall_contacts);
  CHECK(a.rebuilds == b.rebuilds);
  CHECK(a.touching == b.touching);
}

constexpr std::uint64_t steps = 300;

}  // namespace

TEST_CASE("repeated single-thread runs are bit-identical") {
  const auto a = run(1, steps);
  const auto b = run(1, steps);
  // The scene exercised what can go wrong: many contacts with tangential history, rebuilds.
  CHECK(a.touching > 2000);
  CHECK(a.rebuilds > 5);
  check_identical(a, b);
}

#if LITHODEM_HAS_OPENMP
TEST_CASE("one, two and three threads and any split of the work give the same bits") {
  const auto one = run(1, steps);
  const auto two = run(2, steps);
  CHECK(one.touching > 2000);
  CHECK(one.rebuilds > 5);
  check_identical(one, two);
  check_identical(one, run(2, steps));
  check_identical(one, run(3, steps));
  // Fixed uneven splits: the boundaries (and the shared particles) move, the sums do not.
  check_identical(one, run(2, steps, false, nullptr, {1.0, 3.0}));
  check_identical(one, run(2, steps, false, nullptr, {5.0, 1.0}));
  check_identical(one, run(3, steps, false, nullptr, {1.0, 2.0, 4.0}));
  // The walls took part: every wall has contacts.
  REQUIRE(one.wall_force.size() == 4);
  std::size_t on_walls = 0;
  for (std::size_t k = 0; k < 4; ++k) on_walls += one.wall_contacts[k];
  CHECK(on_walls > 100);
}

TEST_CASE("two threads: a thin shared band when ids follow space, most particles when they do "
          "not") {
  std::size_t band_rows = 0, band_shuffled = 0;
  const auto rows = run(2, 1, false, &band_rows, {1.0, 1.0});
  const auto shuffled = run(2, 1, true, &band_shuffled, {1.0, 1.0});
  const std::size_t n = rows.x.size();
  MESSAGE("particles gathered from the pair records: "
          << band_rows << " (ids along rows), " << band_shuffled << " (shuffled ids) of " << n);
  // Rows of 60: the particles of the rows on either side of the boundary.
  CHECK(band_rows > 0);
  CHECK(band_rows < n / 10);
  CHECK(band_shuffled > n / 2);
  // Either way one thread's bits, also over many steps with scattered ids.
  check_identical(run(1, 1, false), rows);
  check_identical(run(1, 1, true), shuffled);
  check_identical(run(1, steps, true), run(2, steps, true));
}

TEST_CASE("thread shares: reported, validated") {
  scene s = make_scene();
  CHECK(s.thread_shares().empty());
  s.set_threads(2);
  s.set_thread_shares({1.0, 3.0});
  s.run(2);
  const auto sh = s.thread_shares();
  REQUIRE(sh.size() == 2);
  CHECK(sh[0] == doctest::Approx(0.25).epsilon(1e-12));
  CHECK(sh[1] == doctest::Approx(0.75).epsilon(1e-12));
  CHECK_THROWS_WITH_AS(s.set_thread_shares({1.0, 0.0}), doctest::Contains("thread_shares[1]"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(s.set_thread_shares({std::nan(""), 1.0}),
                       doctest::Contains("finite and > 0"), invalid_parameter);
  // Back to measured shares: still a split of the whole.
  s.set_thread_shares({});
  s.run(50);
  double sum = 0;
  for (double x : s.thread_shares()) sum += x;
  CHECK(sum == doctest::Approx(1.0).epsilon(1e-12));
}
#endif

#if LITHODEM_HAS_OPENMP
namespace {

using bonded_scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                                integrate::velocity_verlet, damping::local, boundary::no_walls>;

struct bonded_snapshot {
  std::vector<vec> x, f;
  std::size_t bonds = 0, events = 0;
};

// A bonded hexagonal block of 80 x 40 touching discs with random velocities: bonds break
// during the run, so the bond store (and with it the thread split) changes.
bonded_snapshot run_bonded(int threads, int steps) {
  contact::jiang_bond_params p;
  p.kn = 1.0e8;
  p.ks = 4.0e7;
  p.tensile_strength = 1.0e3;
  p.compressive_strength = 1.0e4;
  bonded_scene s(p, damping::local{0.0});
  constexpr double r = 1e-3;
  constexpr int nx = 80, ny = 40;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      s.add_particle(vec((2 * i + (j % 2)) * r, j * std::sqrt(3.0) * r), r, 2700.0);
  REQUIRE(s.install_bonds(0.0) > std::size_t(2 * nx * ny));
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& v : s.particles().velocities()) {
    const double vy = u(gen);  // vy before vx: one draw per statement, the same on any compiler
    const double vx = u(gen);
    v = vec(1.5 * vx, 1.5 * vy);
  }
  s.set_threads(threads);
  s.set_time_step_from_critical(0.5);
  s.run(static_cast<std::uint64_t>(steps));
  return {s.particles().positions(), s.particles().forces(), s.bond_count(),
          s.events().events().size()};
}

}  // namespace

TEST_CASE("two threads on a bonded block whose bonds break: one thread's bits") {
  const auto one = run_bonded(1, 300), two = run_bonded(2, 300);
  MESSAGE("bonded block, 300 steps: " << one.events << " bonds broke, " << one.bonds << " left");
  CHECK(one.events > 100);
  CHECK(one.bonds > 0);
  CHECK(one.x == two.x);
  CHECK(one.f == two.f);
  CHECK(one.events == two.events);
  CHECK(one.bonds == two.bonds);
  const auto three = run_bonded(3, 300);
  CHECK(one.x == three.x);
  CHECK(one.f == three.f);
}
#endif
