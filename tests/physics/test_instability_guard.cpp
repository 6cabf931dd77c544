// The critical time step and the instability guard, validated from both sides.
//
// A pair of equal particles held in contact by two opposite external loads, one mode excited
// at a time:
// - normal mode (k_s = 0): relative normal oscillation, omega^2 = 2 k_n / m. The Gershgorin
//   estimate of simulation::critical_time_step() is exact for it: dt_c = 2 / omega;
// - tangential-rotational mode (k_s = k_n, no slip): delta_t = (y_j - y_i) - l (theta_i +
//   theta_j), omega^2 = k_s (2/m + 2 l^2/I) (docs/reconstructions.md, 'Tangential-rotational
//   mode': 6 k_s/m for discs, 7 k_s/m for spheres; l = r - delta/2 the lever arm). The estimate
//   bounds it by the Gershgorin row sum of the rank-one contact stiffness, 6.83 k_s/m for
//   discs: dt 0.937 of the exact one (0.926 for spheres).
// Velocity Verlet is stable below 2 / omega and unstable above: each mode is run at 0.9 and
// 1.0 x the estimate, 0.97 and 1.03 x the exact critical step, and 1.5 x the estimate.
// In the normal mode the instability blows the pair up and the guard
// (lithodem::instability_error) stops the run within a few dozen steps, naming the step, a
// particle and a time step that then runs stably. In the tangential mode the pair instead
// slides apart and flies off at a moderate speed (PFC: "bodies flying off to infinity"): the
// energy grows by orders of magnitude, which is what is checked, but no particle moves far
// in one step, so the guard rightly stays silent.
//
// A dense packing in a box: the estimate is a lower bound there too (the run is stable at
// 1.2 x the estimate: Gershgorin sums over all contacts of a particle), and 2 x the estimate
// is caught by the guard within a few steps.
//
// The loaded pair has a slow physical instability of its own (one disc rolling over the
// other under the fixed-direction loads, growth rate sqrt(F_n / (d m)) ~ 10 /s here): the
// tangential runs use a small normal force and stay short (0.4 s) so that it stays invisible.
#include <doctest/doctest.h>

#include <lithodem/core/simulation.hpp>

#include <lithodem/detect/cell_grid.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>

using namespace lithodem;

namespace {

constexpr double radius = 0.01, density = 2650, kn = 1e6;

enum class mode { normal, tangential };

// The pair along x: particle 0 at the origin, particle 1 at 2r - delta0, pushed together by
// loads k_n delta0, with the velocities of one mode of amplitude `amp` (m of delta_n or
// delta_t).
template <class Space>
struct loaded_pair {
  using vec = typename Space::vec;
  using sim_t = simulation<Space, detect::brute_force, contact::linear>;
  mode kind;
  double delta0, m, inertia, lever, omega;
  sim_t s;

