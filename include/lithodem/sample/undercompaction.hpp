/// \file undercompaction.hpp
/// \brief The multilayer under-compaction method (UCM) of Jiang, Konrad & Leroueil (2003) for
/// uniform rectangular 2D samples.
///
/// Jiang, Konrad & Leroueil (2003), Computers and Geotechnics 30:579-597: the specimen is
/// built in N layers, each compacted by a rigid platen to a target that is looser than the
/// final state for the lower layers (under-compaction), because the compaction of the layers
/// above densifies them further; with a nonlinear under-compaction criterion the final void
/// ratio profile is nearly uniform. The paper's own algorithm could not be re-checked
/// (reconstructed; the reasoning is in docs/reconstructions.md, 'Under-compaction');
/// lithodem implements the height-based variant:
///
///   y_n = H * (A_1 + ... + A_n) / A_total * (1 + U_n),
///   U_n = U_N + (U_1 - U_N) * (1 - x_n)^p,  x_n = (n - 1) / (N - 1),
///
/// where A_k is the solid area of layer k, y_n the platen height at which layer n is held,
/// U_1 the under-compaction of the bottom layer, U_N = 0 that of the top layer (so the last
/// layer ends exactly at the sample height H), and p the criterion exponent (p = 1: linear
/// criterion). Each layer's particles are first placed without overlap (random sequential
/// addition, largest first) in a loose strip above the packing, then the platen moves down at
/// a fixed small displacement per step and holds at y_n until the layer is at rest. Gravity
/// acts during generation so that every layer deposits into a contact network (without it,
/// a layer whose target is looser than jamming leaves floating particles); the generation
/// uses its own soft linear contacts with low friction (denser packing); the real contact law
/// enters later, at consolidation.
#ifndef LITHODEM_SAMPLE_UNDERCOMPACTION_HPP
#define LITHODEM_SAMPLE_UNDERCOMPACTION_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/detect/cell_grid.hpp>
#include <lithodem/integrate/damping.hpp>
#include <lithodem/integrate/velocity_verlet.hpp>
#include <lithodem/sample/equilibrate.hpp>
#include <lithodem/sample/packing.hpp>
#include <lithodem/sample/psd.hpp>
#include <lithodem/sample/random.hpp>
#include <lithodem/scene/simulation.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace lithodem::sample {

/// Parameters of the multilayer under-compaction method. Defaults: the paper's sample
/// (section 3.2): 10,000 discs of the paper's PSD in 6.9 cm (width) x 13.8 cm (height).
struct undercompaction_params {
  double width = 6.9 * units::cm;             ///< sample width W (m)
  double height = 13.8 * units::cm;           ///< sample height H (m)
  std::size_t particles = 10000;              ///< number of discs
  psd size_distribution = psd::paper_rock();  ///< particle size distribution
  std::size_t layers = 5;                     ///< number of layers N (at most; layer_count())
  /// Thinnest layer, in largest diameters (>= 1): a sample lower than layers x this is built
  /// in fewer layers (layer_count()). A layer about as thick as two of its largest discs
  /// cannot hold them stacked at the target solid fraction without overlaps of half a
  /// radius (docs/samples.md, "Narrow samples").
  double min_layer_thickness = 3.0;
  double undercompaction_bottom = 0.08;  ///< U_1, under-compaction of the bottom layer (-)
  double undercompaction_top = 0.0;      ///< U_N, under-compaction of the top layer (-)
  double criterion_exponent = 2.0;       ///< p of the nonlinear criterion (1 = linear)
  double density = 2700;                 ///< particle density (kg/m^3)
  double stiffness = 1.0e8;              ///< generation contact stiffness k_n (N/m); k_s = k_n/2
  double friction = 0.1;                 ///< generation friction coefficient (-)
  double damping = 0.7;                  ///< local damping coefficient during generation (-)
  double platen_step = 0.01;             ///< platen advance per step / smallest radius (-)
  /// Gravity during deposition (m/s^2, downwards): 100 g. It only has to bring each loose
  /// layer down into a contact network under its platen; per step, g x 100 is the same as
  /// scaling the masses by 100 (dt x 10) in this quasi-static phase, and a layer held looser
  /// than jamming comes to rest in about 10 times fewer steps than under 1 g
  /// (docs/samples.md, "Preparation time").
  double gravity = 100 * 9.81;
  double loose_solid_fraction = 0.35;  ///< solid fraction of the placed loose strip (-)
  std::uint64_t seed = 1;              ///< random seed (placement and size order)
  /// Threads of the generation scenes (the layers and the pressure matching); the results
  /// are bit-identical for every count (docs/performance.md, "Thread scaling").
  int threads = 1;
  rest_criterion rest{
      1e-2, 200,
      400000};  ///< when a compacted layer is at rest (the layers above disturb it anyway)

