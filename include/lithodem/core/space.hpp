/// \file space.hpp
/// \brief The compile-time space of a scene: dimension (2 or 3) and scalar type.
///
/// Conventions (stated once for the whole library; see docs/conventions.md):
/// - SI units everywhere inside the library (m, kg, s, N, Pa). In 2D every extensive
///   quantity is per unit out-of-plane thickness (1 m), as in PFC2D: a disc of radius r has
///   mass rho*pi*r^2*1 m, a contact force is in N (per metre of thickness), a "stress" on a
///   wall of length L is F/(L*1 m).
/// - A 2D scene rotates with a scalar: the orientation is an angle (rad, counter-clockwise
///   positive) and the angular velocity and torque are scalars about +z.
/// - A 3D scene uses a unit quaternion for orientation and 3-vectors for angular velocity and
///   torque.
#ifndef LITHODEM_CORE_SPACE_HPP
#define LITHODEM_CORE_SPACE_HPP

#include <lithodem/core/config.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <type_traits>

namespace lithodem {

/// A space: dimension \p D (2 or 3) and scalar type \p S (float or double).
/// \tparam D number of spatial dimensions.
/// \tparam S floating-point scalar of every state variable.
template <int D, class S>
struct space {
  static_assert(D == 2 || D == 3, "lithodem::space: the dimension must be 2 or 3");
  static_assert(std::is_floating_point_v<S>, "lithodem::space: the scalar must be float or double");
  /// Number of spatial dimensions.
  static constexpr int dim = D;
  /// Number of rotational degrees of freedom (1 in 2D, 3 in 3D).
  static constexpr int rot_dim = D == 2 ? 1 : 3;
  /// Scalar type of every state variable.
  using scalar = S;
  /// Position, velocity and force vectors.
  using vec = Eigen::Matrix<S, D, 1>;
  /// Angular velocity, torque and moment: a scalar about +z in 2D, a 3-vector in 3D.
  using angvel = std::conditional_t<D == 2, S, Eigen::Matrix<S, 3, 1>>;
  /// Orientation: an angle (rad) in 2D, a unit quaternion in 3D.
  using orientation = std::conditional_t<D == 2, S, Eigen::Quaternion<S>>;
};

/// 2D scene in double precision.
using dim2 = space<2, double>;
/// 3D scene in double precision.
using dim3 = space<3, double>;
/// 2D scene in single precision.
using dim2f = space<2, float>;
/// 3D scene in single precision.
using dim3f = space<3, float>;

/// True for the instantiations of lithodem::space.
template <class T>
struct is_space : std::false_type {};
template <int D, class S>
struct is_space<space<D, S>> : std::true_type {};
/// True for the instantiations of lithodem::space.
template <class T>
inline constexpr bool is_space_v = is_space<T>::value;

/// Small vector helpers that hide the 2D/3D difference of rotations.
namespace geom {

/// Zero of an angular quantity (scalar in 2D, 3-vector in 3D).
template <class Space>
typename Space::angvel zero_angvel() {
  if constexpr (Space::dim == 2) {
    return typename Space::scalar(0);
  } else {
    return Space::angvel::Zero();
  }
}

/// Identity orientation.
template <class Space>
typename Space::orientation identity_orientation() {
  if constexpr (Space::dim == 2) {
    return typename Space::scalar(0);
  } else {
    return Space::orientation::Identity();
  }
}

/// Cross product a x b of two in-plane or spatial vectors: the z component (a scalar) in 2D,
/// the vector in 3D. This is the torque of force b applied at lever a.
template <class Space>
LITHODEM_ALWAYS_INLINE typename Space::angvel cross(const typename Space::vec& a,
                                                    const typename Space::vec& b) {
  if constexpr (Space::dim == 2) {
    return a[0] * b[1] - a[1] * b[0];
  } else {
    return a.cross(b);
  }
}

/// Velocity of a point at lever \p r from a centre rotating with \p w: w x r.
template <class Space>
LITHODEM_ALWAYS_INLINE typename Space::vec rotational_velocity(const typename Space::angvel& w,
                                                               const typename Space::vec& r) {
  if constexpr (Space::dim == 2) {
    return typename Space::vec(-w * r[1], w * r[0]);
  } else {
    return w.cross(r);
  }
}

/// Squared magnitude of an angular quantity.
template <class S>
LITHODEM_ALWAYS_INLINE S angvel_norm2(S w) {
  return w * w;
}
template <class S>
LITHODEM_ALWAYS_INLINE S angvel_norm2(const Eigen::Matrix<S, 3, 1>& w) {
  return w.squaredNorm();
}

/// True if every component is finite.
template <class S>
LITHODEM_ALWAYS_INLINE bool all_finite(S w) requires std::is_floating_point_v<S> {
  return std::isfinite(w);
}
template <class Derived>
LITHODEM_ALWAYS_INLINE bool all_finite(const Eigen::MatrixBase<Derived>& v) {
  return v.allFinite();
}

}  // namespace geom
}  // namespace lithodem

#endif