  loaded_pair(mode k, double amp)
      : kind(k), delta0(k == mode::normal ? 1e-4 : 1e-6),
        m(particle_store<Space>::mass_of(radius, density)),
        inertia(particle_store<Space>::inertia_of(radius, m)), lever(radius - 0.5 * delta0),
        omega(0), s(params(k)) {
    const double ks = s.law().params().ks;
    omega = k == mode::normal ? std::sqrt(2 * kn / m)
                              : std::sqrt(ks * (2 / m + 2 * lever * lever / inertia));
    vec x1 = vec::Zero(), load = vec::Zero(), v0 = vec::Zero(), v1 = vec::Zero();
    x1[0] = 2 * radius - delta0;
    load[0] = kn * delta0;
    typename Space::angvel w = geom::zero_angvel<Space>();
    if (k == mode::normal) {
      // delta_n' = v_0x - v_1x = amp omega.
      v0[0] = 0.5 * amp * omega;
      v1[0] = -0.5 * amp * omega;
    } else {
      // Mode shape M^-1 g with g = (-1, 1, -l, -l) over (y_0, y_1, theta_0, theta_1), scaled
      // so that delta_t' = g^T q' = amp omega.
      const double c = amp * ks / omega;
      v0[1] = -c / m;
      v1[1] = c / m;
      const double wz = -c * lever / inertia;
      if constexpr (Space::dim == 2) {
        w = wz;
      } else {
        w = typename Space::angvel(0, 0, wz);
      }
    }
    s.add_particle(vec::Zero(), radius, density, v0, w);
    s.add_particle(x1, radius, density, v1, w);
    s.apply_load(0, load);
    s.apply_load(1, -load);
  }
  static contact::linear_params params(mode k) {
    contact::linear_params p;
    p.kn = kn;
    p.ks = k == mode::normal ? 0.0 : kn;
    p.friction = 1e3;  // no slip
    return p;
  }
  // Exact critical step of velocity Verlet for the excited mode.
  double exact_critical() const { return 2 / omega; }
  // The excited coordinate minus its rest value (m).
  double coordinate() const {
    const auto& x = s.particles().positions();
    if (kind == mode::normal) return 2 * radius - (x[1] - x[0]).norm() - delta0;
    const auto& q = s.particles().rotations();
    double th0 = 0, th1 = 0;
    if constexpr (Space::dim == 2) {
      th0 = q[0];
      th1 = q[1];
    } else {
      th0 = 2 * std::atan2(q[0].z(), q[0].w());
      th1 = 2 * std::atan2(q[1].z(), q[1].w());
    }
    return (x[1][1] - x[0][1]) - lever * (th0 + th1);
  }
};

struct run_result {
  std::optional<instability_error> error;
  double amp_first = 0, amp_second = 0;  // max |coordinate| over the two halves
  double energy_gain = 0;                // kinetic energy at the end / at the start
  std::size_t touching = 0;              // touching pairs at the end
};

// Normal mode: delta_n amplitude 1e-5 m (0.1 delta_0; near the limit Verlet's discrete
// oscillation is up to 4 x wider and must not open the contact). Tangential: 1e-7 m.
template <class Space>
run_result run_pair(mode k, double dt, std::uint64_t steps) {
  loaded_pair<Space> p(k, k == mode::normal ? 1e-5 : 1e-7);
  p.s.set_time_step(dt, time_step_check::allow_above_critical);
  run_result r;
  const auto kinetic = [&] {
    const auto e = p.s.energy();
    return e.kinetic_translation + e.kinetic_rotation;
  };
  const double e0 = kinetic();
  try {
    for (std::uint64_t n = 0; n < steps; ++n) {
      p.s.step();
      double& a = n < steps / 2 ? r.amp_first : r.amp_second;
      a = std::max(a, std::abs(p.coordinate()));
    }
  } catch (const instability_error& e) {
    r.error = e;
  }
  r.energy_gain = kinetic() / e0;
  r.touching = p.s.touching_contacts();
  return r;
}

template <class Space>
void check_stable(mode k, double dt, std::uint64_t steps) {
  CAPTURE(dt);
  const auto r = run_pair<Space>(k, dt, steps);
  REQUIRE_FALSE(r.error.has_value());
  CAPTURE(r.amp_first);
  CAPTURE(r.amp_second);
  CHECK(r.amp_first > 0);
  // No growth: Verlet's discrete oscillation keeps its amplitude.
  CHECK(r.amp_second <= 1.02 * r.amp_first);
}

// The tangential instability: the pair slides apart and flies off.
template <class Space>
void check_flies_apart(mode k, double dt, std::uint64_t steps) {
  CAPTURE(dt);
  const auto r = run_pair<Space>(k, dt, steps);
  CAPTURE(r.energy_gain);
  CHECK_FALSE(r.error.has_value());
  CHECK(r.touching == 0);
  CHECK(r.energy_gain > 1e4);
}

template <class Space>
instability_error check_caught(mode k, double dt, std::uint64_t steps, std::uint64_t within) {
  CAPTURE(dt);
  const auto r = run_pair<Space>(k, dt, steps);
  REQUIRE(r.error.has_value());
  const auto& e = *r.error;
  CAPTURE(e.what());
  CHECK(e.step() <= within);
  CHECK((e.particle_id() == 0 || e.particle_id() == 1));
  const std::string what = e.what();
  CHECK(what.find("step " + std::to_string(e.step())) != std::string::npos);
  CHECK(what.find("particle " + std::to_string(e.particle_id())) != std::string::npos);
  CHECK(std::isfinite(e.suggested_time_step()));
  CHECK(e.suggested_time_step() > 0);
  return e;
}

}  // namespace

