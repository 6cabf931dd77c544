// Least-squares fits of the functional forms of the macro-micro relations, Eqs. (5)-(10) of
// the weathering paper (section 3.3), to the points of a parametric DEM study
// (examples/calibrate). Each form is linear in all but at most one coefficient; that one is
// found by a one-dimensional search over the residual of the linear solve (variable projection)
// on a bracketing interval: a 2000-point grid, because that residual has several local minima
// and poles across the interval (the pole p_E of Eq. (5) sweeps past the data), and needs no
// starting guess; then Boost.Math's Brent minimiser around the grid's best point; then Eigen's
// Levenberg-Marquardt (MINPACK lmder, unsupported/Eigen/NonLinearOptimization) on all the
// coefficients at once with the analytic Jacobian, which takes the optimum from the 1-D search's
// sqrt(machine epsilon), where the residual is flat, to full precision. An optimum on the
// interval's end is flagged.
//
// Each fit reports, beside its coefficients, the residual sum of squares, the degrees of freedom
// n - p, R^2 and the standard errors of all its coefficients (quality::standard_errors, in the
// order of the coefficients), from the Jacobian of the full model at the optimum
// (lithodem::weathering::least_squares_standard_errors: s^2 (J^T J)^-1, s^2 = rss/(n - p)).
// Fewer points than coefficients are refused; exactly as many give an exactly determined fit
// (quality::exactly_determined()): no residual, no R^2, no standard errors (NaN).
//
//   (5)  E/kn = (c_E/d50) (r - q_E)/(r - p_E), r = ks/kn: for fixed p_E, linear in
//        A = c_E/d50 and B = -A q_E with the regressors r/(r - p_E) and 1/(r - p_E)
//   (6)  nu = (a - b r)/(1 + c r): for fixed c, linear in a and b
//   (7)  sigma_t = Rt/(c_t d50^2): a line through the origin
//   (9)  sigma_c d50^2/Rt = k_0 - k_1 ln(Rt/Rc): a line in ln(Rt/Rc)
#ifndef LITHODEM_EXAMPLES_CALIBRATE_RELATION_FITS_HPP
#define LITHODEM_EXAMPLES_CALIBRATE_RELATION_FITS_HPP

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>
#include <vector>

// The *_single twin of calibrate builds against the generated single header only.
#ifdef LITHODEM_SINGLE_HEADER
#include <lithodem.hpp>
#else
#include <lithodem/weathering/fitting.hpp>
#endif

namespace relation_fits {

/// Fit quality in the space of the fitted quantity.
struct quality {
  double rms = 0;           ///< root-mean-square residual (units of the fitted quantity)
  double rms_relative = 0;  ///< root-mean-square of residual / value (-)
  double r_squared = 0;     ///< coefficient of determination (-); NaN when exactly determined
  std::size_t points = 0;   ///< n
  double rss = 0;           ///< residual sum of squares (units of the fitted quantity squared)
  std::size_t dof = 0;      ///< degrees of freedom n - p
  /// Standard errors of the fit's coefficients, in the order they are listed in the fit; NaN
  /// when exactly determined.
  std::vector<double> standard_errors;