  /// Throws invalid_parameter naming the first bad parameter.
  void validate() const {
    check::positive("undercompaction.width", width);
    check::positive("undercompaction.height", height);
    if (particles < 1) throw invalid_parameter("undercompaction.particles", 0, ">= 1");
    if (layers < 1) throw invalid_parameter("undercompaction.layers", 0, ">= 1");
    if (layers > particles)
      throw invalid_parameter("undercompaction.layers", static_cast<double>(layers),
                              "<= particles (" + std::to_string(particles) + ")");
    check::in_half_open("undercompaction.undercompaction_bottom", undercompaction_bottom, 0.0, 1.0);
    check::in_half_open("undercompaction.undercompaction_top", undercompaction_top, 0.0, 1.0);
    check::positive("undercompaction.criterion_exponent", criterion_exponent);
    if (!(min_layer_thickness >= 1.0))
      throw invalid_parameter("undercompaction.min_layer_thickness", min_layer_thickness,
                              ">= 1 (largest diameters)");
    check::positive("undercompaction.density", density);
    check::positive("undercompaction.stiffness", stiffness);
    check::non_negative("undercompaction.friction", friction);
    check::in_half_open("undercompaction.damping", damping, 0.0, 1.0);
    check::in_open("undercompaction.platen_step", platen_step, 0.0, 0.5);
    check::non_negative("undercompaction.gravity", gravity);
    check::in_open("undercompaction.loose_solid_fraction", loose_solid_fraction, 0.0, 0.55);
    if (threads < 1) throw invalid_parameter("undercompaction.threads", threads, ">= 1");
    if (2.0 * size_distribution.d_max() >= width)
      throw invalid_parameter("undercompaction.width", width,
                              "> 2 x the largest particle diameter (" +
                                  std::to_string(2.0 * size_distribution.d_max()) + " m)");
    // The solid area of the stratified sizes the sample gets (psd::counts).
    const auto counts = size_distribution.counts(particles, 2);
    double solid = 0;
    for (std::size_t k = 0; k < counts.size(); ++k)
      solid += static_cast<double>(counts[k]) * std::numbers::pi * 0.25 *
               size_distribution.diameters()[k] * size_distribution.diameters()[k];
    if (!(solid < 0.9 * width * height))
      throw invalid_parameter("undercompaction.particles", static_cast<double>(particles),
                              "a count whose solid area (" + std::to_string(solid) +
                                  " m^2) is below 0.9 x the sample area (" +
                                  std::to_string(width * height) + " m^2)");
  }

  /// The number of layers the sample is built in: `layers`, or fewer when the sample is
  /// lower than layers x min_layer_thickness largest diameters (at least 1).
  std::size_t layer_count() const noexcept {
    const double fit = std::floor(height / (min_layer_thickness * size_distribution.d_max()));
    if (!(fit >= 1.0)) return 1;
    return fit < static_cast<double>(layers) ? static_cast<std::size_t>(fit) : layers;
  }

  /// Under-compaction U_n of layer n (1-based, of layer_count()) under the nonlinear criterion.
  double undercompaction(std::size_t n) const noexcept {
    const std::size_t count = layer_count();
    if (count == 1) return undercompaction_top;
    const double x = static_cast<double>(n - 1) / static_cast<double>(count - 1);
    return undercompaction_top +
           (undercompaction_bottom - undercompaction_top) * std::pow(1.0 - x, criterion_exponent);
  }
};

