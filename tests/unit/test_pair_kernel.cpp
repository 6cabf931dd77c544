// The two-pair SSE2 kernels against the scalar loops they replace: the 2D linear law
// (contact/linear_simd.hpp) on a dense, sliding, polydisperse scene, and the Jiang bond
// (contact/jiang_bond_simd.hpp) on a bonded block whose bonds break, for each envelope shape,
// interaction and envelope input. Kernel and scalar loop give the same trajectory, bit for
// bit where the compiler forms no fused multiply-add (the generic x86-64 build of the suite),
// and to rounding otherwise; the pairs the kernels hand back (zero distance, overlap above
// the guard, a breaking bond, the odd last pair) behave as on the scalar path.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace lithodem;

namespace {

using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                         damping::local>;
using vec = dim2::vec;

#if defined(__FMA__)
constexpr bool exact = false;  // contraction may differ between the two paths
#else
constexpr bool exact = true;
#endif

constexpr double kn = 1e7, mu = 0.4;

// 50 x 50 discs, radii 0.92-1 mm in every other row (polydisperse: odd and even runs of
// pairs per particle), overlapping by 2-10 % of r, random velocities and spins, in a closed box
// under gravity: many contacts slide, rebuilds merge the store.
scene make_scene(bool shuffled, int threads, bool vectorised) {
  contact::linear_params p;
  p.kn = kn;
  p.ks = 0.5 * kn;
  p.friction = mu;
  scene s(p, damping::local{0.1});
  std::mt19937 gen(99);
  std::uniform_real_distribution<double> rr(0.9e-3, 1.0e-3), u(-1.0, 1.0);
  const int per_row = 50;
  const double pitch = 1.95e-3, side = per_row * pitch;
  struct disc {
    vec x;
    double r;
    vec v;
    double w;
  };
  std::vector<disc> discs;
  for (int iy = 0; iy < per_row; ++iy)
    for (int ix = 0; ix < per_row; ++ix) {
      const double r = iy % 2 == 0 ? 1.0e-3 : rr(gen);
      const double vy = u(gen);  // vy before vx: one draw per statement, the same on any compiler
      const double vx = u(gen);
      discs.push_back({vec((ix + 0.5) * pitch, (iy + 0.5) * pitch), r, vec(0.3 * vx, 0.3 * vy),
                       400.0 * u(gen)});
    }
  if (shuffled) std::shuffle(discs.begin(), discs.end(), std::mt19937(3));
  for (const disc& d : discs) s.add_particle(d.x, d.r, 2650, d.v, d.w);
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
  s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(1, 0)));
  s.add_wall(boundary::wall<dim2>::plane(vec(side, 0), vec(-1, 0)));
  s.add_wall(boundary::wall<dim2>::plane(vec(0, side), vec(0, -1)));
  s.set_gravity(vec(0, -50.0));
  s.set_skin(1e-4);
  s.set_time_step_from_critical(0.4);
  s.set_threads(threads);
  s.set_vectorised(vectorised);
  return s;
}

struct snapshot {
  std::vector<vec> x, v, f;
  std::vector<double> q, w, t, shear;
  std::size_t touching = 0, sliding = 0;
};

snapshot take(const scene& s) {
  snapshot o;
  o.x = s.particles().positions();
  o.v = s.particles().velocities();
  o.f = s.particles().forces();
  o.q = s.particles().rotations();
  o.w = s.particles().omegas();
  o.t = s.particles().torques();
  for (const auto& st : s.contacts().states()) o.shear.push_back(st.shear);
  o.touching = s.touching_contacts();
  // Contacts on the Coulomb limit at the last evaluation: |F_s| = mu k_n overlap (the forces
  // were evaluated at the final positions).
  const auto& keys = s.contacts().keys();
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const double sh = std::abs(s.contacts().states()[c].shear);
    if (sh == 0) continue;
    const auto g = s.geometry(s.contacts().slots_i()[c], s.contacts().slots_j()[c]);
    if (g.overlap > 0 && std::abs(sh - mu * kn * g.overlap) <= 1e-12 * sh) ++o.sliding;
  }
  return o;
}

snapshot run(bool shuffled, int threads, bool vectorised, int steps) {
  scene s = make_scene(shuffled, threads, vectorised);
  s.run(static_cast<std::uint64_t>(steps));
  return take(s);
}

template <class T>
double max_difference(const std::vector<T>& a, const std::vector<T>& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if constexpr (std::is_same_v<T, double>) {
      d = std::max(d, std::abs(a[k] - b[k]));
    } else {
      d = std::max(d, (a[k] - b[k]).norm());
    }
  }
  return d;
}

void check_same(const snapshot& a, const snapshot& b) {
  REQUIRE(a.x.size() == b.x.size());
  REQUIRE(a.shear.size() == b.shear.size());
  CHECK(a.touching == b.touching);
  if (exact) {
    CHECK(a.x == b.x);
    CHECK(a.v == b.v);
    CHECK(a.f == b.f);
    CHECK(a.q == b.q);
    CHECK(a.w == b.w);
    CHECK(a.t == b.t);
    CHECK(a.shear == b.shear);
  } else {
    CHECK(max_difference(a.x, b.x) < 1e-12);
  }
}

}  // namespace