  /// n = p: the curve passes through every point; there is no residual to judge it by.
  bool exactly_determined() const noexcept { return dof == 0; }
};

/// The line a program prints for a fit's uncertainty: the standard errors of the coefficients
/// (named by `names`, in their order), RSS, dof and R^2; or, for n = p, "exactly determined: no
/// residual, no standard errors".
inline std::string describe(const quality& q, const std::vector<std::string>& names = {}) {
  if (q.exactly_determined())
    return "exactly determined: no residual, no standard errors (" + std::to_string(q.points) +
           " points for as many coefficients)";
  std::string s;
  char buf[160];
  for (std::size_t j = 0; j < names.size() && j < q.standard_errors.size(); ++j) {
    std::snprintf(buf, sizeof buf, "%sse(%s) = %.3g", j ? ", " : "standard errors ",
                  names[j].c_str(), q.standard_errors[j]);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, "%sRSS = %.4g, dof = %zu, R^2 = %.4f", s.empty() ? "" : "; ",
                q.rss, q.dof, q.r_squared);
  return s + buf;
}

namespace detail {

inline void check(const std::vector<double>& x, const std::vector<double>& y, std::size_t min_n,
                  const char* what) {
  if (x.size() != y.size())
    throw std::invalid_argument(std::string(what) + ": x and y have different lengths");
  if (x.size() < min_n)
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(x.size()) +
                                " points, at least " + std::to_string(min_n) + " needed");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument(std::string(what) + ": point " + std::to_string(i) +
                                  " is not finite");
}

// Fit quality and the standard errors from the Jacobian rows jac(x) (d f/d coefficient at x).
template <class F, class J>
quality quality_of(const std::vector<double>& x, const std::vector<double>& y, F&& f, J&& jac,
                   std::size_t p) {
  quality q;
  q.points = x.size();
  q.dof = x.size() - p;
  double ym = 0;
  for (double v : y) ym += v;
  ym /= static_cast<double>(y.size());
  double ss = 0, st = 0, sr = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double e = f(x[i]) - y[i];
    ss += e * e;
    st += (y[i] - ym) * (y[i] - ym);
    if (y[i] != 0) sr += (e / y[i]) * (e / y[i]);
  }
  const double n = static_cast<double>(x.size());
  q.rms = std::sqrt(ss / n);
  q.rms_relative = std::sqrt(sr / n);
  q.rss = ss;
  q.r_squared = q.exactly_determined() ? std::numeric_limits<double>::quiet_NaN()
                : st > 0               ? 1 - ss / st
                                       : 1.0;
  Eigen::MatrixXd m(static_cast<Eigen::Index>(x.size()), static_cast<Eigen::Index>(p));
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::vector<double> row = jac(x[i]);
    for (std::size_t j = 0; j < p; ++j)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
  }
  const Eigen::VectorXd se = lithodem::weathering::least_squares_standard_errors(m, ss);
  q.standard_errors.assign(se.data(), se.data() + se.size());
  return q;
}

// Least squares y ~ alpha u + beta v (two regressors, no intercept); returns the residual
// sum of squares, +inf if singular.
inline double solve2(const std::vector<double>& u, const std::vector<double>& v,
                     const std::vector<double>& y, double& alpha, double& beta) {
  double uu = 0, uv = 0, vv = 0, uy = 0, vy = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    uu += u[i] * u[i];
    uv += u[i] * v[i];
    vv += v[i] * v[i];
    uy += u[i] * y[i];
    vy += v[i] * y[i];
  }
  const double det = uu * vv - uv * uv;
  if (!(std::abs(det) > 1e-300 * (uu * vv + 1e-300)))
    return std::numeric_limits<double>::infinity();
  alpha = (uy * vv - vy * uv) / det;
  beta = (vy * uu - uy * uv) / det;
  double ss = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double e = alpha * u[i] + beta * v[i] - y[i];
    ss += e * e;
  }
  return ss;
}

// Minimises f over [lo, hi]: a grid of n points brackets the global minimum (f has several
// local minima and poles on the interval), then Boost.Math's Brent minimiser refines it inside
// the two grid cells around the best point to full double precision.
template <class F>
double minimise(F&& f, double lo, double hi, int n = 2000) {
  double best = lo, fb = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const double x = lo + (hi - lo) * i / n;
    const double v = f(x);
    if (v < fb) fb = v, best = x;
  }
  const double a = std::max(lo, best - (hi - lo) / n), b = std::min(hi, best + (hi - lo) / n);
  std::uintmax_t iterations = 500;
  const auto [m, fm] =
      boost::math::tools::brent_find_minima([&](double x) { return f(x); }, a, b,
                                            std::numeric_limits<double>::digits, iterations);
  return fm <= fb ? m : best;
}

// Eigen's Levenberg-Marquardt functor for y ~ model(theta, x) with the analytic Jacobian.
template <class Model, class Jacobian>
struct lm_functor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  const std::vector<double>& x;
  const std::vector<double>& y;
  Model model;
  Jacobian jacobian;
  int p;
  int inputs() const { return p; }
  int values() const { return static_cast<int>(x.size()); }
  int operator()(const Eigen::VectorXd& theta, Eigen::VectorXd& f) const {
    for (std::size_t i = 0; i < x.size(); ++i)
      f[static_cast<Eigen::Index>(i)] = model(theta, x[i]) - y[i];
    return 0;
  }
  int df(const Eigen::VectorXd& theta, Eigen::MatrixXd& jac) const {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::vector<double> row = jacobian(theta, x[i]);
      for (int j = 0; j < p; ++j) jac(static_cast<Eigen::Index>(i), j) = row[j];
    }
    return 0;
  }
};

