/// \file fitting.hpp
/// \brief Least-squares fits of the macro weathering laws to data: y = y0 a exp(-b t) (the form
/// of Eqs. (1)-(3)) and y = a + s t (the form of Eq. (4)).
///
/// Which constant comes out of an exponential fit depends on how the data are normalised and
/// which residual is minimised; the options make both explicit. The default, residuals of the
/// normalised values y/y0 with y0 the maximum of the data and the amplitude fixed at 1, is the
/// one that reproduces the paper's Eqs. (1) and (3) (docs/weathering.md lists all variants
/// against the printed constants).
///
/// Every fit reports its uncertainty beside its coefficients: the residual sum of squares, the
/// degrees of freedom n - p, R^2 and the standard errors of the coefficients from the Jacobian
/// at the optimum (least_squares_standard_errors()). A fit with fewer points than coefficients
/// is refused; one with exactly as many is exactly determined: it has no residual and no
/// standard errors (NaN), and exactly_determined() says so, for callers to print.
#ifndef LITHODEM_WEATHERING_FITTING_HPP
#define LITHODEM_WEATHERING_FITTING_HPP

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
#include <lithodem/weathering/macro_laws.hpp>
#include <lithodem/weathering/validity.hpp>
#include <span>
#include <string>
#include <vector>

namespace lithodem::weathering {

/// Standard errors of least-squares coefficients from the Jacobian J (n x p, d model / d
/// coefficient at the optimum) and the residual sum of squares rss: the square roots of the
/// diagonal of the linearised covariance s^2 (J^T J)^-1 with s^2 = rss/(n - p) (Seber & Wild
/// 2003, Nonlinear Regression, Sect. 2.1.2, Theorem 2.1 and Eq. (2.21) for s^2; for a linear
/// model J is the design matrix and this is the ordinary least-squares covariance). J is
/// column-scaled before the solve, so that coefficients of very different magnitudes do not
/// ruin the conditioning. NaN for every coefficient when n <= p (no residual to estimate s^2)
/// or when J is rank deficient (a coefficient the data do not determine).
inline Eigen::VectorXd least_squares_standard_errors(const Eigen::MatrixXd& jacobian, double rss) {
  const Eigen::Index n = jacobian.rows();
  const Eigen::Index p = jacobian.cols();
  Eigen::VectorXd se = Eigen::VectorXd::Constant(p, std::numeric_limits<double>::quiet_NaN());
  if (n <= p || !std::isfinite(rss) || !jacobian.allFinite()) return se;
  Eigen::VectorXd scale(p);
  for (Eigen::Index j = 0; j < p; ++j) {
    const double norm = jacobian.col(j).norm();
    if (!(norm > 0)) return se;
    scale[j] = 1.0 / norm;
  }
  const Eigen::MatrixXd js = jacobian * scale.asDiagonal();
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(js);
  if (qr.rank() < p) return se;
  // (Js^T Js)^-1 with Js = Q R P^T is P R^-1 R^-T P^T.
  const Eigen::MatrixXd r =
      qr.matrixR().topLeftCorner(p, p).template triangularView<Eigen::Upper>();
  const Eigen::MatrixXd r_inv =
      r.template triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cov_scaled =
      qr.colsPermutation() * (r_inv * r_inv.transpose()) * qr.colsPermutation().transpose();
  const double s2 = rss / static_cast<double>(n - p);
  for (Eigen::Index j = 0; j < p; ++j) se[j] = std::sqrt(s2 * cov_scaled(j, j)) * scale[j];
  return se;
}

/// Goodness of a least-squares fit in the space of its residuals.
struct fit_statistics {
  double rss = std::numeric_limits<double>::quiet_NaN();  ///< residual sum of squares
  std::size_t points = 0;                                 ///< n, number of data points
  std::size_t parameters = 0;                             ///< p, number of fitted coefficients
  /// R^2 = 1 - rss/(total sum of squares about the mean); NaN when exactly determined.
  double r_squared = std::numeric_limits<double>::quiet_NaN();

