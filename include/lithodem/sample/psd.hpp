/// \file psd.hpp
/// \brief Particle size distributions: discrete sizes with mass fractions, generators, and
/// stratified sampling of radii.
///
/// A PSD is a set of diameters with the mass fraction of each. The mass-median diameter d50
/// is read off the cumulative "mass passing" curve by linear interpolation between the
/// sizes, the way a sieve curve is read. Sampling is stratified: the number of particles of
/// each size is the rounded expected number (largest-remainder rounding), so a sample of
/// N particles reproduces the PSD as closely as N allows, then the radii are shuffled.
///
/// The paper's PSD (section 3.2, Fig. 7; Jiang et al. 2013): 15 sizes between 0.5 and 2 mm,
/// average (mass-median) diameter 1.3 mm, and 10,000 discs fill 13.8 cm x 6.9 cm. The
/// figure's fractions are not available to us. No PSD linear in mass meets both facts (with
/// d50 = 1.3 mm, 10,000 such discs would fill the sample at porosity 0.135, denser than a
/// random 2D packing reaches), so paper_rock() reconstructs the fractions as the smoothest
/// profile that meets both: quadratic in the diameter, with d50 = 1.3 mm and the mean disc
/// area that fills the sample at porosity 0.16; see docs/samples.md.
#ifndef LITHODEM_SAMPLE_PSD_HPP
#define LITHODEM_SAMPLE_PSD_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/sample/random.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

namespace lithodem::sample {

/// A discrete particle size distribution.
class psd {
 public:
  /// A PSD from diameters (m, strictly increasing, > 0) and mass fractions (>= 0, normalised
  /// here). \throws invalid_parameter on bad input.
  psd(std::vector<double> diameters, std::vector<double> mass_fractions)
      : m_d(std::move(diameters)), m_f(std::move(mass_fractions)) {
    if (m_d.empty()) throw invalid_parameter("psd.diameters.size", 0, ">= 1");
    if (m_d.size() != m_f.size())
      throw invalid_parameter("psd.mass_fractions.size", static_cast<double>(m_f.size()),
                              "equal to the number of diameters (" + std::to_string(m_d.size()) +
                                  ")");
    double sum = 0;
    for (std::size_t k = 0; k < m_d.size(); ++k) {
      check::positive("psd.diameters[" + std::to_string(k) + "]", m_d[k]);
      if (k > 0 && !(m_d[k] > m_d[k - 1]))
        throw invalid_parameter("psd.diameters[" + std::to_string(k) + "]", m_d[k],
                                "> the previous diameter (" + std::to_string(m_d[k - 1]) + " m)");
      check::non_negative("psd.mass_fractions[" + std::to_string(k) + "]", m_f[k]);
      sum += m_f[k];
    }
    if (!(sum > 0)) throw invalid_parameter("psd.mass_fractions.sum", sum, "> 0");
    for (auto& f : m_f) f /= sum;
  }

  /// Mass fractions linear in the diameter over n_sizes evenly spaced sizes in
  /// [d_min, d_max], with the slope solved so that the mass-median diameter is d50.
  /// \throws invalid_parameter if d50 cannot be reached by a non-negative linear profile.
  static psd linear_in_mass(double d_min, double d_max, std::size_t n_sizes, double d50) {
    check::positive("psd.d_min", d_min);
    check::less_than("psd.d_min", d_min, "psd.d_max", d_max);
    if (n_sizes < 2) throw invalid_parameter("psd.n_sizes", static_cast<double>(n_sizes), ">= 2");
    std::vector<double> d(n_sizes);
    for (std::size_t k = 0; k < n_sizes; ++k)
      d[k] = d_min + (d_max - d_min) * static_cast<double>(k) / static_cast<double>(n_sizes - 1);
    const double mid = 0.5 * (d_min + d_max), half = 0.5 * (d_max - d_min);
    // f_k = 1 + s (d_k - mid)/half with s in [-1, 1] keeps every fraction >= 0; d50 grows
    // monotonically with s, so bisection finds it.
    auto make = [&](double s) {
      std::vector<double> f(n_sizes);
      for (std::size_t k = 0; k < n_sizes; ++k) f[k] = 1.0 + s * (d[k] - mid) / half;
      return psd(d, f);
    };
    const double lo_d50 = make(-1.0).mass_median(), hi_d50 = make(1.0).mass_median();
    if (!(d50 >= lo_d50 && d50 <= hi_d50)) {
      throw invalid_parameter("psd.d50", d50,
                              "[" + std::to_string(lo_d50) + ", " + std::to_string(hi_d50) +
                                  "] m (reachable by mass fractions linear in the diameter)");
    }
    double lo = -1.0, hi = 1.0;
    for (int it = 0; it < 200; ++it) {
      const double s = 0.5 * (lo + hi);
      (make(s).mass_median() < d50 ? lo : hi) = s;
    }
    return make(0.5 * (lo + hi));
  }