TEST_CASE_TEMPLATE("critical step of the normal mode: exact estimate, stable below, caught above",
                   Space, dim2, dim3) {
  loaded_pair<Space> p(mode::normal, 1e-5);
  const double est = p.s.critical_time_step();
  const double exact = p.exact_critical();
  CHECK(est == doctest::Approx(exact).epsilon(1e-9));
  check_stable<Space>(mode::normal, 0.9 * est, 2000);
  check_stable<Space>(mode::normal, 0.97 * exact, 2000);
  // Just above the limit (1.03 x) the amplitude grows by |lambda| = 1.63 per step: caught.
  check_caught<Space>(mode::normal, 1.03 * exact, 2000, 300);
  // 1.5 x the estimate: the guard stops the run within a few steps; its suggestion (the
  // estimate times the safety factor) is accepted by the checked set_time_step and runs.
  const auto e = check_caught<Space>(mode::normal, 1.5 * est, 2000, 50);
  CHECK(e.suggested_time_step() <= est);
  check_stable<Space>(mode::normal, e.suggested_time_step(), 2000);
  loaded_pair<Space> again(mode::normal, 1e-5);
  CHECK_NOTHROW(again.s.set_time_step(e.suggested_time_step()));
}

TEST_CASE_TEMPLATE("critical step of the tangential-rotational mode: the estimate is a tight "
                   "lower bound",
                   Space, dim2, dim3) {
  loaded_pair<Space> p(mode::tangential, 1e-7);
  const double est = p.s.critical_time_step();
  const double exact = p.exact_critical();
  // omega^2 = k_s (2/m + 2 l^2 / I): 6 k_s/m for discs, 7 k_s/m for spheres (l ~ r).
  const double shape = Space::dim == 2 ? 6.0 : 7.0;
  CHECK(p.omega * p.omega * p.m / kn == doctest::Approx(shape).epsilon(1e-3));
  // Conservative, by at most 10 %: 0.937 (discs), 0.926 (spheres).
  CAPTURE(est / exact);
  CHECK(est <= exact);
  CHECK(est >= 0.9 * exact);
  constexpr std::uint64_t steps = 600;  // 0.4 s: the physical rolling instability stays small
  check_stable<Space>(mode::tangential, 0.9 * est, steps);
  check_stable<Space>(mode::tangential, est, steps);
  check_stable<Space>(mode::tangential, 0.97 * exact, steps);
  check_flies_apart<Space>(mode::tangential, 1.03 * exact, steps);
  check_flies_apart<Space>(mode::tangential, 1.5 * est, steps);
}