  /// Degrees of freedom n - p of the residual.
  std::size_t dof() const noexcept { return points - parameters; }
  /// True when n = p: the curve passes through every point, with no residual and no standard
  /// errors; callers print "exactly determined: no residual, no standard errors".
  bool exactly_determined() const noexcept { return points == parameters; }
  /// s^2 = rss/(n - p), NaN when exactly determined.
  double residual_variance() const noexcept {
    return dof() > 0 ? rss / static_cast<double>(dof()) : std::numeric_limits<double>::quiet_NaN();
  }
};

/// Where the residuals of an exponential fit are taken.
enum class residual_space : std::uint8_t {
  linear,       ///< sum (y_i/y0 - a exp(-b t_i))^2: nonlinear least squares, the default
  logarithmic,  ///< sum (ln(y_i/y0) - ln a + b t_i)^2: linear regression of ln y (Excel
                ///< "trendline")
};

/// Options of fit_exponential_decay.
struct decay_fit_options {
  residual_space residual = residual_space::linear;  ///< residual to minimise
  bool free_amplitude = false;  ///< fit a too; otherwise a = 1 (the law passes through y0 at t = 0)
  /// Normaliser y0 (units of y). NaN: the maximum of the data, the paper's "maximum strength".
  double reference = std::numeric_limits<double>::quiet_NaN();
};

/// Result of fit_exponential_decay: y(t) = reference * amplitude * exp(-rate t).
struct decay_fit {
  double amplitude = 1.0;     ///< a (-); 1 when the amplitude is fixed
  double rate = 0.0;          ///< b (1/s)
  double reference = 0.0;     ///< y0 used to normalise (units of y)
  double rms_residual = 0.0;  ///< sqrt(mean squared residual) in the chosen residual space
  std::size_t points = 0;     ///< number of data points
  time_range data_span;       ///< [0, largest t]: where the fit is supported by data
  /// rss, dof and R^2 in the chosen residual space (of y/y0, or of ln(y/y0)).
  fit_statistics statistics;
  /// Standard error of rate (1/s); NaN when exactly determined.
  double rate_standard_error = std::numeric_limits<double>::quiet_NaN();
  /// Standard error of amplitude (-); NaN when exactly determined or when the amplitude is fixed.
  double amplitude_standard_error = std::numeric_limits<double>::quiet_NaN();

  /// b per ka (1/ka).
  double rate_per_ka() const noexcept { return rate * units::ka; }
  /// The fitted value at t = 0, reference * amplitude (units of y).
  double unweathered_value() const noexcept { return reference * amplitude; }
  /// The fitted curve at t (s), units of y.
  double predict(double t) const noexcept { return reference * amplitude * std::exp(-rate * t); }
  /// The fit as a law y/y(0) = exp(-b t), valid on data_span. With a free amplitude the law's
  /// normaliser is unweathered_value(), not reference.
  exponential_decay_law law(std::string label) const {
    return exponential_decay_law(std::move(label), rate, data_span);
  }
};

/// Result of fit_linear: y(t) = intercept + slope t.
struct linear_fit {
  double intercept = 0.0;     ///< a (units of y)
  double slope = 0.0;         ///< s (units of y per s)
  double rms_residual = 0.0;  ///< sqrt(mean squared residual)
  std::size_t points = 0;     ///< number of data points
  time_range data_span;       ///< [smallest t, largest t]
  fit_statistics statistics;  ///< rss (units of y squared), dof and R^2
  /// Standard error of intercept (units of y); NaN when exactly determined (two points).
  double intercept_standard_error = std::numeric_limits<double>::quiet_NaN();
  /// Standard error of slope (units of y per s); NaN when exactly determined.
  double slope_standard_error = std::numeric_limits<double>::quiet_NaN();

