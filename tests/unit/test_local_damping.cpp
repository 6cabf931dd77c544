// Local non-viscous damping (integrate/damping.hpp) on a particle store, without an engine:
// every free force and torque component gets F_k - alpha |F_k| sign(v_k) (PFC's local damping;
// Potyondy & Cundall 2004), components with a prescribed velocity keep their force (the
// constraint's reaction), and the returned power is the sum of F_k^d v_k. The reference below
// is the formula written out per component; the library's loop (an SSE2 one for 2D double
// scenes) must give the same bits for the forces and torques, whatever the split of the slots.
#include <doctest/doctest.h>

#include <lithodem/core/particle_store.hpp>
#include <lithodem/integrate/damping.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace lithodem;

namespace {

// In the scene's scalar S, as the library computes it: f + (-alpha |f| sign(v)).
template <class S>
S reference_force(S alpha, S f, S v) {
  // sign(0) = 0: a component at rest is not damped.
  const S sign = v > 0 ? S(1) : (v < 0 ? S(-1) : S(0));
  return f + -(alpha * std::abs(f)) * sign;
}

template <class Space>
particle_store<Space> random_store(std::size_t n, std::uint64_t seed) {
  particle_store<Space> p;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    typename Space::vec x, v;
    for (int d = 0; d < Space::dim; ++d) {
      x[d] = static_cast<typename Space::scalar>(u(rng));
      // Every fifth velocity component exactly zero, to check the sign(0) = 0 rule.
      v[d] = (k + d) % 5 == 0 ? 0 : static_cast<typename Space::scalar>(u(rng));
    }
    typename Space::angvel w;
    if constexpr (Space::dim == 2) w = k % 7 == 0 ? 0 : static_cast<typename Space::scalar>(u(rng));
    else
      for (int d = 0; d < 3; ++d) w[d] = static_cast<typename Space::scalar>(u(rng));
    p.add(x, 0.01, 1.0, 1e-4, v, w);
    for (int d = 0; d < Space::dim; ++d)
      p.forces()[k][d] = static_cast<typename Space::scalar>(100 * u(rng));
    if constexpr (Space::dim == 2) p.torques()[k] = static_cast<typename Space::scalar>(u(rng));
    else
      for (int d = 0; d < 3; ++d) p.torques()[k][d] = static_cast<typename Space::scalar>(u(rng));
  }
  // A few particles with prescribed components (platens, grips).
  p.fixities()[3] = fix_y;
  p.fixities()[10] = fix_all;
  p.fixities()[11] = fix_rotation;
  p.fixities()[n - 1] = fix_x | fix_rotation;
  return p;
}

}  // namespace

TEST_CASE_TEMPLATE("local damping: F - alpha |F| sign(v) per free component, fixed ones untouched",
                   Space, dim2, dim3, dim2f) {
  using S = typename Space::scalar;
  const std::size_t n = 257;  // odd, so that no split is even
  const double alpha = 0.7;
  particle_store<Space> p = random_store<Space>(n, 42);
  const auto f0 = p.forces();
  const auto t0 = p.torques();
  const S power = integrate::local_damping{alpha}.apply(p);
  double expected_power = 0;
  for (std::size_t s = 0; s < n; ++s) {
    const std::uint8_t fx = p.fixities()[s];
    for (int d = 0; d < Space::dim; ++d) {
      const S want = (fx & (1u << d))
                         ? f0[s][d]
                         : reference_force(static_cast<S>(alpha), f0[s][d], p.velocities()[s][d]);
      CHECK(p.forces()[s][d] == want);  // bit for bit
      expected_power += (static_cast<double>(p.forces()[s][d]) - f0[s][d]) * p.velocities()[s][d];
    }
    if constexpr (Space::dim == 2) {
      const S want = (fx & fix_rotation)
                         ? t0[s]
                         : reference_force(static_cast<S>(alpha), t0[s], p.omegas()[s]);
      CHECK(p.torques()[s] == want);
      expected_power += (static_cast<double>(p.torques()[s]) - t0[s]) * p.omegas()[s];
    } else {
      for (int d = 0; d < 3; ++d) {
        const S want = (fx & fix_rotation)
                           ? t0[s][d]
                           : reference_force(static_cast<S>(alpha), t0[s][d], p.omegas()[s][d]);
        CHECK(p.torques()[s][d] == want);
        expected_power += (static_cast<double>(p.torques()[s][d]) - t0[s][d]) * p.omegas()[s][d];
      }
    }
  }
  // Damping only removes energy; the sum differs from the reference's only by the order of
  // the additions (one accumulator per component in the library).
  CHECK(power < 0);
  const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-12;
  CHECK(static_cast<double>(power) == doctest::Approx(expected_power).epsilon(tol));
}

TEST_CASE_TEMPLATE("local damping: the same bits for any split of the slots (the engine's threads)",
                   Space, dim2, dim3) {
  using S = typename Space::scalar;
  const std::size_t n = 257;
  particle_store<Space> whole = random_store<Space>(n, 7);
  particle_store<Space> parts = whole;
  const integrate::local_damping d{0.7};
  const S p_whole = d.apply(whole);
  S p_parts = 0;
  const std::size_t cuts[] = {0, 1, 100, 101, 256, n};
  for (std::size_t k = 0; k + 1 < std::size(cuts); ++k)
    p_parts += d.apply(parts, cuts[k], cuts[k + 1]);
  for (std::size_t s = 0; s < n; ++s) {
    CHECK(whole.forces()[s] == parts.forces()[s]);
    CHECK(whole.torques()[s] == parts.torques()[s]);
  }
  CHECK(static_cast<double>(p_parts) ==
        doctest::Approx(static_cast<double>(p_whole)).epsilon(1e-12));
}

TEST_CASE("local damping: alpha = 0 leaves every force and returns zero power") {
  particle_store<dim2> p = random_store<dim2>(33, 3);
  const auto f0 = p.forces();
  CHECK(integrate::local_damping{0.0}.apply(p) == 0.0);
  for (std::size_t s = 0; s < p.size(); ++s) CHECK(p.forces()[s] == f0[s]);
}