TEST_CASE("a dense packing: the estimate is a lower bound, twice it is caught by the guard") {
  using sim_t = simulation<dim2, detect::cell_grid, contact::linear>;
  using vec = dim2::vec;
  // 12 x 12 discs of radius 1.02 mm (+-5 %) on a 2 mm lattice in a box: every disc starts
  // with overlaps of about 2 % of its radius, with random velocities.
  auto make = [] {
    contact::linear_params lp;
    lp.kn = 1e7;
    lp.ks = 5e6;
    lp.friction = 0.5;
    sim_t s(lp);
    std::mt19937 gen(3);
    std::uniform_real_distribution<double> u(-1, 1);
    const int n = 12;
    const double pitch = 2e-3, side = n * pitch;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        // One draw per statement (vy, vx, radius, y, x), the same on any compiler.
        const double vy = u(gen);
        const double vx = u(gen);
        const double ur = u(gen);
        const double uy = u(gen);
        const double ux = u(gen);
        s.add_particle(vec((i + 0.5) * pitch + 1e-4 * ux, (j + 0.5) * pitch + 1e-4 * uy),
                       1.02e-3 + 5e-5 * ur, 2650, vec(0.05 * vx, 0.05 * vy));
      }
    s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
    s.add_wall(boundary::wall<dim2>::plane(vec(0, side), vec(0, -1)));
    s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(1, 0)));
    s.add_wall(boundary::wall<dim2>::plane(vec(side, 0), vec(-1, 0)));
    return s;
  };
  auto total_energy = [](sim_t& s) { return s.energy().mechanical(); };
  sim_t probe = make();
  const double est = probe.critical_time_step();
  for (const double f : {0.9, 1.2}) {
    CAPTURE(f);
    sim_t s = make();
    s.set_time_step(f * est, time_step_check::allow_above_critical);
    const double e0 = total_energy(s);
    REQUIRE_NOTHROW(s.run(3000));
    // No energy source: friction only dissipates.
    CHECK(total_energy(s) <= e0);
  }
  sim_t s = make();
  s.set_time_step(2 * est, time_step_check::allow_above_critical);
  try {
    s.run(3000);
    FAIL_CHECK("no instability detected at 2 x the estimate");
  } catch (const instability_error& e) {
    CAPTURE(e.what());
    CHECK(e.step() <= 20);
    CHECK(s.particles().slot_of(static_cast<particle_id>(e.particle_id())) != npos32);
    CHECK(e.suggested_time_step() <= est);
    sim_t again = make();
    again.set_time_step(e.suggested_time_step());  // checked: below the estimate
    CHECK_NOTHROW(again.run(3000));
  }
}

namespace {

template <class Fn>
void expect_overlap_error(Fn&& make_and_step, const std::string& between) {
  try {
    make_and_step();
    FAIL_CHECK("no exception thrown");
  } catch (const instability_error& e) {
    const std::string what = e.what();
    CAPTURE(what);
    CHECK(e.step() == 0);
    CHECK(what.find("overlap of") != std::string::npos);
    CHECK(what.find(between) != std::string::npos);
    CHECK(what.find("nan") == std::string::npos);
    CHECK(what.find("inf") == std::string::npos);
    CHECK(std::isfinite(e.suggested_time_step()));
    CHECK(e.suggested_time_step() > 0);
  }
}

}  // namespace

TEST_CASE("huge initial overlaps give a clear error, not NaN") {
  using sim_t = simulation<dim2, detect::brute_force, contact::linear>;
  using vec = dim2::vec;
  SUBCASE("two particles overlapping by 0.8 r") {
    expect_overlap_error(
        [] {
      sim_t s;
      s.add_particle(vec(0, 0), radius, density);
      s.add_particle(vec(1.2 * radius, 0), radius, density);
      s.set_time_step_from_critical();
      s.step();
        },
        "overlap of 0.8 x the smaller radius between particles 0 and 1");
  }
  SUBCASE("coincident centres") {
    expect_overlap_error(
        [] {
      sim_t s;
      s.add_particle(vec(0, 0), radius, density);
      s.add_particle(vec(0, 0), 0.5 * radius, density);
      s.set_time_step_from_critical();
      s.step();
        },
        "overlap of 3 x the smaller radius between particles 0 and 1");
  }
  SUBCASE("a particle deep in a wall") {
    expect_overlap_error(
        [] {
      sim_t s;
      s.add_particle(vec(0, 0.3 * radius), radius, density);
      s.add_wall(boundary::wall<dim2>::plane(vec(0, 0), vec(0, 1)));
      s.set_time_step_from_critical();
      s.step();
        },
        "between particle and wall");
  }
  SUBCASE("with a relaxed guard the overlap is resolved without NaN") {
    sim_t s;
    s.add_particle(vec(0, 0), radius, density);
    s.add_particle(vec(1.2 * radius, 0), radius, density);
    s.set_guard(2.0, 2.0);
    s.set_time_step_from_critical();
    s.run(200);
    const auto& x = s.particles().positions();
    CHECK(x[0].allFinite());
    CHECK(x[1].allFinite());
    CHECK((x[1] - x[0]).norm() > 2 * radius);  // pushed apart, energy 0.5 k_n (0.8 r)^2
  }
}
