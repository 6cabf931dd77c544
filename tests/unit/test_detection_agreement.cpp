// Detection agreement: brute_force, cell_grid and rtree find exactly the same candidate pairs
// on random polydisperse packings (2D and 3D, size ratios 1 to 20, several skins), and a
// scene gives the same contacts and the same trajectory whichever detector it uses. Contact
// history (the tangential spring) survives re-detection: forced rebuilds, skin crossings,
// store reindexing and particle removal leave it exactly as in a run that never rebuilds.
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/detect/rtree.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

using namespace lithodem;

namespace {

using pair_set = std::vector<std::pair<slot_index, slot_index>>;

// Sorted (min, max) slot pairs; also fails the test if a detector reports a pair twice or a
// self pair (the detector contract: each pair once, a != b).
pair_set normalised(const std::vector<detect::slot_pair>& raw) {
  pair_set out;
  out.reserve(raw.size());
  std::size_t self_pairs = 0;
  for (const auto& p : raw) {
    self_pairs += p.a == p.b;
    out.emplace_back(std::min(p.a, p.b), std::max(p.a, p.b));
  }
  CHECK(self_pairs == 0);
  std::sort(out.begin(), out.end());
  CHECK(std::adjacent_find(out.begin(), out.end()) == out.end());
  return out;
}

// A random polydisperse packing of n particles, radii log-uniform in [r_min, ratio r_min],
// centres uniform in a cube sized for a solid fraction of about `fraction` (overlaps allowed:
// detection does not care, and dense clusters are the hard case for a grid).
template <class Space>
particle_store<Space> random_packing(std::size_t n, double ratio, double fraction,
                                     std::uint32_t seed) {
  using vec = typename Space::vec;
  using S = typename Space::scalar;
  std::mt19937 gen(seed);
  const double r_min = 1e-3;
  std::uniform_real_distribution<double> logr(0.0, std::log(ratio));
  std::vector<double> radii(n);
  double volume = 0;
  for (auto& r : radii) {
    r = r_min * std::exp(logr(gen));
    volume += Space::dim == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  const double side = std::pow(volume / fraction, 1.0 / Space::dim);
  std::uniform_real_distribution<double> u(0.0, side);
  particle_store<Space> p;
  for (std::size_t k = 0; k < n; ++k) {
    vec x;
    for (int d = 0; d < Space::dim; ++d) x[d] = static_cast<S>(u(gen));
    const S r = static_cast<S>(radii[k]);
    p.add(x, r, S(1), S(1), vec::Zero(), geom::zero_angvel<Space>());
  }
  return p;
}

// The tight bounding box of the centres: particles lie on its faces, the edge case of the
// grid's binning.
template <class Space>
box<Space> bounding_box(const particle_store<Space>& p) {
  box<Space> b;
  b.lo = b.hi = p.positions()[0];
  for (const auto& x : p.positions()) {
    b.lo = b.lo.cwiseMin(x);
    b.hi = b.hi.cwiseMax(x);
  }
  return b;
}

template <class Space>
void check_detectors_agree(std::size_t n, double ratio, double fraction, std::uint32_t seed,
                           std::size_t min_pairs) {
  const auto p = random_packing<Space>(n, ratio, fraction, seed);
  const auto domain = bounding_box(p);
  const double r_min = p.min_radius(), r_max = p.max_radius();
  for (const double skin : {0.0, 0.1 * r_min, 0.5 * r_min, 1.0 * r_max}) {
    CAPTURE(skin);
    using S = typename Space::scalar;
    std::vector<detect::slot_pair> bf_raw, cg_raw, rt_raw;
    detect::brute_force_detector<Space>{}.find_pairs(p, domain, static_cast<S>(skin), bf_raw);
    detect::cell_grid_detector<Space> cg;
    cg.find_pairs(p, domain, static_cast<S>(skin), cg_raw);
    detect::rtree_detector<Space> rt;
    rt.find_pairs(p, domain, static_cast<S>(skin), rt_raw);
    const auto bf = normalised(bf_raw), grid = normalised(cg_raw), tree = normalised(rt_raw);
    // Every case yields many pairs: an empty agreement would prove nothing.
    CHECK(bf.size() >= min_pairs);
    CHECK(grid == bf);
    CHECK(tree == bf);
    // A second call on the same (reused) detector objects gives the same answer: the
    // internal buffers carry nothing over.
    cg_raw.clear();
    rt_raw.clear();
    cg.find_pairs(p, domain, static_cast<S>(skin), cg_raw);
    rt.find_pairs(p, domain, static_cast<S>(skin), rt_raw);
    CHECK(normalised(cg_raw) == bf);
    CHECK(normalised(rt_raw) == bf);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("brute_force, cell_grid and rtree find identical pair sets", Space, dim2, dim3,
                   dim2f, dim3f) {
  SUBCASE("monodisperse") { check_detectors_agree<Space>(1500, 1.0, 0.6, 11, 1000); }
  SUBCASE("size ratio 4") { check_detectors_agree<Space>(1500, 4.0, 0.6, 12, 1000); }
  SUBCASE("extreme size ratio 20") { check_detectors_agree<Space>(1500, 20.0, 0.5, 13, 1000); }
  SUBCASE("sparse cloud, many empty cells") {
    check_detectors_agree<Space>(1500, 4.0, 0.05, 14, 100);
  }
}

TEST_CASE("cell_grid handles a flat domain and particles outside the domain") {
  // All centres on one line: the tight bounding box has zero extent along y.
  particle_store<dim2> p;
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> u(0.0, 0.2), rr(1e-3, 4e-3);
  for (int k = 0; k < 300; ++k) {
    const double r = rr(gen);  // the radius before x: one draw per statement, any compiler
    p.add({u(gen), 0.05}, r, 1, 1, {0, 0}, 0.0);
  }
  // Two touching particles absurdly far outside any domain (a user error the engine rejects
  // before detection; the detector itself must still not overflow its cell index).
  p.add({1e20, 0.05}, 1e-3, 1, 1, {0, 0}, 0.0);
  p.add({1e20, 0.0505}, 1e-3, 1, 1, {0, 0}, 0.0);
  std::vector<detect::slot_pair> bf_raw, cg_raw, cg_out_raw;
  box<dim2> flat;
  flat.lo = {0.0, 0.05};
  flat.hi = {0.2, 0.05};
  detect::brute_force_detector<dim2>{}.find_pairs(p, flat, 1e-4, bf_raw);
  detect::cell_grid_detector<dim2> cg;
  cg.find_pairs(p, flat, 1e-4, cg_raw);
  CHECK(normalised(cg_raw) == normalised(bf_raw));
  // A domain covering only part of the particles: the grid clamps outsiders into the border
  // cells, which keeps neighbouring cells neighbouring, so no pair is lost.
  box<dim2> part;
  part.lo = {0.05, 0.0};
  part.hi = {0.1, 0.1};
  cg.find_pairs(p, part, 1e-4, cg_out_raw);
  CHECK(normalised(cg_out_raw) == normalised(bf_raw));
}

namespace {

// A polydisperse (ratio 4) assembly falling under gravity into a box with random initial
// velocities: contacts open and close and the store is rebuilt many times.
template <class Space, class Detect>
auto settling_scene(std::size_t per_row, std::uint32_t seed) {
  using vec = typename Space::vec;
  using sim_t = simulation<Space, Detect, contact::linear>;
  contact::linear_params lp;
  // Stiffness and gravity (a centrifuge) chosen so that the assembly settles within a few
  // thousand steps with overlaps of a few per cent of the smallest radius.
  lp.kn = Space::dim == 2 ? 1e7 : 1e5;
  lp.ks = 0.5 * lp.kn;
  lp.friction = 0.4;
  lp.normal_damping = 0.5;
  sim_t s(lp);
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> rr(1e-3, 4e-3), u(0.0, 1.0), vv(-0.2, 0.2);
  // Jittered lattice of pitch 2 r_max + 0.2 mm, filled: no initial overlap, many collisions.
  const double pitch = 8.2e-3;
  const double side = pitch * static_cast<double>(per_row);
  std::size_t n = 1;
  for (int d = 0; d < Space::dim; ++d) n *= per_row;
  vec g = vec::Zero();
  g[1] = Space::dim == 2 ? -300.0 : -1000.0;
  s.set_gravity(g);
  for (int d = 0; d < Space::dim; ++d) {
    vec nrm = vec::Zero();
    nrm[d] = 1;
    s.add_wall(boundary::wall<Space>::plane(vec::Zero(), nrm));
    s.add_wall(boundary::wall<Space>::plane(side * nrm, -nrm));
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double r = rr(gen);
    vec x, v;
    std::size_t rem = k;
    for (int d = 0; d < Space::dim; ++d) {
      const auto cell = rem % per_row;
      rem /= per_row;
      x[d] = pitch * (static_cast<double>(cell) + 0.5) + (4.1e-3 - r) * (2 * u(gen) - 1);
      v[d] = vv(gen);
    }
    REQUIRE(rem == 0);
    s.add_particle(x, r, 2650, v);
  }
  return s;
}

template <class Sim>
std::vector<pair_key> touching_keys(Sim& s) {
  std::vector<pair_key> out;
  const auto& c = s.contacts();
  for (std::size_t k = 0; k < c.size(); ++k)
    if (s.geometry(c.slots_i()[k], c.slots_j()[k]).overlap > 0) out.push_back(c.keys()[k]);
  return out;
}

template <class Space>
void check_scene_agreement(std::size_t per_row, std::uint64_t steps) {
  auto bf = settling_scene<Space, detect::brute_force>(per_row, 21);
  auto cg = settling_scene<Space, detect::cell_grid>(per_row, 21);
  auto rt = settling_scene<Space, detect::rtree>(per_row, 21);
  const std::size_t n = bf.particles().size();
  const auto dt = static_cast<typename Space::scalar>(0.3 * bf.critical_time_step());
  bf.set_time_step(dt);
  cg.set_time_step(dt);
  rt.set_time_step(dt);
  bf.run(steps);
  cg.run(steps);
  rt.run(steps);
  // The dynamics must have exercised detection: many rebuilds and many contacts.
  CHECK(bf.rebuild_count() > 10);
  const auto t_bf = touching_keys(bf);
  CHECK(t_bf.size() > n / 4);
  CHECK(touching_keys(cg) == t_bf);
  CHECK(touching_keys(rt) == t_bf);
  // Identical candidate sets give an identical, key-sorted contact store, hence the same
  // summation order and a bit-identical trajectory.
  CHECK(cg.contacts().keys() == bf.contacts().keys());
  CHECK(rt.contacts().keys() == bf.contacts().keys());
  CHECK(cg.particles().positions() == bf.particles().positions());
  CHECK(rt.particles().positions() == bf.particles().positions());
  CHECK(cg.particles().velocities() == bf.particles().velocities());
  CHECK(rt.particles().velocities() == bf.particles().velocities());
}

}  // namespace

TEST_CASE_TEMPLATE("a scene gives the same contacts and trajectory with every detector", Space,
                   dim2, dim3) {
  check_scene_agreement<Space>(Space::dim == 2 ? 20 : 7, Space::dim == 2 ? 4000 : 5000);
}

namespace {

// Two discs pressed together (ids 2 and 3) and sheared: disc 2 at rest, disc 3 moving
// tangentially, both with prescribed velocities. Particles 0 and 1 fly past each other 0.9
// skin apart, never touching: with a small skin their pair enters and leaves the candidate
// list, shifting the sheared pair's index in the store. Particle 4 is a bystander that can be
// removed, as can particle 0 (shifting the sheared pair's slots).
struct shear_scene {
  using sim_t = simulation<dim2, detect::cell_grid, contact::linear>;
  static constexpr double r = 0.01, overlap = 1e-4, v_t = 0.01, dt = 1e-6;
  static constexpr double kn = 1e6, ks = 4e5, small_skin = 2e-4;
  sim_t s;
  shear_scene() : s(params()) {
    s.add_particle({-0.0008, 0.05}, r, 2650, {4.0, 0.0});
    s.add_particle({0.0008, 0.05 + 2 * r + 0.9 * small_skin}, r, 2650, {-4.0, 0.0});
    s.add_particle({0.0, 0.0}, r, 2650);
    s.add_particle({0.0, 2 * r - overlap}, r, 2650, {v_t, 0.0});
    s.add_particle({0.3, -0.3}, r, 2650);
    s.particles().fixities()[2] = fix_all;
    s.particles().fixities()[3] = fix_all;
    s.set_time_step(dt);
  }
  static contact::linear_params params() {
    contact::linear_params p;
    p.kn = kn;
    p.ks = ks;
    p.friction = 10.0;  // stick: the spring stays far below the Coulomb limit
    return p;
  }
  double spring() const {
    const auto& c = s.contacts();
    const auto k = c.find(pair_key::of(2, 3));
    REQUIRE(k != npos32);
    return c.state(k).shear;
  }
  bool flyby_candidate() const { return s.contacts().find(pair_key::of(0, 1)) != npos32; }
};

}  // namespace

TEST_CASE("a sheared pair keeps its tangential spring across every kind of re-detection") {
  constexpr int steps = 400;
  shear_scene ref;
  ref.s.set_skin(1.0);  // no particle crosses skin/2: no rebuild after the first step
  shear_scene forced, crossing, removal;
  crossing.s.set_skin(shear_scene::small_skin);  // a rebuild every 25 steps
  std::vector<double> f_ref, f_forced, f_crossing, f_removal;
  bool flyby_seen = false;
  std::uint64_t ref_rebuilds = 0;
  std::size_t index_min = 100, index_max = 0;
  for (int k = 0; k < steps; ++k) {
    if (k % 7 == 3) forced.s.invalidate();
    if (k == 200) {
      removal.s.remove_particles([&](slot_index s) { return removal.s.particles().ids()[s] == 4; });
    }
    if (k == 250) {
      removal.s.remove_particles([&](slot_index s) { return removal.s.particles().ids()[s] == 0; });
      REQUIRE(removal.s.particles().slot_of(2) == 1);
    }
    ref.s.step();
    if (k == 0) ref_rebuilds = ref.s.rebuild_count();
    forced.s.step();
    crossing.s.step();
    removal.s.step();
    f_ref.push_back(ref.spring());
    f_forced.push_back(forced.spring());
    f_crossing.push_back(crossing.spring());
    f_removal.push_back(removal.spring());
    flyby_seen = flyby_seen || crossing.flyby_candidate();
    const std::size_t idx = crossing.s.contacts().find(pair_key::of(2, 3));
    index_min = std::min(index_min, idx);
    index_max = std::max(index_max, idx);
  }
  CHECK(ref.s.rebuild_count() == ref_rebuilds);
  CHECK(forced.s.rebuild_count() > 50);
  CHECK(crossing.s.rebuild_count() > 10);
  // The fly-by pair entered the candidate list and left it again, moving the sheared pair to
  // another index of the store and back.
  CHECK(flyby_seen);
  CHECK_FALSE(crossing.flyby_candidate());
  CHECK(index_max > index_min);
  // Without dashpots or damping the forces depend on positions and springs only, and the
  // re-evaluation after invalidate() advances no spring (dt = 0): the histories are
  // bit-identical to the run that never rebuilds.
  CHECK(f_forced == f_ref);
  CHECK(f_crossing == f_ref);
  CHECK(f_removal == f_ref);
  // And they are right: t = z x n = -x for n = +y, so the spring force on j (disc 3),
  // spring * t, opposes j's motion along +x when the scalar spring is +k_s u_t.
  const double u_t = shear_scene::v_t * shear_scene::dt * steps;
  CHECK(f_ref.back() == doctest::Approx(shear_scene::ks * u_t).epsilon(1e-3));
}

TEST_CASE_TEMPLATE("cell_grid on several threads gives one thread's pairs in the same order", Space,
                   dim2, dim3) {
  // 6000 particles: above the 4096 from which the search splits over the threads.
  const auto p = random_packing<Space>(6000, 4.0, 0.6, 21);
  const auto domain = bounding_box(p);
  using S = typename Space::scalar;
  const S skin = static_cast<S>(0.2 * p.min_radius());
  detect::cell_grid_detector<Space> one;
  std::vector<detect::slot_pair> serial;
  one.find_pairs(p, domain, skin, serial);
  CHECK(serial.size() > 6000);
  for (const int threads : {2, 3}) {
    CAPTURE(threads);
    detect::cell_grid_detector<Space> many;
    many.set_threads(threads);
    for (int repeat = 0; repeat < 2; ++repeat) {  // reused buffers carry nothing over
      std::vector<detect::slot_pair> parallel;
      many.find_pairs(p, domain, skin, parallel);
      REQUIRE(parallel.size() == serial.size());
      bool same = true;
      for (std::size_t k = 0; k < serial.size(); ++k)
        same = same && parallel[k].a == serial[k].a && parallel[k].b == serial[k].b;
      CHECK(same);
    }
  }
}