/// Result of the multilayer under-compaction method.
struct undercompaction_result {
  packing<dim2> sample;               ///< the packing, region [0, W] x [0, H]
  std::vector<double> layer_heights;  ///< platen height y_n at which each layer was held (m)
  /// Largest overlap (max_overlap_ratio(), floor, side walls and platen included) when each
  /// layer came to rest under its platen (-).
  std::vector<double> layer_max_overlap;
  std::uint64_t steps = 0;  ///< time steps taken
};

namespace detail {

// Random sequential addition of discs (largest first) in [x0, x1] x [y0, y0 + h] without
// overlap, with each other and with the fixed discs (centres fixed_pos, radii fixed_r: the
// discs of the layers below that reach above y0); the strip grows by 10 % when a disc finds
// no place after many attempts.
template <class Rng>
std::vector<Eigen::Vector2d> place_loose(std::vector<double> radii, double x0, double x1, double y0,
                                         double& h, Rng& rng,
                                         const std::vector<Eigen::Vector2d>& fixed_pos = {},
                                         const std::vector<double>& fixed_r = {}) {
  if (fixed_pos.size() != fixed_r.size())
    throw invalid_parameter("place_loose.fixed_r.size", static_cast<double>(fixed_r.size()),
                            "the size of fixed_pos (" + std::to_string(fixed_pos.size()) + ")");
  const std::size_t n = radii.size();
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return radii[a] > radii[b]; });
  // The fixed discs follow the new ones in pos and radii, placed from the start.
  radii.insert(radii.end(), fixed_r.begin(), fixed_r.end());
  const double rmax = *std::max_element(radii.begin(), radii.end());
  const double cell = 2.0 * rmax;
  const int nx = std::max(1, static_cast<int>((x1 - x0) / cell));
  std::vector<Eigen::Vector2d> pos(n, Eigen::Vector2d::Zero());
  pos.insert(pos.end(), fixed_pos.begin(), fixed_pos.end());
  std::vector<std::vector<std::size_t>> grid;
  int ny = 0;
  auto rebuild_grid = [&](const std::vector<std::size_t>& placed) {
    ny = std::max(1, static_cast<int>(h / cell) + 1);
    grid.assign(static_cast<std::size_t>(nx * ny), {});
    for (std::size_t k : placed) {
      const int i = std::clamp(static_cast<int>((pos[k][0] - x0) / (x1 - x0) * nx), 0, nx - 1);
      const int j = std::clamp(static_cast<int>((pos[k][1] - y0) / cell), 0, ny - 1);
      grid[static_cast<std::size_t>(j * nx + i)].push_back(k);
    }
  };
  std::vector<std::size_t> placed;
  for (std::size_t k = n; k < radii.size(); ++k) placed.push_back(k);
  rebuild_grid(placed);
  for (std::size_t k : order) {
    const double r = radii[k];
    bool ok = false;
    for (int attempt = 0; !ok; ++attempt) {
      if (attempt > 0 && attempt % 2000 == 0) {
        h *= 1.1;
        rebuild_grid(placed);
      }
      // y is drawn before x; two draws in one argument list would leave the order to the
      // compiler.
      const double uy = uniform_01(rng);
      const double ux = uniform_01(rng);
      const Eigen::Vector2d c(x0 + r + ux * (x1 - x0 - 2 * r), y0 + r + uy * (h - 2 * r));
      const int ci = std::clamp(static_cast<int>((c[0] - x0) / (x1 - x0) * nx), 0, nx - 1);
      const int cj = std::clamp(static_cast<int>((c[1] - y0) / cell), 0, ny - 1);
      ok = true;
      for (int j = std::max(0, cj - 1); ok && j <= std::min(ny - 1, cj + 1); ++j)
        for (int i = std::max(0, ci - 1); ok && i <= std::min(nx - 1, ci + 1); ++i)
          for (std::size_t o : grid[static_cast<std::size_t>(j * nx + i)])
            if ((pos[o] - c).squaredNorm() < (radii[o] + r) * (radii[o] + r)) {
              ok = false;
              break;
            }
      if (ok) {
        pos[k] = c;
        placed.push_back(k);
        grid[static_cast<std::size_t>(cj * nx + ci)].push_back(k);
      }
    }
  }
  pos.resize(n);
  return pos;
}