TEST_CASE("the two-pair kernel applies to the 2D linear scene") {
#if defined(__SSE2__) || defined(_M_X64)
  static_assert(scene::has_pair_kernel,
                "x86-64: the linear 2D double scene must use the SSE2 kernel");
#endif
  // Not for a law it does not implement, nor for float or 3D.
  static_assert(!simulation<dim2, detect::cell_grid, contact::linear_rolling>::has_pair_kernel);
  static_assert(!simulation<dim2f, detect::cell_grid, contact::linear>::has_pair_kernel);
  static_assert(!simulation<dim3, detect::cell_grid, contact::linear>::has_pair_kernel);
  scene s;
  CHECK(s.vectorised());
}

TEST_CASE("kernel and scalar loop give the same trajectory (one thread)") {
  for (bool shuffled : {false, true}) {
    CAPTURE(shuffled);
    const auto a = run(shuffled, 1, true, 400);
    const auto b = run(shuffled, 1, false, 400);
    // The scene exercises the kernel's branches: touching and open pairs, sliding contacts.
    MESSAGE("touching " << a.touching << " of " << a.shear.size() << " candidate pairs, "
                        << a.sliding << " on the Coulomb limit");
    CHECK(a.touching > a.x.size() / 2);
    CHECK(a.touching < a.shear.size());
    CHECK(a.sliding > 20);
    check_same(a, b);
  }
}

#if LITHODEM_HAS_OPENMP
TEST_CASE("kernel and scalar loop give the same trajectory (two threads, buffered and direct "
          "pairs)") {
  for (bool shuffled : {false, true}) {
    CAPTURE(shuffled);
    check_same(run(shuffled, 2, true, 300), run(shuffled, 2, false, 300));
  }
}
#endif

TEST_CASE("pairs the kernel hands back: zero distance, a small odd range, the overlap guard") {
  auto tiny = [](bool vectorised, double gap) {
    contact::linear_params p;
    p.kn = kn;
    p.ks = 0.5 * kn;
    p.friction = mu;
    scene s(p, damping::local{0.0});
    // Four discs, three candidate pairs (an odd range) and two discs at the same
    // centre (distance 0: the normal falls back to +x, as on the scalar path).
    s.add_particle(vec(0, 0), 1e-3, 2650, vec(0.1, 0), 5.0);
    s.add_particle(vec(2e-3 - gap, 0), 1e-3, 2650, vec(-0.1, 0.02), -3.0);
    s.add_particle(vec(4e-3 - 2 * gap, 1e-5), 1e-3, 2650, vec(0, 0), 0.0);
    s.add_particle(vec(4e-3 - 2 * gap, 2e-3 - gap), 1e-3, 2650, vec(0, -0.05), 1.0);
    s.set_domain(box<dim2>{vec(-0.01, -0.01), vec(0.02, 0.01)});
    s.set_vectorised(vectorised);
    s.set_time_step(1e-6);
    return s;
  };
  SUBCASE("small odd range") {
    scene a = tiny(true, 2e-5), b = tiny(false, 2e-5);
    a.run(20);
    b.run(20);
    check_same(take(a), take(b));
    CHECK(a.touching_contacts() >= 1);
  }
  SUBCASE("overlap above the guard: the same error on both paths") {
    std::string wa, wb;
    scene a = tiny(true, 9e-4), b = tiny(false, 9e-4);  // overlap 0.9 r
    a.set_guard(0.5, 0.5);
    b.set_guard(0.5, 0.5);
    try {
      a.run(1);
    } catch (const instability_error& e) {
      wa = e.what();
    }
    try {
      b.run(1);
    } catch (const instability_error& e) {
      wb = e.what();
    }
    CHECK(!wa.empty());
    CHECK(wa == wb);
  }
  SUBCASE("zero distance") {
    auto pair_at_one_point = [](bool vectorised) {
      contact::linear_params p;
      p.kn = kn;
      p.ks = 0.5 * kn;
      scene s(p, damping::local{0.0});
      s.add_particle(vec(0, 0), 1e-3, 2650);
      s.add_particle(vec(0, 0), 1e-3, 2650);
      s.add_particle(vec(5e-3, 0), 1e-3, 2650);
      s.add_particle(vec(6.9e-3, 0), 1e-3, 2650);
      s.set_domain(box<dim2>{vec(-0.01, -0.01), vec(0.02, 0.01)});
      s.set_guard(0.5, 10.0);  // let the full overlap through
      s.set_vectorised(vectorised);
      s.set_time_step(1e-7);
      s.run(1);
      return take(s);
    };
    const auto a = pair_at_one_point(true), b = pair_at_one_point(false);
    check_same(a, b);
    // The coincident pair pushes along the fallback normal +x: j (the higher id) to +x.
    CHECK(a.f[1].x() > 0);
    CHECK(a.f[0].x() < 0);
  }
}