  /// s per ka.
  double slope_per_ka() const noexcept { return slope * units::ka; }
  /// The fit as a law valid on data_span.
  linear_law law(std::string label) const {
    return linear_law(std::move(label), intercept, slope, data_span);
  }
};

namespace detail {

inline void check_series(std::span<const double> t, std::span<const double> y, std::size_t min_n,
                         bool positive_y) {
  if (t.size() != y.size())
    throw invalid_parameter("fit: y.size()", static_cast<double>(y.size()),
                            "equal to t.size() = " + std::to_string(t.size()));
  if (t.size() < min_n)
    throw invalid_parameter("fit: number of points", static_cast<double>(t.size()),
                            ">= " + std::to_string(min_n) +
                                " (the number of fitted coefficients; fewer points do not "
                                "determine them)");
  for (std::size_t i = 0; i < t.size(); ++i) {
    check::non_negative("fit: t[" + std::to_string(i) + "] (s)", t[i]);
    if (positive_y) check::positive("fit: y[" + std::to_string(i) + "]", y[i]);
    else check::finite("fit: y[" + std::to_string(i) + "]", y[i]);
  }
}

inline double r_squared(std::span<const double> y, double rss) {
  double m = 0.0;
  for (double v : y) m += v;
  m /= static_cast<double>(y.size());
  double st = 0.0;
  for (double v : y) st += (v - m) * (v - m);
  return st > 0 ? 1.0 - rss / st : std::numeric_limits<double>::quiet_NaN();
}

/// Minimises a profile S(beta) on beta >= 0 given its derivative g(beta) (scaled rate).
/// Scans a geometric grid to bracket the global minimum, then solves g = 0 there to full
/// precision with Boost's TOMS 748 (falls back on Boost's Brent minimiser when g does not change
/// sign in the bracket). The grid is there because S need not be unimodal in beta over twelve
/// decades (with a free amplitude, a fast decay that fits only the first point is a second
/// local minimum), and because it needs no starting guess.
template <class S, class G>
double minimise_rate(const S& s, const G& g) {
  constexpr int n = 601;
  constexpr double lo = 1e-8;
  constexpr double hi = 1e4;  // exp(-1e4) underflows: any faster decay is indistinguishable
  std::vector<double> beta(n + 1);
  beta[0] = 0.0;
  for (int k = 0; k < n; ++k) beta[k + 1] = lo * std::pow(hi / lo, double(k) / (n - 1));
  std::size_t best = 0;
  double best_s = s(0.0);
  for (std::size_t k = 1; k < beta.size(); ++k) {
    const double v = s(beta[k]);
    if (v < best_s) {
      best_s = v;
      best = k;
    }
  }
  if (best == beta.size() - 1)
    throw lithodem::error("lithodem: fit_exponential_decay: the best decay rate exceeds " +
                          std::to_string(hi) +
                          " per time span of the data; the data do not follow exp(-b t)");
  if (best == 0) return 0.0;  // no decay: S grows from b = 0
  const double a = beta[best - 1];
  const double b = beta[best + 1];
  const double ga = g(a);
  const double gb = g(b);
  if (ga < 0 && gb > 0) {
    std::uintmax_t iters = 200;
    const auto r =
        boost::math::tools::toms748_solve(g, a, b, ga, gb,
                                          boost::math::tools::eps_tolerance<double>(52), iters);
    return 0.5 * (r.first + r.second);
  }
  return boost::math::tools::brent_find_minima(s, a, b, std::numeric_limits<double>::digits).first;
}

}  // namespace detail

/// Fits y = y0 a exp(-b t) by least squares.
/// \param t   weathering times (s), finite and >= 0, at least one > 0.
/// \param y   observed values (any unit), finite and > 0.
/// \param opt normalisation, residual space and whether a is fitted.
/// \throws invalid_parameter on malformed data, lithodem::error when the data do not decay.
inline decay_fit fit_exponential_decay(std::span<const double> t, std::span<const double> y,
                                       const decay_fit_options& opt = {}) {
  detail::check_series(t, y, opt.free_amplitude ? 2 : 1, true);
  const std::size_t n = t.size();
  double y0 = opt.reference;
  if (std::isnan(y0)) {
    y0 = *std::max_element(y.begin(), y.end());
  } else {
    check::positive("decay_fit_options.reference", y0);
  }
  // Scale times by the largest one so that the rate searched for is of order one.
  const double t_scale = *std::max_element(t.begin(), t.end());
  if (!(t_scale > 0))
    throw invalid_parameter("fit: largest t (s)", t_scale, "> 0 (a rate needs a time span)");
  std::vector<double> tau(n), ny(n);
  for (std::size_t i = 0; i < n; ++i) {
    tau[i] = t[i] / t_scale;
    ny[i] = y[i] / y0;
  }

  decay_fit fit;
  fit.reference = y0;
  fit.points = n;
  fit.statistics.points = n;
  fit.statistics.parameters = opt.free_amplitude ? 2 : 1;
  fit.data_span = time_range{0.0, t_scale, false};
  double beta = 0.0;
  double amp = 1.0;

  if (opt.residual == residual_space::logarithmic) {
    // ln(y/y0) = ln a - beta tau: linear regression, through the origin when a = 1.
    std::vector<double> ly(n);
    for (std::size_t i = 0; i < n; ++i) ly[i] = std::log(ny[i]);
    if (!opt.free_amplitude) {
      double stl = 0.0;
      double stt = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        stl += tau[i] * ly[i];
        stt += tau[i] * tau[i];
      }
      beta = -stl / stt;
    } else {
      double tm = 0.0;
      double lm = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        tm += tau[i];
        lm += ly[i];
      }
      tm /= double(n);
      lm /= double(n);
      double sxy = 0.0;
      double sxx = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        sxy += (tau[i] - tm) * (ly[i] - lm);
        sxx += (tau[i] - tm) * (tau[i] - tm);
      }
      if (!(sxx > 0))
        throw invalid_parameter("fit: spread of t (s^2)", sxx, "> 0 (two distinct times)");
      beta = -sxy / sxx;
      amp = std::exp(lm + beta * tm);
    }
    double ss = 0.0;
    Eigen::MatrixXd jac(n, opt.free_amplitude ? 2 : 1);
    for (std::size_t i = 0; i < n; ++i) {
      const double r = ly[i] - std::log(amp) + beta * tau[i];
      ss += r * r;
      const auto row = static_cast<Eigen::Index>(i);
      jac(row, 0) = -tau[i];                    // d(ln a - beta tau)/d beta
      if (opt.free_amplitude) jac(row, 1) = 1;  // d(ln a - beta tau)/d ln a
    }
    fit.rms_residual = std::sqrt(ss / double(n));
    fit.statistics.rss = ss;
    fit.statistics.r_squared = fit.statistics.exactly_determined()
                                   ? std::numeric_limits<double>::quiet_NaN()
                                   : detail::r_squared(ly, ss);
    const Eigen::VectorXd se = least_squares_standard_errors(jac, ss);
    fit.rate_standard_error = se[0] / t_scale;
    if (opt.free_amplitude) fit.amplitude_standard_error = amp * se[1];  // delta method, a = e^ln a
  } else {
    // Optimal amplitude for a given rate (linear in a), so that only the rate is searched.
    auto amplitude = [&](double b) {
      if (!opt.free_amplitude) return 1.0;
      double num = 0.0;
      double den = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double e = std::exp(-b * tau[i]);
        num += ny[i] * e;
        den += e * e;
      }
      return num / den;
    };
    auto sum_sq = [&](double b) {
      const double a = amplitude(b);
      double ss = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double r = a * std::exp(-b * tau[i]) - ny[i];
        ss += r * r;
      }
      return ss;
    };
    // dS/dbeta at the optimal a (the a-derivative vanishes there, so it drops out).
    auto d_sum_sq = [&](double b) {
      const double a = amplitude(b);
      double d = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double e = std::exp(-b * tau[i]);
        d += -2.0 * a * tau[i] * e * (a * e - ny[i]);
      }
      return d;
    };
    beta = detail::minimise_rate(sum_sq, d_sum_sq);
    amp = amplitude(beta);
    const double ss = sum_sq(beta);
    fit.rms_residual = std::sqrt(ss / double(n));
    Eigen::MatrixXd jac(n, opt.free_amplitude ? 2 : 1);
    for (std::size_t i = 0; i < n; ++i) {
      const double e = std::exp(-beta * tau[i]);
      const auto row = static_cast<Eigen::Index>(i);
      jac(row, 0) = -amp * tau[i] * e;          // d(a e^{-beta tau})/d beta
      if (opt.free_amplitude) jac(row, 1) = e;  // d(a e^{-beta tau})/d a
    }
    fit.statistics.rss = ss;
    fit.statistics.r_squared = fit.statistics.exactly_determined()
                                   ? std::numeric_limits<double>::quiet_NaN()
                                   : detail::r_squared(ny, ss);
    const Eigen::VectorXd se = least_squares_standard_errors(jac, ss);
    fit.rate_standard_error = se[0] / t_scale;
    if (opt.free_amplitude) fit.amplitude_standard_error = se[1];
  }
  fit.rate = beta / t_scale;
  fit.amplitude = amp;
  return fit;
}