// The radii of each layer (m): the sizes stratified over the whole sample (psd::counts of
// all the particles), dealt to the layers largest first in a snake order (layer 1 to N, then
// N to 1, ...), so that every layer carries the PSD and the layers' solid areas differ by
// less than one disc of each size. Stratifying each layer on its own would round the counts
// of a layer of a few tens of discs: with the paper's 15 sizes, every size expected 0.5 to 1
// times per layer is rounded up, and a 150-disc sample of 30-disc layers got 9 % more solid
// area than the PSD gives it (solid fraction 0.914 of the sample instead of 0.84, denser than
// a random packing of discs can be without overlaps of a third of a radius).
inline std::vector<std::vector<double>> layer_radii(const psd& d, std::size_t particles,
                                                    std::size_t layers) {
  const auto counts = d.counts(particles, 2);
  std::vector<std::vector<double>> out(layers);
  std::size_t k = 0;
  for (std::size_t s = counts.size(); s-- > 0;)
    for (std::size_t c = 0; c < counts[s]; ++c, ++k) {
      const std::size_t round = k / layers, at = k % layers;
      out[round % 2 == 0 ? at : layers - 1 - at].push_back(0.5 * d.diameters()[s]);
    }
  return out;
}

// The order in which the discs of a layer get their ids (and slots): rows of height `row`
// from y0 upwards, left to right within a row. The engine visits contacts and bonds in
// id order, so ids that follow space keep the particles a pair reads close in memory
// (docs/performance.md, "Particle order"); the random order of place_loose would scatter
// them over the whole layer.
inline std::vector<std::size_t> spatial_order(const std::vector<Eigen::Vector2d>& pos, double y0,
                                              double row) {
  std::vector<std::size_t> order(pos.size());
  std::vector<long long> band(pos.size());
  for (std::size_t k = 0; k < pos.size(); ++k) {
    order[k] = k;
    band[k] = static_cast<long long>(std::floor((pos[k][1] - y0) / row));
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return band[a] != band[b] ? band[a] < band[b] : pos[a][0] < pos[b][0];
  });
  return order;
}

}  // namespace detail