  /// Mass fractions quadratic in the diameter, f = 1 + s u + c (u^2 - <u^2>) with
  /// u = (d - mid)/half, over n_sizes evenly spaced sizes in [d_min, d_max], with (s, c)
  /// solved so that the mass-median diameter is d50 and the number-mean particle measure
  /// (disc area for dim 2, sphere volume for dim 3) equals mean_measure. c > 0 puts more mass
  /// at both ends (more small particles by number), c < 0 concentrates it in the middle.
  /// \throws invalid_parameter if no non-negative profile of this form meets both targets.
  static psd quadratic_in_mass(double d_min, double d_max, std::size_t n_sizes, double d50,
                               double mean_measure, int dim = 2) {
    check::positive("psd.d_min", d_min);
    check::less_than("psd.d_min", d_min, "psd.d_max", d_max);
    check::positive("psd.mean_measure", mean_measure);
    if (n_sizes < 3) throw invalid_parameter("psd.n_sizes", static_cast<double>(n_sizes), ">= 3");
    std::vector<double> d(n_sizes), u(n_sizes);
    double u2 = 0;
    for (std::size_t k = 0; k < n_sizes; ++k) {
      d[k] = d_min + (d_max - d_min) * static_cast<double>(k) / static_cast<double>(n_sizes - 1);
      u[k] = -1.0 + 2.0 * static_cast<double>(k) / static_cast<double>(n_sizes - 1);
      u2 += u[k] * u[k] / static_cast<double>(n_sizes);
    }
    auto fractions = [&](double s, double c) {
      std::vector<double> f(n_sizes);
      for (std::size_t k = 0; k < n_sizes; ++k) f[k] = 1.0 + s * u[k] + c * (u[k] * u[k] - u2);
      return f;
    };
    auto valid = [&](double s, double c) {
      for (double v : fractions(s, c))
        if (v < 0) return false;
      return true;
    };
    // For a curvature c, the slope range keeping f >= 0 and the slope that gives d50.
    auto slope_for = [&](double c, double& s_out) {
      double lo = -4, hi = 4;
      while (!valid(lo, c) && lo < 0) lo *= 0.5, lo = lo > -1e-9 ? 0.0 : lo;
      while (!valid(hi, c) && hi > 0) hi *= 0.5, hi = hi < 1e-9 ? 0.0 : hi;
      if (!valid(lo, c) || !valid(hi, c)) return false;
      // Tighten the bounds to the edge of validity.
      for (double* b : {&lo, &hi}) {
        double in = 0, out = *b * 2;
        if (valid(out, c)) {
          *b = out;
          continue;
        }
        for (int it = 0; it < 60; ++it) {
          const double m = 0.5 * (in + out);
          (valid(m, c) ? in : out) = m;
        }
        *b = in;
      }
      if (psd(d, fractions(lo, c)).mass_median() > d50 ||
          psd(d, fractions(hi, c)).mass_median() < d50)
        return false;
      for (int it = 0; it < 200; ++it) {
        const double m = 0.5 * (lo + hi);
        (psd(d, fractions(m, c)).mass_median() < d50 ? lo : hi) = m;
      }
      s_out = 0.5 * (lo + hi);
      return true;
    };
    auto measure_for = [&](double c, double& s) -> double {
      if (!slope_for(c, s)) return std::numeric_limits<double>::quiet_NaN();
      return psd(d, fractions(s, c)).mean_particle_measure(dim);
    };
    // The mean measure falls as c grows (more small particles); scan then bisect.
    double c_lo = -2, c_hi = 4, s = 0;
    std::vector<double> grid;
    for (double c = c_lo; c <= c_hi + 1e-12; c += 0.05) grid.push_back(c);
    double best_lo = std::numeric_limits<double>::quiet_NaN(), best_hi = best_lo;
    for (std::size_t k = 0; k + 1 < grid.size(); ++k) {
      double s1 = 0, s2 = 0;
      const double m1 = measure_for(grid[k], s1), m2 = measure_for(grid[k + 1], s2);
      if (std::isnan(m1) || std::isnan(m2)) continue;
      if ((m1 - mean_measure) * (m2 - mean_measure) <= 0) {
        best_lo = grid[k];
        best_hi = grid[k + 1];
        break;
      }
    }
    if (std::isnan(best_lo)) {
      throw invalid_parameter("psd.mean_measure", mean_measure,
                              "a mean particle measure reachable with d50 = " +
                                  std::to_string(d50) +
                                  " m by a non-negative quadratic mass profile");
    }
    const double m_lo = measure_for(best_lo, s);
    for (int it = 0; it < 100; ++it) {
      const double c = 0.5 * (best_lo + best_hi);
      const double m = measure_for(c, s);
      if ((m - mean_measure) * (m_lo - mean_measure) > 0) {
        best_lo = c;
      } else {
        best_hi = c;
      }
    }
    const double c = 0.5 * (best_lo + best_hi);
    measure_for(c, s);
    return psd(d, fractions(s, c));
  }