// Polishes theta (the variable-projection optimum) with Levenberg-Marquardt on all
// coefficients; keeps the polished point only when it is finite and its RSS is not larger.
template <class Model, class Jacobian>
Eigen::VectorXd polish(const std::vector<double>& x, const std::vector<double>& y,
                       Eigen::VectorXd theta, Model model, Jacobian jacobian) {
  lm_functor<Model, Jacobian> f{x, y, model, jacobian, static_cast<int>(theta.size())};
  auto rss = [&](const Eigen::VectorXd& t) {
    Eigen::VectorXd r(static_cast<Eigen::Index>(x.size()));
    f(t, r);
    return r.squaredNorm();
  };
  Eigen::VectorXd polished = theta;
  Eigen::LevenbergMarquardt<lm_functor<Model, Jacobian>> lm(f);
  lm.parameters.ftol = lm.parameters.xtol = std::numeric_limits<double>::epsilon();
  lm.parameters.maxfev = 200;
  lm.minimize(polished);
  const double before = rss(theta), after = rss(polished);
  return polished.allFinite() && std::isfinite(after) && after <= before ? polished : theta;
}

}  // namespace detail

/// Eq. (5) fitted: E/kn = (c/d50)(r - q)/(r - p).
struct modulus_fit {
  double c = 0, q = 0, p = 0;      ///< c_E (-), q_E, p_E
  double d50 = 0;                  ///< m
  bool p_at_search_bound = false;  ///< the optimum lies on the searched interval's end
  quality fit;                     ///< in E/kn (1/m); standard errors of c, q, p
  double se_c() const { return fit.standard_errors.at(0); }
  double se_q() const { return fit.standard_errors.at(1); }
  double se_p() const { return fit.standard_errors.at(2); }
  double operator()(double r) const { return c / d50 * (r - q) / (r - p); }
};

/// Fits Eq. (5) to (r_i, E_i/kn_i), at least three points with distinct r > 0. p is searched in
/// [p_lo, min r - margin] (the pole p must lie below the data).
inline modulus_fit fit_modulus(const std::vector<double>& r, const std::vector<double>& e_over_kn,
                               double d50, double p_lo = -20.0) {
  detail::check(r, e_over_kn, 3, "Eq. (5) fit");
  const double rmin = *std::min_element(r.begin(), r.end());
  const double margin = 0.02 * rmin;
  auto residual = [&](double p, double& A, double& B) {
    std::vector<double> u(r.size()), v(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) u[i] = r[i] / (r[i] - p), v[i] = 1 / (r[i] - p);
    return detail::solve2(u, v, e_over_kn, A, B);
  };
  double A = 0, B = 0;
  const double hi = rmin - margin;
  const double p = detail::minimise([&](double x) { return residual(x, A, B); }, p_lo, hi);
  residual(p, A, B);
  auto model = [d50](const Eigen::VectorXd& t, double x) {
    return t[0] / d50 * (x - t[1]) / (x - t[2]);
  };
  auto jacobian = [d50](const Eigen::VectorXd& t, double x) {
    const double k = t[0] / d50;
    return std::vector<double>{(x - t[1]) / ((x - t[2]) * d50), -k / (x - t[2]),
                               k * (x - t[1]) / ((x - t[2]) * (x - t[2]))};
  };
  Eigen::VectorXd theta(3);
  theta << A * d50, -B / A, p;
  // The polish may not move the pole above the data or below the searched interval.
  const Eigen::VectorXd polished = detail::polish(r, e_over_kn, theta, model, jacobian);
  if (polished[2] >= p_lo && polished[2] <= hi) theta = polished;
  modulus_fit f;
  f.d50 = d50;
  f.c = theta[0];
  f.q = theta[1];
  f.p = theta[2];
  f.p_at_search_bound = std::abs(p - p_lo) < 1e-6 * std::abs(p_lo) || std::abs(p - hi) < 1e-9;
  f.fit = detail::quality_of(
      r, e_over_kn, f, [&](double x) { return jacobian(theta, x); }, 3);
  return f;
}

/// Eq. (6) fitted: nu = (a - b r)/(1 + c r).
struct poisson_fit {
  double a = 0, b = 0, c = 0;
  bool c_at_search_bound = false;
  quality fit;  ///< in nu; standard errors of a, b, c
  double se_a() const { return fit.standard_errors.at(0); }
  double se_b() const { return fit.standard_errors.at(1); }
  double se_c() const { return fit.standard_errors.at(2); }
  double operator()(double r) const { return (a - b * r) / (1 + c * r); }
};