/// Builds a uniform rectangular 2D sample by the multilayer under-compaction method.
/// \param report optional callback receiving one line per finished layer.
inline undercompaction_result multilayer_undercompaction(
    const undercompaction_params& p, const std::function<void(const std::string&)>& report = {}) {
  p.validate();
  using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                           integrate::local_damping>;
  using vec = dim2::vec;
  contact::linear_params lp;
  lp.kn = p.stiffness;
  lp.ks = 0.5 * p.stiffness;
  lp.friction = p.friction;
  lp.normal_damping = 0.1;
  scene sim(lp, integrate::local_damping{p.damping});
  sim.set_threads(p.threads);
  const double W = p.width, H = p.height;
  sim.add_wall(scene::wall_type::plane(vec(0, 0), vec(0, 1)));   // floor
  sim.add_wall(scene::wall_type::plane(vec(0, 0), vec(1, 0)));   // left
  sim.add_wall(scene::wall_type::plane(vec(W, 0), vec(-1, 0)));  // right
  const std::size_t platen = sim.add_wall(scene::wall_type::plane(vec(0, H), vec(0, -1)));
  for (std::size_t k = 0; k < 3; ++k) sim.wall(k).area = k == 0 ? W : H;
  sim.set_gravity(vec(0, -p.gravity));
  sim.wall(platen).area = W;

  std::mt19937_64 rng(p.seed);
  const std::vector<std::vector<double>> layer_radii =
      detail::layer_radii(p.size_distribution, p.particles, p.layer_count());
  double total_solid = 0;
  for (const auto& layer : layer_radii)
    for (double r : layer) total_solid += std::numbers::pi * r * r;
  const double r_min = 0.5 * p.size_distribution.d_min();
  const double r_max = 0.5 * p.size_distribution.d_max();

  undercompaction_result out;
  double cum_solid = 0;
  double top = 0;  // current top of the packing (m)
  for (std::size_t n = 1; n <= p.layer_count(); ++n) {
    const auto& radii = layer_radii[n - 1];
    double solid = 0;
    for (double r : radii) solid += std::numbers::pi * r * r;
    cum_solid += solid;
    double h = solid / (W * p.loose_solid_fraction);
    // The discs below that reach above the placement strip's floor (a compacted layer
    // presses into its platen, so its top discs rise above the layer height).
    std::vector<vec> below_pos;
    std::vector<double> below_r;
    for (std::size_t k = 0; k < sim.particles().size(); ++k) {
      const vec x = sim.particles().positions()[k];
      const double r = sim.particles().radii()[k];
      if (x[1] + r > top) {
        below_pos.push_back(x);
        below_r.push_back(r);
      }
    }
    const auto pos = detail::place_loose(radii, 0.0, W, top, h, rng, below_pos, below_r);
    for (std::size_t k : detail::spatial_order(pos, top, 2.0 * r_max))
      sim.add_particle(pos[k], radii[k], p.density);
    const double target = H * cum_solid / total_solid * (1.0 + p.undercompaction(n));
    auto& pl = sim.wall(platen);
    pl.point = vec(0, std::max(top + h, target) + 0.5 * r_min);
    pl.velocity = vec::Zero();
    sim.set_domain(
        box<dim2>{vec(-r_max, -r_max), vec(W + r_max, std::max(H, top + h) * 1.5 + 4 * r_max)});
    sim.set_time_step_from_critical(0.5);
    const double speed = p.platen_step * r_min / sim.time_step();
    sim.wall(platen).velocity = vec(0, -speed);
    // The platen moves platen_step x r_min per step: twice the steps that takes, and 1000
    // more, bound the loop (a platen whose step is below its coordinate's resolution, or one
    // that the time step left behind, would otherwise never arrive).
    const double travel = sim.wall(platen).point[1] - target;
    const double max_steps = 2 * travel / (p.platen_step * r_min) + 1000;
    std::uint64_t layer_steps = 0;
    while (sim.wall(platen).point[1] > target) {
      if (!(static_cast<double>(layer_steps) < max_steps))
        throw error("lithodem: undercompaction layer " + std::to_string(n) +
                    ": the platen did not reach y = " + std::to_string(target) + " m within " +
                    std::to_string(layer_steps) +
                    " steps (it is at y = " + std::to_string(sim.wall(platen).point[1]) +
                    " m, moving undercompaction.platen_step x r_min = " +
                    std::to_string(p.platen_step * r_min) +
                    " m per step): raise undercompaction.platen_step");
      sim.step();
      ++out.steps;
      ++layer_steps;
    }
    sim.wall(platen).velocity = vec::Zero();
    sim.wall(platen).point[1] = target;
    sim.invalidate();
    const auto rest = equilibrate(sim, p.rest);
    out.steps += rest.steps;
    out.layer_heights.push_back(target);
    out.layer_max_overlap.push_back(
        max_overlap_ratio(packing_of(sim, box<dim2>{vec(0, 0), vec(W, target)}, p.density)));
    top = target;
    if (report) {
      report("undercompaction: layer " + std::to_string(n) + "/" + std::to_string(p.layer_count()) +
             " held at y = " + std::to_string(target) +
             " m (U = " + std::to_string(p.undercompaction(n)) + "), " +
             std::to_string(layer_steps) + " steps of platen travel, " +
             std::to_string(rest.steps) + " steps to rest, largest overlap " +
             std::to_string(out.layer_max_overlap.back()) + " x the smaller radius");
    }
  }
  out.sample = packing_of(sim, box<dim2>{vec(0, 0), vec(W, H)}, p.density);
  return out;
}

