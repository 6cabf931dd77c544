// A law written here, outside contact/, gets a fast path through the kernel customization
// point (contact/kernel.hpp): it declares `using pair_kernel = ...;` and the scene hands that
// kernel its contact ranges. The kernel evaluates the law's arithmetic on the batch view; the
// scene must then give the same trajectory as its scalar loop (bit for bit where no fused
// multiply-add is formed, to rounding otherwise), with one thread and in a thread team (the
// mixed variant), and must not run a kernel the law declines or that does not apply.
#include <doctest/doctest.h>

#include <lithodem/contact/kernel.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/cell_grid.hpp>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

namespace ld = lithodem;

namespace {

using vec = ld::dim2::vec;

#if defined(__FMA__)
constexpr bool exact = false;  // contraction may differ between the two paths
#else
constexpr bool exact = true;
#endif

// Pairs the kernel evaluated itself (not handed back to the scalar path).
std::atomic<std::size_t> kernel_pairs{0};

struct spring_kernel;

// A linear normal spring without friction or history, F_n = k_n overlap along n (force on j).
// Kernel selects the pair kernel (spring_kernel or kernel::none).
template <class Space, class Kernel>
class spring_law {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  struct params_type {
    double kn = 1.0e6;       // N/m
    bool use_kernel = true;  // the kernel applies (a switch the test flips)
  };
  struct contact_state {};
  static constexpr bool moment_free = true;
  using pair_kernel = Kernel;

  explicit spring_law(const params_type& p = {}) : m_params(p) { ld::check::positive("kn", p.kn); }
  const params_type& params() const { return m_params; }
  ld::contact::contact_result<Space, contact_state> contact(
      const ld::contact::pair_geometry<Space>& g, const ld::contact::pair_kinematics<Space>&,
      scalar, const contact_state&) const {
    ld::contact::contact_result<Space, contact_state> r;
    r.f.force = (g.overlap > 0 ? scalar(m_params.kn) * g.overlap : scalar(0)) * g.normal;
    r.f.moment = ld::geom::zero_angvel<Space>();
    return r;
  }
  ld::contact::pair_stiffness<scalar> stiffness(const ld::contact::pair_geometry<Space>&) const {
    ld::contact::pair_stiffness<scalar> s;
    s.normal = scalar(m_params.kn);
    return s;
  }
  scalar elastic_energy(const ld::contact::pair_geometry<Space>& g, const contact_state&) const {
    return g.overlap > 0 ? scalar(0.5 * m_params.kn) * g.overlap * g.overlap : scalar(0);
  }

