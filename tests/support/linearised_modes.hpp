// The exact highest eigenfrequency of a 2D scene linearised about its current configuration,
// the reference against which the critical-step estimate (a Gershgorin bound, see
// docs/conventions.md) is checked by the extreme-case tests.
//
// Degrees of freedom (x, y, theta) per disc with the inertial masses M = diag(m, m, I); fixed
// components (fixities) are removed. Every touching pair and wall contact adds the rank-one
// stiffnesses of its three springs (conventions of contact/pair.hpp):
//   normal:     delta_n = -(u_j - u_i) . n                       stiffness k_n
//   tangential: delta_t = (u_j - u_i) . t - l_i theta_i - l_j theta_j   stiffness k_s
//   rolling:    delta_r = theta_j - theta_i                      stiffness k_r(r_common)
// (for a wall contact j is the wall: no degrees of freedom, l_j = 0, r_common = 2 r_i), and
// omega_max^2 is the largest eigenvalue of M^-1/2 K M^-1/2. The geometric stiffness of the
// prestress (F_n / d across the normal) is left out: it is O(overlap / r) of k_n.
#ifndef LITHODEM_TESTS_LINEARISED_MODES_HPP
#define LITHODEM_TESTS_LINEARISED_MODES_HPP

#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <vector>

namespace lithodem::testing {

/// The highest mode of a linearised scene.
struct highest_mode {
  double omega = 0;             ///< angular frequency (rad/s)
  double rotational_share = 0;  ///< share of the mode's (mass-normalised) norm in rotations
  /// Exact critical step of velocity Verlet for this mode, 2 / omega (s).
  double critical_step() const { return 2.0 / omega; }
};

/// Spring constants of a contact: k_n, k_s and the rolling stiffness as a function of r_common
/// (moment per radian of relative rotation).
struct spring_constants {
  double kn = 0, ks = 0;
  double rolling_per_rc2 = 0;  ///< k_r / r_common^2 (N m/rad / m^2)
};

template <class Scene>
highest_mode linearised_highest_mode(Scene& s, const spring_constants& k) {
  static_assert(Scene::dim == 2, "linearised_highest_mode: 2D scenes");
  const auto& p = s.particles();
  const std::size_t n = p.size();
  const auto& x = p.positions();
  const auto& r = p.radii();
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  Eigen::VectorXd m(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    m[3 * i] = m[3 * i + 1] = 1.0 / static_cast<double>(p.inverse_inertial_masses()[i]);
    m[3 * i + 2] = 1.0 / static_cast<double>(p.inverse_inertial_inertias()[i]);
  }
  auto rank_one = [&](const Eigen::VectorXd& g, double stiffness) {
    K += stiffness * g * g.transpose();
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector2d dx(x[j][0] - x[i][0], x[j][1] - x[i][1]);
      const double d = dx.norm(), overlap = r[i] + r[j] - d;
      if (!(overlap > 0)) continue;
      const Eigen::Vector2d nn = dx / d, t(-nn[1], nn[0]);
      Eigen::VectorXd gn = Eigen::VectorXd::Zero(3 * n), gt = gn, gr = gn;
      gn.segment<2>(3 * i) = nn;
      gn.segment<2>(3 * j) = -nn;
      gt.segment<2>(3 * i) = -t;
      gt.segment<2>(3 * j) = t;
      gt[3 * i + 2] = -(r[i] - 0.5 * overlap);
      gt[3 * j + 2] = -(r[j] - 0.5 * overlap);
      gr[3 * i + 2] = -1;
      gr[3 * j + 2] = 1;
      const double rc = 2 * r[i] * r[j] / (r[i] + r[j]);
      rank_one(gn, k.kn);
      rank_one(gt, k.ks);
      rank_one(gr, k.rolling_per_rc2 * rc * rc);
    }
  }
  if constexpr (Scene::has_walls) {
    for (const auto& w : s.walls()) {
      const Eigen::Vector2d N(w.normal[0], w.normal[1]);
      for (std::size_t i = 0; i < n; ++i) {
        const double d = (x[i][0] - w.point[0]) * N[0] + (x[i][1] - w.point[1]) * N[1];
        if (!(r[i] - d > 0)) continue;
        const Eigen::Vector2d nn = -N, t(-nn[1], nn[0]);
        Eigen::VectorXd gn = Eigen::VectorXd::Zero(3 * n), gt = gn, gr = gn;
        gn.segment<2>(3 * i) = nn;
        gt.segment<2>(3 * i) = -t;
        gt[3 * i + 2] = -d;
        gr[3 * i + 2] = -1;
        const double rc = 2 * r[i];
        rank_one(gn, k.kn);
        rank_one(gt, k.ks);
        rank_one(gr, k.rolling_per_rc2 * rc * rc);
      }
    }
  }
  std::vector<int> free;
  std::vector<bool> rotational;
  for (std::size_t i = 0; i < n; ++i) {
    const auto f = p.fixities()[i];
    if (!(f & fix_x)) free.push_back(static_cast<int>(3 * i)), rotational.push_back(false);
    if (!(f & fix_y)) free.push_back(static_cast<int>(3 * i + 1)), rotational.push_back(false);
    if (!(f & fix_rotation))
      free.push_back(static_cast<int>(3 * i + 2)), rotational.push_back(true);
  }
  const auto nf = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd A(nf, nf);
  for (Eigen::Index a = 0; a < nf; ++a)
    for (Eigen::Index b = 0; b < nf; ++b)
      A(a, b) = K(free[a], free[b]) / std::sqrt(m[free[a]] * m[free[b]]);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  Eigen::Index top = 0;
  es.eigenvalues().maxCoeff(&top);
  highest_mode h;
  h.omega = std::sqrt(es.eigenvalues()[top]);
  const Eigen::VectorXd v = es.eigenvectors().col(top);
  double rot = 0;
  for (Eigen::Index a = 0; a < nf; ++a)
    if (rotational[static_cast<std::size_t>(a)]) rot += v[a] * v[a];
  h.rotational_share = rot / v.squaredNorm();
  return h;
}

}  // namespace lithodem::testing

#endif