/// Brings a 2D packing, in the soft generation scene of the under-compaction method, to an
/// isotropic stress (Pa) between four servo-controlled walls, without gravity, and returns it
/// at rest, every wall within \p tolerance (relative) of the stress. consolidate() uses it to
/// hand a packing over to a stiffer law at the same dimensionless pressure stress / k_n, so
/// that the contact network survives the change of stiffness. \p report, if given, receives
/// a progress line every \p report_every steps (the largest relative wall-stress deviation
/// and the mechanical ratio): near jamming this stage can take hundreds of thousands of steps.
inline packing<dim2> compress_isotropic(const packing<dim2>& p, double stress,
                                        const undercompaction_params& gen = {},
                                        double mechanical_ratio = 1e-3,
                                        std::uint64_t max_steps = 2000000, double tolerance = 0.01,
                                        const std::function<void(const std::string&)>& report = {},
                                        std::uint64_t report_every = 100000) {
  check::positive("compress_isotropic.stress", stress);
  check::in_open("compress_isotropic.tolerance", tolerance, 0.0, 1.0);
  using scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                           integrate::local_damping>;
  using vec = dim2::vec;
  contact::linear_params lp;
  lp.kn = gen.stiffness;
  lp.ks = 0.5 * gen.stiffness;
  lp.friction = gen.friction;
  lp.normal_damping = 0.1;
  scene sim(lp, integrate::local_damping{gen.damping});
  sim.set_threads(gen.threads);
  add_to(sim, p);
  const vec lo = p.region.lo, hi = p.region.hi;
  const std::size_t walls[4] = {sim.add_wall(scene::wall_type::plane(lo, vec(0, 1))),
                                sim.add_wall(scene::wall_type::plane(hi, vec(0, -1))),
                                sim.add_wall(scene::wall_type::plane(lo, vec(1, 0))),
                                sim.add_wall(scene::wall_type::plane(hi, vec(-1, 0)))};
  const double rmax = *std::max_element(p.radii.begin(), p.radii.end());
  const double rmin = *std::min_element(p.radii.begin(), p.radii.end());
  const vec ext = hi - lo;
  sim.set_domain(box<dim2>{lo - 0.5 * ext - vec::Constant(2 * rmax),
                           hi + 0.5 * ext + vec::Constant(2 * rmax)});
  sim.set_time_step_from_critical(0.5);
  for (std::size_t k : walls) {
    auto& w = sim.wall(k);
    w.control = boundary::wall_control::servo;
    w.target_stress = stress;
    w.relaxation = 0.2;
    w.max_speed = 1e-4 * rmin / sim.time_step();
  }
  std::uint64_t steps = 0;
  for (;;) {
    sim.run(200);
    steps += 200;
    const double h = sim.wall(walls[1]).point[1] - sim.wall(walls[0]).point[1];
    const double w = sim.wall(walls[3]).point[0] - sim.wall(walls[2]).point[0];
    sim.wall(walls[0]).area = sim.wall(walls[1]).area = w;
    sim.wall(walls[2]).area = sim.wall(walls[3]).area = h;
    double worst = 0;
    for (std::size_t k : walls)
      worst = std::max(worst, std::abs(sim.wall(k).stress() - stress) / stress);
    const bool ok = worst <= tolerance;
    if (ok && sim.mechanical_ratio() < mechanical_ratio) break;
    if (report && report_every > 0 && steps / report_every != (steps - 200) / report_every) {
      report("pressure matching: " + std::to_string(steps) + " steps, walls within " +
             std::to_string(100 * worst) + " % of " + std::to_string(stress) + " Pa (goal " +
             std::to_string(100 * tolerance) + " %), mechanical ratio " +
             std::to_string(sim.mechanical_ratio()));
    }
    if (steps >= max_steps) {
      throw error("lithodem: compress_isotropic (pressure matching) did not reach " +
                  std::to_string(stress) +
                  " Pa at rest within max_steps = " + std::to_string(max_steps) +
                  " steps (walls within " + std::to_string(100 * worst) + " % of it, goal " +
                  std::to_string(100 * tolerance) + " %; mechanical ratio " +
                  std::to_string(sim.mechanical_ratio()) +
                  "): raise max_steps (consolidate(): consolidation.max_steps) or the tolerance "
                  "(consolidation.match_tolerance)");
    }
  }
  if (report)
    report("pressure matching: " + std::to_string(steps) + " steps to " + std::to_string(stress) +
           " Pa");
  const box<dim2> region{vec(sim.wall(walls[2]).point[0], sim.wall(walls[0]).point[1]),
                         vec(sim.wall(walls[3]).point[0], sim.wall(walls[1]).point[1])};
  return packing_of(sim, region, p.density);
}

}  // namespace lithodem::sample

#endif
