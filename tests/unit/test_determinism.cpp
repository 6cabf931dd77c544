// Determinism of the parallel force loop on a few-thousand-particle scene: polydisperse 2D
// discs compressed in a closed box, under gravity, with random initial velocities and spins,
// friction, dashpots, local damping and many detection rebuilds. Repeated runs with the same
// thread count are bit-identical in positions, orientations, velocities, forces, angular
// velocities and contact states. One and two threads sum the per-pair forces in a different
// order (each thread accumulates its static share of the contact list, then the shares are
// added in thread order), so they agree only to rounding, which chaos then amplifies: the
// difference is reported, and bounded after one step, where it is pure rounding.
// The thread split writes a thread's pairs straight into the forces where no lower thread
// touches the same particles and the rest through a per-thread buffer: with ids that follow
// space the buffers cover a thin band, with ids scattered over space nearly every slot; both
// give the same forces to rounding, for contacts and for bonds. Each thread takes the wall
// contacts of the particles it integrates; the walls' sums agree with one thread's to
// rounding.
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
      const vec v(0.3 * u(gen), 0.3 * u(gen));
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

snapshot run(int threads, std::uint64_t steps, bool shuffled = false, std::size_t* buffered = nullptr) {
  scene s = make_scene(shuffled);
  s.set_threads(threads);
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
  if (buffered) *buffered = s.buffered_force_slots();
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

double max_position_difference(const snapshot& a, const snapshot& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.x.size(); ++k) d = std::max(d, (a.x[k] - b.x[k]).norm());
  return d;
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
TEST_CASE("repeated two-thread runs are bit-identical, one vs two threads differ by rounding") {
  const auto a = run(2, steps);
  const auto b = run(2, steps);
  check_identical(a, b);
  // One vs two threads: the same physics summed in another order.
  const auto one = run(1, steps);
  const double d = max_position_difference(one, a);
  MESSAGE("1 vs 2 threads after " << steps << " steps: max position difference " << d
                                  << " m (radii 0.95 to 1 mm)");
  CHECK(d < 1e-6);  // far below the particle size: the same trajectory, to rounding and chaos
  // After one step the difference is rounding only: the resultant forces agree to a few
  // ulps of the largest force (only particles with contacts in both threads' shares differ).
  const auto one1 = run(1, 1), two1 = run(2, 1);
  double df = 0, fmax = 0;
  std::size_t differing = 0;
  for (std::size_t k = 0; k < one1.f.size(); ++k) {
    df = std::max(df, (one1.f[k] - two1.f[k]).norm());
    fmax = std::max(fmax, one1.f[k].norm());
    differing += one1.f[k] != two1.f[k];
  }
  MESSAGE("1 vs 2 threads after 1 step: " << differing << " of " << one1.f.size()
                                          << " resultant forces differ, by at most " << df / fmax
                                          << " of the largest");
  CHECK(df <= 1e-14 * fmax);
  // With a team each thread takes the wall contacts of its own particle block: the walls'
  // sums are the threads' shares added in thread order, the same contacts, the same force to
  // rounding.
  REQUIRE(one1.wall_force.size() == 4);
  CHECK(one1.wall_contacts == two1.wall_contacts);
  std::size_t on_walls = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    on_walls += one1.wall_contacts[k];
    CHECK((one1.wall_force[k] - two1.wall_force[k]).norm() <= 1e-14 * one1.wall_force[k].norm());
  }
  CHECK(on_walls > 100);
}
#endif

#if LITHODEM_HAS_OPENMP
namespace {

// Largest difference of the resultant forces of two snapshots, relative to the largest force.
double max_force_difference(const snapshot& a, const snapshot& b) {
  double df = 0, fmax = 0;
  for (std::size_t k = 0; k < a.f.size(); ++k) {
    df = std::max(df, (a.f[k] - b.f[k]).norm());
    fmax = std::max(fmax, a.f[k].norm());
  }
  return df / fmax;
}

}  // namespace

TEST_CASE("two threads: a thin buffer band when ids follow space, every slot when they do not") {
  std::size_t band_rows = 0, band_shuffled = 0;
  const auto rows = run(2, 1, false, &band_rows);
  const auto shuffled = run(2, 1, true, &band_shuffled);
  const std::size_t n = rows.x.size();
  MESSAGE("slots summed through the thread buffers: " << band_rows << " (ids along rows), " << band_shuffled
                                                      << " (shuffled ids) of " << n);
  // Rows of 60: the pairs of the second thread's first rows reach one row below its first id.
  CHECK(band_rows > 0);
  CHECK(band_rows < n / 10);
  CHECK(band_shuffled > n / 2);
  // Either way the same forces as one thread, to rounding.
  CHECK(max_force_difference(run(1, 1, false), rows) <= 1e-14);
  CHECK(max_force_difference(run(1, 1, true), shuffled) <= 1e-14);
  // And repeated runs with scattered ids are bit-identical.
  check_identical(run(2, steps, true), run(2, steps, true));
}

namespace {

using bonded_scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>, integrate::velocity_verlet,
                                damping::local, boundary::no_walls>;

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
    for (int i = 0; i < nx; ++i) s.add_particle(vec((2 * i + (j % 2)) * r, j * std::sqrt(3.0) * r), r, 2700.0);
  REQUIRE(s.install_bonds(0.0) > std::size_t(2 * nx * ny));
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& v : s.particles().velocities()) v = vec(1.5 * u(gen), 1.5 * u(gen));
  s.set_threads(threads);
  s.set_time_step_from_critical(0.5);
  s.run(static_cast<std::uint64_t>(steps));
  return {s.particles().positions(), s.particles().forces(), s.bond_count(), s.events().events().size()};
}

}  // namespace

TEST_CASE("two threads on a bonded block whose bonds break: repeatable, and one thread's forces to rounding") {
  const auto one = run_bonded(1, 1), two = run_bonded(2, 1);
  double df = 0, fmax = 0;
  for (std::size_t k = 0; k < one.f.size(); ++k) {
    df = std::max(df, (one.f[k] - two.f[k]).norm());
    fmax = std::max(fmax, one.f[k].norm());
  }
  CHECK(df <= 1e-14 * fmax);
  const auto a = run_bonded(2, 300), b = run_bonded(2, 300);
  MESSAGE("bonded block, 300 steps on two threads: " << a.events << " bonds broke, " << a.bonds << " left");
  CHECK(a.events > 100);
  CHECK(a.bonds > 0);
  CHECK(a.x == b.x);
  CHECK(a.f == b.f);
  CHECK(a.events == b.events);
}
#endif
