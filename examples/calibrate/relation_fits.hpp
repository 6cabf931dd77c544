// Least-squares fits of the functional forms of the macro-micro relations, Eqs. (5)-(10) of
// the weathering paper (section 3.3), to the points of a parametric DEM study
// (examples/calibrate). Each form is linear in all but at most one coefficient; that one is
// found by a one-dimensional search over the residual of the linear solve on a bracketing
// interval (a 2000-point grid, then golden-section refinement around its best point), so no
// starting guess is needed; an optimum on the interval's end is flagged.
//
//   (5)  E/kn = (c_E/d50) (r - q_E)/(r - p_E), r = ks/kn: for fixed p_E, linear in
//        A = c_E/d50 and B = -A q_E with the regressors r/(r - p_E) and 1/(r - p_E)
//   (6)  nu = (a - b r)/(1 + c r): for fixed c, linear in a and b
//   (7)  sigma_t = Rt/(c_t d50^2): a line through the origin
//   (9)  sigma_c d50^2/Rt = k_0 - k_1 ln(Rt/Rc): a line in ln(Rt/Rc)
#ifndef LITHODEM_EXAMPLES_CALIBRATE_RELATION_FITS_HPP
#define LITHODEM_EXAMPLES_CALIBRATE_RELATION_FITS_HPP

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace relation_fits {

/// Fit quality in the space of the fitted quantity.
struct quality {
  double rms = 0;           ///< root-mean-square residual (units of the fitted quantity)
  double rms_relative = 0;  ///< root-mean-square of residual / value (-)
  double r_squared = 0;     ///< coefficient of determination (-)
  std::size_t points = 0;
};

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

template <class F>
quality quality_of(const std::vector<double>& x, const std::vector<double>& y, F&& f) {
  quality q;
  q.points = x.size();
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
  q.r_squared = st > 0 ? 1 - ss / st : 1.0;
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

// Minimises f over [lo, hi]: a grid of n points, then golden-section refinement around the
// best grid point (the residuals of these forms are smooth in the searched coefficient).
template <class F>
double minimise(F&& f, double lo, double hi, int n = 2000) {
  double best = lo, fb = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= n; ++i) {
    const double x = lo + (hi - lo) * i / n;
    const double v = f(x);
    if (v < fb) fb = v, best = x;
  }
  double a = std::max(lo, best - (hi - lo) / n), b = std::min(hi, best + (hi - lo) / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - g * (b - a), d = a + g * (b - a), fc = f(c), fd = f(d);
  for (int it = 0; it < 200 && b - a > 1e-15 * (1 + std::abs(a)); ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - g * (b - a), fc = f(c);
    else a = c, c = d, fc = fd, d = a + g * (b - a), fd = f(d);
  }
  const double m = 0.5 * (a + b);
  return f(m) <= fb ? m : best;
}

}  // namespace detail

/// Eq. (5) fitted: E/kn = (c/d50)(r - q)/(r - p).
struct modulus_fit {
  double c = 0, q = 0, p = 0;      ///< c_E (-), q_E, p_E
  double d50 = 0;                  ///< m
  bool p_at_search_bound = false;  ///< the optimum lies on the searched interval's end
  quality fit;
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
  modulus_fit f;
  f.d50 = d50;
  f.p = p;
  f.c = A * d50;
  f.q = -B / A;
  f.p_at_search_bound = std::abs(p - p_lo) < 1e-6 * std::abs(p_lo) || std::abs(p - hi) < 1e-9;
  f.fit = detail::quality_of(r, e_over_kn, f);
  return f;
}

/// Eq. (6) fitted: nu = (a - b r)/(1 + c r).
struct poisson_fit {
  double a = 0, b = 0, c = 0;
  bool c_at_search_bound = false;
  quality fit;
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
  poisson_fit f;
  f.a = a;
  f.b = -mb;
  f.c = c;
  f.c_at_search_bound = std::abs(c - lo) < 1e-9 || std::abs(c - c_hi) < 1e-9 * c_hi;
  f.fit = detail::quality_of(r, nu, f);
  return f;
}

/// Eq. (7) fitted: sigma_t = Rt/(c_t d50^2).
struct tensile_fit {
  double c = 0, d50 = 0;
  quality fit;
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
  f.fit = detail::quality_of(rt, sigma_t, f);
  return f;
}

/// Eq. (9) fitted: k d50^2 = sigma_c d50^2/Rt = k0 - k1 ln(Rt/Rc).
struct compressive_fit {
  double k0 = 0, k1 = 0;
  quality fit;  ///< in the space of k d50^2 against ln(Rt/Rc)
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
  f.fit = detail::quality_of(ln_ratio, k_d50sq, f);
  return f;
}

}  // namespace relation_fits

#endif