/// Fits y = a + s t by ordinary least squares.
/// \param t times (s), finite and >= 0, at least two distinct.
/// \param y values, finite.
inline linear_fit fit_linear(std::span<const double> t, std::span<const double> y) {
  detail::check_series(t, y, 2, false);
  const std::size_t n = t.size();
  double tm = 0.0;
  double ym = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    tm += t[i];
    ym += y[i];
  }
  tm /= double(n);
  ym /= double(n);
  double sxy = 0.0;
  double sxx = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxy += (t[i] - tm) * (y[i] - ym);
    sxx += (t[i] - tm) * (t[i] - tm);
  }
  if (!(sxx > 0))
    throw invalid_parameter("fit: spread of t (s^2)", sxx, "> 0 (two distinct times)");
  linear_fit fit;
  fit.slope = sxy / sxx;
  fit.intercept = ym - fit.slope * tm;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = fit.intercept + fit.slope * t[i] - y[i];
    ss += r * r;
  }
  fit.rms_residual = std::sqrt(ss / double(n));
  fit.points = n;
  fit.statistics = {ss, n, 2, std::numeric_limits<double>::quiet_NaN()};
  if (!fit.statistics.exactly_determined()) fit.statistics.r_squared = detail::r_squared(y, ss);
  // Ordinary least squares: se(s)^2 = s^2/Sxx, se(a)^2 = s^2 (1/n + tm^2/Sxx), the closed form
  // of s^2 (J^T J)^-1 for J = [1, t] (least_squares_standard_errors); NaN for two points.
  const double s2 = fit.statistics.residual_variance();
  fit.slope_standard_error = std::sqrt(s2 / sxx);
  fit.intercept_standard_error = std::sqrt(s2 * (1.0 / double(n) + tm * tm / sxx));
  fit.data_span = time_range{*std::min_element(t.begin(), t.end()),
                             *std::max_element(t.begin(), t.end()), false};
  return fit;
}

}  // namespace lithodem::weathering

#endif