 private:
  params_type m_params;
};

// The spring law's arithmetic on a batch, in the scalar path's order of operations: the
// geometry of pair_geometry (n = dx / d, overlap = r_i + r_j - d, levers r - overlap / 2),
// F_j += f, F_i -= f, T_i -= l_i (n x f), T_j -= l_j (n x f). Pairs at zero distance, above
// the overlap guard or, in a team, with a shared end go back to the scalar path.
struct spring_kernel {
  template <class Law>
  static bool applies(const Law& law) noexcept {
    return law.params().use_kernel;
  }
  template <bool Mixed, class Law, class ScalarPair>
  static std::size_t evaluate(
      const Law& law,
      const ld::contact::kernel::pair_batch<ld::dim2, typename Law::contact_state>& b,
      std::size_t begin, std::size_t end, ScalarPair&& scalar_pair) {
    const double kn = law.params().kn;
    std::size_t touching = 0, mine = 0;
    for (std::size_t c = begin; c < end; ++c) {
      const ld::slot_index i = b.si[c], j = b.sj[c];
      if constexpr (Mixed) {
        if (b.shared[i] | b.shared[j]) {
          touching += static_cast<std::size_t>(scalar_pair(c));
          continue;
        }
      }
      const vec dx = b.x[j] - b.x[i];
      const double d2 = dx.squaredNorm();
      const double rs = b.r[i] + b.r[j];
      if (d2 >= rs * rs) continue;  // open: no force, no history to reset
      const double d = std::sqrt(d2);
      const double overlap = b.r[i] + b.r[j] - d;
      if (!(d > 0) || overlap > b.guard * std::min(b.r[i], b.r[j])) {
        touching += static_cast<std::size_t>(scalar_pair(c));
        continue;
      }
      const vec n = vec(dx / d);
      const vec f = (overlap > 0 ? kn * overlap : 0.0) * n;
      const double lever_i = b.r[i] - 0.5 * overlap, lever_j = b.r[j] - 0.5 * overlap;
      b.F[j] += f;
      b.F[i] -= f;
      const double cr = ld::geom::cross<ld::dim2>(n, f);
      b.T[i] -= lever_i * cr;
      b.T[j] -= lever_j * cr;
      ++touching;
      ++mine;
    }
    kernel_pairs += mine;
    return touching;
  }
};

struct spring {
  template <class Space>
  using bind = spring_law<Space, spring_kernel>;
};
struct spring_without_kernel {
  template <class Space>
  using bind = spring_law<Space, ld::contact::kernel::none>;
};

template <class Law>
using scene_of = ld::simulation<ld::dim2, ld::detect::cell_grid, Law,
                                ld::integrate::velocity_verlet, ld::damping::local>;
using scene = scene_of<spring>;

static_assert(scene::has_pair_kernel, "a law from tests/ gets its fast path");
static_assert(!scene_of<spring_without_kernel>::has_pair_kernel,
              "kernel::none declines the fast path");
static_assert(ld::contact::kernel::pair_kernel_for<spring_kernel, scene::law_type>);

// 30 x 30 discs, radii 0.9-1 mm, overlapping by up to 10 % of r, random velocities and spins,
// in a closed box under gravity.
scene make_scene(int threads, bool vectorised, bool use_kernel) {
  scene::law_params p;
  p.kn = 1e7;
  p.use_kernel = use_kernel;
  scene s(p, ld::damping::local{0.05});
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> rr(0.9e-3, 1.0e-3), u(-1.0, 1.0);
  const int per_row = 30;
  const double pitch = 1.9e-3, side = per_row * pitch;
  for (int iy = 0; iy < per_row; ++iy)
    for (int ix = 0; ix < per_row; ++ix) {
      const double r = rr(gen);
      const double vx = 0.3 * u(gen);
      const double vy = 0.3 * u(gen);
      const double w = 400.0 * u(gen);
      s.add_particle(vec((ix + 0.5) * pitch, (iy + 0.5) * pitch), r, 2650, vec(vx, vy), w);
    }
  s.add_wall(ld::boundary::wall<ld::dim2>::plane(vec(0, 0), vec(0, 1)));
  s.add_wall(ld::boundary::wall<ld::dim2>::plane(vec(0, 0), vec(1, 0)));
  s.add_wall(ld::boundary::wall<ld::dim2>::plane(vec(side, 0), vec(-1, 0)));
  s.add_wall(ld::boundary::wall<ld::dim2>::plane(vec(0, side), vec(0, -1)));
  s.set_gravity(vec(0, -50.0));
  s.set_skin(1e-4);
  s.set_time_step_from_critical(0.4);
  s.set_threads(threads);
  s.set_vectorised(vectorised);
  return s;
}

struct snapshot {
  std::vector<vec> x, v, f;
  std::vector<double> w, t;
  std::size_t touching = 0;
  std::size_t kernel_pairs = 0;
};

snapshot run(int threads, bool vectorised, bool use_kernel = true, int steps = 300) {
  kernel_pairs = 0;
  scene s = make_scene(threads, vectorised, use_kernel);
  s.run(static_cast<std::uint64_t>(steps));
  snapshot o;
  o.x = s.particles().positions();
  o.v = s.particles().velocities();
  o.f = s.particles().forces();
  o.w = s.particles().omegas();
  o.t = s.particles().torques();
  o.touching = s.touching_contacts();
  o.kernel_pairs = kernel_pairs;
  return o;
}

double max_difference(const std::vector<vec>& a, const std::vector<vec>& b) {
  double d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, (a[k] - b[k]).norm());
  return d;
}

void check_same(const snapshot& a, const snapshot& b) {
  REQUIRE(a.x.size() == b.x.size());
  CHECK(a.touching == b.touching);
  if (exact) {
    CHECK(a.x == b.x);
    CHECK(a.v == b.v);
    CHECK(a.f == b.f);
    CHECK(a.w == b.w);
    CHECK(a.t == b.t);
  } else {
    CHECK(max_difference(a.x, b.x) < 1e-12);
  }
}

}  // namespace

TEST_CASE("a law from tests/ runs its own pair kernel, with the scalar loop's bits") {
  const snapshot scalar_path = run(1, false);
  const snapshot kernel_path = run(1, true);
  CHECK(scalar_path.kernel_pairs == 0);
  // 300 steps over 900 discs that keep some 400 contacts (touching at the end): the kernel,
  // not the scalar path, evaluated the bulk of them.
  CHECK(kernel_path.touching > 300);
  CHECK(kernel_path.kernel_pairs > 300 * 300);
  check_same(scalar_path, kernel_path);
}

#if LITHODEM_HAS_OPENMP
TEST_CASE("a thread team hands the custom kernel the mixed variant") {
  const snapshot scalar_path = run(2, false);
  const snapshot kernel_path = run(2, true);
  CHECK(scalar_path.kernel_pairs == 0);
  CHECK(kernel_path.kernel_pairs > 0);
  check_same(scalar_path, kernel_path);
  check_same(run(1, false), kernel_path);
}
#endif

TEST_CASE("a kernel that does not apply to the law as configured is not run") {
  const snapshot declined = run(1, true, false, 50);
  CHECK(declined.kernel_pairs == 0);
  check_same(run(1, false, true, 50), declined);
}