/// Fits Eq. (6) to (r_i, nu_i), at least three points with distinct r > 0; c is searched in
/// (-1/max r, c_hi].
inline poisson_fit fit_poisson(const std::vector<double>& r, const std::vector<double>& nu,
                               double c_hi = 50.0) {
  detail::check(r, nu, 3, "Eq. (6) fit");
  const double rmax = *std::max_element(r.begin(), r.end());
  auto residual = [&](double c, double& a, double& mb) {
    std::vector<double> u(r.size()), v(r.size());
    for (std::size_t i = 0; i < r.size(); ++i)
      u[i] = 1 / (1 + c * r[i]), v[i] = r[i] / (1 + c * r[i]);
    return detail::solve2(u, v, nu, a, mb);
  };
  double a = 0, mb = 0;
  const double lo = -0.95 / rmax;
  const double c = detail::minimise([&](double x) { return residual(x, a, mb); }, lo, c_hi);
  residual(c, a, mb);
  auto model = [](const Eigen::VectorXd& t, double x) {
    return (t[0] - t[1] * x) / (1 + t[2] * x);
  };
  auto jacobian = [](const Eigen::VectorXd& t, double x) {
    const double d = 1 + t[2] * x;
    return std::vector<double>{1 / d, -x / d, -x * (t[0] - t[1] * x) / (d * d)};
  };
  Eigen::VectorXd theta(3);
  theta << a, -mb, c;
  const Eigen::VectorXd polished = detail::polish(r, nu, theta, model, jacobian);
  if (polished[2] >= lo && polished[2] <= c_hi) theta = polished;
  poisson_fit f;
  f.a = theta[0];
  f.b = theta[1];
  f.c = theta[2];
  f.c_at_search_bound = std::abs(c - lo) < 1e-9 || std::abs(c - c_hi) < 1e-9 * c_hi;
  f.fit = detail::quality_of(
      r, nu, f, [&](double x) { return jacobian(theta, x); }, 3);
  return f;
}

/// Eq. (7) fitted: sigma_t = Rt/(c_t d50^2).
struct tensile_fit {
  double c = 0, d50 = 0;
  quality fit;  ///< in sigma_t (Pa); standard error of c
  double se_c() const { return fit.standard_errors.at(0); }
  double operator()(double rt) const { return rt / (c * d50 * d50); }
};

/// Fits Eq. (7) to (Rt_i, sigma_t_i), at least one point, by least squares through the origin.
inline tensile_fit fit_tensile(const std::vector<double>& rt, const std::vector<double>& sigma_t,
                               double d50) {
  detail::check(rt, sigma_t, 1, "Eq. (7) fit");
  double xy = 0, xx = 0;
  for (std::size_t i = 0; i < rt.size(); ++i) xy += rt[i] * sigma_t[i], xx += rt[i] * rt[i];
  if (!(xy > 0)) throw std::invalid_argument("Eq. (7) fit: the data do not give a positive slope");
  tensile_fit f;
  f.d50 = d50;
  f.c = xx / (xy * d50 * d50);
  f.fit = detail::quality_of(
      rt, sigma_t, f, [&](double x) { return std::vector<double>{-x / (f.c * f.c * d50 * d50)}; },
      1);
  return f;
}

/// Eq. (9) fitted: k d50^2 = sigma_c d50^2/Rt = k0 - k1 ln(Rt/Rc).
struct compressive_fit {
  double k0 = 0, k1 = 0;
  quality fit;  ///< in the space of k d50^2 against ln(Rt/Rc); standard errors of k0, k1
  double se_k0() const { return fit.standard_errors.at(0); }
  double se_k1() const { return fit.standard_errors.at(1); }
  double operator()(double ln_ratio) const { return k0 - k1 * ln_ratio; }
};

/// Fits Eq. (9) to (ln(Rt/Rc)_i, sigma_c_i d50^2/Rt_i), at least two distinct ratios.
inline compressive_fit fit_compressive(const std::vector<double>& ln_ratio,
                                       const std::vector<double>& k_d50sq) {
  detail::check(ln_ratio, k_d50sq, 2, "Eq. (9) fit");
  const double n = static_cast<double>(ln_ratio.size());
  double xm = 0, ym = 0;
  for (std::size_t i = 0; i < ln_ratio.size(); ++i) xm += ln_ratio[i], ym += k_d50sq[i];
  xm /= n;
  ym /= n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < ln_ratio.size(); ++i)
    sxy += (ln_ratio[i] - xm) * (k_d50sq[i] - ym), sxx += (ln_ratio[i] - xm) * (ln_ratio[i] - xm);
  if (!(sxx > 0)) throw std::invalid_argument("Eq. (9) fit: at least two distinct Rt/Rc needed");
  compressive_fit f;
  f.k1 = -sxy / sxx;
  f.k0 = ym + f.k1 * xm;
  f.fit = detail::quality_of(
      ln_ratio, k_d50sq, f,
      [](double x) {
    return std::vector<double>{1.0, -x};
      },
      2);
  return f;
}

}  // namespace relation_fits

#endif