namespace {

// A bonded hexagonal block of 40 x 20 discs, centres 0.5 % closer than touching (the contact
// parts start pressed), with random velocities and spins: contacts open and close, and bonds
// break in tension, shear and rolling during the run.
template <class Shape, class Interaction>
struct bonded_run {
  using law = contact::jiang_bond<Shape, Interaction>;
  using bonded_scene = simulation<dim2, detect::cell_grid, law, integrate::velocity_verlet,
                                  damping::local, boundary::no_walls>;
  std::vector<vec> x, v, f;
  std::vector<double> w, t, bond_values, contact_values;
  std::vector<std::uint64_t> event_keys;
  std::size_t bonds = 0, touching = 0;

  bonded_run(bool vectorised, contact::envelope_force input, int steps, int threads = 1) {
    static_assert(bonded_scene::has_bond_kernel || !contact::simd::has_jiang_bonds_2d);
    contact::jiang_bond_params p;
    p.kn = 1.0e8;
    p.ks = 4.0e7;
    p.tensile_strength = 1.0e3;
    p.compressive_strength = 1.0e4;
    p.envelope_input = input;
    bonded_scene s(p, damping::local{0.05});
    constexpr double r = 1e-3, pitch = 2 * r * 0.995;
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 40; ++i)
        s.add_particle(vec((i + 0.5 * (j % 2)) * pitch, j * std::sqrt(3.0) * 0.5 * pitch), r,
                       2700.0);
    REQUIRE(s.install_bonds(0.0) > std::size_t(2 * 40 * 20));
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (auto& vv : s.particles().velocities()) {
      const double vy = u(gen);  // vy before vx: one draw per statement, the same on any compiler
      const double vx = u(gen);
      vv = vec(1.2 * vx, 1.2 * vy);
    }
    for (auto& ww : s.particles().omegas()) ww = 400.0 * u(gen);
    s.set_vectorised(vectorised);
    s.set_threads(threads);
    s.set_time_step_from_critical(0.5);
    s.run(static_cast<std::uint64_t>(steps));
    x = s.particles().positions();
    v = s.particles().velocities();
    f = s.particles().forces();
    w = s.particles().omegas();
    t = s.particles().torques();
    for (const auto& b : s.bonds().states()) {
      bond_values.push_back(b.reference_distance);
      bond_values.push_back(b.shear);
      bond_values.push_back(b.moment);
    }
    for (const auto& c : s.contacts().states()) {
      contact_values.push_back(c.shear);
      contact_values.push_back(c.rolling);
    }
    for (const auto& e : s.events().events())
      event_keys.push_back(e.step * 1000003u + e.id_i * 1009u + e.id_j * 7u +
                           static_cast<std::uint64_t>(e.mode));
    bonds = s.bond_count();
    touching = s.touching_contacts();
  }
};

template <class Shape, class Interaction>
void check_bonded(contact::envelope_force input, int threads = 1) {
  const bonded_run<Shape, Interaction> a(true, input, 300, threads), b(false, input, 300, threads);
  MESSAGE("bonded block: " << a.event_keys.size() << " bonds broke, " << a.bonds << " left, "
                           << a.touching << " touching");
  CHECK(a.event_keys.size() > 50);
  CHECK(a.bonds > 500);
  CHECK(a.event_keys == b.event_keys);
  CHECK(a.bonds == b.bonds);
  CHECK(a.touching == b.touching);
  REQUIRE(a.x.size() == b.x.size());
  if (exact) {
    CHECK(a.x == b.x);
    CHECK(a.v == b.v);
    CHECK(a.f == b.f);
    CHECK(a.w == b.w);
    CHECK(a.t == b.t);
    CHECK(a.bond_values == b.bond_values);
    CHECK(a.contact_values == b.contact_values);
  } else {
    CHECK(max_difference(a.x, b.x) < 1e-12);
  }
}

}  // namespace

TEST_CASE("bond kernel and scalar bond loop give the same trajectory, breaks and states") {
  SUBCASE("logarithmic envelope, elliptical interaction, bond action") {
    check_bonded<contact::envelope::logarithmic, contact::interaction::elliptical>(
        contact::envelope_force::bond);
  }
  SUBCASE("logarithmic envelope, elliptical interaction, total action") {
    check_bonded<contact::envelope::logarithmic, contact::interaction::elliptical>(
        contact::envelope_force::total);
  }
  SUBCASE("parabolic envelope, separate criteria") {
    check_bonded<contact::envelope::parabolic, contact::interaction::separate>(
        contact::envelope_force::bond);
  }
#if LITHODEM_HAS_OPENMP
  SUBCASE("two threads") {
    check_bonded<contact::envelope::logarithmic, contact::interaction::elliptical>(
        contact::envelope_force::bond, 2);
  }
#endif
}