  /// The paper's PSD, reconstructed (see the file comment): 15 sizes in 0.5-2 mm with
  /// d50 = 1.3 mm, and a mean disc area such that the paper's 10,000 discs fill its
  /// 6.9 cm x 13.8 cm sample at porosity paper_porosity.
  static psd paper_rock() {
    const double area = 6.9 * units::cm * 13.8 * units::cm;
    return quadratic_in_mass(0.5 * units::mm, 2.0 * units::mm, 15, 1.3 * units::mm,
                             area * (1.0 - paper_porosity) / 10000.0, 2);
  }
  /// Porosity at which the reconstructed paper PSD fills the paper's sample with 10,000 discs:
  /// a dense but reachable 2D polydisperse packing (docs/samples.md).
  static constexpr double paper_porosity = 0.16;

  /// A single size.
  static psd monodisperse(double diameter) { return psd({diameter}, {1.0}); }

  /// Diameters (m), increasing.
  const std::vector<double>& diameters() const noexcept { return m_d; }
  /// Mass fractions (sum 1).
  const std::vector<double>& mass_fractions() const noexcept { return m_f; }
  /// Number of sizes.
  std::size_t size() const noexcept { return m_d.size(); }
  /// Smallest diameter (m).
  double d_min() const noexcept { return m_d.front(); }
  /// Largest diameter (m).
  double d_max() const noexcept { return m_d.back(); }

  /// Mass-median diameter (m): where the cumulative mass passing reaches 50 %, interpolated
  /// linearly between sizes.
  double mass_median() const noexcept { return mass_quantile(0.5); }

  /// Diameter (m) at which the cumulative mass passing reaches q in (0, 1].
  double mass_quantile(double q) const noexcept {
    double c = 0;
    for (std::size_t k = 0; k < m_d.size(); ++k) {
      const double next = c + m_f[k];
      if (next >= q) {
        if (k == 0) return m_d[0];
        return m_d[k - 1] + (q - c) / (next - c) * (m_d[k] - m_d[k - 1]);
      }
      c = next;
    }
    return m_d.back();
  }

  /// Number fractions for particles of dimension dim (mass of one particle ~ d^dim).
  std::vector<double> number_fractions(int dim) const {
    std::vector<double> n(m_d.size());
    double s = 0;
    for (std::size_t k = 0; k < m_d.size(); ++k) {
      n[k] = m_f[k] / std::pow(m_d[k], dim);
      s += n[k];
    }
    for (auto& v : n) v /= s;
    return n;
  }

  /// Expected solid area (2D) or volume (3D) of one particle (m^2 or m^3).
  double mean_particle_measure(int dim) const {
    const auto n = number_fractions(dim);
    double a = 0;
    for (std::size_t k = 0; k < m_d.size(); ++k) {
      const double r = 0.5 * m_d[k];
      a += n[k] * (dim == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r);
    }
    return a;
  }

  /// Particle counts per size for n particles (largest-remainder rounding of n x fraction).
  std::vector<std::size_t> counts(std::size_t n, int dim) const {
    const auto nf = number_fractions(dim);
    std::vector<std::size_t> c(nf.size());
    std::vector<std::pair<double, std::size_t>> rem(nf.size());
    std::size_t used = 0;
    for (std::size_t k = 0; k < nf.size(); ++k) {
      const double e = nf[k] * static_cast<double>(n);
      c[k] = static_cast<std::size_t>(std::floor(e));
      used += c[k];
      rem[k] = {e - std::floor(e), k};
    }
    std::sort(rem.begin(), rem.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    for (std::size_t k = 0; used < n; ++k, ++used) ++c[rem[k % rem.size()].second];
    return c;
  }

  /// n radii (m) with the stratified counts, in random order (sample::shuffle: the same order
  /// with every standard library).
  template <class Rng>
  std::vector<double> sample_radii(std::size_t n, int dim, Rng& rng) const {
    const auto c = counts(n, dim);
    std::vector<double> r;
    r.reserve(n);
    for (std::size_t k = 0; k < c.size(); ++k) r.insert(r.end(), c[k], 0.5 * m_d[k]);
    sample::shuffle(r.begin(), r.end(), rng);
    return r;
  }

  /// Mass-median diameter (m) of a set of radii (2D discs or 3D spheres), interpolated like
  /// mass_median() over the distinct sizes present.
  static double mass_median_of(const std::vector<double>& radii, int dim) {
    std::vector<double> r = radii;
    std::sort(r.begin(), r.end());
    std::vector<double> d, f;
    for (double v : r) {
      const double m = std::pow(v, dim);
      if (!d.empty() && std::abs(d.back() - 2 * v) <= 1e-12 * v) {
        f.back() += m;
      } else {
        d.push_back(2 * v);
        f.push_back(m);
      }
    }
    return psd(d, f).mass_median();
  }

 private:
  std::vector<double> m_d;
  std::vector<double> m_f;
};

}  // namespace lithodem::sample

#endif
