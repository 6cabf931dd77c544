// lithodem 0.1.0 - header-only C++20 discrete element method for bonded rock.
//
// GENERATED FILE - DO NOT EDIT - run tools/amalgamate
//
// This is every header under include/lithodem/ reachable from lithodem/lithodem.hpp, inlined
// once each in depth-first order. Edit the headers under include/lithodem/ and run
// tools/amalgamate to regenerate it; the test single_include.up_to_date fails when it is
// stale. Needs Eigen 3.4 and Boost 1.74 (headers) on the include path and C++20.
// 85 headers.

// ---- begin include/lithodem/lithodem.hpp
/// \file lithodem.hpp
/// \brief Umbrella header: everything lithodem offers. The root of single_include/lithodem.hpp.
#ifndef LITHODEM_LITHODEM_HPP
#define LITHODEM_LITHODEM_HPP

// ---- begin include/lithodem/version.hpp
/// \file version.hpp
/// \brief lithodem's version numbers (kept in step with project(VERSION) in CMakeLists.txt).
#ifndef LITHODEM_VERSION_HPP
#define LITHODEM_VERSION_HPP

#define LITHODEM_VERSION_MAJOR 0
#define LITHODEM_VERSION_MINOR 1
#define LITHODEM_VERSION_PATCH 0

namespace lithodem {
/// Version as a string "major.minor.patch".
inline constexpr const char* version_string = "0.1.0";
}  // namespace lithodem

#endif
// ---- end include/lithodem/version.hpp

// ---- begin include/lithodem/core/box.hpp
/// \file box.hpp
/// \brief Axis-aligned box: the detection domain of a scene.
#ifndef LITHODEM_CORE_BOX_HPP
#define LITHODEM_CORE_BOX_HPP

// ---- begin include/lithodem/core/space.hpp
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

// ---- begin include/lithodem/core/config.hpp
/// \file config.hpp
/// \brief Compiler portability macros used across lithodem.
#ifndef LITHODEM_CORE_CONFIG_HPP
#define LITHODEM_CORE_CONFIG_HPP

// Zero-size members for policies and states that carry nothing (a scene without rolling
// resistance stores no rolling spring). MSVC spells the attribute differently.
#if defined(_MSC_VER) && !defined(__clang__)
#define LITHODEM_NO_UNIQUE_ADDRESS [[msvc::no_unique_address]]
#else
#define LITHODEM_NO_UNIQUE_ADDRESS [[no_unique_address]]
#endif

#if defined(__GNUC__) || defined(__clang__)
#define LITHODEM_ALWAYS_INLINE inline __attribute__((always_inline))
#define LITHODEM_UNLIKELY(x) __builtin_expect(!!(x), 0)
// Inlines every call made by the function (the hot loops: the contact law inlined into the
// contact loop keeps the pair geometry in registers and lets unused fields go).
#define LITHODEM_FLATTEN __attribute__((flatten))
#else
#define LITHODEM_ALWAYS_INLINE inline
#define LITHODEM_UNLIKELY(x) (x)
#define LITHODEM_FLATTEN
#endif

// OpenMP is optional: the force loop is parallel when the translation unit is compiled with
// OpenMP (CMake option LITHODEM_OPENMP links OpenMP::OpenMP_CXX); otherwise it is serial.
// Defining LITHODEM_HAS_OPENMP=0 before the first lithodem include keeps a translation unit
// serial even when it is compiled with OpenMP.
#if !defined(LITHODEM_HAS_OPENMP)
#if defined(_OPENMP)
#define LITHODEM_HAS_OPENMP 1
#else
#define LITHODEM_HAS_OPENMP 0
#endif
#endif
#if LITHODEM_HAS_OPENMP
#if !defined(_OPENMP)
#error "LITHODEM_HAS_OPENMP=1 needs a translation unit compiled with OpenMP (-fopenmp)"
#endif
#include <omp.h>
#endif

// The inline namespace of the parts whose function bodies differ with OpenMP (the scene, the
// threaded cell search). A program may mix translation units compiled with and without
// OpenMP: each then names its own types (lithodem::omp1::simulation<...> or
// lithodem::serial1::simulation<...>), so the linker cannot merge two different bodies under
// one name (an ODR violation that would otherwise go unnoticed). Users keep writing
// lithodem::simulation.
#if LITHODEM_HAS_OPENMP
#define LITHODEM_ABI_NAMESPACE omp1
#else
#define LITHODEM_ABI_NAMESPACE serial1
#endif

#endif
// ---- end include/lithodem/core/config.hpp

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
// ---- end include/lithodem/core/space.hpp

namespace lithodem {

/// Axis-aligned box [lo, hi] (m).
template <class Space>
struct box {
  using vec = typename Space::vec;
  vec lo = vec::Zero();  ///< lower corner (m)
  vec hi = vec::Zero();  ///< upper corner (m)

  /// True if the box has positive extent along every axis.
  bool valid() const { return (hi - lo).minCoeff() > 0; }
  /// True if the point lies inside the closed box.
  bool contains(const vec& x) const {
    return (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
  }
  /// Extent hi - lo.
  vec extent() const { return hi - lo; }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/box.hpp
// ---- begin include/lithodem/core/energy_ledger.hpp
/// \file energy_ledger.hpp
/// \brief The energy balance of a scene.
///
/// balance = kinetic + elastic + dissipated - input work. For an exact integrator it stays at
/// its initial value; the difference is the residual, the integration error of the energy.
#ifndef LITHODEM_CORE_ENERGY_LEDGER_HPP
#define LITHODEM_CORE_ENERGY_LEDGER_HPP

#include <algorithm>
#include <cmath>

namespace lithodem {

/// Energies and works (J; per unit thickness in 2D).
struct energy_ledger {
  double kinetic_translation = 0;   ///< sum of m v^2/2 (inertial masses)
  double kinetic_rotation = 0;      ///< sum of I omega^2/2 (inertial)
  double elastic_contact = 0;       ///< energy stored in contact springs
  double elastic_bond = 0;          ///< energy stored in intact bonds
  double friction_dissipation = 0;  ///< dissipated by sliding and rolling slip (accumulated)
  double dashpot_dissipation = 0;   ///< dissipated by contact dashpots (accumulated)
  double damping_dissipation = 0;   ///< dissipated by local damping (accumulated)
  double breakage_release = 0;      ///< bond strain energy released at breakage (accumulated)
  double wall_work = 0;             ///< work done by moving walls on the particles (accumulated)
  double body_force_work = 0;       ///< work done by gravity and external loads (accumulated)
  double fixity_work = 0;           ///< work done by prescribed-velocity constraints (accumulated)
  double reference = 0;             ///< balance() when tracking started

  /// Kinetic plus elastic energy.
  double mechanical() const noexcept {
    return kinetic_translation + kinetic_rotation + elastic_contact + elastic_bond;
  }
  /// Everything dissipated so far.
  double dissipated() const noexcept {
    return friction_dissipation + dashpot_dissipation + damping_dissipation + breakage_release;
  }
  /// Work put in by walls, gravity and constraints.
  double input() const noexcept { return wall_work + body_force_work + fixity_work; }
  /// mechanical + dissipated - input: constant for an exact integration.
  double balance() const noexcept { return mechanical() + dissipated() - input(); }
  /// balance() minus its value when tracking started.
  double residual() const noexcept { return balance() - reference; }
  /// residual relative to the largest energy term seen (0 if all are zero).
  double relative_residual() const noexcept {
    const double scale =
        std::max({std::abs(reference), mechanical(), dissipated(), std::abs(input())});
    return scale > 0 ? residual() / scale : 0.0;
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/energy_ledger.hpp
// ---- begin include/lithodem/core/error.hpp
/// \file error.hpp
/// \brief Exceptions thrown by lithodem and the parameter checks that raise them.
///
/// Every message names the parameter, its value and the valid range, so that a user can fix
/// the input without reading the source.
#ifndef LITHODEM_CORE_ERROR_HPP
#define LITHODEM_CORE_ERROR_HPP

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lithodem {

/// Base class of every exception lithodem throws.
class error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parameter outside its valid range (or NaN). Carries the parameter name and value.
class invalid_parameter : public error {
 public:
  /// \param name  the parameter as the user spells it (e.g. "linear.kn").
  /// \param value the offending value.
  /// \param valid the valid range in words (e.g. "finite and > 0").
  invalid_parameter(std::string name, double value, std::string valid)
      : error(format(name, value, valid)), m_name(std::move(name)), m_value(value),
        m_valid(std::move(valid)) {}
  /// Name of the parameter.
  const std::string& name() const noexcept { return m_name; }
  /// The value that was rejected.
  double value() const noexcept { return m_value; }
  /// The valid range in words.
  const std::string& valid_range() const noexcept { return m_valid; }

 private:
  static std::string format(const std::string& name, double value, const std::string& valid) {
    std::ostringstream os;
    os.precision(17);
    os << "lithodem: invalid parameter '" << name << "' = " << value << ": valid range is "
       << valid;
    return os.str();
  }
  std::string m_name;
  double m_value;
  std::string m_valid;
};

/// A numerical instability: a non-finite state, a particle moving too far in one step or an
/// overlap far beyond what a stable run produces. Says what to change.
class instability_error : public error {
 public:
  /// \param what what was detected.
  /// \param step the step at which it was detected.
  /// \param particle_id the stable id of the particle concerned.
  /// \param suggested_dt a time step that the critical-step estimate considers safe (s).
  instability_error(const std::string& what, std::uint64_t step, std::uint64_t particle_id,
                    double suggested_dt)
      : error(format(what, step, particle_id, suggested_dt)), m_step(step), m_particle(particle_id),
        m_suggested_dt(suggested_dt) {}
  /// Step at which the instability was detected.
  std::uint64_t step() const noexcept { return m_step; }
  /// Stable id of the particle concerned.
  std::uint64_t particle_id() const noexcept { return m_particle; }
  /// Suggested time step (s).
  double suggested_time_step() const noexcept { return m_suggested_dt; }

 private:
  static std::string format(const std::string& what, std::uint64_t step, std::uint64_t id,
                            double dt) {
    std::ostringstream os;
    os.precision(6);
    os << "lithodem: numerical instability at step " << step << ", particle " << id << ": " << what;
    // Without a finite, positive estimate there is no step to advise.
    if (std::isfinite(dt) && dt > 0)
      os << ". Reduce the time step to at most " << dt
         << " s (critical-step estimate times the safety factor), or reduce the stiffness or the "
            "loading rate";
    else os << ". Reduce the time step, the stiffness or the loading rate";
    return os.str();
  }
  std::uint64_t m_step;
  std::uint64_t m_particle;
  double m_suggested_dt;
};

/// A particle outside the detection domain, or another geometric precondition that fails.
class domain_error : public error {
 public:
  using error::error;
};

/// A file that cannot be read or written, or that has the wrong format.
class io_error : public error {
 public:
  using error::error;
};

/// Parameter checks. Each throws lithodem::invalid_parameter naming the parameter.
namespace check {

/// The value is finite (not NaN, not infinite).
inline void finite(std::string_view name, double v) {
  if (!std::isfinite(v)) throw invalid_parameter(std::string(name), v, "finite");
}
/// The value is finite and > 0.
inline void positive(std::string_view name, double v) {
  if (!(std::isfinite(v) && v > 0)) throw invalid_parameter(std::string(name), v, "finite and > 0");
}
/// The value is finite and >= 0.
inline void non_negative(std::string_view name, double v) {
  if (!(std::isfinite(v) && v >= 0))
    throw invalid_parameter(std::string(name), v, "finite and >= 0");
}
/// lo <= v <= hi.
inline void in_closed(std::string_view name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    std::ostringstream os;
    os.precision(17);
    os << "[" << lo << ", " << hi << "]";
    throw invalid_parameter(std::string(name), v, os.str());
  }
}
/// lo <= v < hi.
inline void in_half_open(std::string_view name, double v, double lo, double hi) {
  if (!(v >= lo && v < hi)) {
    std::ostringstream os;
    os.precision(17);
    os << "[" << lo << ", " << hi << ")";
    throw invalid_parameter(std::string(name), v, os.str());
  }
}
/// lo < v < hi.
inline void in_open(std::string_view name, double v, double lo, double hi) {
  if (!(v > lo && v < hi)) {
    std::ostringstream os;
    os.precision(17);
    os << "(" << lo << ", " << hi << ")";
    throw invalid_parameter(std::string(name), v, os.str());
  }
}
/// v < bound, where bound is another parameter (named in the message).
inline void less_than(std::string_view name, double v, std::string_view bound_name, double bound) {
  if (!(v < bound)) {
    std::ostringstream os;
    os.precision(17);
    os << "< " << bound_name << " (= " << bound << ")";
    throw invalid_parameter(std::string(name), v, os.str());
  }
}
/// Every component of an Eigen vector (or a scalar) is finite.
template <class V>
void finite_vector(std::string_view name, const V& v) {
  if constexpr (std::is_arithmetic_v<V>) {
    finite(name, static_cast<double>(v));
  } else {
    for (int k = 0; k < static_cast<int>(v.size()); ++k) {
      if (!std::isfinite(static_cast<double>(v[k]))) {
        throw invalid_parameter(std::string(name) + "[" + std::to_string(k) + "]",
                                static_cast<double>(v[k]), "finite");
      }
    }
  }
}

}  // namespace check
}  // namespace lithodem

#endif
// ---- end include/lithodem/core/error.hpp
// ---- begin include/lithodem/core/pair_key.hpp
/// \file pair_key.hpp
/// \brief Stable identifiers of particles and of particle pairs.
#ifndef LITHODEM_CORE_PAIR_KEY_HPP
#define LITHODEM_CORE_PAIR_KEY_HPP

#include <compare>
#include <cstdint>
#include <limits>

namespace lithodem {

/// Stable particle id: assigned once when a particle is added, never reused, unchanged when
/// other particles are removed or the store is reordered.
using particle_id = std::uint32_t;

/// Index of a particle in the structure-of-arrays store (changes when particles are removed).
using slot_index = std::uint32_t;

/// "No index".
inline constexpr std::uint32_t npos32 = std::numeric_limits<std::uint32_t>::max();

/// A pair of stable ids in canonical order (lo < hi). Contacts and bonds are keyed by it, so
/// the orientation of every pair state (normal from lo to hi) is unambiguous and the order of
/// the force loop is deterministic. For wall contacts lo is the wall index and hi the
/// particle id.
struct pair_key {
  particle_id lo = 0;  ///< smaller id (wall index for wall contacts)
  particle_id hi = 0;  ///< larger id (particle id for wall contacts)

  /// Canonical key of two particle ids.
  static constexpr pair_key of(particle_id a, particle_id b) noexcept {
    return a < b ? pair_key{a, b} : pair_key{b, a};
  }
  /// The key as one 64-bit number: sorting by it sorts by (lo, hi).
  constexpr std::uint64_t packed() const noexcept {
    return (static_cast<std::uint64_t>(lo) << 32) | hi;
  }
  friend constexpr bool operator==(pair_key a, pair_key b) noexcept = default;
  friend constexpr auto operator<=>(pair_key a, pair_key b) noexcept {
    return a.packed() <=> b.packed();
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/pair_key.hpp
// ---- begin include/lithodem/core/particle_store.hpp
/// \file particle_store.hpp
/// \brief Structure-of-arrays store of discs (2D) or spheres (3D) with stable ids.
#ifndef LITHODEM_CORE_PARTICLE_STORE_HPP
#define LITHODEM_CORE_PARTICLE_STORE_HPP

// ---- begin include/lithodem/core/units.hpp
/// \file units.hpp
/// \brief Every unit conversion lithodem performs lives here.
///
/// The library works in SI (m, kg, s, N, Pa). Programs and papers speak MPa, GPa, mm and
/// thousands of years (ka); these constants convert at the boundary only. In 2D, forces and
/// stiffnesses are per unit out-of-plane thickness: `unit_thickness` names that 1 m.
#ifndef LITHODEM_CORE_UNITS_HPP
#define LITHODEM_CORE_UNITS_HPP

namespace lithodem::units {

/// 1 MPa in Pa.
inline constexpr double MPa = 1.0e6;
/// 1 GPa in Pa.
inline constexpr double GPa = 1.0e9;
/// 1 kPa in Pa.
inline constexpr double kPa = 1.0e3;
/// 1 mm in m.
inline constexpr double mm = 1.0e-3;
/// 1 cm in m.
inline constexpr double cm = 1.0e-2;
/// Out-of-plane thickness of a 2D scene (m): 2D forces are N per this thickness.
inline constexpr double unit_thickness = 1.0;

/// Pa -> MPa.
constexpr double to_MPa(double pa) { return pa / MPa; }
/// MPa -> Pa.
constexpr double from_MPa(double mpa) { return mpa * MPa; }
/// Pa -> GPa.
constexpr double to_GPa(double pa) { return pa / GPa; }
/// GPa -> Pa.
constexpr double from_GPa(double gpa) { return gpa * GPa; }
/// m -> mm.
constexpr double to_mm(double m) { return m / mm; }
/// mm -> m.
constexpr double from_mm(double v) { return v * mm; }

/// One kilo-annum (ka, a thousand years) in s. The year is the Julian year of 365.25 days
/// (IAU; the "a" of geochronology), so 1 ka = 3.15576e10 s. Weathering laws are printed and
/// fitted in ka; lithodem's weathering module works in s and converts here only.
inline constexpr double ka = 1.0e3 * 365.25 * 86400.0;
/// s -> ka.
constexpr double to_ka(double s) { return s / ka; }
/// ka -> s.
constexpr double from_ka(double v) { return v * ka; }

}  // namespace lithodem::units

#endif
// ---- end include/lithodem/core/units.hpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace lithodem {

/// Degrees of freedom held at their current (prescribed) velocity. A fixed component keeps
/// its velocity: the particle still moves if that velocity is not zero (gripped ends, platens
/// made of particles).
enum fixity : std::uint8_t {
  fix_none = 0,
  fix_x = 1u << 0,         ///< x velocity prescribed
  fix_y = 1u << 1,         ///< y velocity prescribed
  fix_z = 1u << 2,         ///< z velocity prescribed (3D)
  fix_rotation = 1u << 3,  ///< angular velocity prescribed
  fix_translation = fix_x | fix_y | fix_z,
  fix_all = fix_translation | fix_rotation,
};

/// Particle data in structure-of-arrays layout. Slots are dense [0, size()); ids are stable.
/// Masses are physical (they weigh under gravity); the inertial masses used by the integrator
/// may be scaled (density scaling for quasi-static runs, see set_mass_scale()).
template <class Space>
class particle_store {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using orientation = typename Space::orientation;

  /// Mass of a disc (2D, per unit thickness) or sphere (3D) of radius r and density rho.
  static scalar mass_of(scalar radius, scalar density) {
    if constexpr (Space::dim == 2) {
      return density * std::numbers::pi_v<scalar> * radius * radius *
             static_cast<scalar>(units::unit_thickness);
    } else {
      return density * scalar(4) / scalar(3) * std::numbers::pi_v<scalar> * radius * radius *
             radius;
    }
  }
  /// Moment of inertia of a uniform disc (m r^2/2) or sphere (2 m r^2/5).
  static scalar inertia_of(scalar radius, scalar mass) {
    if constexpr (Space::dim == 2) {
      return mass * radius * radius / scalar(2);
    } else {
      return scalar(2) * mass * radius * radius / scalar(5);
    }
  }

  /// Adds a particle with explicit mass and moment of inertia; returns its stable id.
  /// \throws invalid_parameter for a non-positive radius, mass or inertia or a non-finite state.
  particle_id add(const vec& x, scalar radius, scalar mass, scalar inertia, const vec& v,
                  const angvel& w) {
    check::finite_vector("particle.position", x);
    check::finite_vector("particle.velocity", v);
    check::finite_vector("particle.angular_velocity", w);
    check::positive("particle.radius", radius);
    check::positive("particle.mass", mass);
    check::positive("particle.inertia", inertia);
    const particle_id id = m_next_id++;
    m_position.push_back(x);
    m_velocity.push_back(v);
    m_force.push_back(vec::Zero());
    m_rotation.push_back(geom::identity_orientation<Space>());
    m_omega.push_back(w);
    m_torque.push_back(geom::zero_angvel<Space>());
    m_radius.push_back(radius);
    m_mass.push_back(mass);
    m_inertia.push_back(inertia);
    m_inv_mass.push_back(scalar(1) / (m_mass_scale * mass));
    m_inv_inertia.push_back(scalar(1) / (m_mass_scale * inertia));
    m_fixity.push_back(fix_none);
    m_id.push_back(id);
    m_slot_of_id.push_back(static_cast<slot_index>(m_id.size() - 1));
    return id;
  }

  /// Number of particles.
  std::size_t size() const noexcept { return m_id.size(); }
  /// True if the store is empty.
  bool empty() const noexcept { return m_id.empty(); }

  /// Positions (m).
  std::vector<vec>& positions() noexcept { return m_position; }
  const std::vector<vec>& positions() const noexcept { return m_position; }
  /// Velocities (m/s).
  std::vector<vec>& velocities() noexcept { return m_velocity; }
  const std::vector<vec>& velocities() const noexcept { return m_velocity; }
  /// Resultant forces of the last force evaluation (N).
  std::vector<vec>& forces() noexcept { return m_force; }
  const std::vector<vec>& forces() const noexcept { return m_force; }
  /// Orientations (angle in 2D, quaternion in 3D).
  std::vector<orientation>& rotations() noexcept { return m_rotation; }
  const std::vector<orientation>& rotations() const noexcept { return m_rotation; }
  /// Angular velocities (rad/s).
  std::vector<angvel>& omegas() noexcept { return m_omega; }
  const std::vector<angvel>& omegas() const noexcept { return m_omega; }
  /// Resultant torques of the last force evaluation (N m).
  std::vector<angvel>& torques() noexcept { return m_torque; }
  const std::vector<angvel>& torques() const noexcept { return m_torque; }
  /// Radii (m).
  const std::vector<scalar>& radii() const noexcept { return m_radius; }
  /// Physical masses (kg).
  const std::vector<scalar>& masses() const noexcept { return m_mass; }
  /// Physical moments of inertia (kg m^2).
  const std::vector<scalar>& inertias() const noexcept { return m_inertia; }
  /// 1 / (mass scale * mass), used by the integrator.
  const std::vector<scalar>& inverse_inertial_masses() const noexcept { return m_inv_mass; }
  /// 1 / (mass scale * inertia), used by the integrator.
  const std::vector<scalar>& inverse_inertial_inertias() const noexcept { return m_inv_inertia; }
  /// Fixity bit masks (see lithodem::fixity).
  std::vector<std::uint8_t>& fixities() noexcept { return m_fixity; }
  const std::vector<std::uint8_t>& fixities() const noexcept { return m_fixity; }
  /// Stable ids by slot.
  const std::vector<particle_id>& ids() const noexcept { return m_id; }

  /// Slot of a stable id, or npos32 if the particle was removed or never existed.
  slot_index slot_of(particle_id id) const noexcept {
    return id < m_slot_of_id.size() ? m_slot_of_id[id] : npos32;
  }
  /// One more than the largest id ever assigned.
  particle_id id_bound() const noexcept { return m_next_id; }

  /// Changes the radius of a particle, keeping its mass and inertia (use set_mass to update).
  void set_radius(slot_index s, scalar radius) {
    check::positive("particle.radius", radius);
    m_radius[s] = radius;
  }
  /// Changes the mass and inertia of a particle.
  void set_mass(slot_index s, scalar mass, scalar inertia) {
    check::positive("particle.mass", mass);
    check::positive("particle.inertia", inertia);
    m_mass[s] = mass;
    m_inertia[s] = inertia;
    m_inv_mass[s] = scalar(1) / (m_mass_scale * mass);
    m_inv_inertia[s] = scalar(1) / (m_mass_scale * inertia);
  }

  /// Density scaling: the inertial mass and inertia become factor times the physical ones
  /// (the time step may grow by sqrt(factor)); gravity still acts on the physical mass.
  void set_mass_scale(scalar factor) {
    check::positive("density_scaling", factor);
    m_mass_scale = factor;
    for (std::size_t s = 0; s < size(); ++s) {
      m_inv_mass[s] = scalar(1) / (factor * m_mass[s]);
      m_inv_inertia[s] = scalar(1) / (factor * m_inertia[s]);
    }
  }
  /// Current density-scaling factor (1 = physical).
  scalar mass_scale() const noexcept { return m_mass_scale; }

  /// Removes every particle for which pred(slot) is true, keeping the order of the others.
  /// Ids of the kept particles do not change. Returns the number removed.
  template <class Pred>
  std::size_t remove_if(Pred&& pred) {
    const std::size_t n = size();
    std::vector<char> drop(n, 0);
    std::size_t count = 0;
    for (std::size_t s = 0; s < n; ++s) {
      if (pred(static_cast<slot_index>(s))) {
        drop[s] = 1;
        ++count;
      }
    }
    if (count == 0) return 0;
    auto compact = [&](auto& v) {
      std::size_t w = 0;
      for (std::size_t s = 0; s < n; ++s) {
        if (!drop[s]) v[w++] = v[s];
      }
      v.resize(w);
    };
    compact(m_position);
    compact(m_velocity);
    compact(m_force);
    compact(m_rotation);
    compact(m_omega);
    compact(m_torque);
    compact(m_radius);
    compact(m_mass);
    compact(m_inertia);
    compact(m_inv_mass);
    compact(m_inv_inertia);
    compact(m_fixity);
    compact(m_id);
    rebuild_slot_map();
    return count;
  }

  /// Smallest radius (m), 0 if empty.
  scalar min_radius() const {
    return m_radius.empty() ? scalar(0) : *std::min_element(m_radius.begin(), m_radius.end());
  }
  /// Largest radius (m), 0 if empty.
  scalar max_radius() const {
    return m_radius.empty() ? scalar(0) : *std::max_element(m_radius.begin(), m_radius.end());
  }

  /// Visits every stored array with its name (checkpointing). The visitor receives
  /// (const char* name, std::vector<T>&) and may resize the vectors when reading.
  template <class Visitor>
  void visit_arrays(Visitor&& visit) {
    visit("position", m_position);
    visit("velocity", m_velocity);
    visit("force", m_force);
    visit("rotation", m_rotation);
    visit("omega", m_omega);
    visit("torque", m_torque);
    visit("radius", m_radius);
    visit("mass", m_mass);
    visit("inertia", m_inertia);
    visit("inv_mass", m_inv_mass);
    visit("inv_inertia", m_inv_inertia);
    visit("fixity", m_fixity);
    visit("id", m_id);
  }
  /// Restores the scalar bookkeeping after visit_arrays() has read the arrays.
  void restore_after_read(particle_id next_id, scalar mass_scale) {
    m_next_id = next_id;
    m_mass_scale = mass_scale;
    rebuild_slot_map();
  }

 private:
  void rebuild_slot_map() {
    m_slot_of_id.assign(m_next_id, npos32);
    for (std::size_t s = 0; s < m_id.size(); ++s)
      m_slot_of_id[m_id[s]] = static_cast<slot_index>(s);
  }

  std::vector<vec> m_position, m_velocity, m_force;
  std::vector<orientation> m_rotation;
  std::vector<angvel> m_omega, m_torque;
  std::vector<scalar> m_radius, m_mass, m_inertia, m_inv_mass, m_inv_inertia;
  std::vector<std::uint8_t> m_fixity;
  std::vector<particle_id> m_id;
  std::vector<slot_index> m_slot_of_id;
  particle_id m_next_id = 0;
  scalar m_mass_scale = 1;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/particle_store.hpp

// ---- begin include/lithodem/contact/bond_envelope.hpp
/// \file bond_envelope.hpp
/// \brief Peak strength envelope of a Jiang bond: the shape policies (logarithmic, parabolic),
/// the shear-rolling interaction policies (separate, elliptical) and the envelope that
/// combines them with the tension and compression cut-offs.
///
/// The envelope lives in the space (F_n, F_s, M) of a bond's normal force (compression
/// positive), shear force and rolling moment (2D, per unit thickness). Sources and
/// reconstruction status (docs/contact-laws.md; the reasoning: docs/reconstructions.md):
/// - Tension cut-off at F_n = -R_t and compression cut-off at F_n = R_c: Jiang et al. (2015),
///   IJRMMS 78, as summarised by the weathering paper (Jiang et al., "DEM investigation of
///   weathered rocks using a novel bond contact model", section 3.1 and Fig. 6).
/// - Between the cut-offs the peak shear strength R_s and peak rolling strength R_r "increase
///   with the normal force at first, and then decrease" (Jiang, Sun, Li & Zhu 2012, Mech.
///   Mater., abstract). Both are written R_s = mu_b S(F_n), R_r = beta_b r_common S(F_n) / 6
///   with one shape function S (N):
///   * logarithmic (default) [reconstructed, docs/reconstructions.md, 'Envelope shape']:
///       S(F_n) = (F_n + R_t) ln[(R_c + R_t) / (F_n + R_t)],
///     peak (R_c + R_t)/e at F_n + R_t = (R_c + R_t)/e. At F_n = 0 it gives
///     S = R_t ln(1 + R_c/R_t) ~ -R_t ln(R_t/R_c) for R_c >> R_t: the ln(R_t/R_c) dependence
///     of the unconfined strength in Eqs. (8)-(10) of the weathering paper.
///   * parabolic [reconstructed, docs/reconstructions.md, 'Envelope shape']:
///       S(F_n) = 4 S_max (F_n + R_t)(R_c - F_n) / (R_c + R_t)^2,  S_max = (R_c + R_t)/e,
///     i.e. the same peak value as the logarithmic form (so mu_b and beta_b keep their
///     meaning when the shape is swapped), reached at the mid-point (R_c - R_t)/2.
///   The rolling strength carries the same 1/6 as the residual rolling limit of the Jiang
///   contact (M* = F_n beta_p r_common / 6, contact/linear.hpp), so beta_b is a width ratio
///   like beta_p: a bond of width beta_b r_common whose normal capacity is S [reconstructed,
///   docs/reconstructions.md, 'Rolling strength'].
/// - Shear-rolling interaction: either separate checks (|F_s| >= R_s or |M| >= R_r) or the
///   elliptical coupling (F_s/R_s)^2 + (M/R_r)^2 >= 1 which, with a curved S, makes the
///   "elliptical paraboloid" surface of Jiang et al. (2012, abstract) [reconstructed,
///   docs/reconstructions.md, 'Shear-rolling interaction']. The failure mode on the peak
///   section is tension when the bond normal force is tensile, otherwise the larger of the
///   two ratios (shear or rolling).
#ifndef LITHODEM_CONTACT_BOND_ENVELOPE_HPP
#define LITHODEM_CONTACT_BOND_ENVELOPE_HPP

// ---- begin include/lithodem/contact/pair.hpp
/// \file pair.hpp
/// \brief What the engine hands a contact law for one pair, and what the law hands back.
///
/// Sign conventions (the one place they are stated; docs/conventions.md repeats them):
/// - A pair (i, j) is ordered by stable id: i has the smaller id. For a wall contact, i is the
///   particle and j the wall.
/// - `normal` is the unit vector from the centre of i towards the centre of j (towards the wall
///   for a wall contact).
/// - `overlap` = r_i + r_j - distance: positive when the discs interpenetrate (compression),
///   negative for a gap.
/// - Forces are returned as the force *on j*, in the global frame; i receives the opposite.
///   A normal force component along +normal pushes j away from i: compression is positive
///   when the normal component `force . normal` is positive.
/// - `moment` is a pure moment (rolling or bending resistance) on j; i receives the opposite.
///   The engine adds the moments of the contact force about each centre:
///   torque_i = -lever_i (normal x force) - moment,  torque_j = -lever_j (normal x force) + moment.
/// - Rotations are counter-clockwise positive in 2D (about +z). `omega_rel` = omega_j - omega_i.
/// - `v_rel` is the velocity of j's contact point minus that of i's contact point, where the
///   contact point of each disc lies at its lever arm along the normal (mid-overlap).
#ifndef LITHODEM_CONTACT_PAIR_HPP
#define LITHODEM_CONTACT_PAIR_HPP


#include <cstdint>

namespace lithodem::contact {

/// Geometry of one pair at the current positions.
template <class Space>
struct pair_geometry {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  vec normal;            ///< unit vector from i to j (or towards the wall)
  scalar distance;       ///< centre distance (m); centre-to-plane distance for a wall
  scalar overlap;        ///< r_i + r_j - distance (m), > 0 in compression
  scalar radius_i;       ///< radius of i (m)
  scalar radius_j;       ///< radius of j (m); +infinity for a wall
  scalar radius_common;  ///< 2 r_i r_j / (r_i + r_j) (m), Jiang et al. (2005); 2 r_i for a wall
  scalar radius_min;     ///< min(r_i, r_j) (m); r_i for a wall
  scalar lever_i;        ///< centre of i to the contact point (m)
  scalar lever_j;        ///< centre of j to the contact point (m); 0 for a wall
  scalar mass_eff;       ///< m_i m_j / (m_i + m_j) with inertial masses (kg); m_i for a wall
  bool wall = false;     ///< j is a wall
};

/// Relative motion of one pair.
template <class Space>
struct pair_kinematics {
  typename Space::vec v_rel;         ///< velocity of j's contact point minus i's (m/s)
  typename Space::angvel omega_rel;  ///< omega_j - omega_i (rad/s)
};

/// Force and pure moment of one pair, acting on j (i receives the opposite). Both start at
/// zero, so a law that sets only the force applies no moment.
template <class Space>
struct pair_force {
  typename Space::vec force = Space::vec::Zero();              ///< force on j, global frame (N)
  typename Space::angvel moment = geom::zero_angvel<Space>();  ///< pure moment on j (N m)
};

/// Result of one unbonded contact evaluation: force, next state and dissipated energy.
template <class Space, class State>
struct contact_result {
  pair_force<Space> f;                       ///< force and moment on j
  State next;                                ///< the state to commit after this step
  typename Space::scalar friction_work = 0;  ///< energy dissipated by sliding/rolling slip (J)
  typename Space::scalar dashpot_work = 0;   ///< energy dissipated by dashpots this step (J)
};

/// How a bond broke.
enum class failure_mode : std::uint8_t {
  none = 0,     ///< intact
  tension,      ///< tensile cut-off reached
  compression,  ///< compressive cut-off reached
  shear,        ///< peak shear strength reached
  rolling,      ///< peak rolling (bending) strength reached
};

/// Lower-case name of a failure mode ("tension", ...).
inline const char* to_string(failure_mode m) noexcept {
  switch (m) {
    case failure_mode::none: return "none";
    case failure_mode::tension: return "tension";
    case failure_mode::compression: return "compression";
    case failure_mode::shear: return "shear";
    case failure_mode::rolling: return "rolling";
  }
  return "unknown";
}

/// Result of one bonded-pair evaluation: bond and contact part together.
template <class Space, class ContactState, class BondState>
struct bonded_result {
  pair_force<Space> f;                         ///< total force and moment on j
  ContactState next_contact;                   ///< contact part to commit
  BondState next_bond;                         ///< bond part to commit (ignored if broken)
  failure_mode broken = failure_mode::none;    ///< != none: the bond broke this step
  typename Space::scalar released_energy = 0;  ///< bond strain energy released on breakage (J)
  typename Space::scalar friction_work = 0;    ///< sliding dissipation of the contact part (J)
  typename Space::scalar dashpot_work = 0;     ///< dashpot dissipation (J)
};

/// Stiffness of one pair, used by the critical time-step estimate.
template <class S>
struct pair_stiffness {
  S normal = 0;         ///< normal stiffness (N/m)
  S tangential = 0;     ///< tangential stiffness (N/m)
  S rolling = 0;        ///< moment per radian of relative rotation omega_j - omega_i (N m/rad)
  S damping_ratio = 0;  ///< largest critical damping ratio of the dashpots (-)
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/pair.hpp

#include <algorithm>
#include <cmath>
#include <concepts>
#include <numbers>
#include <string>

namespace lithodem::contact {

/// Shape policies of the peak strength between the tension and compression cut-offs.
namespace envelope {

/// S(F_n) = (F_n + R_t) ln[(R_c + R_t)/(F_n + R_t)] (reconstructed; docs/reconstructions.md,
/// 'Envelope shape').
struct logarithmic {
  /// Name used in messages and tables.
  static constexpr const char* name = "logarithmic";
  /// Shape function S (N) at normal force fn in (-rt, rc); 0 at both ends.
  template <class S>
  static S strength(S fn, S rt, S rc) noexcept {
    const S x = fn + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * std::log((rc + rt) / x);
  }
  /// A lower bound of strength() without a logarithm: ln y >= 1 - 1/y with y = W / x,
  /// W = R_c + R_t, gives S >= x (W - x) / W. Lets mode_of() skip the logarithm for a bond
  /// far inside the envelope (most bonds at most steps).
  template <class S>
  static S lower_bound(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, w = rc + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * (w - x) / w;
  }
  /// The same bound times W, x (W - x): no division either (mode_of() folds W into its
  /// other factors).
  template <class S>
  static S scaled_lower_bound(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, w = rc + rt;
    if (!(x > S(0)) || !(fn < rc)) return S(0);
    return x * (w - x);
  }
};

/// S(F_n) = 4 S_max (F_n + R_t)(R_c - F_n)/(R_c + R_t)^2 with S_max = (R_c + R_t)/e, the
/// peak of the logarithmic form (reconstructed; docs/reconstructions.md, 'Envelope shape').
struct parabolic {
  /// Name used in messages and tables.
  static constexpr const char* name = "parabolic";
  /// Shape function S (N) at normal force fn in (-rt, rc); 0 at both ends.
  template <class S>
  static S strength(S fn, S rt, S rc) noexcept {
    const S x = fn + rt, y = rc - fn;
    if (!(x > S(0)) || !(y > S(0))) return S(0);
    const S w = rc + rt;
    return S(4) * (w / std::numbers::e_v<S>)*x * y / (w * w);
  }
};

}  // namespace envelope

/// Policies for the interaction of shear and rolling in the peak envelope.
namespace interaction {

/// Shear and rolling are checked separately: utilisation max(a, b).
struct separate {
  /// Name used in messages and tables.
  static constexpr const char* name = "separate";
  /// Utilisation from the shear ratio a = |F_s|/R_s and rolling ratio b = |M|/R_r (>= 1:
  /// broken).
  template <class S>
  static S utilisation(S a, S b) noexcept {
    return std::max(a, b);
  }
  /// utilisation(a / l, b / l) < u for l > 0, without the divisions.
  template <class S>
  static bool below(S a, S b, S l, S u) noexcept {
    return std::max(a, b) < u * l;
  }
};

/// Elliptical coupling (F_s/R_s)^2 + (M/R_r)^2 >= 1: utilisation sqrt(a^2 + b^2).
struct elliptical {
  /// Name used in messages and tables.
  static constexpr const char* name = "elliptical";
  /// Utilisation from the shear and rolling ratios (>= 1: broken).
  template <class S>
  static S utilisation(S a, S b) noexcept {
    return std::sqrt(a * a + b * b);
  }
  /// utilisation(a / l, b / l) < u for l > 0, without the divisions and the root.
  template <class S>
  static bool below(S a, S b, S l, S u) noexcept {
    const S ul = u * l;
    return a * a + b * b < ul * ul;
  }
};

}  // namespace interaction

/// An envelope shape policy: `static S strength(S fn, S rt, S rc)` and a name.
template <class P>
concept envelope_shape = requires(double fn) {
  { P::strength(fn, fn, fn) } -> std::same_as<double>;
  { P::name } -> std::convertible_to<const char*>;
};

/// A shear-rolling interaction policy: `static S utilisation(S a, S b)` and a name.
template <class P>
concept shear_rolling_interaction = requires(double a) {
  { P::utilisation(a, a) } -> std::same_as<double>;
  { P::name } -> std::convertible_to<const char*>;
};

/// Strength parameters of a Jiang bond envelope (SI; 2D per unit thickness).
struct bond_strength {
  double tensile = 1.0e4;      ///< tensile cut-off R_t (N), > 0
  double compressive = 1.0e5;  ///< compressive cut-off R_c (N), > R_t
  double shear = 0.5;          ///< shear coefficient mu_b (-), > 0
  double rolling = 0.5;        ///< rolling coefficient beta_b (-), > 0
};

/// Result of an envelope check.
template <class S>
struct envelope_check {
  failure_mode mode = failure_mode::none;  ///< none while inside the envelope
  S utilisation = 0;  ///< >= 1 on or outside the envelope; the larger cut-off ratio otherwise
};

/// The full peak envelope: tension and compression cut-offs and the curved shear-rolling
/// section in between.
/// \tparam Shape       envelope::logarithmic or envelope::parabolic
/// \tparam Interaction interaction::separate or interaction::elliptical
/// \tparam S           scalar type
template <class Shape, class Interaction, class S = double>
class bond_envelope {
  static_assert(envelope_shape<Shape>,
                "bond_envelope: Shape needs 'static S strength(S fn, S rt, S rc)' and a name "
                "(use envelope::logarithmic or envelope::parabolic)");
  static_assert(shear_rolling_interaction<Interaction>,
                "bond_envelope: Interaction needs 'static S utilisation(S a, S b)' and a name "
                "(use interaction::separate or interaction::elliptical)");

 public:
  /// Validates and stores the strengths; \p prefix names the law in error messages.
  /// \throws invalid_parameter for non-positive strengths or R_t >= R_c.
  explicit bond_envelope(const bond_strength& p = {}, const std::string& prefix = "bond_envelope")
      : m_params(p) {
    check::positive(prefix + ".tensile_strength", p.tensile);
    check::positive(prefix + ".compressive_strength", p.compressive);
    check::less_than(prefix + ".tensile_strength", p.tensile, prefix + ".compressive_strength",
                     p.compressive);
    check::positive(prefix + ".bond_friction", p.shear);
    check::positive(prefix + ".bond_rolling_coefficient", p.rolling);
    m_rt = static_cast<S>(p.tensile);
    m_rc = static_cast<S>(p.compressive);
    m_mu = static_cast<S>(p.shear);
    m_beta = static_cast<S>(p.rolling);
    m_w_over_mu = static_cast<S>((p.compressive + p.tensile) / p.shear);
    m_6w_over_beta = static_cast<S>(6 * (p.compressive + p.tensile) / p.rolling);
  }

  /// The strengths as given.
  const bond_strength& params() const noexcept { return m_params; }

  /// Shape function S(F_n) (N).
  S shape(S fn) const noexcept { return Shape::strength(fn, m_rt, m_rc); }
  /// Peak shear strength R_s = mu_b S(F_n) (N).
  S shear_strength(S fn) const noexcept { return m_mu * shape(fn); }
  /// Peak rolling strength R_r = beta_b r_common S(F_n) / 6 (N m).
  S rolling_strength(S fn, S r_common) const noexcept {
    return m_beta * r_common * shape(fn) / S(6);
  }

  /// Checks the action (fn, fs, m) of a bond between discs of common radius r_common.
  envelope_check<S> check(S fn, S fs, S m, S r_common) const noexcept {
    envelope_check<S> c;
    if (fn <= -m_rt) {
      c.mode = failure_mode::tension;
      c.utilisation = -fn / m_rt;
      return c;
    }
    if (fn >= m_rc) {
      c.mode = failure_mode::compression;
      c.utilisation = fn / m_rc;
      return c;
    }
    const S rs = shear_strength(fn), rr = rolling_strength(fn, r_common);
    // Inside (-R_t, R_c) S > 0 up to rounding at the very ends; a vanishing strength with a
    // non-zero action is a failure.
    const S a = ratio(std::abs(fs), rs), b = ratio(std::abs(m), rr);
    c.utilisation = Interaction::utilisation(a, b);
    // Mode label on the peak section: a bond that fails while pulled apart (F_n < 0) is a
    // tension failure, one that fails while pressed a shear or rolling failure (the larger
    // ratio). The paper counts "tension" against "shear-rolling" failures (Fig. 15b); since
    // both peak strengths vanish at -R_t, labelling by the larger ratio alone would call
    // almost every tensile failure a shear failure [reconstructed, docs/contact-laws.md].
    if (c.utilisation >= S(1))
      c.mode = fn < S(0) ? failure_mode::tension
                         : (a >= b ? failure_mode::shear : failure_mode::rolling);
    return c;
  }

  /// The failure mode of the action (fn, fs, m): always check(fn, fs, m, r_common).mode, but
  /// cheaper. With a shape's lower bound of the strength (Shape::lower_bound, where it has
  /// one) the utilisation computed from the bound is an upper bound of the true one (both
  /// interaction policies grow with either ratio); below 0.999, which leaves room for the
  /// rounding of both computations, the bond is inside and the exact check is skipped.
  failure_mode mode_of(S fn, S fs, S m, S r_common) const noexcept {
    if constexpr (requires {
                    Shape::scaled_lower_bound(fn, m_rt, m_rc);
                    { Interaction::below(fn, fn, fn, fn) } -> std::same_as<bool>;
                  }) {
      // The same test without division, logarithm or root: with L = W S_lb (the shape's
      // scaled bound) the ratios |F_s| / (mu_b S_lb) and 6 |M| / (beta_b r_common S_lb) are
      // A / (L r_common) and B / (L r_common) with A = |F_s| r_common W / mu_b and
      // B = |M| 6 W / beta_b (W / mu_b and 6 W / beta_b are kept from the constructor).
      if (fn > -m_rt && fn < m_rc) {
        const S l = Shape::scaled_lower_bound(fn, m_rt, m_rc) * r_common;
        if (l > S(0) && Interaction::below(std::abs(fs) * r_common * m_w_over_mu,
                                           std::abs(m) * m_6w_over_beta, l, S(0.999)))
          return failure_mode::none;
      }
    } else if constexpr (requires { Shape::lower_bound(fn, m_rt, m_rc); }) {
      if (fn > -m_rt && fn < m_rc) {
        const S lb = Shape::lower_bound(fn, m_rt, m_rc);
        if (lb > S(0)) {
          const S a = std::abs(fs) / (m_mu * lb), b = std::abs(m) * S(6) / (m_beta * r_common * lb);
          if (Interaction::utilisation(a, b) < S(0.999)) return failure_mode::none;
        }
      }
    }
    return check(fn, fs, m, r_common).mode;
  }

 private:
  static S ratio(S v, S cap) noexcept {
    if (cap > S(0)) return v / cap;
    return v > S(0) ? S(1) : S(0);
  }

  bond_strength m_params;
  S m_rt = 0, m_rc = 0, m_mu = 0, m_beta = 0;
  S m_w_over_mu = 0, m_6w_over_beta = 0;  // (R_c + R_t) / mu_b and 6 (R_c + R_t) / beta_b (mode_of)
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/bond_envelope.hpp
// ---- begin include/lithodem/contact/concepts.hpp
/// \file concepts.hpp
/// \brief The contact-law policy slot: concepts and the diagnose function that explains, in
/// one plain-English line per unmet requirement, what a user-written law lacks.
///
/// A contact-law *policy* is a tag type with a member alias template
/// `template <class Space> using bind = my_law<Space>;` so that a scene names the law once
/// (`simulation<dim2, ..., contact::linear, ...>`) and the space is supplied by the scene.
/// The bound law keeps its parameters (`params()`) apart from the per-contact state: it is a
/// pure function from (geometry, kinematics, dt, previous state) to (force, next state).
#ifndef LITHODEM_CONTACT_CONCEPTS_HPP
#define LITHODEM_CONTACT_CONCEPTS_HPP

// ---- begin include/lithodem/core/bytewise.hpp
/// \file bytewise.hpp
/// \brief The one rule for every value the library copies as raw bytes (checkpoints, lab-test
/// archives, the contact and bond states of a law).
#ifndef LITHODEM_CORE_BYTEWISE_HPP
#define LITHODEM_CORE_BYTEWISE_HPP

#include <concepts>
#include <type_traits>

namespace lithodem {

/// A value whose bytes are the whole value: writing them to a file and reading them back (or
/// `std::memcpy`) yields an equal, independent object. This is "trivially copyable", widened
/// by one case: Eigen 3.4's fixed-size matrices and quaternions declare their copy
/// constructors, so `std::is_trivially_copyable` is false for them and for every struct that
/// holds one, although their coefficients are all they own. The widening admits a copyable,
/// standard-layout type with a trivial destructor: a type that owns memory or a handle
/// (`std::vector`, `std::string`, smart pointers) needs a destructor and is refused, as is a
/// bare pointer (its bytes name an address of this process only).
template <class T>
concept bytewise_copyable =
    !std::is_pointer_v<T> && !std::is_reference_v<T> &&
    (std::is_trivially_copyable_v<T> ||
     (std::copyable<T> && std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>));

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/bytewise.hpp

#include <concepts>
#include <type_traits>

namespace lithodem::contact {

/// The policy names a law for a space through `bind<Space>`.
template <class P, class Space>
concept law_policy_binds = requires {
  typename P::template bind<Space>;
};

/// The law declares space_type, params_type and contact_state.
template <class L>
concept law_has_types = requires {
  typename L::space_type;
  typename L::params_type;
  typename L::contact_state;
};

/// The per-contact state is a regular value type that can be copied bytewise to checkpoints
/// (lithodem::bytewise_copyable, the rule every bytewise copier of the library applies).
template <class L>
concept law_state_storable = law_has_types<L> && std::semiregular<typename L::contact_state> &&
    bytewise_copyable<typename L::contact_state>;

/// The law is constructible from its parameters (which it validates).
template <class L>
concept law_constructible = law_has_types<L> && std::constructible_from<L, typename L::params_type>;

/// The law exposes its parameters.
template <class L>
concept law_has_params = law_has_types<L> && requires(const L& law) {
  { law.params() } -> std::same_as<const typename L::params_type&>;
};

/// contact() with the law's signature can be called on a law reached as \p Self (`const L&`
/// for the requirement, `L&` to tell a missing `const` from a missing function).
template <class L, class Self>
concept law_contact_callable_as = law_has_types<L> &&
    requires(Self law, const pair_geometry<typename L::space_type>& g,
             const pair_kinematics<typename L::space_type>& k, typename L::space_type::scalar dt,
             const typename L::contact_state& prev) {
  {
    law.contact(g, k, dt, prev)
    } -> std::same_as<contact_result<typename L::space_type, typename L::contact_state>>;
};

/// The law computes an unbonded contact.
template <class L>
concept law_computes_contact = law_contact_callable_as<L, const L&>;

/// contact() exists but is not a const member function (the one diagnosis: "add const").
template <class L>
concept law_contact_not_const = !law_computes_contact<L> && law_contact_callable_as<L, L&>;

/// Optional promise of a law: its results never carry a pure moment (`pair_force::moment` is
/// always zero), declared as `static constexpr bool moment_free = true;`. The engine then
/// skips adding the moment to the torques. A law without the declaration is treated as one
/// that may apply moments.
template <class L>
concept moment_free = requires {
  requires L::moment_free;
};

/// The law reports its stiffness for the critical time-step estimate.
template <class L>
concept law_reports_stiffness = law_has_types<L> &&
    requires(const L& law, const pair_geometry<typename L::space_type>& g) {
  { law.stiffness(g) } -> std::same_as<pair_stiffness<typename L::space_type::scalar>>;
};

/// The law reports the elastic energy stored in a contact state.
template <class L>
concept law_reports_energy = law_has_types<L> &&
    requires(const L& law, const pair_geometry<typename L::space_type>& g,
             const typename L::contact_state& s) {
  { law.elastic_energy(g, s) } -> std::convertible_to<typename L::space_type::scalar>;
};

/// A contact law: every requirement above.
template <class L>
concept contact_law =
    law_has_types<L> && law_state_storable<L> && law_constructible<L> && law_has_params<L> &&
    law_computes_contact<L> && law_reports_stiffness<L> && law_reports_energy<L>;

namespace detail {
struct bonded_probe {
  int bonded;
};
// Name lookup of `bonded` in this class is ambiguous exactly when L has a member of that name
// (a function, an overload set or a template alike), which `&L::bonded` cannot tell.
template <class L>
struct bonded_lookup : L, bonded_probe {};
template <class L>
consteval bool names_bonded() {
  if constexpr (!std::is_class_v<L>) {
    return false;
  } else if constexpr (std::is_final_v<L>) {
    return requires { &L::bonded; };
  } else {
    return !requires { &bonded_lookup<L>::bonded; };
  }
}
}  // namespace detail

/// The law means to carry bonds: it declares `bond_state` or `bond_params`, or has a member
/// named `bonded`. Such a law is held to every bonded_law requirement (a slip in one of them
/// must not quietly give a scene without bonds).
template <class L>
concept meant_to_be_bonded = requires {
  typename L::bond_state;
}
|| requires { typename L::bond_params; }
|| detail::names_bonded<L>();

/// The per-bond state is a regular value type that can be copied bytewise to checkpoints.
template <class L>
concept law_bond_state_storable = requires {
  typename L::bond_state;
}
&&std::semiregular<typename L::bond_state>&& bytewise_copyable<typename L::bond_state>;

/// The law installs a bond on a pair from its geometry.
template <class L>
concept law_installs_bond = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g) {
  { law.install(g) } -> std::same_as<typename L::bond_state>;
};

/// bonded() with the law's signature can be called on a law reached as \p Self (as
/// law_contact_callable_as).
template <class L, class Self>
concept law_bonded_callable_as = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(Self law, const pair_geometry<typename L::space_type>& g,
              const pair_kinematics<typename L::space_type>& k, typename L::space_type::scalar dt,
              const typename L::contact_state& c, const typename L::bond_state& b) {
  {
    law.bonded(g, k, dt, c, b)
    } -> std::same_as<
        bonded_result<typename L::space_type, typename L::contact_state, typename L::bond_state>>;
};

/// The law computes one step of a bonded pair.
template <class L>
concept law_computes_bonded = law_bonded_callable_as<L, const L&>;

/// bonded() exists with the right parameters but is not a const member function.
template <class L>
concept law_bonded_not_const = !law_computes_bonded<L> && law_bonded_callable_as<L, L&>;

/// The law reports the stiffness and the strain energy of a bond.
template <class L>
concept law_reports_bond_stiffness = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g,
              const typename L::bond_state& b) {
  { law.bond_stiffness(g, b) } -> std::same_as<pair_stiffness<typename L::space_type::scalar>>;
};
template <class L>
concept law_reports_bond_energy = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g,
              const typename L::bond_state& b) {
  { law.bond_energy(g, b) } -> std::convertible_to<typename L::space_type::scalar>;
};

/// A bonded law: a contact law that also carries bonds (bond_state, install, bonded,
/// bond_stiffness, bond_energy).
template <class L>
concept bonded_law = contact_law<L> && law_bond_state_storable<L> && law_installs_bond<L> &&
    law_computes_bonded<L> && law_reports_bond_stiffness<L> && law_reports_bond_energy<L>;

/// A contact-law policy for a space.
template <class P, class Space>
concept contact_law_policy =
    law_policy_binds<P, Space> && contact_law<typename P::template bind<Space>>;

/// Checks the bond part of a law that is meant to be bonded (true for any other law), one
/// static_assert line per unmet requirement.
template <class L>
consteval bool diagnose_bonded_law() {
  if constexpr (!meant_to_be_bonded<L>) {
    return true;
  } else if constexpr (!requires { typename L::bond_state; }) {
    static_assert(
        requires { typename L::bond_state; },
        "bonded law: needs 'using bond_state = ...;' (per-bond state), or no member "
        "named 'bonded' or 'bond_params' for a law without bonds");
    return false;
  } else {
    static_assert(law_bond_state_storable<L>,
                  "bonded law: 'bond_state' must be default-constructible and trivially "
                  "copyable, as it is copied bytewise (plain scalars and Eigen "
                  "fixed-size vectors; no std::vector, std::string or pointer)");
    static_assert(law_installs_bond<L>,
                  "bonded law: needs 'bond_state install(const pair_geometry<space_type>&) "
                  "const' (the bond of a pair installed at its current geometry)");
    if constexpr (law_bonded_not_const<L>) {
      static_assert(law_computes_bonded<L>,
                    "bonded law: 'bonded()' must be a const member function: add 'const' after "
                    "its parameter list (a law is pure; its states are the arguments)");
    } else {
      static_assert(law_computes_bonded<L>,
                    "bonded law: needs 'bonded_result<space_type, contact_state, bond_state> "
                    "bonded(const pair_geometry<space_type>&, const pair_kinematics<space_type>&, "
                    "scalar dt, const contact_state& contact, const bond_state& bond) const'");
    }
    static_assert(law_reports_bond_stiffness<L>,
                  "bonded law: needs 'pair_stiffness<scalar> bond_stiffness(const "
                  "pair_geometry<space_type>&, const bond_state&) const' (for the critical time "
                  "step)");
    static_assert(law_reports_bond_energy<L>,
                  "bonded law: needs 'scalar bond_energy(const pair_geometry<space_type>&, const "
                  "bond_state&) const' (for the energy ledger)");
    return bonded_law<L>;
  }
}

/// Checks a contact-law policy and prints one static_assert line per unmet requirement.
/// Returns true when the policy is valid. Called first thing by lithodem::simulation.
template <class P, class Space>
consteval bool diagnose_contact_law() {
  if constexpr (!law_policy_binds<P, Space>) {
    static_assert(law_policy_binds<P, Space>,
                  "contact law policy: needs a member 'template <class Space> using bind = "
                  "your_law<Space>;' naming the law for a space");
    return false;
  } else {
    using L = typename P::template bind<Space>;
    if constexpr (!law_has_types<L>) {
      static_assert(
          requires { typename L::space_type; }, "contact law: needs 'using space_type = Space;'");
      static_assert(
          requires { typename L::params_type; },
          "contact law: needs 'using params_type = ...;' (the parameter aggregate)");
      static_assert(
          requires { typename L::contact_state; },
          "contact law: needs 'using contact_state = ...;' (per-contact state; an "
          "empty struct for a history-free law)");
      return false;
    } else {
      static_assert(std::is_same_v<typename L::space_type, Space>,
                    "contact law: 'space_type' must be the scene's space");
      static_assert(law_state_storable<L>,
                    "contact law: 'contact_state' must be default-constructible and trivially "
                    "copyable, as it is copied bytewise (plain scalars and Eigen "
                    "fixed-size vectors; no std::vector, std::string or pointer)");
      static_assert(law_constructible<L>,
                    "contact law: needs a constructor 'explicit your_law(const params_type&)' "
                    "that validates the parameters");
      static_assert(law_has_params<L>, "contact law: needs 'const params_type& params() const'");
      if constexpr (law_contact_not_const<L>) {
        static_assert(law_computes_contact<L>,
                      "contact law: 'contact()' must be a const member function: add 'const' "
                      "after its parameter list (a law is pure; its state is the argument)");
      } else {
        static_assert(law_computes_contact<L>,
                      "contact law: needs 'contact_result<space_type, contact_state> "
                      "contact(const pair_geometry<space_type>&, const "
                      "pair_kinematics<space_type>&, scalar dt, const contact_state& previous) "
                      "const'");
      }
      static_assert(law_reports_stiffness<L>,
                    "contact law: needs 'pair_stiffness<scalar> stiffness(const "
                    "pair_geometry<space_type>&) const' (for the critical time step)");
      static_assert(law_reports_energy<L>,
                    "contact law: needs 'scalar elastic_energy(const pair_geometry<space_type>&, "
                    "const contact_state&) const' (for the energy ledger)");
      if constexpr (contact_law<L>) {
        return diagnose_bonded_law<L>();
      } else {
        return false;
      }
    }
  }
}

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/concepts.hpp
// ---- begin include/lithodem/contact/jiang_bond.hpp
/// \file jiang_bond.hpp
/// \brief The Jiang bond contact model for rock (2D): a breakable elastic bond of width B_b in
/// parallel with the unbonded Jiang contact (contact::linear_rolling), after Jiang, Chen &
/// Crosta (2015, IJRMMS 78) as recapped by Jiang et al., "DEM investigation of weathered rocks
/// using a novel bond contact model" (section 3.1, Figs. 4-6, Table 3).
///
///     using scene = simulation<dim2, detect::cell_grid,
///                              contact::jiang_bond<envelope::logarithmic,
///                              interaction::elliptical>, integrate::velocity_verlet,
///                              damping::local>;
///
/// Equations (conventions of contact/pair.hpp; 2D per unit thickness; the reconstruction
/// status of each item is given in docs/contact-laws.md, the reasoning behind each
/// reconstructed item in docs/reconstructions.md):
/// - Particle part: the unbonded Jiang, Yu & Harris (2005) contact, reused from
///   contact/linear.hpp with k_n, k_s, friction mu_p, contact width beta_p r_common, rolling
///   limit F_n beta_p r_common / 6 and the rolling-angle convention of that header. It carries
///   no tension and acts only while the discs overlap.
/// - Bond part (elastic-bond variant; docs/reconstructions.md, 'Jiang bond structure'):
///   normal force F_n^b = k_n^b (d_0 - d) from the stress-free reference distance d_0 stored at
///   installation (absolute, no drift; compression positive), shear force
///   F_s^b <- F_s^b - k_s^b v_s dt and rolling moment M^b <- M^b - k_r^b omega_rel dt, both as
///   scalars of the co-rotating (n, t) frame. k_n^b = bond_normal_stiffness_ratio k_n,
///   k_s^b = bond_shear_stiffness_ratio k_s, bond width B_b = bond_width_ratio r_common and
///   k_r^b = k_n^b B_b^2 / 12 per rad of Jiang rolling angle (uniform normal elements over
///   the width; docs/reconstructions.md, 'Bond and contact springs'), i.e. k_n^b B_b^2/24
///   per rad of relative rotation with rolling_angle::jiang and k_n^b B_b^2/12 with
///   rolling_angle::relative_rotation.
/// - Strength (bond_envelope.hpp): tension cut-off R_t, compression cut-off R_c and, between
///   them, R_s = mu_b S(F_n), R_r = beta_b r_common S(F_n)/6 with the Shape policy S and the
///   Interaction policy for shear and rolling. The bond breaks, irreversibly, in the first
///   step its action reaches the envelope; the bond part is then excluded from that step's
///   force and its strain energy 1/2 (F_n^2/k_n^b + F_s^2/k_s^b + M^2/k_r^b) is released.
/// - Total action on j: particle part + bond part. After breakage only the particle part
///   remains (no tension, Coulomb mu_p, rolling limit); the pair never re-bonds.
/// - Which action enters the envelope (docs/reconstructions.md, 'Which force enters the
///   envelope'): by default the bond part alone (envelope_force::bond). The particle part keeps
///   its own residual limits, so in total-force space the pair's strength is the residual
///   frictional plane plus the bond's peak section on top of it ("above the residual planar
///   envelope the peak section is the bond's"), and the cut-offs R_t, R_c are properties of the
///   cement that do not depend on the particle stiffness or on an overlap present at
///   installation. envelope_force::total evaluates the envelope with the total action instead
///   (closer to the glued-rod tests the envelope was measured on, where only the total force is
///   observable).
#ifndef LITHODEM_CONTACT_JIANG_BOND_HPP
#define LITHODEM_CONTACT_JIANG_BOND_HPP

// ---- begin include/lithodem/contact/bonded_law.hpp
/// \file bonded_law.hpp
/// \brief What a bonded law built on a contact law shares: the bond acts in parallel with an
/// unbonded contact law that also carries the pair after breakage (contact::jiang_bond on
/// linear_rolling, contact::parallel_bond on linear).
///
/// bonded_law_base stores the bonded law's parameters and its contact law, forwards the
/// contact_law part of the contract (contact(), stiffness(), elastic_energy()) to it, and
/// gives bonded() its two common pieces: the contact part of the step and the result of a
/// bond that breaks within the step. The derived law keeps the bond itself: its state,
/// stiffness, strength and energy.
#ifndef LITHODEM_CONTACT_BONDED_LAW_HPP
#define LITHODEM_CONTACT_BONDED_LAW_HPP


namespace lithodem::contact {

/// Parameters and contact law of a bonded law, and the contact_law members forwarded to it.
/// \tparam ContactLaw the unbonded law acting in parallel with the bond and surviving it
/// \tparam Params     the bonded law's parameters
template <class ContactLaw, class Params>
class bonded_law_base {
 public:
  using contact_law_type = ContactLaw;
  using space_type = typename ContactLaw::space_type;
  using scalar = typename space_type::scalar;
  using contact_state = typename ContactLaw::contact_state;
  using params_type = Params;

  /// The parameters as given.
  const params_type& params() const noexcept { return m_params; }
  /// The contact law that acts in parallel with the bond.
  const contact_law_type& contact_law() const noexcept { return m_contact; }

  /// Unbonded contact (after breakage, or a pair that was never bonded): the contact law's.
  contact_result<space_type, contact_state> contact(const pair_geometry<space_type>& g,
                                                    const pair_kinematics<space_type>& k, scalar dt,
                                                    const contact_state& prev) const noexcept {
    return m_contact.contact(g, k, dt, prev);
  }
  /// Stiffness of the contact part (critical time step).
  pair_stiffness<scalar> stiffness(const pair_geometry<space_type>& g) const noexcept {
    return m_contact.stiffness(g);
  }
  /// Elastic energy of the contact part (J).
  scalar elastic_energy(const pair_geometry<space_type>& g, const contact_state& s) const noexcept {
    return m_contact.elastic_energy(g, s);
  }

 protected:
  /// Stores \p params (validated by the derived law) and builds the contact law from
  /// \p contact.
  bonded_law_base(const params_type& params, const typename ContactLaw::params_type& contact)
      : m_params(params), m_contact(contact) {}

  /// The contact part of one bonded step: advances the contact state into \p r (next state,
  /// friction and dashpot work) and returns its result, whose force the bond adds to.
  template <class BondState>
  contact_result<space_type, contact_state> contact_part(
      bonded_result<space_type, contact_state, BondState>& r, const pair_geometry<space_type>& g,
      const pair_kinematics<space_type>& k, scalar dt, const contact_state& c) const noexcept {
    const auto cr = m_contact.contact(g, k, dt, c);
    r.next_contact = cr.next;
    r.friction_work = cr.friction_work;
    r.dashpot_work = cr.dashpot_work;
    return cr;
  }

  /// \p r for a bond that breaks in this step in \p mode, releasing \p energy: the bond is
  /// gone within the step, so only the contact part \p cr acts, and \p b is kept unchanged.
  template <class BondState>
  static bonded_result<space_type, contact_state, BondState> broken_bond(
      bonded_result<space_type, contact_state, BondState>& r,
      const contact_result<space_type, contact_state>& cr, const BondState& b, failure_mode mode,
      scalar energy) noexcept {
    r.broken = mode;
    r.released_energy = energy;
    r.next_bond = b;
    r.f = cr.f;
    return r;
  }

  params_type m_params;
  contact_law_type m_contact;
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/bonded_law.hpp
// ---- begin include/lithodem/contact/jiang_bond_simd.hpp
/// \file jiang_bond_simd.hpp
/// \brief The Jiang bond (2D, double, contact part without dashpots) on two bonds at a time
/// (SSE2): the bond kernel (contact/kernel.hpp) that contact::jiang_bond declares.
///
/// The same arithmetic as jiang_bond_law<space<2, double>, ...>::bonded() (its unbonded
/// contact part, basic_linear_law<space<2, double>, true>::contact(), included) followed by
/// the engine's pair geometry, kinematics, commit and force accumulation
/// (scene/simulation.hpp), done in the two lanes of an SSE2 register, one bond per lane. As in
/// contact/linear_simd.hpp every lane operation is the scalar path's IEEE operation in the same
/// order (note the two orders of the tangential increments: (k_s dt) v_s for the contact part,
/// (k_s^b v_s) dt for the bond, as the laws write them), so the results are the same bits
/// where the compiler forms no fused multiply-add. The envelope check runs per lane on the
/// law's own envelope (bond_envelope::mode_of), so every shape and interaction policy is
/// served.
///
/// Only intact bonds that stay intact are vectorised: a group of two bonds where one breaks
/// this step, sits at zero distance or exceeds the overlap guard is handed back, untouched, to
/// the scalar path (which records the break or reports the guard), as is the last bond of an
/// odd range. Sign conventions are the laws': n from i to j, forces and moments on j,
/// tangential quantities along t = (-n_y, n_x), bond normal force compression positive.
#ifndef LITHODEM_CONTACT_JIANG_BOND_SIMD_HPP
#define LITHODEM_CONTACT_JIANG_BOND_SIMD_HPP

// ---- begin include/lithodem/contact/kernel.hpp
/// \file kernel.hpp
/// \brief The kernel customization point: how a law hands the engine a fast path for its pair
/// loop or its bond loop, without the engine naming the law.
///
/// A law opts in with a member type, `using pair_kernel = my_kernel;` (unbonded contacts) or
/// `using bond_kernel = my_kernel;` (bonds), or declines with `kernel::none`. The engine asks
/// the concepts below and, where a kernel serves the law, hands it a batch view of the arrays
/// of one range of pairs (or bonds) instead of running its scalar loop over them:
///
///     struct my_kernel {
///       // Whether the kernel serves the law as configured (e.g. not with dashpots).
///       static bool applies(const my_law& law) noexcept;
///       // Evaluates pairs [begin, end) and returns how many touch; scalar_pair(c) runs the
///       // engine's scalar path on pair c (returns 1 when it touches) for the pairs the kernel
///       // leaves alone. Mixed: honour batch.shared and batch.rec (a thread team's pass).
///       template <bool Mixed, class ScalarPair>
///       static std::size_t evaluate(const my_law& law,
///                                   const kernel::pair_batch<space_type, contact_state>& batch,
///                                   std::size_t begin, std::size_t end, ScalarPair&& scalar_pair);
///     };
///
/// A kernel owes the engine what its scalar loop does: the same next states, the same forces
/// added in pair order (F_j += f, F_i -= f, then the torques), and, in the mixed variant, the
/// pair record (pair_record) of every pair with a shared end instead of adding into that end.
/// The engine runs a kernel only while vectorised() is on and the energy ledger is off (the
/// ledger needs the per-pair work terms only the scalar path reports). A pair kernel serves
/// unbonded laws only (a bonded law's contacts are evaluated with their bonds).
///
/// This header depends on core types only, so a law's kernel header can include it without
/// pulling in the engine.
#ifndef LITHODEM_CONTACT_KERNEL_HPP
#define LITHODEM_CONTACT_KERNEL_HPP


#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace lithodem::contact::kernel {

/// The layout of one pair record, the action of one pair on its ends as a thread team's pass
/// writes it for the particles it gathers afterwards: the force on j (dim scalars), then the
/// term added to T_i, then the term added to T_j (one scalar each in 2D, three in 3D). A
/// subtraction T_i -= a is recorded as +(-a): IEEE gives x - a and x + (-a) the same bits, so
/// the gather only adds. A pair that acts on nothing records zeros.
template <class Space>
struct pair_record {
  /// Components of one angular quantity (torque, moment).
  static constexpr std::size_t ang_dim = Space::dim == 2 ? 1 : 3;
  static constexpr std::size_t force = 0;                        ///< offset of the force on j
  static constexpr std::size_t torque_i = Space::dim;            ///< offset of i's torque term
  static constexpr std::size_t torque_j = Space::dim + ang_dim;  ///< offset of j's torque term
  /// Scalars per record: record k starts at rec + stride * k.
  static constexpr std::size_t stride = Space::dim + 2 * ang_dim;
};

/// The arrays a pair kernel reads and writes for one range of the contact store, indexed by
/// particle slot (x, v, w, r, inv_mass, F, T, shared) and by pair (si, sj, states, records).
/// Units SI; the pair's normal points from slot si[c] (lower id) to sj[c].
template <class Space, class ContactState>
struct pair_batch {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  /// Scalars per pair record (pair_record<Space>::stride).
  static constexpr std::size_t record_stride = pair_record<Space>::stride;

  const vec* x = nullptr;            ///< positions (m)
  const vec* v = nullptr;            ///< velocities (m/s)
  const angvel* w = nullptr;         ///< angular velocities (rad/s)
  const scalar* r = nullptr;         ///< radii (m)
  const scalar* inv_mass = nullptr;  ///< inverse inertial masses (1/kg; 0: fixed)
  const slot_index* si = nullptr;    ///< slot of each pair's lower id
  const slot_index* sj = nullptr;    ///< slot of each pair's higher id
  ContactState* states = nullptr;    ///< previous states in, next states out
  vec* F = nullptr;                  ///< force accumulators (N)
  angvel* T = nullptr;               ///< torque accumulators (N m)
  /// Mixed variant only: per slot, 1 where the engine gathers the forces from the records.
  const std::uint8_t* shared = nullptr;
  scalar* rec = nullptr;  ///< mixed variant only: record_stride scalars per pair
  scalar dt = 0;          ///< time step (s)
  /// Overlap guard: a pair with overlap / min(r_i, r_j) above it goes to the scalar path,
  /// which reports it.
  scalar guard = 0;
};

/// The arrays a bond kernel reads and writes for one range of the bond store: as pair_batch,
/// indexed by bond, plus each bond's entry in the contact store (the bond's unbonded contact
/// part) and the bond states.
template <class Space, class ContactState, class BondState>
struct bond_batch {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  /// Scalars per pair record (pair_record<Space>::stride).
  static constexpr std::size_t record_stride = pair_record<Space>::stride;

  const vec* x = nullptr;                  ///< positions (m)
  const vec* v = nullptr;                  ///< velocities (m/s)
  const angvel* w = nullptr;               ///< angular velocities (rad/s)
  const scalar* r = nullptr;               ///< radii (m)
  const scalar* inv_mass = nullptr;        ///< inverse inertial masses (1/kg; 0: fixed)
  const slot_index* si = nullptr;          ///< slot of each bond's lower id
  const slot_index* sj = nullptr;          ///< slot of each bond's higher id
  const std::uint32_t* contact = nullptr;  ///< each bond's contact-store index, or no_contact
  ContactState* contacts = nullptr;        ///< contact states, indexed by contact (in and out)
  BondState* bonds = nullptr;              ///< bond states, indexed by bond (in and out)
  vec* F = nullptr;                        ///< force accumulators (N)
  angvel* T = nullptr;                     ///< torque accumulators (N m)
  const std::uint8_t* shared = nullptr;    ///< mixed variant only: as pair_batch::shared
  scalar* rec = nullptr;                   ///< mixed variant only: record_stride per bond
  scalar dt = 0;                           ///< time step (s)
  scalar guard = 0;                        ///< overlap guard, as pair_batch::guard
  /// The marker of a bond without a contact entry (its contact part starts from the default
  /// state and is not stored).
  std::uint32_t no_contact = 0xffffffffu;
};

/// The member type of a law that declines a kernel: `using pair_kernel = kernel::none;`.
struct none {};

/// Stands for the engine's scalar path in the concepts: called with a pair (bond) index, it
/// returns 1 when the pair touches (the bond counts as touching), 0 otherwise.
struct scalar_path {
  int operator()(std::size_t) const;
};

/// The law declares a pair kernel (kernel::none included).
template <class Law>
concept declares_pair_kernel = requires {
  typename Law::pair_kernel;
};
/// The law declares a bond kernel (kernel::none included).
template <class Law>
concept declares_bond_kernel = requires {
  typename Law::bond_kernel;
};

/// K says whether it serves the law as configured.
template <class K, class Law>
concept kernel_applies = requires(const Law& law) {
  { K::applies(law) } -> std::convertible_to<bool>;
};

/// K evaluates a range of pairs of Law, in both variants.
template <class K, class Law>
concept pair_kernel_evaluates = requires(
    const Law& law, const pair_batch<typename Law::space_type, typename Law::contact_state>& batch,
    std::size_t n, scalar_path one) {
  { K::template evaluate<false>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
  { K::template evaluate<true>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
};

/// K evaluates a range of bonds of Law, in both variants.
template <class K, class Law>
concept bond_kernel_evaluates =
    requires(const Law& law,
             const bond_batch<typename Law::space_type, typename Law::contact_state,
                              typename Law::bond_state>& batch,
             std::size_t n, scalar_path one) {
  { K::template evaluate<false>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
  { K::template evaluate<true>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
};

/// K is a pair kernel for Law.
template <class K, class Law>
concept pair_kernel_for = kernel_applies<K, Law> && pair_kernel_evaluates<K, Law>;
/// K is a bond kernel for Law.
template <class K, class Law>
concept bond_kernel_for = kernel_applies<K, Law> && bond_kernel_evaluates<K, Law>;

/// The law has a pair kernel the engine can use (declared, not none, complete).
template <class Law>
concept has_pair_kernel =
    declares_pair_kernel<Law> && !std::is_same_v<typename Law::pair_kernel, none> &&
    pair_kernel_for<typename Law::pair_kernel, Law>;
/// The law has a bond kernel the engine can use (declared, not none, complete).
template <class Law>
concept has_bond_kernel =
    declares_bond_kernel<Law> && !std::is_same_v<typename Law::bond_kernel, none> &&
    bond_kernel_for<typename Law::bond_kernel, Law>;

/// Checks the kernels a law declares and prints one static_assert line per unmet requirement.
/// Returns true when every declared kernel is complete (a law that declares none is fine).
template <class Law>
consteval bool diagnose_kernels() {
  bool ok = true;
  if constexpr (declares_pair_kernel<Law>) {
    using K = typename Law::pair_kernel;
    if constexpr (!std::is_same_v<K, none>) {
      static_assert(kernel_applies<K, Law>,
                    "pair kernel: needs 'static bool applies(const law&)' (whether the kernel "
                    "serves the law as configured)");
      static_assert(pair_kernel_evaluates<K, Law>,
                    "pair kernel: needs 'template <bool Mixed, class ScalarPair> static "
                    "std::size_t evaluate(const law&, const kernel::pair_batch<space_type, "
                    "contact_state>&, std::size_t begin, std::size_t end, ScalarPair&&)'");
      ok = ok && pair_kernel_for<K, Law>;
    }
  }
  if constexpr (declares_bond_kernel<Law>) {
    using K = typename Law::bond_kernel;
    if constexpr (!std::is_same_v<K, none>) {
      static_assert(kernel_applies<K, Law>,
                    "bond kernel: needs 'static bool applies(const law&)' (whether the kernel "
                    "serves the law as configured)");
      static_assert(bond_kernel_evaluates<K, Law>,
                    "bond kernel: needs 'template <bool Mixed, class ScalarBond> static "
                    "std::size_t evaluate(const law&, const kernel::bond_batch<space_type, "
                    "contact_state, bond_state>&, std::size_t begin, std::size_t end, "
                    "ScalarBond&&)'");
      ok = ok && bond_kernel_for<K, Law>;
    }
  }
  return ok;
}

}  // namespace lithodem::contact::kernel

#endif
// ---- end include/lithodem/contact/kernel.hpp
// ---- begin include/lithodem/contact/linear_simd.hpp
/// \file linear_simd.hpp
/// \brief The 2D linear law without dashpots on two pairs at a time (SSE2): the pair kernel
/// (contact/kernel.hpp) that contact::linear declares for 2D, double.
///
/// The same arithmetic as basic_linear_law<space<2, double>, false>::contact() followed by the
/// engine's pair geometry, kinematics and force accumulation (scene/simulation.hpp), done in the
/// two lanes of an SSE2 register, one pair per lane. Every lane operation is the IEEE operation
/// of the scalar path, in the same order, so the results are the same bits wherever the
/// compiler does not contract a x b + c into a fused multiply-add (generic x86-64 builds; with
/// -march=native and FMA both paths still agree to rounding). The forces are added pair by pair
/// in list order, as in the scalar loop: pairs that share a particle see the same sums.
///
/// Only the common case is vectorised: a group of two pairs that holds a touching pair at zero
/// distance, with no overlap left after the square root, or with an overlap above the guard
/// is handed back to the scalar path (which reports the guard), as is the last pair of an odd
/// range. Sign conventions are the law's: the normal n points from i to j, the force is the
/// force on j, the tangential spring is a scalar along t = (-n_y, n_x).
#ifndef LITHODEM_CONTACT_LINEAR_SIMD_HPP
#define LITHODEM_CONTACT_LINEAR_SIMD_HPP


#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <type_traits>

#if defined(__SSE2__) || defined(_M_X64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2)
#include <emmintrin.h>
#define LITHODEM_HAS_SSE2 1
#else
#define LITHODEM_HAS_SSE2 0
#endif

namespace lithodem::contact::simd {

/// True where the two-pair kernel is compiled (x86-64 and any target with SSE2).
inline constexpr bool has_linear_pairs_2d = LITHODEM_HAS_SSE2 != 0;

/// The law's parameters for one step.
struct linear_pairs_2d_params {
  double kn = 0;     ///< normal stiffness (N/m)
  double ks_dt = 0;  ///< tangential stiffness x time step, k_s dt (N s/m), as the law forms it
  double mu = 0;     ///< friction coefficient (-)
};

#if LITHODEM_HAS_SSE2

namespace detail {

// The pieces both two-pair kernels (this file and jiang_bond_simd.hpp) share. Lane k holds
// pair k of the group: (i0, j0) and (i1, j1).

/// The pair record layout (kernel::pair_record) both kernels write.
using record_2d = kernel::pair_record<space<2, double>>;
// store_pair_records writes (f_x, f_y) and (t_i, t_j) with one packed store each, and
// fills the whole record (an open pair's record is zeros): the record must be exactly
// f_x, f_y, t_i, t_j.
static_assert(record_2d::force == 0 && record_2d::torque_i == 2 && record_2d::torque_j == 3 &&
                  record_2d::stride == 4,
              "simd::detail::store_pair_records: the pair record layout changed");

/// X, Y: the components of a[j] - a[i] for both pairs (positions: x_j - x_i).
LITHODEM_ALWAYS_INLINE void lane_differences(const Eigen::Vector2d* a, std::uint32_t i0,
                                             std::uint32_t i1, std::uint32_t j0, std::uint32_t j1,
                                             __m128d& X, __m128d& Y) {
  const __m128d d0 = _mm_sub_pd(_mm_loadu_pd(a[j0].data()), _mm_loadu_pd(a[i0].data()));
  const __m128d d1 = _mm_sub_pd(_mm_loadu_pd(a[j1].data()), _mm_loadu_pd(a[i1].data()));
  X = _mm_unpacklo_pd(d0, d1);
  Y = _mm_unpackhi_pd(d0, d1);
}

/// s[k0] in lane 0, s[k1] in lane 1.
LITHODEM_ALWAYS_INLINE __m128d lanes(const double* s, std::uint32_t k0, std::uint32_t k1) {
  return _mm_set_pd(s[k1], s[k0]);
}

/// Tangential relative velocity of the contact points, v_rel . t with t = (-n_y, n_x), where
/// v_rel = (v_j - v_i) + (w_i l_i + w_j l_j) (n_y, -n_x), as the engine's pair kinematics form
/// it; v_x (-n_y) + v_y n_x is written as a difference (the same IEEE result).
LITHODEM_ALWAYS_INLINE __m128d tangential_velocity(const Eigen::Vector2d* v, std::uint32_t i0,
                                                   std::uint32_t i1, std::uint32_t j0,
                                                   std::uint32_t j1, __m128d WI, __m128d WJ,
                                                   __m128d LI, __m128d LJ, __m128d NX, __m128d NY) {
  __m128d DVX, DVY;
  lane_differences(v, i0, i1, j0, j1, DVX, DVY);
  const __m128d SPIN = _mm_add_pd(_mm_mul_pd(WI, LI), _mm_mul_pd(WJ, LJ));
  const __m128d VX = _mm_add_pd(DVX, _mm_mul_pd(SPIN, NY));
  const __m128d VY = _mm_sub_pd(DVY, _mm_mul_pd(SPIN, NX));
  return _mm_sub_pd(_mm_mul_pd(VY, NX), _mm_mul_pd(VX, NY));
}

/// F_j += f, F_i -= f (f packed as (f_x, f_y)).
LITHODEM_ALWAYS_INLINE void add_pair_force(Eigen::Vector2d* F, std::uint32_t i, std::uint32_t j,
                                           __m128d f) {
  _mm_storeu_pd(F[j].data(), _mm_add_pd(_mm_loadu_pd(F[j].data()), f));
  _mm_storeu_pd(F[i].data(), _mm_sub_pd(_mm_loadu_pd(F[i].data()), f));
}

/// The records of pairs k and k + 1 (kernel::pair_record: f_x, f_y, t_i, t_j) from the lanes.
LITHODEM_ALWAYS_INLINE void store_pair_records(double* rec, std::size_t k, __m128d FX, __m128d FY,
                                               __m128d TI, __m128d TJ) {
  double* const q = rec + record_2d::stride * k;
  _mm_storeu_pd(q + record_2d::force, _mm_unpacklo_pd(FX, FY));
  _mm_storeu_pd(q + record_2d::torque_i, _mm_unpacklo_pd(TI, TJ));
  _mm_storeu_pd(q + record_2d::stride + record_2d::force, _mm_unpackhi_pd(FX, FY));
  _mm_storeu_pd(q + record_2d::stride + record_2d::torque_i, _mm_unpackhi_pd(TI, TJ));
}

}  // namespace detail

/// Evaluates the candidate pairs [begin, end) and returns how many touch. \p scalar_pair(c)
/// evaluates pair c on the scalar path and returns 1 when it touches, 0 otherwise; it is
/// called, in pair order, for both pairs of a group the kernel leaves alone and for the last
/// pair of an odd range. \p a is the engine's batch (its dt is not read: the law's k_s dt is
/// in \p p). \tparam Mixed honour a.shared and a.rec (\p scalar_pair must do the same).
template <bool Mixed = false, class State, class ScalarPair>
inline std::size_t linear_pairs_2d(const kernel::pair_batch<space<2, double>, State>& a,
                                   const linear_pairs_2d_params& p, std::size_t begin,
                                   std::size_t end, ScalarPair&& scalar_pair) {
  // The kernel reads and writes the state as one double, the tangential spring.
  static_assert(sizeof(State) == sizeof(double) && std::is_standard_layout_v<State>,
                "linear_pairs_2d: the contact state must be one double (the spring)");
  const __m128d zero = _mm_setzero_pd();
  const __m128d half = _mm_set1_pd(0.5);
  const __m128d kn = _mm_set1_pd(p.kn);
  const __m128d ks_dt = _mm_set1_pd(p.ks_dt);
  const __m128d mu = _mm_set1_pd(p.mu);
  const __m128d guard = _mm_set1_pd(a.guard);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const Eigen::Vector2d* const x = a.x;
  const Eigen::Vector2d* const v = a.v;
  const double* const w = a.w;
  const double* const r = a.r;
  double* const shear = reinterpret_cast<double*>(a.states);
  Eigen::Vector2d* const F = a.F;
  double* const T = a.T;
  std::size_t touching = 0;
  std::size_t c = begin;
  for (; c + 2 <= end; c += 2) {
    const std::uint32_t i0 = a.si[c], i1 = a.si[c + 1];
    const std::uint32_t j0 = a.sj[c], j1 = a.sj[c + 1];
    // Lane k holds pair c + k; DX, DY: the components of x_j - x_i.
    __m128d DX, DY;
    detail::lane_differences(x, i0, i1, j0, j1, DX, DY);
    const __m128d D2 = _mm_add_pd(_mm_mul_pd(DX, DX), _mm_mul_pd(DY, DY));
    const __m128d RI = detail::lanes(r, i0, i1);
    const __m128d RJ = detail::lanes(r, j0, j1);
    const __m128d RS = _mm_add_pd(RI, RJ);
    // Touching as the scalar loop decides it: not (d^2 >= (r_i + r_j)^2), true for a NaN.
    const __m128d touch = _mm_cmpnge_pd(D2, _mm_mul_pd(RS, RS));
    const int tmask = _mm_movemask_pd(touch);
    bool sh = false;  // an end of either pair is shared (mixed variant)
    if constexpr (Mixed) sh = (a.shared[i0] | a.shared[j0] | a.shared[i1] | a.shared[j1]) != 0;
    if (tmask == 0) {
      // Both open: the history is reset (the law's default state).
      _mm_storeu_pd(shear + c, zero);
      if (LITHODEM_UNLIKELY(sh)) detail::store_pair_records(a.rec, c, zero, zero, zero, zero);
      continue;
    }
    const __m128d D = _mm_sqrt_pd(D2);
    const __m128d OV = _mm_sub_pd(RS, D);  // overlap (r_i + r_j) - d
    // Lanes left to the scalar path: d not > 0 (normal undefined), overlap not > 0 (the law's
    // open branch), overlap > guard x min(r_i, r_j) (reported there).
    const __m128d odd = _mm_or_pd(_mm_or_pd(_mm_cmpngt_pd(D, zero), _mm_cmpngt_pd(OV, zero)),
                                  _mm_cmpgt_pd(OV, _mm_mul_pd(guard, _mm_min_pd(RI, RJ))));
    if (LITHODEM_UNLIKELY(_mm_movemask_pd(_mm_and_pd(odd, touch)) != 0)) {
      touching += static_cast<std::size_t>(scalar_pair(c));
      touching += static_cast<std::size_t>(scalar_pair(c + 1));
      continue;
    }
    const __m128d NX = _mm_div_pd(DX, D);
    const __m128d NY = _mm_div_pd(DY, D);
    const __m128d H = _mm_mul_pd(half, OV);
    const __m128d LI = _mm_sub_pd(RI, H);  // lever of i: r_i - overlap / 2
    const __m128d LJ = _mm_sub_pd(RJ, H);
    const __m128d VS = detail::tangential_velocity(v, i0, i1, j0, j1, detail::lanes(w, i0, i1),
                                                   detail::lanes(w, j0, j1), LI, LJ, NX, NY);
    const __m128d FN = _mm_mul_pd(kn, OV);  // > 0 here: max(F_n, 0) is F_n
    __m128d S = _mm_sub_pd(_mm_loadu_pd(shear + c), _mm_mul_pd(ks_dt, VS));
    const __m128d LIM = _mm_mul_pd(mu, FN);
    const __m128d MAG = _mm_and_pd(S, abs_mask);
    const __m128d slip = _mm_cmpgt_pd(MAG, LIM);
    if (_mm_movemask_pd(_mm_and_pd(slip, touch)) != 0) {
      // Sliding lanes: the spring sits on the Coulomb limit, s (mu F_n / |s|) (|s| > 0 there).
      const __m128d SL = _mm_mul_pd(S, _mm_div_pd(LIM, MAG));
      S = _mm_or_pd(_mm_and_pd(slip, SL), _mm_andnot_pd(slip, S));
    }
    // The next history: the spring of a touching lane, the default (0) of an open one.
    _mm_storeu_pd(shear + c, _mm_and_pd(touch, S));
    // Force on j: F_n n + F_s t, t = (-n_y, n_x).
    const __m128d FX = _mm_sub_pd(_mm_mul_pd(FN, NX), _mm_mul_pd(S, NY));
    const __m128d FY = _mm_add_pd(_mm_mul_pd(FN, NY), _mm_mul_pd(S, NX));
    // Torque lever x force: n x F (scalar z component), times each lever.
    const __m128d C = _mm_sub_pd(_mm_mul_pd(NX, FY), _mm_mul_pd(NY, FX));
    alignas(16) double ti[2], tj[2];
    _mm_store_pd(ti, _mm_mul_pd(LI, C));
    _mm_store_pd(tj, _mm_mul_pd(LJ, C));
    if (LITHODEM_UNLIKELY(sh)) {
      // T_i -= l_i c is recorded as +(-(l_i c)) (the same bits); an open lane records zeros.
      const __m128d sign = _mm_set1_pd(-0.0);
      detail::store_pair_records(a.rec, c, _mm_and_pd(touch, FX), _mm_and_pd(touch, FY),
                                 _mm_and_pd(touch, _mm_xor_pd(sign, _mm_mul_pd(LI, C))),
                                 _mm_and_pd(touch, _mm_xor_pd(sign, _mm_mul_pd(LJ, C))));
      // The ends that are not shared get their share straight.
      alignas(16) double fx[2], fy[2];
      _mm_store_pd(fx, FX);
      _mm_store_pd(fy, FY);
      const std::uint32_t ii[2] = {i0, i1}, jj[2] = {j0, j1};
      for (int l = 0; l < 2; ++l) {
        if (!(tmask & (1 << l))) continue;
        if (!a.shared[jj[l]]) {
          F[jj[l]] += Eigen::Vector2d(fx[l], fy[l]);
          T[jj[l]] -= tj[l];
        }
        if (!a.shared[ii[l]]) {
          F[ii[l]] -= Eigen::Vector2d(fx[l], fy[l]);
          T[ii[l]] -= ti[l];
        }
        ++touching;
      }
      continue;
    }
    // In pair order: F_j += f, F_i -= f, T_i -= l_i c, T_j -= l_j c (as the scalar loop).
    if (tmask & 1) {
      detail::add_pair_force(F, i0, j0, _mm_unpacklo_pd(FX, FY));
      T[i0] -= ti[0];
      T[j0] -= tj[0];
      ++touching;
    }
    if (tmask & 2) {
      detail::add_pair_force(F, i1, j1, _mm_unpackhi_pd(FX, FY));
      T[i1] -= ti[1];
      T[j1] -= tj[1];
      ++touching;
    }
  }
  if (c < end) touching += static_cast<std::size_t>(scalar_pair(c));
  return touching;
}

/// The pair kernel of basic_linear_law<space<2, double>, false> (its member pair_kernel): the
/// law's parameters for the step from the law; the engine's batch goes to linear_pairs_2d as it
/// is.
struct linear_pairs_2d_kernel {
  /// Dashpots stay on the scalar path.
  template <class Law>
  static bool applies(const Law& law) noexcept {
    return !law.damped();
  }
  template <bool Mixed, class Law, class ScalarPair>
  LITHODEM_ALWAYS_INLINE static std::size_t evaluate(
      const Law& law, const kernel::pair_batch<space<2, double>, typename Law::contact_state>& b,
      std::size_t begin, std::size_t end, ScalarPair&& scalar_pair) {
    linear_pairs_2d_params p;
    p.kn = law.params().kn;
    p.ks_dt = law.params().ks * b.dt;  // the law forms k_s dt v_s as (k_s dt) v_s
    p.mu = law.params().friction;
    return linear_pairs_2d<Mixed>(b, p, begin, end, scalar_pair);
  }
};

#else

using linear_pairs_2d_kernel = kernel::none;

#endif  // LITHODEM_HAS_SSE2

}  // namespace lithodem::contact::simd

#endif
// ---- end include/lithodem/contact/linear_simd.hpp

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace lithodem::contact::simd {

/// True where the two-bond kernel is compiled (x86-64 and any target with SSE2).
inline constexpr bool has_jiang_bonds_2d = LITHODEM_HAS_SSE2 != 0;

/// The laws' parameters for one step.
struct jiang_bonds_2d_params {
  double kn = 0;            ///< particle normal stiffness k_n (N/m)
  double ks_dt = 0;         ///< particle tangential stiffness x dt, k_s dt
  double mu = 0;            ///< particle friction coefficient
  double beta = 0;          ///< particle rolling coefficient (contact width B = beta r_c)
  double kr_per_r2 = 0;     ///< particle rolling stiffness / r_c^2
  double limit_factor = 0;  ///< M* / (F_n B) of the particle rolling limit
  double kn_b = 0;          ///< bond normal stiffness (N/m)
  double ks_b = 0;          ///< bond shear stiffness (N/m)
  double kr_b_per_r2 = 0;   ///< bond rolling stiffness / r_c^2
  bool total = false;       ///< the envelope sees the total action (bond + contact part)
};

#if LITHODEM_HAS_SSE2

/// Evaluates the bonds [begin, end) and returns how many touch (every bond the kernel keeps:
/// an intact bond counts). \p scalar_bond(b) evaluates bond b on the scalar path and returns 1
/// when it counts as touching; it is called, in bond order, for both bonds of a group the
/// kernel leaves alone and for the last bond of an odd range. \p a is the engine's batch (dt,
/// the overlap guard and the no-contact marker are read from it). \tparam ContactState the
/// unbonded contact's state (members shear, rolling), \tparam BondState the bond's
/// (reference_distance, shear, moment). \tparam Mixed honour a.shared and a.rec
/// (\p scalar_bond must do the same).
template <bool Mixed = false, class ContactState, class BondState, class Envelope, class ScalarBond>
inline std::size_t jiang_bonds_2d(
    const kernel::bond_batch<space<2, double>, ContactState, BondState>& a,
    const jiang_bonds_2d_params& p, const Envelope& envelope, std::size_t begin, std::size_t end,
    ScalarBond&& scalar_bond) {
  const __m128d zero = _mm_setzero_pd();
  const __m128d half = _mm_set1_pd(0.5);
  const __m128d two = _mm_set1_pd(2.0);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const __m128d kn = _mm_set1_pd(p.kn), ks_dt = _mm_set1_pd(p.ks_dt), mu = _mm_set1_pd(p.mu);
  const __m128d beta = _mm_set1_pd(p.beta), kr_r2 = _mm_set1_pd(p.kr_per_r2),
                lf = _mm_set1_pd(p.limit_factor);
  const __m128d kn_b = _mm_set1_pd(p.kn_b), ks_b = _mm_set1_pd(p.ks_b),
                krb_r2 = _mm_set1_pd(p.kr_b_per_r2);
  const __m128d dt = _mm_set1_pd(a.dt), guard = _mm_set1_pd(a.guard);
  const Eigen::Vector2d* const x = a.x;
  const Eigen::Vector2d* const v = a.v;
  const double* const w = a.w;
  const double* const r = a.r;
  ContactState* const cs = a.contacts;
  BondState* const bs = a.bonds;
  Eigen::Vector2d* const F = a.F;
  double* const T = a.T;
  const std::uint32_t none = a.no_contact;
  std::size_t touching = 0;
  std::size_t b = begin;
  for (; b + 2 <= end; b += 2) {
    const std::uint32_t i0 = a.si[b], i1 = a.si[b + 1];
    const std::uint32_t j0 = a.sj[b], j1 = a.sj[b + 1];
    __m128d DX, DY;
    detail::lane_differences(x, i0, i1, j0, j1, DX, DY);
    const __m128d D = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(DX, DX), _mm_mul_pd(DY, DY)));
    const __m128d RI = detail::lanes(r, i0, i1);
    const __m128d RJ = detail::lanes(r, j0, j1);
    const __m128d RS = _mm_add_pd(RI, RJ);
    const __m128d OV = _mm_sub_pd(RS, D);  // overlap (r_i + r_j) - d, negative when apart
    // Left to the scalar path: d not > 0 (normal undefined), overlap above the guard.
    const __m128d odd =
        _mm_or_pd(_mm_cmpngt_pd(D, zero), _mm_cmpgt_pd(OV, _mm_mul_pd(guard, _mm_min_pd(RI, RJ))));
    if (LITHODEM_UNLIKELY(_mm_movemask_pd(odd) != 0)) {
      touching += static_cast<std::size_t>(scalar_bond(b));
      touching += static_cast<std::size_t>(scalar_bond(b + 1));
      continue;
    }
    const __m128d NX = _mm_div_pd(DX, D);
    const __m128d NY = _mm_div_pd(DY, D);
    const __m128d RC =
        _mm_div_pd(_mm_mul_pd(_mm_mul_pd(two, RI), RJ), RS);  // 2 r_i r_j / (r_i + r_j)
    const __m128d H = _mm_mul_pd(half, OV);
    const __m128d LI = _mm_sub_pd(RI, H);
    const __m128d LJ = _mm_sub_pd(RJ, H);
    const __m128d WI = detail::lanes(w, i0, i1);
    const __m128d WJ = detail::lanes(w, j0, j1);
    const __m128d WREL = _mm_sub_pd(WJ, WI);  // omega_j - omega_i
    const __m128d VS = detail::tangential_velocity(v, i0, i1, j0, j1, WI, WJ, LI, LJ, NX, NY);

    // Unbonded contact part (basic_linear_law<.., true>::contact without dashpots); lanes
    // without overlap give no force and the default state.
    const std::uint32_t c0 = a.contact[b], c1 = a.contact[b + 1];
    const __m128d touch = _mm_cmpgt_pd(OV, zero);
    const __m128d PS = _mm_set_pd(c1 != none ? cs[c1].shear : 0.0, c0 != none ? cs[c0].shear : 0.0);
    const __m128d PR =
        _mm_set_pd(c1 != none ? cs[c1].rolling : 0.0, c0 != none ? cs[c0].rolling : 0.0);
    const __m128d FN = _mm_mul_pd(kn, OV);  // > 0 on touching lanes: max(F_n, 0) is F_n
    __m128d S = _mm_sub_pd(PS, _mm_mul_pd(ks_dt, VS));
    const __m128d LIM = _mm_mul_pd(mu, FN);
    const __m128d MAG = _mm_and_pd(S, abs_mask);
    const __m128d slip = _mm_and_pd(_mm_cmpgt_pd(MAG, LIM), touch);
    if (_mm_movemask_pd(slip) != 0)
      S = _mm_or_pd(_mm_and_pd(slip, _mm_mul_pd(S, _mm_div_pd(LIM, MAG))), _mm_andnot_pd(slip, S));
    const __m128d KR = _mm_mul_pd(_mm_mul_pd(kr_r2, RC), RC);
    __m128d MR = _mm_sub_pd(PR, _mm_mul_pd(_mm_mul_pd(KR, dt), WREL));
    const __m128d MLIM = _mm_mul_pd(_mm_mul_pd(FN, _mm_mul_pd(beta, RC)), lf);
    const __m128d MMAG = _mm_and_pd(MR, abs_mask);
    const __m128d rslip = _mm_and_pd(_mm_cmpgt_pd(MMAG, MLIM), touch);
    if (_mm_movemask_pd(rslip) != 0)
      MR = _mm_or_pd(_mm_and_pd(rslip, _mm_mul_pd(MR, _mm_div_pd(MLIM, MMAG))),
                     _mm_andnot_pd(rslip, MR));
    S = _mm_and_pd(touch, S);
    MR = _mm_and_pd(touch, MR);
    const __m128d CFX = _mm_and_pd(touch, _mm_sub_pd(_mm_mul_pd(FN, NX), _mm_mul_pd(S, NY)));
    const __m128d CFY = _mm_and_pd(touch, _mm_add_pd(_mm_mul_pd(FN, NY), _mm_mul_pd(S, NX)));

    // Bond part.
    const __m128d REF = _mm_set_pd(bs[b + 1].reference_distance, bs[b].reference_distance);
    const __m128d BS = _mm_set_pd(bs[b + 1].shear, bs[b].shear);
    const __m128d BM = _mm_set_pd(bs[b + 1].moment, bs[b].moment);
    const __m128d KRB = _mm_mul_pd(_mm_mul_pd(krb_r2, RC), RC);
    const __m128d FNB = _mm_mul_pd(kn_b, _mm_sub_pd(REF, D));
    const __m128d NBS = _mm_sub_pd(BS, _mm_mul_pd(_mm_mul_pd(ks_b, VS), dt));
    const __m128d NBM = _mm_sub_pd(BM, _mm_mul_pd(_mm_mul_pd(KRB, WREL), dt));
    __m128d EFN = FNB, EFS = NBS, EM = NBM;
    if (p.total) {
      EFN = _mm_add_pd(EFN, _mm_add_pd(_mm_mul_pd(CFX, NX), _mm_mul_pd(CFY, NY)));
      EFS = _mm_add_pd(EFS, _mm_sub_pd(_mm_mul_pd(CFY, NX), _mm_mul_pd(CFX, NY)));
      EM = _mm_add_pd(EM, MR);
    }
    alignas(16) double efn[2], efs[2], em[2], rc[2];
    _mm_store_pd(efn, EFN);
    _mm_store_pd(efs, EFS);
    _mm_store_pd(em, EM);
    _mm_store_pd(rc, RC);
    if (LITHODEM_UNLIKELY(envelope.mode_of(efn[0], efs[0], em[0], rc[0]) != failure_mode::none ||
                          envelope.mode_of(efn[1], efs[1], em[1], rc[1]) != failure_mode::none)) {
      // A bond breaks: the scalar path records the event in bond order.
      touching += static_cast<std::size_t>(scalar_bond(b));
      touching += static_cast<std::size_t>(scalar_bond(b + 1));
      continue;
    }

    // Commit: the contact part's next state (where the bond has a contact entry), the bond's.
    alignas(16) double s_out[2], m_out[2], bs_out[2], bm_out[2];
    _mm_store_pd(s_out, S);
    _mm_store_pd(m_out, MR);
    _mm_store_pd(bs_out, NBS);
    _mm_store_pd(bm_out, NBM);
    if (c0 != none) {
      cs[c0].shear = s_out[0];
      cs[c0].rolling = m_out[0];
    }
    if (c1 != none) {
      cs[c1].shear = s_out[1];
      cs[c1].rolling = m_out[1];
    }
    bs[b].shear = bs_out[0];
    bs[b].moment = bm_out[0];
    bs[b + 1].shear = bs_out[1];
    bs[b + 1].moment = bm_out[1];

    // Total action on j: (contact force + F_n^b n) + F_s^b t, moment M_c + M_b.
    const __m128d FX = _mm_sub_pd(_mm_add_pd(CFX, _mm_mul_pd(FNB, NX)), _mm_mul_pd(NBS, NY));
    const __m128d FY = _mm_add_pd(_mm_add_pd(CFY, _mm_mul_pd(FNB, NY)), _mm_mul_pd(NBS, NX));
    const __m128d M = _mm_add_pd(MR, NBM);
    const __m128d C = _mm_sub_pd(_mm_mul_pd(NX, FY), _mm_mul_pd(NY, FX));  // n x F
    alignas(16) double ti[2], tj[2];
    _mm_store_pd(ti, _mm_add_pd(_mm_mul_pd(LI, C), M));  // l_i c + M
    _mm_store_pd(tj, _mm_sub_pd(M, _mm_mul_pd(LJ, C)));  // M - l_j c
    if constexpr (Mixed) {
      if (LITHODEM_UNLIKELY((a.shared[i0] | a.shared[j0] | a.shared[i1] | a.shared[j1]) != 0)) {
        // T_i -= l_i c + M is recorded as +(-(l_i c + M)) (the same bits).
        const __m128d TI = _mm_load_pd(ti);
        detail::store_pair_records(a.rec, b, FX, FY, _mm_xor_pd(_mm_set1_pd(-0.0), TI),
                                   _mm_load_pd(tj));
        alignas(16) double fx[2], fy[2];
        _mm_store_pd(fx, FX);
        _mm_store_pd(fy, FY);
        const std::uint32_t ii[2] = {i0, i1}, jj[2] = {j0, j1};
        for (int l = 0; l < 2; ++l) {
          if (!a.shared[jj[l]]) {
            F[jj[l]] += Eigen::Vector2d(fx[l], fy[l]);
            T[jj[l]] += tj[l];
          }
          if (!a.shared[ii[l]]) {
            F[ii[l]] -= Eigen::Vector2d(fx[l], fy[l]);
            T[ii[l]] -= ti[l];
          }
        }
        touching += 2;
        continue;
      }
    }
    detail::add_pair_force(F, i0, j0, _mm_unpacklo_pd(FX, FY));
    T[i0] -= ti[0];
    T[j0] += tj[0];
    detail::add_pair_force(F, i1, j1, _mm_unpackhi_pd(FX, FY));
    T[i1] -= ti[1];
    T[j1] += tj[1];
    touching += 2;
  }
  if (b < end) touching += static_cast<std::size_t>(scalar_bond(b));
  return touching;
}

/// The bond kernel of jiang_bond_law<space<2, double>, Shape, Interaction> (its member
/// bond_kernel): the laws' parameters for the step from the law and its contact part; the
/// engine's batch goes to jiang_bonds_2d as it is.
struct jiang_bonds_2d_kernel {
  /// A contact part with dashpots stays on the scalar path.
  template <class Law>
  static bool applies(const Law& law) noexcept {
    return !law.contact_law().damped();
  }
  template <bool Mixed, class Law, class ScalarBond>
  LITHODEM_ALWAYS_INLINE static std::size_t evaluate(
      const Law& law,
      const kernel::bond_batch<space<2, double>, typename Law::contact_state,
                               typename Law::bond_state>& b,
      std::size_t begin, std::size_t end, ScalarBond&& scalar_bond) {
    const auto& cl = law.contact_law();
    jiang_bonds_2d_params p;
    p.kn = cl.params().kn;
    p.ks_dt = cl.params().ks * b.dt;  // the contact part forms (k_s dt) v_s
    p.mu = cl.params().friction;
    p.beta = cl.params().rolling_coefficient;
    p.kr_per_r2 = cl.rolling_stiffness_per_r2();
    p.limit_factor = cl.rolling_limit_factor();
    p.kn_b = law.bond_normal_stiffness();
    p.ks_b = law.bond_shear_stiffness();
    p.kr_b_per_r2 = law.bond_rolling_stiffness_per_r2();
    p.total = law.envelope_on_total();
    return jiang_bonds_2d<Mixed>(b, p, law.envelope(), begin, end, scalar_bond);
  }
};

#else

using jiang_bonds_2d_kernel = kernel::none;

#endif  // LITHODEM_HAS_SSE2

}  // namespace lithodem::contact::simd

#endif
// ---- end include/lithodem/contact/jiang_bond_simd.hpp
// ---- begin include/lithodem/contact/linear.hpp
/// \file linear.hpp
/// \brief Linear spring-dashpot contact with Coulomb friction, and the same with rolling
/// resistance after Jiang, Yu & Harris (2005).
///
/// Equations (conventions of contact/pair.hpp; 2D per unit thickness):
/// - Normal: F_n = k_n u_n - c_n v_n with u_n the overlap, v_n = v_rel . n, and the dashpot
///   c_n = 2 zeta_n sqrt(m_eff k_n) (PFC linear model, Itasca documentation "Linear Model").
///   The contact carries no tension: F_n >= 0 unless params.dashpot_tension is set, in which
///   case the classical spring-dashpot is kept until the overlap vanishes.
/// - Tangential: incremental spring F_s <- F_s - k_s v_s dt, dashpot -c_s v_s with
///   c_s = 2 zeta_s sqrt(m_eff k_s), Coulomb limit |F_s| <= mu max(F_n, 0) (a tensile dashpot
///   force gives no friction). Sliding when the spring force exceeds the limit: the spring is
///   scaled back to it and the dashpot is inactive (PFC linear model). Otherwise the dashpot
///   acts beside the spring, cut back where the total would exceed the limit. In 2D F_s is a
///   scalar along t = z x n, so it rotates with the contact automatically; in 3D the spring
///   vector is projected onto the current tangent plane and rescaled every step (LAMMPS
///   GRANULAR, rotate_rescale).
/// - Rolling (linear_rolling only), Jiang, Yu & Harris (2005), reconstructed as explained in
///   docs/reconstructions.md, 'Rolling resistance': contact width B = beta * r_common with
///   r_common = 2 r_i r_j / (r_i + r_j); rolling stiffness k_r = k_n B^2 / 12; rolling limit
///   M* = F_n B / 6 (2D). In 3D the circular-contact analogues k_r = k_n B^2 / 16 and
///   M* = F_n B / 8 are used (I/A and I/(A B/2) of a disc of diameter B).
///   Rolling angle: with rolling_angle::jiang (default) the rolling angle increment is
///   d theta_r = (omega_j - omega_i) dt / 2, Jiang's geometric rolling displacement divided by
///   r_common; with rolling_angle::relative_rotation it is (omega_j - omega_i) dt (PFC rrlinear,
///   YADE). M <- M - k_r d theta_r, capped at |M| <= M* (with max(F_n, 0)); the rolling dashpot
///   c_r = c_n B^2/12 (2D) follows the rules of the tangential one. Calibrated beta values are
///   only transferable within one convention.
/// - Opening: when the overlap vanishes the history is reset; the energy left in the
///   tangential and rolling springs is reported as friction_work (see contact()).
#ifndef LITHODEM_CONTACT_LINEAR_HPP
#define LITHODEM_CONTACT_LINEAR_HPP


#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace lithodem::contact {

/// Definition of the rolling angle (see the file comment).
enum class rolling_angle : std::uint8_t {
  jiang,              ///< (omega_j - omega_i) dt / 2: Jiang's rolling displacement / r_common
  relative_rotation,  ///< (omega_j - omega_i) dt: relative rotation (PFC rrlinear, YADE)
};

/// Parameters of the linear contact (SI; in 2D per unit thickness).
struct linear_params {
  double kn = 1.0e8;            ///< normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;            ///< tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;        ///< Coulomb friction coefficient mu (-), >= 0
  double normal_damping = 0.0;  ///< critical damping ratio zeta_n of the normal dashpot, [0, 1)
  double tangential_damping =
      0.0;  ///< critical damping ratio zeta_s of the tangential dashpot, [0, 1)
  bool dashpot_tension = false;  ///< let the dashpot pull while the discs separate
};

/// Parameters of the linear contact with Jiang rolling resistance.
struct linear_rolling_params {
  double kn = 1.0e8;                 ///< normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;                 ///< tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;             ///< Coulomb friction coefficient mu (-), >= 0
  double normal_damping = 0.0;       ///< critical damping ratio zeta_n, [0, 1)
  double tangential_damping = 0.0;   ///< critical damping ratio zeta_s, [0, 1)
  bool dashpot_tension = false;      ///< let the dashpot pull while the discs separate
  double rolling_coefficient = 0.5;  ///< beta: contact width B = beta r_common (-), >= 0
  rolling_angle convention = rolling_angle::jiang;  ///< definition of the rolling angle
};

namespace detail {

/// Tangential and rolling history of the linear family.
template <class Space, bool Rolling>
struct linear_state;

template <class Space>
struct linear_state<Space, false> {
  /// Tangential spring force on j: scalar along t in 2D, vector in 3D (N).
  std::conditional_t<Space::dim == 2, typename Space::scalar, typename Space::vec> shear{};
  linear_state() {
    if constexpr (Space::dim == 3) shear.setZero();
  }
};

template <class Space>
struct linear_state<Space, true> {
  /// Tangential spring force on j (N).
  std::conditional_t<Space::dim == 2, typename Space::scalar, typename Space::vec> shear{};
  /// Rolling spring moment on j (N m).
  typename Space::angvel rolling{};
  linear_state() {
    if constexpr (Space::dim == 3) {
      shear.setZero();
      rolling.setZero();
    }
  }
};

/// Signed magnitude helpers so that one code path serves 2D (scalars) and 3D (vectors).
template <class S>
LITHODEM_ALWAYS_INLINE S mag(S v) {
  return std::abs(v);
}
template <class S, int N>
LITHODEM_ALWAYS_INLINE S mag(const Eigen::Matrix<S, N, 1>& v) {
  return v.norm();
}
template <class S>
LITHODEM_ALWAYS_INLINE S dotp(S a, S b) {
  return a * b;
}
template <class S, int N>
LITHODEM_ALWAYS_INLINE S dotp(const Eigen::Matrix<S, N, 1>& a, const Eigen::Matrix<S, N, 1>& b) {
  return a.dot(b);
}

/// The part lambda d (lambda in [0, 1], as large as possible) of a dashpot force d that can act
/// beside a spring force s, |s| <= limit, without |s + lambda d| exceeding the limit.
template <class V, class S>
LITHODEM_ALWAYS_INLINE V limited_dashpot(const V& s, const V& d, S limit) {
  const V total = s + d;
  if (dotp(total, total) <= limit * limit) return d;
  // |s + lambda d|^2 = limit^2: a lambda^2 + 2 b lambda + c = 0 with c = |s|^2 - limit^2 <= 0.
  const S a = dotp(d, d);
  if (!(a > S(0))) return d;
  const S b = dotp(s, d);
  const S c = dotp(s, s) - limit * limit;
  const S lambda = (-b + std::sqrt(std::max(S(0), b * b - a * c))) / a;
  return V(d * std::clamp(lambda, S(0), S(1)));
}

/// Projects a 3D history vector onto the plane normal to n, keeping its magnitude.
template <class S>
LITHODEM_ALWAYS_INLINE Eigen::Matrix<S, 3, 1> rotate_rescale(const Eigen::Matrix<S, 3, 1>& h,
                                                             const Eigen::Matrix<S, 3, 1>& n) {
  const S m2 = h.squaredNorm();
  if (m2 == S(0)) return h;
  Eigen::Matrix<S, 3, 1> p = h - h.dot(n) * n;
  const S p2 = p.squaredNorm();
  if (p2 == S(0)) return Eigen::Matrix<S, 3, 1>::Zero();
  return p * std::sqrt(m2 / p2);
}

}  // namespace detail

/// The linear family. \tparam Rolling adds the Jiang rolling spring and its limit.
template <class Space, bool Rolling>
class basic_linear_law {
 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = std::conditional_t<Rolling, linear_rolling_params, linear_params>;
  using contact_state = detail::linear_state<Space, Rolling>;
  /// True when the law carries a rolling spring.
  static constexpr bool has_rolling = Rolling;
  /// Without the rolling spring the law applies no pure moment (contact/concepts.hpp).
  static constexpr bool moment_free = !Rolling;
  /// The two-pair SSE2 kernel (contact/linear_simd.hpp) for contact::linear in 2D, double;
  /// none otherwise.
  using pair_kernel = std::conditional_t<!Rolling && std::is_same_v<Space, space<2, double>>,
                                         simd::linear_pairs_2d_kernel, kernel::none>;

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit basic_linear_law(const params_type& p = {}) : m_params(p) {
    const char* law = Rolling ? "linear_rolling" : "linear";
    const std::string n(law);
    check::positive(n + ".kn", p.kn);
    check::non_negative(n + ".ks", p.ks);
    check::non_negative(n + ".friction", p.friction);
    check::in_half_open(n + ".normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open(n + ".tangential_damping", p.tangential_damping, 0.0, 1.0);
    m_kn = static_cast<scalar>(p.kn);
    m_ks = static_cast<scalar>(p.ks);
    m_mu = static_cast<scalar>(p.friction);
    m_zn = static_cast<scalar>(p.normal_damping);
    m_zs = static_cast<scalar>(p.tangential_damping);
    m_damped = m_zn > 0 || m_zs > 0;
    if constexpr (Rolling) {
      check::non_negative(n + ".rolling_coefficient", p.rolling_coefficient);
      m_beta = static_cast<scalar>(p.rolling_coefficient);
      m_angle_factor = p.convention == rolling_angle::jiang ? scalar(0.5) : scalar(1);
      m_kr_per_r2 = m_kn * m_beta * m_beta * inertia_factor() * m_angle_factor;
    }
  }

  /// The parameters as given.
  const params_type& params() const noexcept { return m_params; }
  /// True when a dashpot is on (normal_damping or tangential_damping > 0).
  bool damped() const noexcept { return m_damped; }

  /// Contact width B = beta r_common (m) (rolling law only).
  scalar contact_width(const pair_geometry<Space>& g) const noexcept requires Rolling {
    return m_beta * g.radius_common;
  }

  /// Rolling stiffness per radian of relative rotation omega_j - omega_i (N m/rad).
  scalar rolling_stiffness(const pair_geometry<Space>& g) const noexcept requires Rolling {
    // k_n B^2 I/A (x the angle factor) with B = beta r_common; the factor of r_common^2 is
    // kept from the constructor.
    return m_kr_per_r2 * g.radius_common * g.radius_common;
  }

  /// Rolling stiffness / r_common^2 (N m/rad/m^2) (rolling law only): rolling_stiffness(g) is
  /// this x r_common x r_common (the two-pair kernels form it the same way).
  scalar rolling_stiffness_per_r2() const noexcept requires Rolling { return m_kr_per_r2; }
  /// M* / (F_n B) of the rolling limit: 1/6 in 2D, 1/8 in 3D.
  static constexpr scalar rolling_limit_factor() noexcept { return limit_factor(); }

  /// Rolling moment limit M* for a normal force fn (N m).
  scalar rolling_limit(const pair_geometry<Space>& g, scalar fn) const noexcept requires Rolling {
    return fn * contact_width(g) * limit_factor();
  }

  /// Unbonded contact: force on j, next state and dissipation of one step.
  contact_result<Space, contact_state> contact(const pair_geometry<Space>& g,
                                               const pair_kinematics<Space>& k, scalar dt,
                                               const contact_state& prev) const noexcept {
    contact_result<Space, contact_state> r;
    if (!(g.overlap > scalar(0))) {
      // Open contact: the history is reset (default state). The energy still held by the
      // tangential and rolling springs goes with it. In continuous time the Coulomb and
      // rolling limits, which vanish with F_n, slide the springs off before the discs part;
      // a discrete step can leave up to (mu k_n v_n dt)^2 / (2 k_s) in them. It is booked as
      // slip dissipation, so that the energy ledger closes (it is O(dt^2) per contact).
      r.f.force = vec::Zero();
      r.f.moment = geom::zero_angvel<Space>();
      r.friction_work = history_energy(g, prev);
      return r;
    }
    const vec& n = g.normal;
    const scalar vn = k.v_rel.dot(n);
    const scalar fn_el = m_kn * g.overlap;
    // Undamped contacts (the usual choice beside local damping) skip the dashpot arithmetic;
    // the results are those of a zero dashpot.
    scalar cn = 0;
    scalar fn = fn_el;
    if (LITHODEM_UNLIKELY(m_damped) && m_zn > 0) {
      cn = scalar(2) * m_zn * std::sqrt(g.mass_eff * m_kn);
      fn = fn_el - cn * vn;
      if (!m_params.dashpot_tension && fn < scalar(0)) fn = scalar(0);
      r.dashpot_work = -(fn - fn_el) * vn * dt;
    }

    // Tangential spring (history in the co-rotating frame).
    using shear_t = decltype(prev.shear);
    shear_t vs;
    shear_t spring_prev;
    if constexpr (Space::dim == 2) {
      const vec t(-n[1], n[0]);
      vs = k.v_rel.dot(t);
      spring_prev = prev.shear;
    } else {
      vs = k.v_rel - vn * n;
      spring_prev = detail::rotate_rescale(prev.shear, n);
    }
    shear_t spring = spring_prev - m_ks * dt * vs;
    const scalar cs = LITHODEM_UNLIKELY(m_damped) && m_zs > 0
                          ? scalar(2) * m_zs * std::sqrt(g.mass_eff * m_ks)
                          : scalar(0);
    // A tensile normal force (dashpot_tension) gives no friction capacity: the limit is
    // mu max(F_n, 0), never negative (a negative limit would reverse the friction force).
    const scalar fn_pos = std::max(fn, scalar(0));
    const scalar limit = m_mu * fn_pos;
    shear_t ft;
    const scalar spring_mag = detail::mag(spring);
    if (spring_mag > limit) {
      // Sliding: the spring sits on the Coulomb limit and the dashpot is inactive (PFC linear
      // model: the slip test is made on the spring force).
      spring = spring_mag > scalar(0) ? shear_t(spring * (limit / spring_mag))
                                      : shear_t(spring * scalar(0));
      ft = spring;
    } else {
      // Sticking: spring and dashpot in parallel, the dashpot cut back where it would carry
      // the total past mu F_n. The spring keeps only its own elastic force: storing the
      // capped total in it (dashpot force included) would create elastic energy from nothing.
      if (cs > 0) {
        const shear_t fd = detail::limited_dashpot(spring, shear_t(-cs * vs), limit);
        ft = spring + fd;
        r.dashpot_work -= detail::dotp(fd, vs) * dt;
      } else {
        ft = spring;
      }
    }
    // Energy absorbed by the spring-slider over the step (trapezoid rule; zero in the
    // elastic range) minus the change of stored energy = sliding dissipation.
    if (m_ks > 0) {
      const scalar absorbed = -scalar(0.5) * detail::dotp(shear_t(spring_prev + spring), vs) * dt;
      const scalar stored =
          scalar(0.5) * (detail::dotp(spring, spring) - detail::dotp(spring_prev, spring_prev)) /
          m_ks;
      r.friction_work = std::max(scalar(0), absorbed - stored);
    }
    r.next.shear = spring;

    if constexpr (Space::dim == 2) {
      r.f.force = fn * n + ft * vec(-n[1], n[0]);
    } else {
      r.f.force = fn * n + ft;
    }

    if constexpr (Rolling) {
      const scalar b = contact_width(g);
      const scalar kr = rolling_stiffness(g);
      angvel w_roll;
      angvel m_prev;
      if constexpr (Space::dim == 2) {
        w_roll = k.omega_rel;
        m_prev = prev.rolling;
      } else {
        w_roll = k.omega_rel - k.omega_rel.dot(n) * n;  // bending part only (no twisting)
        m_prev = detail::rotate_rescale(prev.rolling, n);
      }
      angvel m_roll = m_prev - kr * dt * w_roll;
      // Rolling dashpot of the distributed normal dashpots: c_r = c_n B^2/12 (2D).
      const scalar cr =
          LITHODEM_UNLIKELY(m_damped) ? cn * b * b * inertia_factor() * m_angle_factor : scalar(0);
      const scalar mlim = fn_pos * b * limit_factor();
      angvel m_tot;
      const scalar m_mag = detail::mag(m_roll);
      if (m_mag > mlim) {
        // Rolling slip: the spring sits on M*, the dashpot is inactive (as for sliding).
        m_roll = m_mag > scalar(0) ? angvel(m_roll * (mlim / m_mag)) : angvel(m_roll * scalar(0));
        m_tot = m_roll;
      } else {
        if (cr > 0) {
          const angvel md = detail::limited_dashpot(m_roll, angvel(-cr * w_roll), mlim);
          m_tot = m_roll + md;
          r.dashpot_work -= detail::dotp(md, w_roll) * dt;
        } else {
          m_tot = m_roll;
        }
      }
      if (kr > 0) {
        const scalar absorbed = -scalar(0.5) * detail::dotp(angvel(m_prev + m_roll), w_roll) * dt;
        const scalar stored =
            scalar(0.5) * (detail::dotp(m_roll, m_roll) - detail::dotp(m_prev, m_prev)) / kr;
        r.friction_work += std::max(scalar(0), absorbed - stored);
      }
      r.next.rolling = m_roll;
      r.f.moment = m_tot;
    } else {
      r.f.moment = geom::zero_angvel<Space>();
    }
    return r;
  }

  /// Stiffness for the critical time-step estimate.
  pair_stiffness<scalar> stiffness(const pair_geometry<Space>& g) const noexcept {
    pair_stiffness<scalar> s;
    s.normal = m_kn;
    s.tangential = m_ks;
    if constexpr (Rolling) s.rolling = rolling_stiffness(g);
    (void)g;
    s.damping_ratio = std::max(m_zn, m_zs);
    return s;
  }

  /// Elastic energy stored in the contact (J): normal, tangential and rolling springs; 0 for
  /// an open contact (overlap <= 0).
  scalar elastic_energy(const pair_geometry<Space>& g, const contact_state& s) const noexcept {
    if (!(g.overlap > scalar(0))) return scalar(0);
    return scalar(0.5) * m_kn * g.overlap * g.overlap + history_energy(g, s);
  }

 private:
  // Energy of the tangential and rolling springs of state s (J): F_s^2/(2 k_s) + M^2/(2 k_r).
  scalar history_energy(const pair_geometry<Space>& g, const contact_state& s) const noexcept {
    scalar e = 0;
    if (m_ks > 0) e += scalar(0.5) * detail::dotp(s.shear, s.shear) / m_ks;
    if constexpr (Rolling) {
      const scalar kr = rolling_stiffness(g);
      if (kr > 0) e += scalar(0.5) * detail::dotp(s.rolling, s.rolling) / kr;
    } else {
      (void)g;
    }
    return e;
  }

  // I/A of the contact width: B^2/12 (strip, 2D) or B^2/16 (disc, 3D).
  static constexpr scalar inertia_factor() {
    return Space::dim == 2 ? scalar(1) / 12 : scalar(1) / 16;
  }
  // M*/(F_n B): 1/6 (2D) or 1/8 (3D).
  static constexpr scalar limit_factor() { return Space::dim == 2 ? scalar(1) / 6 : scalar(1) / 8; }

  params_type m_params;
  scalar m_kn = 0, m_ks = 0, m_mu = 0, m_zn = 0, m_zs = 0;
  bool m_damped = false;  // a dashpot is on: the undamped contact skips their arithmetic
  scalar m_beta = 0, m_angle_factor = 1;
  scalar m_kr_per_r2 = 0;  // rolling stiffness / r_common^2 (rolling law only)
};

/// Policy: linear spring-dashpot with Coulomb friction, no rolling resistance.
struct linear {
  template <class Space>
  using bind = basic_linear_law<Space, false>;
};

/// Policy: linear spring-dashpot with Coulomb friction and Jiang, Yu & Harris (2005) rolling
/// resistance (the unbonded Jiang contact).
struct linear_rolling {
  template <class Space>
  using bind = basic_linear_law<Space, true>;
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/linear.hpp

#include <cstdint>
#include <string>
#include <type_traits>

namespace lithodem::contact {

/// Which action of a bonded pair is checked against the Jiang strength envelope.
enum class envelope_force : std::uint8_t {
  bond,   ///< the bond part alone (default; see the file comment)
  total,  ///< bond part plus particle contact part
};

/// Parameters of the Jiang bond model (SI; 2D, per unit thickness). The defaults of the four
/// coefficients are the fixed micro-parameters of Table 3 of the weathering paper
/// (mu_p = 1, beta_p = 1.5, mu_b = 0.5, beta_b = 0.5). The paper's weathering chain
/// (Eqs. 11-14) supplies k_n, k_s, R_t and R_c: assign them to kn, ks, tensile_strength and
/// compressive_strength; with the default stiffness ratios of 1 the bond springs are as stiff
/// as the particle springs (see docs/contact-laws.md for this mapping).
struct jiang_bond_params {
  // Particle contact (the unbonded Jiang contact).
  double kn = 1.0e8;                 ///< particle normal stiffness k_n (N/m), > 0
  double ks = 5.0e7;                 ///< particle tangential stiffness k_s (N/m), >= 0
  double friction = 1.0;             ///< inter-particle friction mu_p (-), >= 0
  double rolling_coefficient = 1.5;  ///< inter-particle rolling coefficient beta_p (-), >= 0
  double normal_damping = 0.0;  ///< critical damping ratio of the particle normal dashpot, [0, 1)
  double tangential_damping = 0.0;  ///< critical damping ratio of the tangential dashpot, [0, 1)
  rolling_angle convention = rolling_angle::jiang;  ///< rolling angle of contact and bond
  // Bond.
  double bond_normal_stiffness_ratio = 1.0;  ///< k_n^b / k_n (-), > 0
  double bond_shear_stiffness_ratio = 1.0;   ///< k_s^b / k_s (-), > 0
  double bond_width_ratio = 1.5;             ///< B_b / r_common (-), > 0
  double tensile_strength = 1.0e4;           ///< tensile cut-off R_t (N), > 0
  double compressive_strength = 1.0e5;       ///< compressive cut-off R_c (N), > R_t
  double bond_friction = 0.5;                ///< inter-bond friction coefficient mu_b (-), > 0
  double bond_rolling_coefficient = 0.5;     ///< inter-bond rolling coefficient beta_b (-), > 0
  envelope_force envelope_input = envelope_force::bond;  ///< action checked against the envelope
};

/// Per-bond state of the Jiang bond (2D).
template <class Space>
struct jiang_bond_state {
  using scalar = typename Space::scalar;
  scalar reference_distance = 0;  ///< centre distance d_0 at installation (m)
  scalar shear = 0;               ///< bond shear force on j along t = z x n (N)
  scalar moment = 0;              ///< bond rolling moment on j (N m)
};

/// Action of a bond on j in the local frame (compression positive).
template <class S>
struct bond_action_2d {
  S normal = 0;  ///< normal force, compression positive (N)
  S shear = 0;   ///< shear force along t = z x n (N)
  S moment = 0;  ///< moment, counter-clockwise positive (N m)
};

/// The Jiang bond law for a 2D space.
/// \tparam Shape       envelope::logarithmic (default) or envelope::parabolic
/// \tparam Interaction interaction::elliptical (default) or interaction::separate
template <class Space, class Shape = envelope::logarithmic,
          class Interaction = interaction::elliptical>
class jiang_bond_law : public bonded_law_base<basic_linear_law<Space, true>, jiang_bond_params> {
  static_assert(Space::dim == 2,
                "contact::jiang_bond is a 2D model (discs, per unit thickness); use "
                "contact::parallel_bond for a 3D scene");
  using base = bonded_law_base<basic_linear_law<Space, true>, jiang_bond_params>;

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = jiang_bond_params;
  /// The unbonded Jiang contact that acts in parallel with the bond and survives it.
  using contact_law_type = basic_linear_law<Space, true>;
  using contact_state = typename contact_law_type::contact_state;
  using bond_state = jiang_bond_state<Space>;
  /// The two-bond SSE2 kernel (contact/jiang_bond_simd.hpp) in 2D, double; none otherwise.
  using bond_kernel = std::conditional_t<std::is_same_v<Space, space<2, double>>,
                                         simd::jiang_bonds_2d_kernel, kernel::none>;
  using envelope_type = bond_envelope<Shape, Interaction, scalar>;

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit jiang_bond_law(const params_type& p = {})
      : base{validated(p), contact_params(p)}, m_envelope(strength_params(p), "jiang_bond") {
    m_kn_b = static_cast<scalar>(p.bond_normal_stiffness_ratio * p.kn);
    m_ks_b = static_cast<scalar>(p.bond_shear_stiffness_ratio * p.ks);
    m_lambda = static_cast<scalar>(p.bond_width_ratio);
    m_angle_factor = p.convention == rolling_angle::jiang ? scalar(0.5) : scalar(1);
    m_kr_b_per_r2 = m_kn_b * m_lambda * m_lambda / scalar(12) * m_angle_factor;
    m_total = p.envelope_input == envelope_force::total;
  }

  // params() and contact_law() (the unbonded Jiang contact): contact/bonded_law.hpp.
  /// The strength envelope.
  const envelope_type& envelope() const noexcept { return m_envelope; }

  /// Bond normal stiffness k_n^b (N/m).
  scalar bond_normal_stiffness() const noexcept { return m_kn_b; }
  /// Bond shear stiffness k_s^b (N/m).
  scalar bond_shear_stiffness() const noexcept { return m_ks_b; }
  /// Bond rolling stiffness / r_common^2 (N m/rad/m^2): bond_rolling_stiffness(g) is this x
  /// r_common x r_common.
  scalar bond_rolling_stiffness_per_r2() const noexcept { return m_kr_b_per_r2; }
  /// True when the envelope is checked against the total action (envelope_force::total).
  bool envelope_on_total() const noexcept { return m_total; }
  /// Bond width B_b = bond_width_ratio r_common (m).
  scalar bond_width(const pair_geometry<Space>& g) const noexcept {
    return m_lambda * g.radius_common;
  }
  /// Bond rolling stiffness per rad of relative rotation omega_j - omega_i (N m/rad).
  scalar bond_rolling_stiffness(const pair_geometry<Space>& g) const noexcept {
    // k_n^b B_b^2 / 12 (x 1/2 for Jiang's rolling angle) with B_b = lambda r_common; the
    // factor of r_common^2 is kept from the constructor (no division per bond).
    return m_kr_b_per_r2 * g.radius_common * g.radius_common;
  }

  // contact_law: contact(), stiffness() and elastic_energy() are the particle part's
  // (contact/bonded_law.hpp).

  // ------------------------------------------------------------------ bonded_law

  /// Stress-free bond at the current geometry.
  bond_state install(const pair_geometry<Space>& g) const noexcept {
    bond_state b;
    b.reference_distance = g.distance;
    return b;
  }

  /// The bond's action on j for state b at geometry g (without advancing it).
  bond_action_2d<scalar> bond_forces(const pair_geometry<Space>& g,
                                     const bond_state& b) const noexcept {
    return {m_kn_b * (b.reference_distance - g.distance), b.shear, b.moment};
  }

  /// One step of a bonded pair: particle part and bond part in parallel, envelope check.
  bonded_result<Space, contact_state, bond_state> bonded(const pair_geometry<Space>& g,
                                                         const pair_kinematics<Space>& k, scalar dt,
                                                         const contact_state& c,
                                                         const bond_state& b) const noexcept {
    bonded_result<Space, contact_state, bond_state> r;
    const auto cr = this->contact_part(r, g, k, dt, c);

    const vec& n = g.normal;
    const vec t(-n[1], n[0]);
    const scalar kr = bond_rolling_stiffness(g);
    bond_state nb = b;
    const scalar fn = m_kn_b * (b.reference_distance - g.distance);
    nb.shear = b.shear - m_ks_b * k.v_rel.dot(t) * dt;
    nb.moment = b.moment - kr * k.omega_rel * dt;

    scalar efn = fn, efs = nb.shear, em = nb.moment;
    if (m_total) {
      efn += cr.f.force.dot(n);
      efs += cr.f.force.dot(t);
      em += cr.f.moment;
    }
    const failure_mode mode = m_envelope.mode_of(efn, efs, em, g.radius_common);
    if (mode != failure_mode::none)
      return this->broken_bond(r, cr, b, mode, strain_energy(fn, nb.shear, nb.moment, kr));
    r.next_bond = nb;
    r.f.force = cr.f.force + fn * n + nb.shear * t;
    r.f.moment = cr.f.moment + nb.moment;
    return r;
  }

  /// Bond stiffness for the critical time step (added to the particle part by the engine).
  pair_stiffness<scalar> bond_stiffness(const pair_geometry<Space>& g,
                                        const bond_state&) const noexcept {
    pair_stiffness<scalar> s;
    s.normal = m_kn_b;
    s.tangential = m_ks_b;
    s.rolling = bond_rolling_stiffness(g);
    return s;
  }

  /// Strain energy stored in the bond (J).
  scalar bond_energy(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    return strain_energy(m_kn_b * (b.reference_distance - g.distance), b.shear, b.moment,
                         bond_rolling_stiffness(g));
  }

 private:
  // Every check names the jiang_bond parameter (the particle-part law would name its own).
  static const params_type& validated(const params_type& p) {
    check::positive("jiang_bond.kn", p.kn);
    check::non_negative("jiang_bond.ks", p.ks);
    check::non_negative("jiang_bond.friction", p.friction);
    check::non_negative("jiang_bond.rolling_coefficient", p.rolling_coefficient);
    check::in_half_open("jiang_bond.normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open("jiang_bond.tangential_damping", p.tangential_damping, 0.0, 1.0);
    check::positive("jiang_bond.bond_normal_stiffness_ratio", p.bond_normal_stiffness_ratio);
    check::positive("jiang_bond.bond_shear_stiffness_ratio", p.bond_shear_stiffness_ratio);
    check::positive("jiang_bond.bond_width_ratio", p.bond_width_ratio);
    check::positive("jiang_bond.tensile_strength", p.tensile_strength);
    check::positive("jiang_bond.compressive_strength", p.compressive_strength);
    check::less_than("jiang_bond.tensile_strength", p.tensile_strength,
                     "jiang_bond.compressive_strength", p.compressive_strength);
    check::positive("jiang_bond.bond_friction", p.bond_friction);
    check::positive("jiang_bond.bond_rolling_coefficient", p.bond_rolling_coefficient);
    return p;
  }
  static linear_rolling_params contact_params(const params_type& p) {
    linear_rolling_params c;
    c.kn = p.kn;
    c.ks = p.ks;
    c.friction = p.friction;
    c.normal_damping = p.normal_damping;
    c.tangential_damping = p.tangential_damping;
    c.dashpot_tension = false;
    c.rolling_coefficient = p.rolling_coefficient;
    c.convention = p.convention;
    return c;
  }
  static bond_strength strength_params(const params_type& p) {
    return {p.tensile_strength, p.compressive_strength, p.bond_friction,
            p.bond_rolling_coefficient};
  }
  scalar strain_energy(scalar fn, scalar fs, scalar m, scalar kr) const noexcept {
    scalar e = scalar(0.5) * fn * fn / m_kn_b;
    if (m_ks_b > 0) e += scalar(0.5) * fs * fs / m_ks_b;
    if (kr > 0) e += scalar(0.5) * m * m / kr;
    return e;
  }

  envelope_type m_envelope;
  scalar m_kn_b = 0, m_ks_b = 0, m_lambda = 0, m_angle_factor = 1;
  scalar m_kr_b_per_r2 = 0;  // bond rolling stiffness / r_common^2 (N m/rad/m^2)
  bool m_total = false;
};

/// Policy: the Jiang bond model (2D only).
/// \tparam Shape       envelope::logarithmic (default) or envelope::parabolic
/// \tparam Interaction interaction::elliptical (default) or interaction::separate
template <class Shape = envelope::logarithmic, class Interaction = interaction::elliptical>
struct jiang_bond {
  template <class Space>
  using bind = jiang_bond_law<Space, Shape, Interaction>;
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/jiang_bond.hpp
// ---- begin include/lithodem/contact/parallel_bond.hpp
/// \file parallel_bond.hpp
/// \brief The bonded-particle model of Potyondy & Cundall (2004): a parallel bond (an elastic
/// beam of radius R_bar = lambda min(R_i, R_j) across the contact) in parallel with the linear
/// contact (contact::linear), in 2D and 3D.
///
/// Equations (Potyondy & Cundall 2004, Int. J. Rock Mech. Min. Sci. 41, section 2.2, as
/// reconstructed in docs/reconstructions.md, 'Parallel-bond equations'; conventions of
/// contact/pair.hpp):
/// - Section: 2D (thickness t = units::unit_thickness) A = 2 R_bar t, I = (2/3) t R_bar^3;
///   3D A = pi R_bar^2, I = pi R_bar^4 / 4, J = pi R_bar^4 / 2.
/// - Bond springs with normal and shear stiffness per area k_n_bar, k_s_bar (Pa/m).
///   Normal force from the stress-free reference distance d_0 of installation,
///   F_n = k_n_bar A (d_0 - d) (absolute form; equal to P&C's increments
///   dF_n = k_n_bar A dU_n for constant stiffness, without drift), compression positive.
///   Shear force dF_s = -k_s_bar A v_s dt, bending moment dM_b = -k_n_bar I dtheta_b and, in
///   3D, twisting moment dM_t = -k_s_bar J dtheta_t, with dtheta = (omega_j - omega_i) dt split
///   into its twist (along n) and bending parts (P&C Eq. 5 ff.).
/// - Frame: in 2D F_s and M_b are scalars of the co-rotating (n, t) frame. In 3D the stored
///   shear force and bending moment are rotated every step by the rotation that takes the
///   normal of the previous step to the current one (no spurious forces under a rigid
///   rotation); the twist
///   moment is a scalar along n. The spin of the pair about n itself does not rotate them
///   (the kinematics handed to a law carry the relative rotation only).
/// - Maximum stresses at the bond periphery (P&C Eqs. 11-12, moment-contribution factor
///   beta_bar of PFC 5 "linearpbond", 1 in P&C 2004):
///   sigma_max = -F_n/A + beta_bar |M_b| R_bar / I   (tension positive),
///   tau_max   = |F_s|/A + beta_bar |M_t| R_bar / J  (no twist term in 2D).
///   The bond breaks in tension when sigma_max >= sigma_c and in shear when
///   tau_max >= tau_c = c - sigma tan(phi), sigma = -F_n/A (PFC 5 "linearpbond" shear
///   strength; phi = 0 gives P&C 2004's constant tau_c = c). Where both are reached the mode
///   is the larger ratio. On breakage the bond part is excluded from that step's force and its
///   strain energy F_n^2/(2 k_n A) + |F_s|^2/(2 k_s A) + |M_b|^2/(2 k_n I) + M_t^2/(2 k_s J)
///   is released; the linear contact (no tension, Coulomb friction) remains.
#ifndef LITHODEM_CONTACT_PARALLEL_BOND_HPP
#define LITHODEM_CONTACT_PARALLEL_BOND_HPP


#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <type_traits>

namespace lithodem::contact {

/// Parameters of the parallel-bond model (SI; 2D per unit thickness). The bond defaults are
/// placeholders of consistent magnitude for millimetre discs with the linear defaults
/// (k_n_bar A ~ k_n); calibrate them. P&C 2004 derive k_n_bar = E_c / (R_i + R_j) from a
/// bond modulus E_c and use k_n_bar / k_s_bar = 2.5, lambda = 1.
struct parallel_bond_params {
  // Linear contact (contact::linear).
  double kn = 1.0e8;                ///< contact normal stiffness k_n (N/m), > 0
  double ks = 4.0e7;                ///< contact tangential stiffness k_s (N/m), >= 0
  double friction = 0.5;            ///< contact friction coefficient mu (-), >= 0
  double normal_damping = 0.0;      ///< critical damping ratio of the normal dashpot, [0, 1)
  double tangential_damping = 0.0;  ///< critical damping ratio of the tangential dashpot, [0, 1)
  // Parallel bond.
  double radius_multiplier = 1.0;         ///< lambda_bar: R_bar = lambda_bar min(R_i, R_j) (-), > 0
  double bond_normal_stiffness = 5.0e10;  ///< k_n_bar, normal stiffness per area (Pa/m), > 0
  double bond_shear_stiffness = 2.0e10;   ///< k_s_bar, shear stiffness per area (Pa/m), > 0
  double tensile_strength = 1.0e7;        ///< sigma_c_bar (Pa), > 0
  double shear_strength = 1.0e7;          ///< cohesion c_bar: tau_c at zero normal stress (Pa), > 0
  double friction_angle = 0.0;            ///< phi_bar (rad), [0, pi/2): tau_c = c - sigma tan(phi)
  double moment_factor = 1.0;             ///< beta_bar, moment contribution to the stresses, [0, 1]
};

namespace detail {

template <class Space>
struct parallel_bond_state;

template <class S>
struct parallel_bond_state<space<2, S>> {
  S reference_distance = 0;  ///< centre distance d_0 at installation (m)
  S shear = 0;               ///< bond shear force on j along t = z x n (N)
  S bending = 0;             ///< bond bending moment on j (N m)
};

template <class S>
struct parallel_bond_state<space<3, S>> {
  S reference_distance = 0;        ///< centre distance d_0 at installation (m)
  Eigen::Matrix<S, 3, 1> normal;   ///< contact normal of the last committed step
  Eigen::Matrix<S, 3, 1> shear;    ///< bond shear force on j, tangent to the contact plane (N)
  Eigen::Matrix<S, 3, 1> bending;  ///< bond bending moment on j, in the contact plane (N m)
  S twist = 0;                     ///< bond twisting moment on j along n (N m)
  parallel_bond_state()
      : normal(Eigen::Matrix<S, 3, 1>::UnitX()), shear(Eigen::Matrix<S, 3, 1>::Zero()),
        bending(Eigen::Matrix<S, 3, 1>::Zero()) {}
};

/// Rotates v by the minimal rotation taking unit a to unit b (Rodrigues, axis a x b).
template <class S>
LITHODEM_ALWAYS_INLINE Eigen::Matrix<S, 3, 1> rotate_between(const Eigen::Matrix<S, 3, 1>& v,
                                                             const Eigen::Matrix<S, 3, 1>& a,
                                                             const Eigen::Matrix<S, 3, 1>& b) {
  const Eigen::Matrix<S, 3, 1> w = a.cross(b);
  const S c = a.dot(b);
  if (c <= S(-1) + std::numeric_limits<S>::epsilon()) return v - v.dot(b) * b;  // reversal
  return v + w.cross(v) + w.cross(w.cross(v)) / (S(1) + c);
}

}  // namespace detail

/// Action of a parallel bond on j (compression positive): scalars in 2D, vectors in 3D.
template <class Space>
struct parallel_bond_action {
  using scalar = typename Space::scalar;
  scalar normal = 0;  ///< normal force, compression positive (N)
  std::conditional_t<Space::dim == 2, scalar, typename Space::vec> shear{};  ///< shear force (N)
  typename Space::angvel bending{};  ///< bending moment (N m)
  scalar twist = 0;                  ///< twisting moment about n (N m), 0 in 2D
  parallel_bond_action() {
    if constexpr (Space::dim == 3) {
      shear.setZero();
      bending.setZero();
    }
  }
};

/// Maximum periphery stresses of a parallel bond.
template <class S>
struct parallel_bond_stress {
  S tensile = 0;         ///< sigma_max = -F_n/A + beta |M_b| R/I (Pa), tension positive
  S shear = 0;           ///< tau_max = |F_s|/A + beta |M_t| R/J (Pa)
  S shear_strength = 0;  ///< tau_c = c - sigma tan(phi) at the current normal stress (Pa)
};

/// The parallel-bond law (Potyondy & Cundall 2004) for a 2D or 3D space.
template <class Space>
class parallel_bond_law
    : public bonded_law_base<basic_linear_law<Space, false>, parallel_bond_params> {
  using base = bonded_law_base<basic_linear_law<Space, false>, parallel_bond_params>;

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using params_type = parallel_bond_params;
  /// The linear contact that acts in parallel with the bond and survives it.
  using contact_law_type = basic_linear_law<Space, false>;
  using contact_state = typename contact_law_type::contact_state;
  using bond_state = detail::parallel_bond_state<space<Space::dim, scalar>>;
  using action_type = parallel_bond_action<Space>;

  /// Section of a bond: radius, area, second moment, polar moment.
  struct section {
    scalar radius = 0;   ///< R_bar (m)
    scalar area = 0;     ///< A (m^2; 2 R_bar x unit thickness in 2D)
    scalar inertia = 0;  ///< I (m^4)
    scalar polar = 0;    ///< J (m^4), 0 in 2D
  };

  /// Validates and stores the parameters.
  /// \throws invalid_parameter naming the first parameter out of range.
  explicit parallel_bond_law(const params_type& p = {}) : base{validated(p), contact_params(p)} {
    m_knb = static_cast<scalar>(p.bond_normal_stiffness);
    m_ksb = static_cast<scalar>(p.bond_shear_stiffness);
    m_lambda = static_cast<scalar>(p.radius_multiplier);
    m_sigma_c = static_cast<scalar>(p.tensile_strength);
    m_coh = static_cast<scalar>(p.shear_strength);
    m_tan_phi = static_cast<scalar>(std::tan(p.friction_angle));
    m_beta = static_cast<scalar>(p.moment_factor);
  }

  // params() and contact_law() (the linear contact): contact/bonded_law.hpp.

  /// Section of the bond between the discs/spheres of geometry g.
  section bond_section(const pair_geometry<Space>& g) const noexcept {
    section s;
    const scalar r = m_lambda * g.radius_min;
    s.radius = r;
    if constexpr (Space::dim == 2) {
      const scalar th = static_cast<scalar>(units::unit_thickness);
      s.area = scalar(2) * r * th;
      s.inertia = scalar(2) / scalar(3) * th * r * r * r;
    } else {
      const scalar pi = std::numbers::pi_v<scalar>;
      s.area = pi * r * r;
      s.inertia = pi * r * r * r * r / scalar(4);
      s.polar = scalar(2) * s.inertia;
    }
    return s;
  }

  // contact_law: contact(), stiffness() and elastic_energy() are the linear contact's
  // (contact/bonded_law.hpp).

  // ------------------------------------------------------------------ bonded_law

  /// Stress-free bond at the current geometry.
  bond_state install(const pair_geometry<Space>& g) const noexcept {
    bond_state b;
    b.reference_distance = g.distance;
    if constexpr (Space::dim == 3) b.normal = g.normal;
    return b;
  }

  /// The bond's action on j for state b at geometry g (without advancing it).
  action_type bond_forces(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    const section s = bond_section(g);
    action_type a;
    a.normal = m_knb * s.area * (b.reference_distance - g.distance);
    a.shear = b.shear;
    a.bending = b.bending;
    if constexpr (Space::dim == 3) a.twist = b.twist;
    return a;
  }

  /// Maximum periphery stresses for state b at geometry g.
  parallel_bond_stress<scalar> bond_stresses(const pair_geometry<Space>& g,
                                             const bond_state& b) const noexcept {
    return stresses(bond_section(g), bond_forces(g, b));
  }

  /// One step of a bonded pair: linear contact and parallel bond, strength check.
  bonded_result<Space, contact_state, bond_state> bonded(const pair_geometry<Space>& g,
                                                         const pair_kinematics<Space>& k, scalar dt,
                                                         const contact_state& c,
                                                         const bond_state& b) const noexcept {
    bonded_result<Space, contact_state, bond_state> r;
    const auto cr = this->contact_part(r, g, k, dt, c);

    const section s = bond_section(g);
    const vec& n = g.normal;
    const scalar kna = m_knb * s.area, ksa = m_ksb * s.area, kni = m_knb * s.inertia;
    bond_state nb = b;
    action_type a;
    a.normal = kna * (b.reference_distance - g.distance);
    if constexpr (Space::dim == 2) {
      const vec t(-n[1], n[0]);
      nb.shear = b.shear - ksa * k.v_rel.dot(t) * dt;
      nb.bending = b.bending - kni * k.omega_rel * dt;
      a.shear = nb.shear;
      a.bending = nb.bending;
    } else {
      const scalar ksj = m_ksb * s.polar;
      const vec vs = k.v_rel - k.v_rel.dot(n) * n;
      const scalar wt = k.omega_rel.dot(n);
      const vec wb = k.omega_rel - wt * n;
      vec fs = detail::rotate_between(b.shear, b.normal, n);
      vec mb = detail::rotate_between(b.bending, b.normal, n);
      fs -= fs.dot(n) * n;  // keep them exactly in the contact plane
      mb -= mb.dot(n) * n;
      nb.shear = fs - ksa * dt * vs;
      nb.bending = mb - kni * dt * wb;
      nb.twist = b.twist - ksj * wt * dt;
      nb.normal = n;
      a.shear = nb.shear;
      a.bending = nb.bending;
      a.twist = nb.twist;
    }

    const auto st = stresses(s, a);
    const scalar rt = st.tensile / m_sigma_c;
    // A shear strength driven to zero by tension (phi > 0) fails at any shear stress.
    const scalar rs = st.shear_strength > scalar(0) ? st.shear / st.shear_strength : scalar(1);
    if (rt >= scalar(1) || rs >= scalar(1))
      return this->broken_bond(r, cr, b, rt >= rs ? failure_mode::tension : failure_mode::shear,
                               strain_energy(s, a));
    r.next_bond = nb;
    if constexpr (Space::dim == 2) {
      r.f.force = cr.f.force + a.normal * n + a.shear * vec(-n[1], n[0]);
      r.f.moment = cr.f.moment + a.bending;
    } else {
      r.f.force = cr.f.force + a.normal * n + a.shear;
      r.f.moment = cr.f.moment + a.bending + a.twist * n;
    }
    return r;
  }

  /// Bond stiffness for the critical time step: k_n_bar A, k_s_bar A and the bending stiffness
  /// k_n_bar I (the larger of bending and twisting in 3D).
  pair_stiffness<scalar> bond_stiffness(const pair_geometry<Space>& g,
                                        const bond_state&) const noexcept {
    const section s = bond_section(g);
    pair_stiffness<scalar> p;
    p.normal = m_knb * s.area;
    p.tangential = m_ksb * s.area;
    p.rolling = std::max(m_knb * s.inertia, m_ksb * s.polar);
    return p;
  }

  /// Strain energy stored in the bond (J).
  scalar bond_energy(const pair_geometry<Space>& g, const bond_state& b) const noexcept {
    return strain_energy(bond_section(g), bond_forces(g, b));
  }

 private:
  static const params_type& validated(const params_type& p) {
    check::positive("parallel_bond.kn", p.kn);
    check::non_negative("parallel_bond.ks", p.ks);
    check::non_negative("parallel_bond.friction", p.friction);
    check::in_half_open("parallel_bond.normal_damping", p.normal_damping, 0.0, 1.0);
    check::in_half_open("parallel_bond.tangential_damping", p.tangential_damping, 0.0, 1.0);
    check::positive("parallel_bond.radius_multiplier", p.radius_multiplier);
    check::positive("parallel_bond.bond_normal_stiffness", p.bond_normal_stiffness);
    check::positive("parallel_bond.bond_shear_stiffness", p.bond_shear_stiffness);
    check::positive("parallel_bond.tensile_strength", p.tensile_strength);
    check::positive("parallel_bond.shear_strength", p.shear_strength);
    check::in_half_open("parallel_bond.friction_angle", p.friction_angle, 0.0,
                        std::numbers::pi / 2);
    check::in_closed("parallel_bond.moment_factor", p.moment_factor, 0.0, 1.0);
    return p;
  }
  static linear_params contact_params(const params_type& p) {
    linear_params c;
    c.kn = p.kn;
    c.ks = p.ks;
    c.friction = p.friction;
    c.normal_damping = p.normal_damping;
    c.tangential_damping = p.tangential_damping;
    c.dashpot_tension = false;
    return c;
  }

  parallel_bond_stress<scalar> stresses(const section& s, const action_type& a) const noexcept {
    parallel_bond_stress<scalar> st;
    const scalar sigma = -a.normal / s.area;  // average normal stress, tension positive
    st.tensile = sigma + m_beta * detail::mag(a.bending) * s.radius / s.inertia;
    st.shear = detail::mag(a.shear) / s.area;
    if constexpr (Space::dim == 3) st.shear += m_beta * std::abs(a.twist) * s.radius / s.polar;
    st.shear_strength = m_coh - sigma * m_tan_phi;
    return st;
  }

  scalar strain_energy(const section& s, const action_type& a) const noexcept {
    scalar e = scalar(0.5) * a.normal * a.normal / (m_knb * s.area);
    e += scalar(0.5) * detail::dotp(a.shear, a.shear) / (m_ksb * s.area);
    e += scalar(0.5) * detail::dotp(a.bending, a.bending) / (m_knb * s.inertia);
    if constexpr (Space::dim == 3) e += scalar(0.5) * a.twist * a.twist / (m_ksb * s.polar);
    return e;
  }

  scalar m_knb = 0, m_ksb = 0, m_lambda = 0, m_sigma_c = 0, m_coh = 0, m_tan_phi = 0, m_beta = 0;
};

/// Policy: the parallel-bond model (2D and 3D).
struct parallel_bond {
  template <class Space>
  using bind = parallel_bond_law<Space>;
};

}  // namespace lithodem::contact

#endif
// ---- end include/lithodem/contact/parallel_bond.hpp

// ---- begin include/lithodem/detect/brute_force.hpp
/// \file brute_force.hpp
/// \brief O(N^2) detection: the reference the other detectors are tested against.
#ifndef LITHODEM_DETECT_BRUTE_FORCE_HPP
#define LITHODEM_DETECT_BRUTE_FORCE_HPP

// ---- begin include/lithodem/detect/concepts.hpp
/// \file concepts.hpp
/// \brief The detection policy slot (broad phase).
///
/// A detection policy is a tag type with `template <class Space> using bind = ...;`. The bound
/// detector appends to `out` every pair of slots (a, b), a != b, each pair once, whose centre
/// distance is below r_a + r_b + skin, for the particles inside `domain`. The engine turns the
/// pairs into keys, sorts them and merges them with the persistent contact store, and rebuilds
/// only when some particle may have moved by more than skin/2 (Verlet skin).
#ifndef LITHODEM_DETECT_CONCEPTS_HPP
#define LITHODEM_DETECT_CONCEPTS_HPP


#include <concepts>
#include <vector>

namespace lithodem::detect {

/// Two slots whose particles are closer than r_a + r_b + skin.
struct slot_pair {
  slot_index a;  ///< one slot
  slot_index b;  ///< the other slot
};

/// The policy names a detector for a space through `bind<Space>`.
template <class P, class Space>
concept detector_policy_binds = requires {
  typename P::template bind<Space>;
};

/// A bound detector.
template <class D, class Space>
concept detector = std::default_initializable<D> &&
    requires(D& d, const particle_store<Space>& p, const box<Space>& domain,
             typename Space::scalar skin, std::vector<slot_pair>& out) {
  d.find_pairs(p, domain, skin, out);
};

/// A detection policy for a space.
template <class P, class Space>
concept detector_policy =
    detector_policy_binds<P, Space> && detector<typename P::template bind<Space>, Space>;

/// Checks a detection policy, one static_assert line per unmet requirement.
template <class P, class Space>
consteval bool diagnose_detector() {
  if constexpr (!detector_policy_binds<P, Space>) {
    static_assert(detector_policy_binds<P, Space>,
                  "detection policy: needs a member 'template <class Space> using bind = "
                  "your_detector<Space>;'");
    return false;
  } else {
    using D = typename P::template bind<Space>;
    static_assert(std::default_initializable<D>, "detector: must be default-constructible");
    static_assert(
        requires(D & d, const particle_store<Space>& p, const box<Space>& domain,
                 typename Space::scalar skin,
                 std::vector<slot_pair>& out) { d.find_pairs(p, domain, skin, out); },
        "detector: needs 'void find_pairs(const particle_store<Space>&, const "
        "box<Space>& domain, scalar skin, std::vector<detect::slot_pair>& out)' that "
        "appends every pair closer than r_a + r_b + skin");
    return detector<D, Space>;
  }
}

}  // namespace lithodem::detect

#endif
// ---- end include/lithodem/detect/concepts.hpp

namespace lithodem::detect {

/// Every pair is tested. Exact and simple; use for small scenes and as the reference.
template <class Space>
class brute_force_detector {
 public:
  using scalar = typename Space::scalar;
  /// Appends every pair closer than r_a + r_b + skin.
  void find_pairs(const particle_store<Space>& p, const box<Space>& /*domain*/, scalar skin,
                  std::vector<slot_pair>& out) const {
    const auto& x = p.positions();
    const auto& r = p.radii();
    const std::size_t n = p.size();
    for (std::size_t a = 0; a < n; ++a) {
      for (std::size_t b = a + 1; b < n; ++b) {
        const scalar cut = r[a] + r[b] + skin;
        if ((x[b] - x[a]).squaredNorm() < cut * cut) {
          out.push_back({static_cast<slot_index>(a), static_cast<slot_index>(b)});
        }
      }
    }
  }
};

/// Policy: brute-force O(N^2) detection.
struct brute_force {
  template <class Space>
  using bind = brute_force_detector<Space>;
};

}  // namespace lithodem::detect

#endif
// ---- end include/lithodem/detect/brute_force.hpp
// ---- begin include/lithodem/detect/cell_grid.hpp
/// \file cell_grid.hpp
/// \brief Linked-cell detection on a uniform grid over the domain.
///
/// Cell edge h >= 2 r_max + skin, so every candidate pair lies in the same or a neighbouring
/// cell. Particles are binned by a counting sort (no allocation once the buffers have grown),
/// and each cell is compared with itself and half of its neighbours, so each pair is found
/// once. Cost O(N) for roughly monodisperse packings; with a very wide size distribution the
/// cells follow the largest particle and the cost degrades gracefully (not wrongly). With
/// several threads (set_threads, from 4096 particles) each scans a contiguous block of cells
/// (equal numbers of particles) into its own list and the lists are joined in block order:
/// the pairs come out in the same order as on one thread.
#ifndef LITHODEM_DETECT_CELL_GRID_HPP
#define LITHODEM_DETECT_CELL_GRID_HPP


#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace lithodem::detect {

// The pair search is threaded with OpenMP: its own inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// Linked-cell detector.
template <class Space>
class cell_grid_detector {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  static constexpr int D = Space::dim;

  /// Threads of the pair search (the engine passes its own; 1 without OpenMP).
  void set_threads(int n) noexcept { m_threads = std::max(1, n); }

  /// Appends every pair closer than r_a + r_b + skin. Particles must lie inside the domain
  /// (the engine checks this before calling).
  void find_pairs(const particle_store<Space>& p, const box<Space>& domain, scalar skin,
                  std::vector<slot_pair>& out) {
    const std::size_t n = p.size();
    if (n < 2) return;
    const auto& x = p.positions();
    const auto& r = p.radii();
    scalar h = scalar(2) * p.max_radius() + skin;
    const vec ext = domain.extent();
    // Keep the number of cells at most ~2N (memory and the cost of empty cells).
    std::array<std::int64_t, 3> dims{1, 1, 1};
    for (;;) {
      std::int64_t total = 1;
      for (int d = 0; d < D; ++d) {
        dims[d] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::floor(ext[d] / h)));
        total *= dims[d];
      }
      if (total <= static_cast<std::int64_t>(2 * n + 8)) break;
      h *= scalar(1.25);
    }
    std::int64_t ncell = 1;
    for (int d = 0; d < D; ++d) ncell *= dims[d];
    // A flat domain (zero extent along d: all centres in one plane) has one cell along d;
    // 0 instead of dims/0 keeps the cell index 0 * inf = NaN out of the integer conversion.
    vec inv_h;
    for (int d = 0; d < D; ++d)
      inv_h[d] = ext[d] > scalar(0) ? static_cast<scalar>(dims[d]) / ext[d] : scalar(0);

    m_cell_of.resize(n);
    m_start.assign(static_cast<std::size_t>(ncell) + 1, 0);
    for (std::size_t s = 0; s < n; ++s) {
      std::int64_t c = 0, stride = 1;
      for (int d = 0; d < D; ++d) {
        // Clamped in floating point before the conversion, so that a particle far outside
        // the domain lands in a border cell instead of overflowing the integer. Clamping keeps
        // neighbouring cells neighbouring, so outsiders still find all their pairs.
        const scalar u = (x[s][d] - domain.lo[d]) * inv_h[d];
        const std::int64_t k =
            !(u > scalar(0)) ? 0
            : u >= static_cast<scalar>(dims[d])
                ? dims[d] - 1
                : std::min<std::int64_t>(static_cast<std::int64_t>(u), dims[d] - 1);
        c += k * stride;
        stride *= dims[d];
      }
      m_cell_of[s] = static_cast<std::uint32_t>(c);
      ++m_start[static_cast<std::size_t>(c) + 1];
    }
    for (std::int64_t c = 0; c < ncell; ++c) m_start[c + 1] += m_start[c];
    m_sorted.resize(n);
    m_fill.assign(m_start.begin(), m_start.end() - 1);
    for (std::size_t s = 0; s < n; ++s)
      m_sorted[m_fill[m_cell_of[s]]++] = static_cast<slot_index>(s);

    // Half stencil: offsets whose first non-zero component is positive (plus the cell itself).
    std::vector<std::array<int, 3>>& stencil = m_stencil;
    stencil.clear();
    for (int dz = (D == 3 ? -1 : 0); dz <= (D == 3 ? 1 : 0); ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const std::array<int, 3> o{dx, dy, dz};
          int first = 0;
          for (int d = D - 1; d >= 0; --d)
            if (o[d] != 0) first = o[d];
          if (first > 0) stencil.push_back(o);
        }

    // The cells [c_begin, c_end), pairs appended to list in cell order.
    auto scan = [&](std::int64_t c_begin, std::int64_t c_end, std::vector<slot_pair>& list) {
      auto emit = [&](slot_index a, slot_index b) {
        const scalar cut = r[a] + r[b] + skin;
        if ((x[b] - x[a]).squaredNorm() < cut * cut) list.push_back({a, b});
      };
      std::array<std::int64_t, 3> k{0, 0, 0};
      for (std::int64_t c = c_begin; c < c_end; ++c) {
        {
          std::int64_t rem = c;
          for (int d = 0; d < D; ++d) {
            k[d] = rem % dims[d];
            rem /= dims[d];
          }
        }
        const auto b0 = m_start[c], b1 = m_start[c + 1];
        if (b0 == b1) continue;
        for (auto u = b0; u < b1; ++u)
          for (auto v = u + 1; v < b1; ++v) emit(m_sorted[u], m_sorted[v]);
        for (const auto& o : stencil) {
          std::int64_t cc = 0, stride = 1;
          bool inside = true;
          for (int d = 0; d < D; ++d) {
            const std::int64_t kk = k[d] + o[d];
            if (kk < 0 || kk >= dims[d]) {
              inside = false;
              break;
            }
            cc += kk * stride;
            stride *= dims[d];
          }
          if (!inside) continue;
          const auto e0 = m_start[cc], e1 = m_start[cc + 1];
          for (auto u = b0; u < b1; ++u)
            for (auto v = e0; v < e1; ++v) emit(m_sorted[u], m_sorted[v]);
        }
      }
    };
#if LITHODEM_HAS_OPENMP
    if (m_threads > 1 && n >= 4096) {
      m_part.resize(static_cast<std::size_t>(m_threads));
      for (auto& l : m_part) l.pairs.clear();
#pragma omp parallel num_threads(m_threads)
      {
        // The team may be smaller than asked for: split by the team that runs. Blocks of
        // cells holding equal numbers of particles (a settled packing fills only the lower
        // cells of its domain).
        const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
        const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
        auto first_cell = [&](std::size_t k) -> std::int64_t {
          if (k >= team) return ncell;
          return std::lower_bound(m_start.begin(), m_start.begin() + ncell,
                                  static_cast<std::uint32_t>(n * k / team)) -
                 m_start.begin();
        };
        scan(first_cell(t), first_cell(t + 1), m_part[t].pairs);
      }
      for (const auto& l : m_part) out.insert(out.end(), l.pairs.begin(), l.pairs.end());
      return;
    }
#endif
    scan(0, ncell, out);
  }

 private:
  std::vector<std::uint32_t> m_cell_of;
  std::vector<std::uint32_t> m_start, m_fill;
  std::vector<slot_index> m_sorted;
  std::vector<std::array<int, 3>> m_stencil;
  // Per-thread lists of the pair search, a cache line each: the vectors' end pointers change
  // at every pair found, and two of them in one line made two threads slower than one.
  struct alignas(64) thread_list {
    std::vector<slot_pair> pairs;
  };
  std::vector<thread_list> m_part;
  int m_threads = 1;
};

}  // namespace LITHODEM_ABI_NAMESPACE

/// Policy: linked-cell grid with a Verlet skin.
struct cell_grid {
  template <class Space>
  using bind = cell_grid_detector<Space>;
};

}  // namespace lithodem::detect

#endif
// ---- end include/lithodem/detect/cell_grid.hpp
// ---- begin include/lithodem/detect/rtree.hpp
/// \file rtree.hpp
/// \brief Detection with a Boost.Geometry R-tree of particle bounding boxes.
///
/// The tree is bulk-loaded (packing algorithm) at each rebuild; each particle queries the
/// boxes intersecting its own box grown by its radius plus the skin, and the exact distance
/// test keeps pairs closer than r_a + r_b + skin. Robust to very wide size distributions,
/// where a uniform grid is a poor fit. This is the only header that includes
/// boost/geometry/index.
#ifndef LITHODEM_DETECT_RTREE_HPP
#define LITHODEM_DETECT_RTREE_HPP


// Only what the tree needs: the whole <boost/geometry.hpp> triples the compile time of every
// translation unit that includes lithodem.hpp.
//
// Boost 1.74's <boost/math/tools/cxx03_warn.hpp>, which box.hpp reaches, includes the deprecated
// forwarding header <boost/detail/no_exceptions_support.hpp>; that header prints a 14-line
// #pragma message note in every translation unit and then only includes
// <boost/core/no_exceptions_support.hpp>. Including the core header here and marking the
// forwarding one as already seen (its include guard) removes the note and nothing else. The
// documented switch, BOOST_ALLOW_DEPRECATED_HEADERS, would silence the user's own deprecated
// Boost includes too: it fixes the note macro for the whole translation unit once read.
#include <boost/core/no_exceptions_support.hpp>
#ifndef BOOST_DETAIL_NO_EXCEPTIONS_SUPPORT_HPP
#define BOOST_DETAIL_NO_EXCEPTIONS_SUPPORT_HPP
#endif
#include <boost/geometry/core/cs.hpp>
#include <boost/geometry/geometries/box.hpp>
#include <boost/geometry/geometries/point.hpp>
#include <boost/geometry/index/rtree.hpp>

#include <iterator>
#include <utility>
#include <vector>

namespace lithodem::detect {

/// R-tree detector.
template <class Space>
class rtree_detector {
 public:
  using scalar = typename Space::scalar;
  static constexpr int D = Space::dim;
  using point = boost::geometry::model::point<scalar, D, boost::geometry::cs::cartesian>;
  using bbox = boost::geometry::model::box<point>;
  using value = std::pair<bbox, slot_index>;

  /// Appends every pair closer than r_a + r_b + skin.
  void find_pairs(const particle_store<Space>& p, const box<Space>& /*domain*/, scalar skin,
                  std::vector<slot_pair>& out) {
    namespace bgi = boost::geometry::index;
    const auto& x = p.positions();
    const auto& r = p.radii();
    const std::size_t n = p.size();
    m_values.clear();
    m_values.reserve(n);
    for (std::size_t s = 0; s < n; ++s)
      m_values.emplace_back(box_of(x[s], r[s]), static_cast<slot_index>(s));
    bgi::rtree<value, bgi::quadratic<16>> tree(m_values.begin(), m_values.end());
    for (std::size_t s = 0; s < n; ++s) {
      m_hits.clear();
      tree.query(bgi::intersects(box_of(x[s], r[s] + skin)), std::back_inserter(m_hits));
      for (const auto& h : m_hits) {
        const slot_index b = h.second;
        if (b <= s) continue;
        const scalar cut = r[s] + r[b] + skin;
        if ((x[b] - x[s]).squaredNorm() < cut * cut) out.push_back({static_cast<slot_index>(s), b});
      }
    }
  }

 private:
  static bbox box_of(const typename Space::vec& c, scalar half) {
    point lo, hi;
    lo.template set<0>(c[0] - half);
    hi.template set<0>(c[0] + half);
    lo.template set<1>(c[1] - half);
    hi.template set<1>(c[1] + half);
    if constexpr (D == 3) {
      lo.template set<2>(c[2] - half);
      hi.template set<2>(c[2] + half);
    }
    return bbox(lo, hi);
  }
  std::vector<value> m_values;
  std::vector<value> m_hits;
};

/// Policy: Boost.Geometry R-tree detection.
struct rtree {
  template <class Space>
  using bind = rtree_detector<Space>;
};

}  // namespace lithodem::detect

#endif
// ---- end include/lithodem/detect/rtree.hpp

// ---- begin include/lithodem/integrate/concepts.hpp
/// \file concepts.hpp
/// \brief The integrator and damping policy slots.
///
/// An integrator is a type with `static constexpr int order` (its nominal global order of
/// accuracy, checked by the convergence tests) and a member template
/// `template <class System> void step(System& sys)` that advances the scene by one time step
/// through the system interface, the lithodem::step_view (scene/step_view.hpp) the scene hands
/// it (the scene's own protocol members are private):
///
/// | call                         | does                                                        |
/// |------------------------------|-------------------------------------------------------------|
/// | `sys.begin_step()`           | makes the forces of the current state available              |
/// | `sys.kick(h)`                | v += h F/m, omega += h T/I on the free degrees of freedom    |
/// | `sys.drift(h)`               | x += h v, rotation += h omega, walls move; instability guard |
/// | `sys.evaluate_forces()`      | forces at the current state, contact states committed       |
/// | `sys.end_step()`             | time and step counter advance, servo walls update           |
///
/// The view also offers two fused calls with the same results as their parts, in
/// fewer passes: `sys.kick_drift(hk, hd)` (kick(hk) then drift(hd)) and
/// `sys.evaluate_forces_and_kick(h)` (evaluate_forces() then kick(h)); velocity Verlet uses
/// them where present.
///
/// An integrator that needs the space's scalar (e.g. to own a Boost.Odeint stepper) may instead
/// provide `template <class Space> using bind = ...;` naming the bound integrator.
///
/// A damping policy provides `template <class Space> scalar apply(particle_store<Space>&) const`
/// that adds the damping forces to the resultant forces and torques and returns their power
/// (W, <= 0), and `void validate() const`.
#ifndef LITHODEM_INTEGRATE_CONCEPTS_HPP
#define LITHODEM_INTEGRATE_CONCEPTS_HPP


#include <concepts>
#include <type_traits>

namespace lithodem::integrate {

namespace detail {
template <class I, class Space>
struct bound_integrator {
  using type = I;
};
template <class I, class Space>
requires requires { typename I::template bind<Space>; }
struct bound_integrator<I, Space> {
  using type = typename I::template bind<Space>;
};
}  // namespace detail

/// The integrator actually stored by a scene: I::bind<Space> if present, else I.
template <class I, class Space>
using bound_integrator_t = typename detail::bound_integrator<I, Space>::type;

/// The integrator declares its nominal order.
template <class I, class Space>
concept integrator_has_order = requires {
  { bound_integrator_t<I, Space>::order } -> std::convertible_to<int>;
};

/// An integrator policy (the step() member template is checked when the scene steps).
template <class I, class Space>
concept integrator_policy =
    std::default_initializable<bound_integrator_t<I, Space>> && integrator_has_order<I, Space>;

/// Checks an integrator policy, one static_assert line per unmet requirement.
template <class I, class Space>
consteval bool diagnose_integrator() {
  static_assert(std::default_initializable<bound_integrator_t<I, Space>>,
                "integrator: must be default-constructible");
  static_assert(integrator_has_order<I, Space>, "integrator: needs 'static constexpr int order = "
                                                "...;' (nominal order of accuracy)");
  return integrator_policy<I, Space>;
}

/// Checks that an integrator can step a system (used inside simulation::step()).
template <class I, class System>
concept integrator_steps = requires(I& i, System& s) {
  i.step(s);
};

/// A damping policy for a space.
template <class P, class Space>
concept damping_policy = std::default_initializable<P> &&
    requires(const P& d, particle_store<Space>& p) {
  { d.apply(p) } -> std::convertible_to<typename Space::scalar>;
  d.validate();
};

/// Checks a damping policy, one static_assert line per unmet requirement.
template <class P, class Space>
consteval bool diagnose_damping() {
  static_assert(std::default_initializable<P>, "damping: must be default-constructible");
  static_assert(
      requires(const P& d, particle_store<Space>& p) {
        { d.apply(p) } -> std::convertible_to<typename Space::scalar>;
      },
      "damping: needs 'template <class Space> scalar apply(particle_store<Space>&) "
      "const' returning the power of the damping forces (W)");
  static_assert(
      requires(const P& d) { d.validate(); },
      "damping: needs 'void validate() const' that throws on bad parameters");
  return damping_policy<P, Space>;
}

}  // namespace lithodem::integrate

#endif
// ---- end include/lithodem/integrate/concepts.hpp
// ---- begin include/lithodem/integrate/damping.hpp
/// \file damping.hpp
/// \brief Damping policies: none, and local non-viscous damping (Cundall; PFC).
///
/// Local damping adds to each degree of freedom k of each particle the force
/// F_k^d = -alpha |F_k| sign(v_k) (PFC "local damping", Itasca documentation; Potyondy &
/// Cundall 2004 use alpha = 0.7). It vanishes at equilibrium, does not depend on the mass
/// (so it is insensitive to density scaling) and damps the free flight as well: use it for
/// quasi-static phases and report alpha. Viscous damping lives in the contact laws (dashpots).
/// Components with a prescribed velocity (particle_store fixities) are not damped: their
/// velocity does not respond to the force, and their force must stay the constraint's reaction
/// (the grip force of a direct tension test is read from it) and its work the fixity work.
#ifndef LITHODEM_INTEGRATE_DAMPING_HPP
#define LITHODEM_INTEGRATE_DAMPING_HPP


#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace lithodem::integrate {

/// No damping.
struct no_damping {
  /// Adds nothing; returns 0.
  template <class Space>
  typename Space::scalar apply(particle_store<Space>&) const noexcept {
    return 0;
  }
  /// Nothing to validate.
  void validate() const noexcept {}
};

/// Local non-viscous damping with coefficient alpha in [0, 1).
struct local_damping {
  double alpha = 0.7;  ///< damping coefficient (-), [0, 1)

  /// Throws invalid_parameter if alpha is outside [0, 1).
  void validate() const { check::in_half_open("local_damping.alpha", alpha, 0.0, 1.0); }
  /// False for alpha = 0: the engine then skips the pass (on several threads it would still
  /// fork a team for nothing).
  bool active() const noexcept { return alpha != 0; }

  /// Adds -alpha |F_k| sign(v_k) to the free force and torque components (fixed ones are
  /// left as the constraint reaction); returns the damping power (W, <= 0).
  template <class Space>
  typename Space::scalar apply(particle_store<Space>& p) const noexcept {
    return apply(p, 0, p.size());
  }

  /// The same on the particle slots [begin, end) (the engine splits the particles over its
  /// threads; each slot is damped independently of the others).
  template <class Space>
  typename Space::scalar apply(particle_store<Space>& p, std::size_t begin,
                               std::size_t end) const noexcept {
    using S = typename Space::scalar;
    const S a = static_cast<S>(alpha);
    if (a == S(0)) return S(0);
    auto* const f = p.forces().data();
    auto* const t = p.torques().data();
    const auto* const v = p.velocities().data();
    const auto* const w = p.omegas().data();
    const std::uint8_t* const fx = p.fixities().data();
    // One power accumulator per component: independent addition chains (the sum over
    // particles is otherwise one long chain of dependent additions).
    S power[Space::dim + (Space::dim == 2 ? 1 : 3)] = {};
#if defined(__SSE2__)
    if constexpr (std::is_same_v<S, double> && Space::dim == 2) {
      // The force of a 2D double particle is two adjacent doubles: one SSE2 register. The
      // same operations as damping_force, lane by lane (|f| by clearing the sign bit, the
      // sign of -v by flipping and keeping v's, zero where v == 0 by the compare mask), and
      // the x and y power sums as the two lanes of one accumulator: the same bits as the
      // scalar loop below, 19 fewer instructions per particle (docs/performance.md).
      const __m128d sign_bit = _mm_set1_pd(-0.0);
      const __m128d av = _mm_set1_pd(a);
      const __m128d zero = _mm_setzero_pd();
      __m128d pf = zero;
      for (std::size_t s = begin; s < end; ++s) {
        if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
          alignas(16) double lanes[2];
          _mm_store_pd(lanes, pf);
          apply_partial(f[s], t[s], v[s], w[s], fx[s], a, lanes[0]);
          pf = _mm_load_pd(lanes);
          continue;
        }
        const __m128d vv = _mm_loadu_pd(v[s].data());
        const __m128d ff = _mm_loadu_pd(f[s].data());
        __m128d fd = _mm_or_pd(_mm_mul_pd(av, _mm_andnot_pd(sign_bit, ff)),
                               _mm_and_pd(sign_bit, _mm_xor_pd(vv, sign_bit)));
        fd = _mm_and_pd(fd, _mm_cmpneq_pd(vv, zero));
        _mm_storeu_pd(f[s].data(), _mm_add_pd(ff, fd));
        pf = _mm_add_pd(pf, _mm_mul_pd(fd, vv));
        const S td = damping_force(a, t[s], w[s]);
        t[s] += td;
        power[2] += td * w[s];
      }
      alignas(16) double lanes[2];
      _mm_store_pd(lanes, pf);
      power[0] = lanes[0];
      power[1] = lanes[1];
      S total = 0;
      for (const S q : power) total += q;
      return total;
    }
#endif
    for (std::size_t s = begin; s < end; ++s) {
      if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
        apply_partial(f[s], t[s], v[s], w[s], fx[s], a, power[0]);
        continue;
      }
      for (int d = 0; d < Space::dim; ++d) {
        const S fd = damping_force(a, f[s][d], v[s][d]);
        f[s][d] += fd;
        power[d] += fd * v[s][d];
      }
      if constexpr (Space::dim == 2) {
        const S td = damping_force(a, t[s], w[s]);
        t[s] += td;
        power[2] += td * w[s];
      } else {
        for (int d = 0; d < 3; ++d) {
          const S td = damping_force(a, t[s][d], w[s][d]);
          t[s][d] += td;
          power[3 + d] += td * w[s][d];
        }
      }
    }
    S total = 0;
    for (const S q : power) total += q;
    return total;
  }

 private:
  // Damps only the free components of a particle with some fixity bits set.
  template <class V, class W, class S>
  static void apply_partial(V& f, W& t, const V& v, const W& w, std::uint8_t fx, S a,
                            S& power) noexcept {
    for (int d = 0; d < static_cast<int>(V::RowsAtCompileTime); ++d) {
      if (fx & (1u << d)) continue;
      const S fd = -a * std::abs(f[d]) * sign(v[d]);
      f[d] += fd;
      power += fd * v[d];
    }
    if (fx & fix_rotation) return;
    if constexpr (std::is_arithmetic_v<W>) {
      const S td = -a * std::abs(t) * sign(w);
      t += td;
      power += td * w;
    } else {
      for (int d = 0; d < 3; ++d) {
        const S td = -a * std::abs(t[d]) * sign(w[d]);
        t[d] += td;
        power += td * w[d];
      }
    }
  }
  template <class S>
  static S sign(S v) noexcept {
    return static_cast<S>((v > S(0)) - (v < S(0)));
  }
  // -alpha |f| sign(v): the magnitude with the sign of -v, zero for v == 0 (bit operations
  // instead of the integer conversions of sign()).
  template <class S>
  LITHODEM_ALWAYS_INLINE static S damping_force(S a, S f, S v) noexcept {
    return v != S(0) ? std::copysign(a * std::abs(f), -v) : S(0);
  }
};

}  // namespace lithodem::integrate

namespace lithodem::damping {
/// Alias: no damping.
using none = integrate::no_damping;
/// Alias: local non-viscous damping.
using local = integrate::local_damping;
}  // namespace lithodem::damping

#endif
// ---- end include/lithodem/integrate/damping.hpp
// ---- begin include/lithodem/integrate/odeint.hpp
/// \file odeint.hpp
/// \brief Adapter that advances a scene with a Boost.Odeint explicit stepper.
///
/// The scene state (positions, orientations, velocities, angular velocities) is packed into
/// one std::vector<scalar> and the stepper calls the scene's force evaluation at each stage.
/// Stage evaluations do not commit contact states: an incremental spring sees the displacement
/// since the committed state (v_rel * (t_stage - t_0)), and the state is committed once, at
/// the end of the step, from the final positions. The translational and rotational dynamics
/// of frictionless or absolute-force contacts are therefore integrated at the stepper's full
/// order (e.g. 4 for runge_kutta4); the history of incremental tangential and rolling springs
/// is integrated at first order. Use these steppers for accuracy studies; they cost several
/// force evaluations per step (runge_kutta4: 4 + 1 commit).
///
/// The steppers resize their internal buffers at every step (odeint's always_resizer, a size
/// comparison when nothing changed): the default initially_resizer sizes them once, at the
/// first step, and a scene that gains or loses particles afterwards would overrun them.
/// The stepper runs on a local clock that starts at 0 each step, so that a stage offset
/// t - t0 is exact even in single precision after a long run.
///
/// Only this header includes Boost.Odeint.
#ifndef LITHODEM_INTEGRATE_ODEINT_HPP
#define LITHODEM_INTEGRATE_ODEINT_HPP

#include <boost/numeric/odeint/algebra/default_operations.hpp>
#include <boost/numeric/odeint/algebra/range_algebra.hpp>
#include <boost/numeric/odeint/stepper/euler.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_cash_karp54.hpp>
#include <boost/numeric/odeint/util/resizer.hpp>

#include <vector>

namespace lithodem::integrate {

/// Runs a Boost.Odeint explicit stepper. \tparam StepperOf maps a state type to the stepper
/// type; \tparam Order is the stepper's nominal order.
template <template <class State> class StepperOf, int Order>
struct odeint_stepper {
  /// Nominal global order of accuracy.
  static constexpr int order = Order;

  /// The stepper bound to a space (owns the Odeint stepper and the packed state).
  template <class Space>
  struct bound {
    static constexpr int order = Order;
    using scalar = typename Space::scalar;
    using state_type = std::vector<scalar>;

    /// Advances the system by one time step.
    template <class System>
    void step(System& sys) {
      const scalar dt = sys.time_step();
      sys.begin_step();
      sys.pack_state(m_y0);
      m_y = m_y0;
      // t is the time since the start of the step (the stage offset).
      auto rhs = [&](const state_type& y, state_type& dydt, scalar t) {
        sys.unpack_state(y);
        sys.evaluate_trial_forces(t);
        sys.state_derivative(dydt);
      };
      m_stepper.do_step(rhs, m_y, scalar(0), dt);
      sys.unpack_state(m_y);
      sys.finish_external_step(m_y0, dt);
      sys.evaluate_forces();
      sys.end_step();
    }

    StepperOf<state_type> m_stepper;
    state_type m_y, m_y0;
  };

  template <class Space>
  using bind = bound<Space>;
};

namespace detail {
namespace odeint = boost::numeric::odeint;
// Full parameter lists only to name always_resizer (see the file comment).
template <class State>
using odeint_euler_of =
    odeint::euler<State, typename State::value_type, State, typename State::value_type,
                  odeint::range_algebra, odeint::default_operations, odeint::always_resizer>;
template <class State>
using odeint_rk4_of =
    odeint::runge_kutta4<State, typename State::value_type, State, typename State::value_type,
                         odeint::range_algebra, odeint::default_operations, odeint::always_resizer>;
template <class State>
using odeint_cash_karp54_of =
    odeint::runge_kutta_cash_karp54<State, typename State::value_type, State,
                                    typename State::value_type, odeint::range_algebra,
                                    odeint::default_operations, odeint::always_resizer>;
}  // namespace detail

/// Odeint explicit Euler (order 1).
using odeint_euler = odeint_stepper<detail::odeint_euler_of, 1>;
/// Odeint classical Runge-Kutta (order 4).
using odeint_rk4 = odeint_stepper<detail::odeint_rk4_of, 4>;
/// Odeint Cash-Karp 5(4) used at fixed step (order 5).
using odeint_cash_karp54 = odeint_stepper<detail::odeint_cash_karp54_of, 5>;

}  // namespace lithodem::integrate

#endif
// ---- end include/lithodem/integrate/odeint.hpp
// ---- begin include/lithodem/integrate/symplectic_euler.hpp
/// \file symplectic_euler.hpp
/// \brief Symplectic (semi-implicit) Euler: v(t+dt) = v(t) + dt F(t)/m, x(t+dt) = x(t) + dt
/// v(t+dt).
///
/// First order, symplectic for conservative forces; one force evaluation per step like
/// velocity Verlet, with the velocity and position at the same time level.
#ifndef LITHODEM_INTEGRATE_SYMPLECTIC_EULER_HPP
#define LITHODEM_INTEGRATE_SYMPLECTIC_EULER_HPP

namespace lithodem::integrate {

/// Symplectic Euler with rotation.
struct symplectic_euler {
  /// Nominal global order of accuracy.
  static constexpr int order = 1;
  /// Advances the system by one time step.
  template <class System>
  void step(System& sys) const {
    const auto dt = sys.time_step();
    sys.begin_step();
    sys.kick(dt);
    sys.drift(dt);
    sys.evaluate_forces();
    sys.end_step();
  }
};

}  // namespace lithodem::integrate

#endif
// ---- end include/lithodem/integrate/symplectic_euler.hpp
// ---- begin include/lithodem/integrate/velocity_verlet.hpp
/// \file velocity_verlet.hpp
/// \brief Velocity Verlet with rotation (kick-drift-kick), the scheme of LAMMPS fix nve/sphere.
///
/// v(t+dt/2) = v(t) + dt/2 F(t)/m;  x(t+dt) = x(t) + dt v(t+dt/2);  F(t+dt);
/// v(t+dt) = v(t+dt/2) + dt/2 F(t+dt)/m, and the same for rotation. Positions coincide with
/// those of the central-difference (leap-frog) scheme of PFC; velocity-dependent forces
/// (dashpots, local damping) see the half-step velocity. Second order, symplectic for
/// conservative forces.
#ifndef LITHODEM_INTEGRATE_VELOCITY_VERLET_HPP
#define LITHODEM_INTEGRATE_VELOCITY_VERLET_HPP

namespace lithodem::integrate {

/// Velocity Verlet (kick-drift-kick) with rotation.
struct velocity_verlet {
  /// Nominal global order of accuracy.
  static constexpr int order = 2;
  /// Advances the system by one time step.
  template <class System>
  void step(System& sys) const {
    const auto dt = sys.time_step();
    sys.begin_step();
    // One pass for the first half kick and the drift where the system offers it (the same
    // result as kick then drift).
    if constexpr (requires { sys.kick_drift(dt / 2, dt); }) {
      sys.kick_drift(dt / 2, dt);
    } else {
      sys.kick(dt / 2);
      sys.drift(dt);
    }
    // The forces and the second half kick in one pass where the system offers it (the same
    // result).
    if constexpr (requires { sys.evaluate_forces_and_kick(dt / 2); }) {
      sys.evaluate_forces_and_kick(dt / 2);
    } else {
      sys.evaluate_forces();
      sys.kick(dt / 2);
    }
    sys.end_step();
  }
};

}  // namespace lithodem::integrate

#endif
// ---- end include/lithodem/integrate/velocity_verlet.hpp

// ---- begin include/lithodem/boundary/wall.hpp
/// \file wall.hpp
/// \brief Rigid walls (lines in 2D, planes in 3D) with velocity or servo (stress) control.
///
/// A wall is the infinite line or plane through `point` with unit `normal` pointing into the
/// region where the particles are. A particle touches the wall when its centre is closer than
/// its radius. Walls are kinematic: they move with their velocity and are not pushed by the
/// particles; the force the particles exert on a wall is measured every step.
///
/// Stress sign: compression positive, stress = -(force . normal) / area, where `area` is the
/// wall length times the unit thickness in 2D (m x 1 m) or its area in 3D, set by the user
/// (for a box, the current width of the sample).
///
/// Servo control (PFC servo mechanism): each step the normal velocity becomes
///   v_n = relaxation * area * (target - stress) / (K * dt),
/// K being the summed normal stiffness of the wall's current contacts, clamped to
/// |v_n| <= max_speed. With relaxation = 0.5 the stress error is halved per step if the
/// packing were rigid; smaller values are smoother. A servo wall that touches nothing
/// (K = 0) moves at max_speed towards (or away from) the particles, which is why a servo wall
/// needs a finite max_speed. The velocity set at the end of one step is used in the next.
#ifndef LITHODEM_BOUNDARY_WALL_HPP
#define LITHODEM_BOUNDARY_WALL_HPP


#include <cmath>
#include <cstdint>
#include <limits>

namespace lithodem::boundary {

/// How a wall moves.
enum class wall_control : std::uint8_t {
  velocity,  ///< moves with its prescribed velocity
  servo,     ///< normal velocity adjusted to hold target_stress
};

/// A rigid wall.
template <class Space>
struct wall {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;

  vec point = vec::Zero();     ///< a point of the wall (m)
  vec normal = vec::UnitY();   ///< unit normal pointing towards the particles
  vec velocity = vec::Zero();  ///< velocity (m/s); the servo sets its normal component
  wall_control control = wall_control::velocity;  ///< velocity or servo control
  scalar target_stress = 0;                       ///< servo target (Pa), compression positive
  scalar relaxation = scalar(0.5);                ///< servo relaxation factor, (0, 1]
  /// Servo speed limit (m/s): finite and > 0 for a servo wall (its approach speed while it
  /// touches nothing); unused by velocity-controlled walls.
  scalar max_speed = std::numeric_limits<scalar>::infinity();
  scalar area = 1;  ///< length x unit thickness (2D) or area (3D) for the stress (m^2)

  // Measured at every force evaluation (read them, do not set them).
  vec force = vec::Zero();         ///< force exerted by the particles on the wall (N)
  scalar stiffness = 0;            ///< summed normal stiffness of the touching contacts (N/m)
  std::uint32_t contacts = 0;      ///< number of touching particles
  vec displacement = vec::Zero();  ///< displacement since the wall was added (m)

  /// A velocity-controlled wall through \p p with normal \p n (normalised here).
  static wall plane(const vec& p, const vec& n, const vec& v = vec::Zero()) {
    wall w;
    w.point = p;
    w.normal = n.normalized();
    w.velocity = v;
    return w;
  }
  /// Normal stress on the wall (Pa), compression positive.
  scalar stress() const noexcept { return -force.dot(normal) / area; }
  /// Signed distance of a point from the wall plane, positive on the particle side (m).
  scalar distance(const vec& x) const noexcept { return (x - point).dot(normal); }

  /// Checks the wall's parameters.
  void validate() const {
    check::finite_vector("wall.point", point);
    check::finite_vector("wall.normal", normal);
    check::finite_vector("wall.velocity", velocity);
    if (std::abs(static_cast<double>(normal.norm()) - 1.0) > 1e-6)
      throw invalid_parameter("wall.normal.norm", static_cast<double>(normal.norm()),
                              "1 (a unit vector; use wall::plane to normalise)");
    check::positive("wall.area", area);
    if (control == wall_control::servo) {
      check::finite("wall.target_stress", target_stress);
      if (!(relaxation > 0 && relaxation <= 1))
        throw invalid_parameter("wall.relaxation", static_cast<double>(relaxation), "(0, 1]");
      // An infinite limit would leave a wall without contacts standing still (its servo speed
      // A * error / (K dt) is undefined for K = 0).
      if (!(std::isfinite(static_cast<double>(max_speed)) && max_speed > 0))
        throw invalid_parameter("wall.max_speed", static_cast<double>(max_speed),
                                "finite and > 0 for a servo wall (its approach speed when it "
                                "touches nothing)");
    }
  }
};

/// Policy: the scene has rigid walls.
struct rigid_walls {
  static constexpr bool enabled = true;
};
/// Policy: the scene has no walls (no storage, no wall loop).
struct no_walls {
  static constexpr bool enabled = false;
};

}  // namespace lithodem::boundary

#endif
// ---- end include/lithodem/boundary/wall.hpp

// ---- begin include/lithodem/scene/event_log.hpp
/// \file event_log.hpp
/// \brief Bond breakage events, collected by the engine in a deterministic order.
#ifndef LITHODEM_SCENE_EVENT_LOG_HPP
#define LITHODEM_SCENE_EVENT_LOG_HPP


#include <cstdint>
#include <vector>

namespace lithodem {

/// One bond breakage.
template <class Space>
struct break_event {
  std::uint64_t step = 0;                                    ///< step at which the bond broke
  double time = 0;                                           ///< simulated time (s)
  particle_id id_i = 0;                                      ///< smaller particle id
  particle_id id_j = 0;                                      ///< larger particle id
  typename Space::vec position;                              ///< contact point (m)
  contact::failure_mode mode = contact::failure_mode::none;  ///< how it broke
  double released_energy = 0;                                ///< bond strain energy released (J)
};

/// Breakage events in the order they happened; within a step, in bond-key order.
template <class Space>
class event_log {
 public:
  /// All events so far.
  const std::vector<break_event<Space>>& events() const noexcept { return m_events; }
  /// Number of events.
  std::size_t size() const noexcept { return m_events.size(); }
  /// Appends one event.
  void push(const break_event<Space>& e) {
    m_events.push_back(e);
    ++m_counts[static_cast<std::size_t>(e.mode)];
  }
  /// Number of breaks of one mode.
  std::size_t count(contact::failure_mode m) const noexcept {
    return m_counts[static_cast<std::size_t>(m)];
  }
  /// Removes every event.
  void clear() noexcept {
    m_events.clear();
    m_counts.assign(5, 0);
  }
  /// Visits the stored arrays (checkpointing).
  template <class Visitor>
  void visit_arrays(Visitor&& visit) {
    visit("events", m_events);
    visit("event_counts", m_counts);
  }

 private:
  std::vector<break_event<Space>> m_events;
  std::vector<std::uint64_t> m_counts = std::vector<std::uint64_t>(5, 0);
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/event_log.hpp
// ---- begin include/lithodem/scene/simulation.hpp
/// \file simulation.hpp
/// \brief lithodem::simulation: a DEM scene composed at compile time from policies.
///
///     using scene = lithodem::simulation<lithodem::dim2,          // space: dimension, scalar
///                                        lithodem::detect::cell_grid,       // detection
///                                        lithodem::contact::linear_rolling, // contact law
///                                        lithodem::integrate::velocity_verlet,
///                                        lithodem::damping::local>;         // damping
///
/// Swapping any argument for another policy of the same slot compiles and runs unchanged.
/// A sixth argument, boundary::rigid_walls (default) or boundary::no_walls, decides whether
/// the scene stores and computes walls at all.
///
/// One step (velocity Verlet): kick, drift (walls move, instability guard), force evaluation
/// (detection rebuild when some particle may have moved by more than skin/2; contact loop over
/// the persistent contact store; bond loop over the persistent bond store; wall loop; damping;
/// commit of contact states and breakage events in bond-key order), kick, end of step (time,
/// servo walls). This class holds the scene's state and API; the stages run in the parts of
/// scene/ (particle_pass, detection_refresh, force_pass, commit, wall_motion; the table in
/// docs/architecture.md).
#ifndef LITHODEM_SCENE_SIMULATION_HPP
#define LITHODEM_SCENE_SIMULATION_HPP

// ---- begin include/lithodem/core/bond_store.hpp
/// \file bond_store.hpp
/// \brief Persistent store of bonds, independent of the detection range.
///
/// Bonds are topology, contacts are proximity: a bond is created by bond installation and
/// lives until it breaks, however far its particles move apart (LAMMPS PR #4685 shows what
/// goes wrong when bonds are kept alive by neighbour-list reach). Bonds are sorted by
/// pair_key, so the bond loop and the order of breakage events are deterministic.
#ifndef LITHODEM_CORE_BOND_STORE_HPP
#define LITHODEM_CORE_BOND_STORE_HPP

// ---- begin include/lithodem/core/contact_store.hpp
/// \file contact_store.hpp
/// \brief Persistent per-pair state keyed by stable particle ids.
///
/// The store holds the candidate pairs of the last detection rebuild, sorted by pair_key, in
/// parallel arrays (keys, slots, states). A rebuild merges the new sorted candidate list with
/// the old one in O(N): pairs present before keep their state (tangential spring, rolling
/// spring), new pairs start from a default state. A law whose state is an empty type stores
/// nothing at all.
#ifndef LITHODEM_CORE_CONTACT_STORE_HPP
#define LITHODEM_CORE_CONTACT_STORE_HPP


#include <algorithm>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem {

/// One candidate pair of a detection rebuild: key by stable ids and the current slots of
/// key.lo (slot_i) and key.hi (slot_j).
struct pair_candidate {
  pair_key key;       ///< canonical key (i has the smaller id)
  slot_index slot_i;  ///< slot of key.lo (for wall contacts: the particle's slot)
  slot_index slot_j;  ///< slot of key.hi (for wall contacts: unused, equal to slot_i)
};

/// Sorts candidate pairs by key (lower id, then higher id), as a merge needs them. Keys are
/// unique, so every correct sort gives the same order; where the ids are dense (the largest
/// lower id at most four times the candidate count, as in every scene whose ids are numbered
/// from 0) a counting sort by the lower id followed by an insertion sort of each id's few
/// partners replaces the O(N log N) comparison sort (std::sort otherwise). The scratch
/// buffers keep their capacity, so a rebuild after the first allocates nothing.
class candidate_sorter {
 public:
  /// Sorts \p c in place.
  void operator()(std::vector<pair_candidate>& c) {
    const std::size_t m = c.size();
    particle_id top = 0;
    for (const pair_candidate& x : c) top = std::max(top, x.key.lo);
    if (m < 64 || static_cast<std::size_t>(top) > 4 * m + 1024) {
      std::sort(c.begin(), c.end(),
                [](const pair_candidate& a, const pair_candidate& b) { return a.key < b.key; });
      return;
    }
    // m_start[lo]: first position of the pairs whose lower id is lo.
    m_start.assign(static_cast<std::size_t>(top) + 2, 0);
    for (const pair_candidate& x : c) ++m_start[static_cast<std::size_t>(x.key.lo) + 1];
    for (std::size_t k = 1; k < m_start.size(); ++k) m_start[k] += m_start[k - 1];
    m_out.resize(m);
    m_fill.assign(m_start.begin(), m_start.end() - 1);
    for (const pair_candidate& x : c) m_out[m_fill[x.key.lo]++] = x;
    for (std::size_t lo = 0; lo + 1 < m_start.size(); ++lo) {
      // Each id has a handful of partners: insertion sort by the higher id.
      for (std::size_t k = m_start[lo] + 1; k < m_start[lo + 1]; ++k) {
        const pair_candidate x = m_out[k];
        std::size_t h = k;
        for (; h > m_start[lo] && m_out[h - 1].key.hi > x.key.hi; --h) m_out[h] = m_out[h - 1];
        m_out[h] = x;
      }
    }
    c.swap(m_out);
  }

 private:
  std::vector<std::size_t> m_start, m_fill;
  std::vector<pair_candidate> m_out;
};

/// Keyed per-pair states, sorted by key.
/// \tparam State the law's per-contact state (a regular value type; may be empty).
template <class State>
class contact_store {
 public:
  /// True when the state type carries data (false for history-free laws).
  static constexpr bool stores_state = !std::is_empty_v<State>;
  using state_type = State;

  /// Number of stored pairs.
  std::size_t size() const noexcept { return m_keys.size(); }
  /// Keys, sorted.
  const std::vector<pair_key>& keys() const noexcept { return m_keys; }
  /// Slot of key.lo for each pair.
  const std::vector<slot_index>& slots_i() const noexcept { return m_slot_i; }
  /// Slot of key.hi for each pair.
  const std::vector<slot_index>& slots_j() const noexcept { return m_slot_j; }

  /// State of pair c (a default-constructed value for empty states).
  State state(std::size_t c) const noexcept {
    if constexpr (stores_state) {
      return m_states[c];
    } else {
      (void)c;
      return State{};
    }
  }
  /// Commits the state of pair c.
  void set_state(std::size_t c, const State& s) noexcept {
    if constexpr (stores_state) {
      m_states[c] = s;
    } else {
      (void)c;
      (void)s;
    }
  }
  /// Direct access to the state array (empty for empty states).
  std::vector<State>& states() noexcept { return m_states; }
  const std::vector<State>& states() const noexcept { return m_states; }

  /// Index of the pair with this key, or npos32. O(log N).
  std::uint32_t find(pair_key key) const noexcept {
    auto it = std::lower_bound(m_keys.begin(), m_keys.end(), key);
    if (it == m_keys.end() || *it != key) return npos32;
    return static_cast<std::uint32_t>(it - m_keys.begin());
  }

  /// Replaces the pair list by \p sorted (sorted by key, no duplicates). Pairs present before
  /// keep their state; new pairs get State{}; vanished pairs are dropped.
  void merge(const std::vector<pair_candidate>& sorted) {
    std::vector<State> next_states;
    if constexpr (stores_state) next_states.resize(sorted.size());
    std::size_t old = 0;
    for (std::size_t c = 0; c < sorted.size(); ++c) {
      const auto k = sorted[c].key.packed();
      while (old < m_keys.size() && m_keys[old].packed() < k) ++old;
      if constexpr (stores_state) {
        if (old < m_keys.size() && m_keys[old].packed() == k) next_states[c] = m_states[old];
      }
    }
    m_keys.resize(sorted.size());
    m_slot_i.resize(sorted.size());
    m_slot_j.resize(sorted.size());
    for (std::size_t c = 0; c < sorted.size(); ++c) {
      m_keys[c] = sorted[c].key;
      m_slot_i[c] = sorted[c].slot_i;
      m_slot_j[c] = sorted[c].slot_j;
    }
    if constexpr (stores_state) m_states.swap(next_states);
  }

  /// Removes every pair.
  void clear() noexcept {
    m_keys.clear();
    m_slot_i.clear();
    m_slot_j.clear();
    m_states.clear();
  }

  /// Visits every stored array with its name (checkpointing).
  template <class Visitor>
  void visit_arrays(const char* prefix, Visitor&& visit) {
    const std::string p(prefix);
    visit((p + ".keys").c_str(), m_keys);
    visit((p + ".slot_i").c_str(), m_slot_i);
    visit((p + ".slot_j").c_str(), m_slot_j);
    if constexpr (stores_state) visit((p + ".states").c_str(), m_states);
  }

 private:
  std::vector<pair_key> m_keys;
  std::vector<slot_index> m_slot_i, m_slot_j;
  std::vector<State> m_states;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/contact_store.hpp

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

namespace lithodem {

/// Sorted store of intact bonds and their states.
/// \tparam BondState the bonded law's per-bond state.
template <class BondState>
class bond_store {
 public:
  using state_type = BondState;

  /// Number of intact bonds.
  std::size_t size() const noexcept { return m_keys.size(); }
  /// Keys, sorted.
  const std::vector<pair_key>& keys() const noexcept { return m_keys; }
  /// Slot of key.lo.
  const std::vector<slot_index>& slots_i() const noexcept { return m_slot_i; }
  /// Slot of key.hi.
  const std::vector<slot_index>& slots_j() const noexcept { return m_slot_j; }
  /// Bond states.
  std::vector<BondState>& states() noexcept { return m_states; }
  const std::vector<BondState>& states() const noexcept { return m_states; }

  /// Index of the bond with this key, or npos32.
  std::uint32_t find(pair_key key) const noexcept {
    auto it = std::lower_bound(m_keys.begin(), m_keys.end(), key);
    if (it == m_keys.end() || *it != key) return npos32;
    return static_cast<std::uint32_t>(it - m_keys.begin());
  }

  /// Inserts bonds (any order). Existing keys are kept unchanged (a pair is bonded at most
  /// once). Returns the number of bonds actually added.
  std::size_t insert(const std::vector<pair_candidate>& pairs,
                     const std::vector<BondState>& states) {
    std::size_t added = 0;
    std::vector<std::size_t> order(pairs.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return pairs[a].key < pairs[b].key; });
    std::vector<pair_key> keys;
    std::vector<slot_index> si, sj;
    std::vector<BondState> st;
    keys.reserve(m_keys.size() + pairs.size());
    std::size_t a = 0, b = 0;
    while (a < m_keys.size() || b < order.size()) {
      const bool take_old =
          b == order.size() || (a < m_keys.size() && m_keys[a] <= pairs[order[b]].key);
      if (take_old) {
        if (b < order.size() && m_keys[a] == pairs[order[b]].key) ++b;  // already bonded
        keys.push_back(m_keys[a]);
        si.push_back(m_slot_i[a]);
        sj.push_back(m_slot_j[a]);
        st.push_back(m_states[a]);
        ++a;
      } else {
        const auto& p = pairs[order[b]];
        if (keys.empty() || keys.back() != p.key) {
          keys.push_back(p.key);
          si.push_back(p.slot_i);
          sj.push_back(p.slot_j);
          st.push_back(states[order[b]]);
          ++added;
        }
        ++b;
      }
    }
    m_keys.swap(keys);
    m_slot_i.swap(si);
    m_slot_j.swap(sj);
    m_states.swap(st);
    return added;
  }

  /// Removes the bonds whose flag is non-zero, keeping the order of the others.
  void erase_flagged(const std::vector<char>& flag) {
    std::size_t w = 0;
    for (std::size_t b = 0; b < m_keys.size(); ++b) {
      if (flag[b]) continue;
      m_keys[w] = m_keys[b];
      m_slot_i[w] = m_slot_i[b];
      m_slot_j[w] = m_slot_j[b];
      m_states[w] = m_states[b];
      ++w;
    }
    m_keys.resize(w);
    m_slot_i.resize(w);
    m_slot_j.resize(w);
    m_states.resize(w);
  }

  /// Re-resolves slots from ids after particles were removed or reordered; drops bonds whose
  /// particles no longer exist. \p slot_of maps a stable id to its slot (npos32 if gone).
  template <class SlotOf>
  void refresh_slots(SlotOf&& slot_of) {
    std::vector<char> gone(m_keys.size(), 0);
    for (std::size_t b = 0; b < m_keys.size(); ++b) {
      m_slot_i[b] = slot_of(m_keys[b].lo);
      m_slot_j[b] = slot_of(m_keys[b].hi);
      gone[b] = m_slot_i[b] == npos32 || m_slot_j[b] == npos32;
    }
    erase_flagged(gone);
  }

  /// Removes every bond.
  void clear() noexcept {
    m_keys.clear();
    m_slot_i.clear();
    m_slot_j.clear();
    m_states.clear();
  }

  /// Visits every stored array with its name (checkpointing).
  template <class Visitor>
  void visit_arrays(const char* prefix, Visitor&& visit) {
    const std::string p(prefix);
    visit((p + ".keys").c_str(), m_keys);
    visit((p + ".slot_i").c_str(), m_slot_i);
    visit((p + ".slot_j").c_str(), m_slot_j);
    visit((p + ".states").c_str(), m_states);
  }

 private:
  std::vector<pair_key> m_keys;
  std::vector<slot_index> m_slot_i, m_slot_j;
  std::vector<BondState> m_states;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/core/bond_store.hpp
// ---- begin include/lithodem/scene/commit.hpp
/// \file commit.hpp
/// \brief lithodem::commit_pass: what a force pass leaves behind once its loops are done.
/// The threads' accumulators (lithodem::force_acc) are combined in thread order, which is
/// pair order; a committing pass then books the energy ledger's terms, records the touching
/// count, and applies the breakage events in bond-key order, so that the events, the bond
/// store and every later step are the same bits for any thread count.
#ifndef LITHODEM_SCENE_COMMIT_HPP
#define LITHODEM_SCENE_COMMIT_HPP

// ---- begin include/lithodem/scene/detection_refresh.hpp
/// \file detection_refresh.hpp
/// \brief lithodem::detection_refresh: when and how the scene brings its pair stores up to
/// date with the positions. The detection domain (fixed, or the particles' bounding box
/// padded by the largest radius and the skin), the precision check, the detector's candidate
/// pairs merged into the contact and wall-contact stores in key order (states kept), the bonds'
/// slots and their links to the contacts, and the rebuild schedule (skin/2 of accumulated
/// displacement).
#ifndef LITHODEM_SCENE_DETECTION_REFRESH_HPP
#define LITHODEM_SCENE_DETECTION_REFRESH_HPP


#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

namespace lithodem {

/// The detection refresh of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct detection_refresh {
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  static constexpr int dim = Scene::dim;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  // Accumulated displacement d (m) of the fastest particle; a rebuild is due when it, or it
  // and the walls' together, may have closed half the skin.
  static void note_displacement(Scene& self, scalar d) {
    self.m_disp_accum += d;
    if (scalar(2) * self.m_disp_accum >= self.m_skin ||
        self.m_disp_accum + self.m_wall_disp_accum >= self.m_skin)
      self.m_needs_rebuild = true;
  }

  static void prepare_domain(Scene& self) {
    const auto& x = self.m_particles.positions();
    const std::size_t n = self.m_particles.size();
    if (self.m_skin_auto) self.m_skin = scalar(0.3) * self.m_particles.min_radius();
    if (!(self.m_skin > 0)) self.m_skin = scalar(1e-6);
    if (self.m_domain_fixed) {
      for (std::size_t s = 0; s < n; ++s) {
        if (!self.m_domain.contains(x[s])) {
          std::ostringstream os;
          os.precision(6);
          os << "lithodem: particle " << self.m_particles.ids()[s] << " at (";
          for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[s][d]);
          os << ") is outside the detection domain [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(self.m_domain.lo[d]);
          os << "] - [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(self.m_domain.hi[d]);
          os << "]: enlarge the domain with set_domain() or remove the particle";
          throw domain_error(os.str());
        }
      }
    } else if (n > 0) {
      vec lo = x[0], hi = x[0];
      for (std::size_t s = 1; s < n; ++s) {
        lo = lo.cwiseMin(x[s]);
        hi = hi.cwiseMax(x[s]);
      }
      for (std::size_t s = 0; s < n; ++s) {
        if (!geom::all_finite(x[s]))
          throw domain_error("lithodem: particle " + std::to_string(self.m_particles.ids()[s]) +
                             " has a non-finite position");
      }
      const scalar pad = self.m_particles.max_radius() + self.m_skin;
      self.m_domain.lo = lo - vec::Constant(pad);
      self.m_domain.hi = hi + vec::Constant(pad);
    }
    check_precision(self);
  }

  // Positions are resolved no better than epsilon x |x|: far from the origin the contact
  // overlaps (1e-3 to 1e-2 of a radius) drown in round-off and the forces become noise without
  // any other symptom (float at 1 km with millimetre discs: overlaps wrong by 100 %, particles
  // at "rest" jittering at cm/s). Checked at every rebuild, off the force loop.
  static void check_precision(const Scene& self) {
    const std::size_t n = self.m_particles.size();
    if (n == 0 || !(self.m_precision_limit < std::numeric_limits<scalar>::infinity())) return;
    const auto& x = self.m_particles.positions();
    scalar far = 0;
    std::size_t worst = 0;
    for (std::size_t s = 0; s < n; ++s) {
      const scalar a = x[s].cwiseAbs().maxCoeff();
      if (a > far) {
        far = a;
        worst = s;
      }
    }
    const scalar r_min = self.m_particles.min_radius();
    const double resolution =
        static_cast<double>(std::numeric_limits<scalar>::epsilon()) * static_cast<double>(far);
    if (!(resolution > static_cast<double>(self.m_precision_limit) * static_cast<double>(r_min)))
      return;
    std::ostringstream os;
    os.precision(4);
    os << "lithodem: particle " << self.m_particles.ids()[worst] << " at (";
    for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[worst][d]);
    os << ") is too far from the origin for "
       << (std::is_same_v<scalar, float> ? "float" : "double")
       << " positions: they are resolved to " << resolution << " m there, "
       << resolution / static_cast<double>(r_min) << " x the smallest radius (precision limit "
       << static_cast<double>(self.m_precision_limit)
       << "), so a contact overlap of 1 % of a radius "
       << "carries a round-off of " << 100.0 * resolution / (0.01 * static_cast<double>(r_min))
       << " %. Move the scene towards the origin, use a double space (dim2, dim3), or relax the "
          "limit with set_precision_limit()";
    throw domain_error(os.str());
  }

  static void rebuild(Scene& self) {
    prepare_domain(self);
    const auto& ids = self.m_particles.ids();
    self.m_pairs.clear();
    self.m_detector.find_pairs(self.m_particles, self.m_domain, self.m_skin, self.m_pairs);
    self.m_candidates.resize(self.m_pairs.size());
    for (std::size_t k = 0; k < self.m_pairs.size(); ++k)
      self.m_candidates[k] = self.candidate_of(self.m_pairs[k].a, self.m_pairs[k].b, ids);
    self.m_sort(self.m_candidates);
    self.m_contacts.merge(self.m_candidates);
    if constexpr (has_walls) {
      self.m_candidates.clear();
      const auto& x = self.m_particles.positions();
      const auto& r = self.m_particles.radii();
      for (std::size_t wk = 0; wk < self.m_walls.size(); ++wk) {
        const auto& wl = self.m_walls[wk];
        // Slots are in id order (ids grow with slots; removal keeps order).
        for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
          if (wl.distance(x[s]) < r[s] + self.m_skin) {
            self.m_candidates.push_back({pair_key{static_cast<particle_id>(wk), ids[s]},
                                         static_cast<slot_index>(s), static_cast<slot_index>(s)});
          }
        }
      }
      self.m_wall_contacts.merge(self.m_candidates);
    }
    if constexpr (has_bonds) {
      self.m_bonds.refresh_slots([&](particle_id id) { return self.m_particles.slot_of(id); });
      relink_bonds(self);
    }
    self.m_r_min = self.m_particles.min_radius();
    self.m_disp_accum = 0;
    self.m_wall_disp_accum = 0;
    self.m_needs_rebuild = false;
    ++self.m_rebuilds;
    ++self.m_topology;
  }

  static void relink_bonds(Scene& self) {
    ++self.m_topology;
    if constexpr (has_bonds) {
      self.m_bond_contact.assign(self.m_bonds.size(), npos32);
      self.m_contact_bond.assign(self.m_contacts.size(), npos32);
      const auto& bk = self.m_bonds.keys();
      const auto& ck = self.m_contacts.keys();
      std::size_t c = 0;
      for (std::size_t b = 0; b < bk.size(); ++b) {
        while (c < ck.size() && ck[c] < bk[b]) ++c;
        if (c < ck.size() && ck[c] == bk[b]) {
          self.m_bond_contact[b] = static_cast<std::uint32_t>(c);
          self.m_contact_bond[c] = static_cast<std::uint32_t>(b);
        }
      }
    }
  }

  // The critical-step estimate over the current pairs, bonds and wall contacts
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/detection_refresh.hpp

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lithodem {

/// A bond that broke in a force pass, kept until the pass commits.
template <class Space>
struct pending_break {
  std::uint32_t bond;            ///< index in the bond store
  contact::failure_mode mode;    ///< how it broke
  double energy;                 ///< elastic energy released (J)
  typename Space::vec position;  ///< the contact point (m)
};

/// One thread's sums over its share of a force pass.
template <class Space>
struct force_acc {
  double friction = 0, dashpot = 0, breakage = 0;  ///< work of the pass (J)
  std::size_t touching = 0;                        ///< touching pairs and intact bonds
  /// The deepest overlap: a contact index, or a bond's | 0x80000000, or a wall contact's
  /// | 0x40000000 (npos32: none above the guard), and its overlap over the smaller radius.
  std::uint32_t bad_overlap = npos32;
  typename Space::scalar bad_ratio = 0;
  std::vector<pending_break<Space>> breaks;  ///< in bond order
  void reset() {
    friction = dashpot = breakage = 0;
    touching = 0;
    bad_overlap = npos32;
    bad_ratio = 0;
    breaks.clear();
  }
};

/// The commit of Scene's force pass (Scene: a lithodem::simulation, whose friend this is).
template <class Scene>
struct commit_pass {
  using Space = typename Scene::space_type;
  using pass_acc = force_acc<Space>;
  static constexpr int dim = Scene::dim;
  static constexpr bool has_bonds = Scene::has_bonds;

  // The threads' accumulators 1 .. nt-1 added to thread 0's, in thread order (each thread's
  // pairs and bonds follow those of the thread before it: the breaks stay in bond order).
  static pass_acc& merge_threads(Scene& self, int nt) {
    pass_acc& acc = self.m_acc_t[0];
    for (int t = 1; t < nt; ++t) {
      acc.friction += self.m_acc_t[t].friction;
      acc.dashpot += self.m_acc_t[t].dashpot;
      acc.breakage += self.m_acc_t[t].breakage;
      acc.touching += self.m_acc_t[t].touching;
      if (self.m_acc_t[t].bad_ratio > acc.bad_ratio) {
        acc.bad_ratio = self.m_acc_t[t].bad_ratio;
        acc.bad_overlap = self.m_acc_t[t].bad_overlap;
      }
      acc.breaks.insert(acc.breaks.end(), self.m_acc_t[t].breaks.begin(),
                        self.m_acc_t[t].breaks.end());
    }
    return acc;
  }

  // A committing pass over dt (s): the touching count, the ledger's terms (damping and wall
  // powers in W, booked over dt), the breakage events.
  static void commit(Scene& self, const pass_acc& acc, typename Scene::scalar dt,
                     typename Scene::scalar damping_power, double wall_power) {
    self.m_touching = acc.touching;
    if (self.m_track) {
      self.m_acc.friction_dissipation += acc.friction;
      self.m_acc.dashpot_dissipation += acc.dashpot;
      self.m_acc.breakage_release += acc.breakage;
      self.m_acc.damping_dissipation -= static_cast<double>(damping_power * dt);
      self.m_acc.wall_work += wall_power * static_cast<double>(dt);
      self.m_acc.fixity_work += fixity_power(self) * static_cast<double>(dt);
    }
    if (!acc.breaks.empty()) apply_breaks(self, acc.breaks);
  }

  // Power of the prescribed-velocity constraints: they cancel the applied force on fixed
  // degrees of freedom.
  static double fixity_power(const Scene& self) {
    double p = 0;
    const auto& fx = self.m_particles.fixities();
    const auto& f = self.m_particles.forces();
    const auto& t = self.m_particles.torques();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      if (fx[s] == fix_none) continue;
      for (int d = 0; d < dim; ++d)
        if (fx[s] & (1u << d)) p -= static_cast<double>(f[s][d] * v[s][d]);
      if (fx[s] & fix_rotation) {
        if constexpr (dim == 2) {
          p -= static_cast<double>(t[s] * w[s]);
        } else {
          p -= static_cast<double>(t[s].dot(w[s]));
        }
      }
    }
    return p;
  }

  static void apply_breaks(Scene& self, const std::vector<pending_break<Space>>& breaks) {
    if constexpr (has_bonds) {
      std::vector<char> flag(self.m_bonds.size(), 0);
      for (const auto& b : breaks) {
        flag[b.bond] = 1;
        break_event<Space> e;
        e.step = self.m_step + 1;
        e.time = self.m_time + static_cast<double>(self.m_dt);
        e.id_i = self.m_bonds.keys()[b.bond].lo;
        e.id_j = self.m_bonds.keys()[b.bond].hi;
        e.position = b.position;
        e.mode = b.mode;
        e.released_energy = b.energy;
        self.m_events.push(e);
      }
      self.m_bonds.erase_flagged(flag);
      detection_refresh<Scene>::relink_bonds(self);
    } else {
      (void)breaks;
    }
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/commit.hpp
// ---- begin include/lithodem/scene/composition.hpp
/// \file composition.hpp
/// \brief How lithodem::simulation binds its policy arguments to types: the law, detector and
/// integrator bound to the space, the bond state of a bonded law, the wall switch, and the
/// empty slots of the stores a scene does not have. A policy the scene diagnosed as incomplete
/// (contact/concepts.hpp, detect/concepts.hpp, integrate/concepts.hpp) binds to a stand-in,
/// so that the diagnostic stays the first error.
#ifndef LITHODEM_SCENE_COMPOSITION_HPP
#define LITHODEM_SCENE_COMPOSITION_HPP


#include <type_traits>

namespace lithodem {

namespace detail {

struct empty_slot {};

// Stands in for a law the scene diagnosed as incomplete, so that the diagnostic stays the
// first error: a contact law that exerts nothing.
template <class Space>
struct placeholder_law {
  using space_type = Space;
  using scalar = typename Space::scalar;
  struct params_type {};
  struct contact_state {};
  explicit placeholder_law(const params_type& = {}) {}
  const params_type& params() const noexcept { return m_params; }
  contact::contact_result<Space, contact_state> contact(const contact::pair_geometry<Space>&,
                                                        const contact::pair_kinematics<Space>&,
                                                        scalar, const contact_state&) const {
    return {};
  }
  contact::pair_stiffness<scalar> stiffness(const contact::pair_geometry<Space>&) const {
    return {};
  }
  scalar elastic_energy(const contact::pair_geometry<Space>&, const contact_state&) const {
    return 0;
  }
  params_type m_params;
};

template <class P, class Space, bool Ok>
struct select_law {
  using type = placeholder_law<Space>;  // after a diagnosed error
};
template <class P, class Space>
struct select_law<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class P, class Space, bool Ok>
struct select_detector {
  using type = detect::brute_force_detector<Space>;
};
template <class P, class Space>
struct select_detector<P, Space, true> {
  using type = typename P::template bind<Space>;
};

template <class I, class Space, bool Ok>
struct select_integrator {
  using type = integrate::velocity_verlet;
};
template <class I, class Space>
struct select_integrator<I, Space, true> {
  using type = integrate::bound_integrator_t<I, Space>;
};

template <class L, bool Bonded>
struct bond_state_of {
  using type = empty_slot;
};
template <class L>
struct bond_state_of<L, true> {
  using type = typename L::bond_state;
};

template <class T, bool Enabled>
using maybe = std::conditional_t<Enabled, T, empty_slot>;

template <class W, bool Ok>
struct walls_enabled : std::false_type {};  // placeholder after a diagnosed error
template <class W>
struct walls_enabled<W, true> : std::bool_constant<static_cast<bool>(W::enabled)> {};

}  // namespace detail

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/composition.hpp
// ---- begin include/lithodem/scene/critical_step.hpp
/// \file critical_step.hpp
/// \brief The critical time-step estimate of a scene: a Gershgorin bound on the largest
/// eigenvalue of the mass-normalised stiffness matrix of its pairs, walls and bonds
/// (docs/conventions.md, "The critical time step"). Used by lithodem::simulation.
///
/// Each pair adds the rank-one contributions of its normal, tangential and rolling springs to
/// the rows of its two particles (translation and rotation rows apart), in mass-normalised
/// coordinates; a particle without any pair is estimated against an identical partner, since
/// it may get one. The largest row sum bounds omega_max^2, and dt_crit = 2 / omega_max
/// (sqrt(1 + zeta^2) - zeta) with zeta the largest damping ratio of the springs.
#ifndef LITHODEM_SCENE_CRITICAL_STEP_HPP
#define LITHODEM_SCENE_CRITICAL_STEP_HPP


#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace lithodem {

/// Accumulates the Gershgorin rows of one estimate (see the file comment).
template <class Space>
class critical_step_estimate {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  static constexpr int dim = Space::dim;

  /// The estimate: dt_crit (s; infinite when nothing is stiff) and the slot of the particle
  /// whose row gave it.
  struct result {
    scalar dt;
    slot_index slot;
  };

  explicit critical_step_estimate(const particle_store<Space>& p)
      : m_p(p), m_row_t(p.size(), 0.0), m_row_r(p.size(), 0.0), m_touched(p.size(), 0) {}

  /// Adds the springs st of a pair (i, j) with geometry g; a wall contact (wall = true)
  /// has particle i only.
  void add(slot_index i, slot_index j, bool wall, const contact::pair_geometry<Space>& g,
           const contact::pair_stiffness<scalar>& st) {
    // Rank-one Gershgorin contributions in mass-normalised coordinates: for a mode with
    // kinematic vector g over the blocks (translation i, translation j, rotation i, rotation j)
    // the stiffness k adds k |g_p| sum_q |g_q| to row p.
    const double ti = gt(i), tj = wall ? 0.0 : gt(j);
    const double hi = static_cast<double>(g.lever_i) * gr(i);
    const double hj = wall ? 0.0 : static_cast<double>(g.lever_j) * gr(j);
    const double ri = gr(i), rj = wall ? 0.0 : gr(j);
    const double kn = st.normal, ks = st.tangential, kr = st.rolling;
    const double kt = std::max(kn, ks);  // n n^T kn + t t^T ks has norm max(kn, ks)
    m_row_t[i] += kt * ti * (ti + tj) + ks * ti * (hi + hj);
    m_row_r[i] += ks * hi * (ti + tj + hi + hj) + kr * ri * (ri + rj);
    if (!wall) {
      m_row_t[j] += kt * tj * (ti + tj) + ks * tj * (hi + hj);
      m_row_r[j] += ks * hj * (ti + tj + hi + hj) + kr * rj * (ri + rj);
      m_touched[j] = 1;
    }
    m_touched[i] = 1;
    m_zeta = std::max(m_zeta, static_cast<double>(st.damping_ratio));
  }

  /// Adds, for every particle without a pair, the springs stiffness_of(g) of a contact with
  /// an identical partner at touching.
  template <class StiffnessOf>
  void add_untouched(StiffnessOf&& stiffness_of) {
    const auto& r = m_p.radii();
    const auto& im = m_p.inverse_inertial_masses();
    for (std::size_t s = 0; s < m_p.size(); ++s) {
      if (m_touched[s]) continue;
      contact::pair_geometry<Space> g;
      g.normal = vec::UnitX();
      g.distance = 2 * r[s];
      g.overlap = 0;
      g.radius_i = g.radius_j = r[s];
      g.radius_common = r[s];
      g.radius_min = r[s];
      g.lever_i = g.lever_j = r[s];
      g.mass_eff = scalar(0.5) / im[s];
      const auto st = stiffness_of(g);
      const slot_index k = static_cast<slot_index>(s);
      const double t = gt(k), h = static_cast<double>(r[s]) * gr(k), q = gr(k);
      const double kt = std::max<double>(st.normal, st.tangential);
      m_row_t[s] += kt * t * (2 * t) + st.tangential * t * (2 * h);
      m_row_r[s] += st.tangential * h * (2 * t + 2 * h) + st.rolling * q * (2 * q);
      m_zeta = std::max(m_zeta, static_cast<double>(st.damping_ratio));
    }
  }

  /// True when some row is stiff (the estimate is finite).
  bool finite() const noexcept { return worst().second > 0; }
  /// The estimate from the rows so far.
  result finish() const {
    const auto [slot, w2] = worst();
    if (!(w2 > 0)) return {std::numeric_limits<scalar>::infinity(), 0};
    const double dt = 2.0 / std::sqrt(w2) * (std::sqrt(1.0 + m_zeta * m_zeta) - m_zeta);
    return {static_cast<scalar>(dt), slot};
  }

 private:
  // A particle is translationally fixed when all of its dimension's translation bits are set.
  static constexpr std::uint8_t all_translation = dim == 2 ? (fix_x | fix_y) : fix_translation;
  double gt(slot_index s) const {
    const auto& fx = m_p.fixities();
    return (fx[s] & all_translation) == all_translation
               ? 0.0
               : std::sqrt(static_cast<double>(m_p.inverse_inertial_masses()[s]));
  }
  double gr(slot_index s) const {
    return (m_p.fixities()[s] & fix_rotation)
               ? 0.0
               : std::sqrt(static_cast<double>(m_p.inverse_inertial_inertias()[s]));
  }
  std::pair<slot_index, double> worst() const {
    double w2 = 0;
    slot_index worst = 0;
    for (std::size_t s = 0; s < m_row_t.size(); ++s) {
      const double rs = std::max(m_row_t[s], m_row_r[s]);
      if (rs > w2) {
        w2 = rs;
        worst = static_cast<slot_index>(s);
      }
    }
    return {worst, w2};
  }

  const particle_store<Space>& m_p;
  std::vector<double> m_row_t, m_row_r;
  std::vector<char> m_touched;
  double m_zeta = 0;
};

/// The estimate over the current pairs, bonds and wall contacts of Scene (a
/// lithodem::simulation, whose friend this is); an estimate with a finite step is kept as the
/// scene's last sane one (for the instability guard's suggestions).
template <class Scene>
struct critical_step_of {
  using Space = typename Scene::space_type;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  static typename critical_step_estimate<Space>::result estimate(Scene& self) {
    if (self.m_particles.size() == 0)
      return {std::numeric_limits<typename Scene::scalar>::infinity(), 0};
    critical_step_estimate<Space> est(self.m_particles);
    for (std::size_t c = 0; c < self.m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = self.m_contacts.slots_i()[c], j = self.m_contacts.slots_j()[c];
      const auto g = self.geometry(i, j);
      if (g.overlap > 0) est.add(i, j, false, g, self.m_law.stiffness(g));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const slot_index i = self.m_bonds.slots_i()[b], j = self.m_bonds.slots_j()[b];
        const auto g = self.geometry(i, j);
        est.add(i, j, false, g, self.m_law.bond_stiffness(g, self.m_bonds.states()[b]));
        // The contact part too, touching or not: a bonded pair sits at (or near) touching,
        // and its contact spring engages at the first compression. Counting it only while
        // overlap > 0 left a pair installed exactly touching with the bond alone, and a
        // contact much stiffer than the bond (3D parallel bond: k_n = 1e8 N/m against
        // k_n_bar A = 1.6e5 N/m) then ran 25 x above its critical step.
        est.add(i, j, false, g, self.m_law.stiffness(g));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < self.m_wall_contacts.size(); ++c) {
        const slot_index i = self.m_wall_contacts.slots_i()[c];
        const auto g = self.wall_geometry(self.m_walls[self.m_wall_contacts.keys()[c].lo], i, 0);
        if (g.overlap > 0) est.add(i, i, true, g, self.m_law.stiffness(g));
      }
    }
    // A particle without contacts may get one: estimate it with an identical partner.
    est.add_untouched(
        [&self](const contact::pair_geometry<Space>& g) { return self.m_law.stiffness(g); });
    const auto r = est.finish();
    if (!est.finite()) return {r.dt, 0};
    self.m_last_critical = r.dt;
    return {r.dt, r.slot};
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/critical_step.hpp
// ---- begin include/lithodem/scene/force_pass.hpp
/// \file force_pass.hpp
/// \brief lithodem::force_pass: one evaluation of the scene's forces. Gravity and the external
/// loads, the contact loop over the contact store, the bond loop over the bond store, the wall
/// loop, damping; on one thread straight into the force and torque accumulators, in a thread
/// team by the plan of scene/thread_team.hpp. The loops hand a batch to the law's pair or bond
/// kernel where it has one (contact/kernel.hpp: the engine asks the concept, never the law)
/// and evaluate the law's contact() and bonded() on the scalar path otherwise. What the pass
/// leaves behind is committed by scene/commit.hpp.
#ifndef LITHODEM_SCENE_FORCE_PASS_HPP
#define LITHODEM_SCENE_FORCE_PASS_HPP

// ---- begin include/lithodem/scene/instability_guard.hpp
/// \file instability_guard.hpp
/// \brief lithodem::instability_guard: the scene's instability guard. A particle moving too
/// far in one step, a non-finite state or a pair overlapping too deeply stops the run with an
/// instability_error that names the particle or pair and suggests a time step
/// (docs/stability.md).
#ifndef LITHODEM_SCENE_INSTABILITY_GUARD_HPP
#define LITHODEM_SCENE_INSTABILITY_GUARD_HPP


#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

namespace lithodem {

/// The instability guard of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct instability_guard {
  using scalar = typename Scene::scalar;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  // The deepest overlap of a force pass stops the run: idx is the contact index, or a bond's
  // | 0x80000000, or a wall contact's | 0x40000000; ratio the overlap over the smaller radius.
  [[noreturn]] static void report_overlap(Scene& self, std::uint32_t idx, scalar ratio,
                                          bool during_run) {
    particle_id a = 0, b = 0;
    std::string what;
    bool wall = false;
    if (idx & 0x80000000u) {
      if constexpr (has_bonds) {
        const auto& key = self.m_bonds.keys()[idx & 0x7fffffffu];
        a = key.lo;
        b = key.hi;
      }
      what = "bonded pair";
    } else if (idx & 0x40000000u) {
      if constexpr (has_walls) {
        const auto& key = self.m_wall_contacts.keys()[idx & 0x3fffffffu];
        a = key.hi;
        b = key.lo;
      }
      what = "particle and wall";
      wall = true;
    } else {
      a = self.m_contacts.keys()[idx].lo;
      b = self.m_contacts.keys()[idx].hi;
      what = "particles";
    }
    std::ostringstream os;
    os.precision(4);
    os << "overlap of " << static_cast<double>(ratio) << " x the smaller radius between " << what;
    // A wall contact names both roles: "particle and wall 3 and 0" read as two particles.
    if (wall) {
      os << ": particle " << a << ", wall " << b;
    } else {
      os << " " << a << " and " << b;
    }
    os << " (guard limit " << static_cast<double>(self.m_guard_overlap)
       << "): the configuration overlaps far beyond normal, or the time step or loading rate "
          "is too large";
    // The initial configuration (no step taken yet) is as given and its estimate applies; an
    // overlap reached by stepping is a blow-up, whose configuration (contacts opened, levers
    // crushed) says little about a safe step.
    const scalar sug =
        during_run ? after_blow_up(self, suggested_time_step(self)) : suggested_time_step(self);
    throw instability_error(os.str(), self.m_step, a, static_cast<double>(sug));
  }

  // safety x the estimate of the configuration now; the estimate kept for later suggestions
  // (m_last_critical) stays the one of the last sane configuration.
  static scalar suggested_time_step(Scene& self) {
    const scalar kept = self.m_last_critical;
    scalar s = 0;
    try {
      s = self.m_safety * self.estimate_critical_step().dt;
    } catch (...) {
      s = 0;
    }
    if (kept > 0) self.m_last_critical = kept;
    return s;
  }

  // A suggestion after the run blew up: never more than safety x the last estimate of a sane
  // configuration, nor more than half the step that just failed (when the run blew up at or
  // below the suggestion, the estimate did not hold for this configuration, and repeating it
  // would be no advice at all).
  static scalar after_blow_up(const Scene& self, scalar s) {
    if (self.m_last_critical > 0) s = std::min(s, self.m_safety * self.m_last_critical);
    if (self.m_dt > 0) s = std::min(s, scalar(0.5) * self.m_dt);
    return s;
  }

  // A particle whose centre or surface (rotation) moves more than guard_disp x the smallest
  // radius in one step, or a non-finite velocity anywhere, stops the run.
  static void guard_motion(const Scene& self, scalar vmax2, scalar spin2, scalar finite_sum,
                           scalar h) {
    const scalar lim = self.m_guard_disp * self.m_r_min;
    const bool ok =
        vmax2 * h * h <= lim * lim && spin2 * h * h <= lim * lim && std::isfinite(finite_sum);
    if (LITHODEM_UNLIKELY(!ok)) report_motion(self, h);
  }

  [[noreturn]] static void report_motion(const Scene& self, scalar h) {
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& x = self.m_particles.positions();
    std::size_t worst = 0;
    scalar worst_v = -1;
    bool nonfinite = false;
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      if (!geom::all_finite(v[s]) || !geom::all_finite(w[s]) || !geom::all_finite(x[s])) {
        worst = s;
        nonfinite = true;
        break;
      }
      const scalar r = self.m_particles.radii()[s];
      const scalar speed2 = std::max(v[s].squaredNorm(), geom::angvel_norm2(w[s]) * r * r);
      if (speed2 > worst_v) {
        worst_v = speed2;
        worst = s;
      }
    }
    std::ostringstream os;
    os.precision(4);
    if (nonfinite) {
      os << "non-finite position, velocity or angular velocity";
    } else {
      os << "particle centre or surface moved "
         << static_cast<double>(std::sqrt(worst_v) * h / self.m_r_min)
         << " x the smallest radius in one step (guard limit "
         << static_cast<double>(self.m_guard_disp) << ")";
    }
    const particle_id id = self.m_particles.ids()[worst];
    // Estimate on a sane state is impossible after a blow-up: report the last good estimate
    // (capped, see after_blow_up()).
    const scalar sug =
        after_blow_up(self, self.m_safety *
                                (self.m_last_critical > 0 ? self.m_last_critical : self.m_dt));
    throw instability_error(os.str(), self.m_step, id, static_cast<double>(sug));
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/instability_guard.hpp
// ---- begin include/lithodem/scene/pair_action.hpp
/// \file pair_action.hpp
/// \brief lithodem::pair_action: how the scene's pair loops turn two particles into a pair's
/// geometry and kinematics, and where a pair's force and moment go (straight into the force
/// and torque accumulators, or into a thread team's pair records). Static and always inlined:
/// the loops of scene/force_pass.hpp call these with values they hold in registers.
#ifndef LITHODEM_SCENE_PAIR_ACTION_HPP
#define LITHODEM_SCENE_PAIR_ACTION_HPP


#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace lithodem {

/// The pair arithmetic of a scene of space Space whose contact law is Law (Law decides only
/// whether the law ever applies a pure moment, contact::moment_free).
template <class Space, class Law>
struct pair_action {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using law_type = Law;
  static constexpr int dim = Space::dim;

  LITHODEM_ALWAYS_INLINE static contact::pair_geometry<Space> pair_geometry_of(
      scalar ri, scalar rj, scalar im_i, scalar im_j, const vec& dx, scalar d) {
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = d > 0 ? vec(dx / d) : vec(vec::UnitX());
    g.overlap = ri + rj - d;
    g.radius_i = ri;
    g.radius_j = rj;
    g.radius_common = scalar(2) * ri * rj / (ri + rj);
    g.radius_min = std::min(ri, rj);
    g.lever_i = ri - scalar(0.5) * g.overlap;
    g.lever_j = rj - scalar(0.5) * g.overlap;
    g.mass_eff = scalar(1) / (im_i + im_j);
    g.wall = false;
    return g;
  }

  LITHODEM_ALWAYS_INLINE static contact::pair_kinematics<Space> pair_kinematics_of(
      const vec& vi, const vec& vj, const angvel& wi, const angvel& wj,
      const contact::pair_geometry<Space>& g) {
    contact::pair_kinematics<Space> k;
    // Contact point of i at +lever_i n, of j at -lever_j n.
    if constexpr (dim == 2) {
      // w x (l n) = w l t with t = z x n = (-n_y, n_x): both rotations move the contact
      // points along t only, so v_rel = (v_j - v_i) - (w_i l_i + w_j l_j) t (the same sum,
      // in fewer operations).
      const scalar spin = wi * g.lever_i + wj * g.lever_j;
      k.v_rel = vec(vj[0] - vi[0] + spin * g.normal[1], vj[1] - vi[1] - spin * g.normal[0]);
    } else {
      k.v_rel = (vj + geom::rotational_velocity<Space>(wj, vec(-g.lever_j * g.normal))) -
                (vi + geom::rotational_velocity<Space>(wi, vec(g.lever_i * g.normal)));
    }
    k.omega_rel = wj - wi;
    return k;
  }

  // The geometry of particle i against wall wl displaced by offset x its velocity (the
  // wall takes the role of j: infinite radius, no lever).
  static contact::pair_geometry<Space> wall_geometry(const particle_store<Space>& particles,
                                                     const boundary::wall<Space>& wl, slot_index i,
                                                     scalar offset) {
    const auto& x = particles.positions();
    const auto& r = particles.radii();
    const auto& im = particles.inverse_inertial_masses();
    const vec p = wl.point + offset * wl.velocity;
    const scalar d = (x[i] - p).dot(wl.normal);
    contact::pair_geometry<Space> g;
    g.distance = d;
    g.normal = -wl.normal;
    g.overlap = r[i] - d;
    g.radius_i = r[i];
    g.radius_j = std::numeric_limits<scalar>::infinity();
    g.radius_common = scalar(2) * r[i];
    g.radius_min = r[i];
    g.lever_i = std::max(d, scalar(0));
    g.lever_j = 0;
    g.mass_eff = scalar(1) / im[i];
    g.wall = true;
    return g;
  }

  // Adds the pair force and moment to the accumulators of i and j.
  LITHODEM_ALWAYS_INLINE static void apply_pair(vec* F, angvel* T, slot_index i, slot_index j,
                                                const contact::pair_geometry<Space>& g,
                                                const contact::pair_force<Space>& f) {
    F[j] += f.force;
    F[i] -= f.force;
    const angvel c = geom::cross<Space>(g.normal, f.force);
    apply_torque_i(T, i, g, f, c);
    apply_torque_j(T, j, g, f, c);
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_i(angvel* T, slot_index i,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      // The law never applies a pure moment: skip the additions of zero (which IEEE
      // arithmetic does not let the compiler drop).
      T[i] -= g.lever_i * c;
    } else {
      T[i] -= g.lever_i * c + f.moment;
    }
  }
  LITHODEM_ALWAYS_INLINE static void apply_torque_j(angvel* T, slot_index j,
                                                    const contact::pair_geometry<Space>& g,
                                                    const contact::pair_force<Space>& f,
                                                    const angvel& c) {
    if constexpr (contact::moment_free<law_type>) {
      T[j] -= g.lever_j * c;
    } else {
      T[j] += f.moment - g.lever_j * c;
    }
  }

  // A team's pair records: per pair the force on j, then the torque terms that apply_pair
  // adds to i and to j, written by whichever thread evaluates the pair and gathered per
  // particle afterwards (thread_team::gather). T_i -= a is recorded as +(-a): IEEE gives
  // x - a and x + (-a) the same bits, so the gather only adds.
  static constexpr std::size_t ang_dim = contact::kernel::pair_record<Space>::ang_dim;
  static constexpr std::size_t record_stride = contact::kernel::pair_record<Space>::stride;
  static_assert(contact::kernel::pair_record<Space>::torque_i == dim &&
                    contact::kernel::pair_record<Space>::torque_j == dim + ang_dim,
                "record_pair writes force, torque_i, torque_j in that order");
  LITHODEM_ALWAYS_INLINE static void put_angvel(scalar* q, const angvel& a) {
    if constexpr (dim == 2) {
      *q = a;
    } else {
      q[0] = a[0], q[1] = a[1], q[2] = a[2];
    }
  }
  LITHODEM_ALWAYS_INLINE static void record_pair(scalar* q, const contact::pair_geometry<Space>& g,
                                                 const contact::pair_force<Space>& f) {
    for (int d = 0; d < dim; ++d) q[d] = f.force[d];
    const angvel c = geom::cross<Space>(g.normal, f.force);
    if constexpr (contact::moment_free<law_type>) {
      put_angvel(q + dim, angvel(-(g.lever_i * c)));
      put_angvel(q + dim + ang_dim, angvel(-(g.lever_j * c)));
    } else {
      put_angvel(q + dim, angvel(-(g.lever_i * c + f.moment)));
      put_angvel(q + dim + ang_dim, angvel(f.moment - g.lever_j * c));
    }
  }
  // Where the pair loops put a pair's action: straight into the accumulators (one thread), or,
  // in a team, straight for the particles whose every pair this thread evaluates and into the
  // pair's record for the shared ones (gathered after the pass). none(k, i, j): pair k acts
  // on nothing this time.
  struct scatter_sink {
    vec* F;
    angvel* T;
    LITHODEM_ALWAYS_INLINE void pair(std::size_t, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      apply_pair(F, T, i, j, g, f);
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t, slot_index, slot_index) const {}
  };
  struct team_sink {
    vec* F;
    angvel* T;
    scalar* rec;                 // record_stride scalars per pair, indexed by the loop's pair index
    const std::uint8_t* shared;  // per slot: 1 where the forces are gathered from the records
    LITHODEM_ALWAYS_INLINE void pair(std::size_t k, slot_index i, slot_index j,
                                     const contact::pair_geometry<Space>& g,
                                     const contact::pair_force<Space>& f) const {
      if (!LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        apply_pair(F, T, i, j, g, f);
        return;
      }
      record_pair(rec + record_stride * k, g, f);
      const angvel c = geom::cross<Space>(g.normal, f.force);
      if (!shared[j]) {
        F[j] += f.force;
        apply_torque_j(T, j, g, f, c);
      }
      if (!shared[i]) {
        F[i] -= f.force;
        apply_torque_i(T, i, g, f, c);
      }
    }
    LITHODEM_ALWAYS_INLINE void none(std::size_t k, slot_index i, slot_index j) const {
      if (LITHODEM_UNLIKELY(shared[i] | shared[j])) {
        for (std::size_t d = 0; d < record_stride; ++d) rec[record_stride * k + d] = scalar(0);
      }
    }
  };
  template <class Sink>
  static constexpr bool mixed = std::is_same_v<Sink, team_sink>;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/pair_action.hpp
// ---- begin include/lithodem/scene/particle_pass.hpp
/// \file particle_pass.hpp
/// \brief lithodem::particle_pass: the scene's per-particle passes (kick, drift, kick-drift,
/// damping, the force initialisation) and how they split over the threads. The integrator
/// protocol's kick and drift (scene/step_view.hpp) run here; the force pass
/// (scene/force_pass.hpp) reuses the blocks for a team's fused kick.
#ifndef LITHODEM_SCENE_PARTICLE_PASS_HPP
#define LITHODEM_SCENE_PARTICLE_PASS_HPP

// ---- begin include/lithodem/scene/wall_motion.hpp
/// \file wall_motion.hpp
/// \brief lithodem::wall_motion: how the scene's walls move. Every wall moves with the drift
/// by h x its velocity (its largest displacement counts towards the rebuild schedule); at the
/// end of a step a servo wall sets its normal speed from the stress error, err = target -
/// stress (> 0: push harder), as v_n = relaxation x area x err / (stiffness x dt), within
/// +-max_speed (full speed towards the target while it touches nothing). boundary/wall.hpp
/// holds the wall itself and its parameters.
#ifndef LITHODEM_SCENE_WALL_MOTION_HPP
#define LITHODEM_SCENE_WALL_MOTION_HPP


#include <algorithm>
#include <cmath>

namespace lithodem {

/// The walls' motion of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct wall_motion {
  using scalar = typename Scene::scalar;
  static constexpr bool has_walls = Scene::has_walls;

  /// Every wall moves by h (s) x its velocity.
  static void move_walls(Scene& self, scalar h) {
    if constexpr (has_walls) {
      scalar wmax = 0;
      for (auto& wl : self.m_walls) {
        wl.point += h * wl.velocity;
        wl.displacement += h * wl.velocity;
        wmax = std::max(wmax, wl.velocity.norm());
      }
      self.m_wall_disp_accum += wmax * h;
    } else {
      (void)h;
    }
  }

  /// Servo walls set their normal velocity from the stress error (see the file comment).
  static void update_servos(Scene& self) {
    if constexpr (has_walls) {
      for (auto& wl : self.m_walls) {
        if (wl.control != boundary::wall_control::servo) continue;
        const scalar err = wl.target_stress - wl.stress();  // > 0: push harder
        scalar vn;
        if (wl.stiffness > 0) {
          vn = wl.relaxation * wl.area * err / (wl.stiffness * self.m_dt);
        } else {
          vn = err > 0 ? wl.max_speed : (err < 0 ? -wl.max_speed : scalar(0));
        }
        if (!std::isfinite(vn)) vn = err > 0 ? wl.max_speed : -wl.max_speed;
        vn = std::clamp(vn, -wl.max_speed, wl.max_speed);
        if (!std::isfinite(vn)) vn = 0;
        wl.velocity += (vn - wl.velocity.dot(wl.normal)) * wl.normal;
      }
    }
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/wall_motion.hpp

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>

namespace lithodem {

/// One thread's partial results of a drift: fastest translation squared, fastest surface
/// speed of a rotation squared, and a sum that a NaN or infinity anywhere poisons.
template <class Scalar>
struct motion_partial {
  Scalar vmax2 = 0, spin2 = 0, sum = 0;
};

// The bodies differ with OpenMP: the scene's inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// The per-particle passes of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct particle_pass {
  using Space = typename Scene::space_type;
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  using angvel = typename Scene::angvel;
  using orientation = typename Scene::orientation;
  using damping_type = typename Scene::damping_type;
  using motion_partial = lithodem::motion_partial<scalar>;
  static constexpr int dim = Scene::dim;
  /// True when the damping policy can damp a range of slots (apply(particles, begin, end)),
  /// so that the threads damp their own blocks.
  static constexpr bool ranged_damping = requires(damping_type & d, particle_store<Space>& p) {
    { d.apply(p, std::size_t(0), std::size_t(0)) } -> std::convertible_to<scalar>;
  };

  /// v += h F / m and omega += h T / I on the free degrees of freedom.
  static void kick(Scene& self, scalar h) {
    // Raw pointers: Eigen's vector stores may alias anything, so the std::vector data
    // pointers would otherwise be reloaded at every particle.
    vec* const v = self.m_particles.velocities().data();
    angvel* const w = self.m_particles.omegas().data();
    const vec* const f = self.m_particles.forces().data();
    const angvel* const t = self.m_particles.torques().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const scalar* const ii = self.m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = self.m_particles.fixities().data();
    for_particles(self, [=](int, std::size_t begin, std::size_t end) {
      kick_block(v, w, f, t, im, ii, fx, h, begin, end);
    });
  }
  /// x += h v, rotation += h omega, walls move; checks the state (instability guard) and
  /// schedules a detection rebuild when needed.
  static void drift(Scene& self, scalar h) {
    vec* const x = self.m_particles.positions().data();
    orientation* const q = self.m_particles.rotations().data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const scalar* const r = self.m_particles.radii().data();
    // vmax2: fastest translation; spin2: fastest surface speed of a rotation (omega r)^2;
    // sum: a NaN or infinity anywhere poisons it (std::max would silently drop a NaN).
    // One partial per thread, combined in thread order (max is exact; the sum only feeds
    // the finiteness test).
    motion_partial* const part = motion_partials(self);
    for_particles(self, [=](int k, std::size_t begin, std::size_t end) {
      part[k] = drift_block(x, q, v, w, r, h, begin, end);
    });
    finish_drift(self, h);
  }
  /// kick(hk) followed by drift(hd) in one pass over the particles (the same operations on
  /// each particle in the same order, so the same bits; velocity Verlet's first half-step).
  static void kick_drift(Scene& self, scalar hk, scalar hd) {
    vec* const x = self.m_particles.positions().data();
    orientation* const q = self.m_particles.rotations().data();
    vec* const v = self.m_particles.velocities().data();
    angvel* const w = self.m_particles.omegas().data();
    const vec* const f = self.m_particles.forces().data();
    const angvel* const t = self.m_particles.torques().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const scalar* const ii = self.m_particles.inverse_inertial_inertias().data();
    const std::uint8_t* const fx = self.m_particles.fixities().data();
    const scalar* const r = self.m_particles.radii().data();
    motion_partial* const part = motion_partials(self);
    for_particles(self, [=](int k, std::size_t begin, std::size_t end) {
      part[k] = kick_drift_block(x, q, v, w, f, t, im, ii, fx, r, hk, hd, begin, end);
    });
    finish_drift(self, hd);
  }

  // The bookkeeping of a drift over h after the particle pass: reduction of the thread
  // partials, body-force work, instability guard, walls, rebuild schedule.
  static void finish_drift(Scene& self, scalar h) {
    const motion_partial* const part = self.m_motion_part.data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const std::size_t n = self.m_particles.size();
    scalar vmax2 = 0, spin2 = 0, sum = 0;
    for (int t = 0; t < self.m_particle_team; ++t) {
      vmax2 = std::max(vmax2, part[t].vmax2);
      spin2 = std::max(spin2, part[t].spin2);
      sum += part[t].sum;
    }
    if (self.m_track) {
      const auto& m = self.m_particles.masses();
      double work = 0;
      for (std::size_t s = 0; s < n; ++s)
        work += static_cast<double>(m[s] * self.m_gravity.dot(v[s]));
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;
        work += static_cast<double>(l.force.dot(v[s]));
        if constexpr (dim == 2) {
          work += static_cast<double>(l.torque * w[s]);
        } else {
          work += static_cast<double>(l.torque.dot(w[s]));
        }
      }
      self.m_acc.body_force_work += work * static_cast<double>(h);
    }
    const scalar vmax = std::sqrt(vmax2);
    instability_guard<Scene>::guard_motion(self, vmax2, spin2, sum, h);
    wall_motion<Scene>::move_walls(self, h);
    self.m_last_vmax = vmax;
    detection_refresh<Scene>::note_displacement(self, vmax * h);
  }

  // The per-particle steps and the blocks that loop over them take every array as an
  // argument: locals, which Eigen's stores cannot alias (pointers captured by the lambdas of
  // for_particles would be reloaded after every store).
  LITHODEM_ALWAYS_INLINE static void kick_one(vec* v, angvel* w, const vec* f, const angvel* t,
                                              const scalar* im, const scalar* ii,
                                              const std::uint8_t* fx, scalar h, std::size_t s) {
    if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
      for (int d = 0; d < dim; ++d)
        if (!(fx[s] & (1u << d))) v[s][d] += h * im[s] * f[s][d];
      if (!(fx[s] & fix_rotation)) w[s] += (h * ii[s]) * t[s];
      return;
    }
    v[s] += (h * im[s]) * f[s];
    w[s] += (h * ii[s]) * t[s];
  }
  LITHODEM_ALWAYS_INLINE static void drift_one(vec* x, orientation* q, const vec* v,
                                               const angvel* w, const scalar* r, scalar h,
                                               std::size_t s, motion_partial& m) {
    x[s] += h * v[s];
    if constexpr (dim == 2) {
      q[s] += h * w[s];
    } else {
      const scalar a = w[s].norm() * h;
      if (a > 0)
        q[s] = (Eigen::Quaternion<scalar>(Eigen::AngleAxis<scalar>(a, w[s] / w[s].norm())) * q[s])
                   .normalized();
    }
    const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
    m.vmax2 = std::max(m.vmax2, v2);
    m.spin2 = std::max(m.spin2, w2 * r[s] * r[s]);
    m.sum += v2 + w2;
  }
  LITHODEM_ALWAYS_INLINE static void kick_block(vec* v, angvel* w, const vec* f, const angvel* t,
                                                const scalar* im, const scalar* ii,
                                                const std::uint8_t* fx, scalar h, std::size_t begin,
                                                std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) kick_one(v, w, f, t, im, ii, fx, h, s);
  }
  LITHODEM_ALWAYS_INLINE static motion_partial drift_block(vec* x, orientation* q, const vec* v,
                                                           const angvel* w, const scalar* r,
                                                           scalar h, std::size_t begin,
                                                           std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) drift_one(x, q, v, w, r, h, s, m);
    return m;
  }
  LITHODEM_ALWAYS_INLINE static motion_partial kick_drift_block(
      vec* x, orientation* q, vec* v, angvel* w, const vec* f, const angvel* t, const scalar* im,
      const scalar* ii, const std::uint8_t* fx, const scalar* r, scalar hk, scalar hd,
      std::size_t begin, std::size_t end) {
    motion_partial m;
    for (std::size_t s = begin; s < end; ++s) {
      kick_one(v, w, f, t, im, ii, fx, hk, s);
      drift_one(x, q, v, w, r, hd, s, m);
    }
    return m;
  }
  LITHODEM_ALWAYS_INLINE static void init_force_block(vec* f, angvel* t, const scalar* m, vec g,
                                                      std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s < end; ++s) {
      f[s] = m[s] * g;
      t[s] = geom::zero_angvel<Space>();
    }
  }
  static motion_partial* motion_partials(Scene& self) {
    const std::size_t nt = static_cast<std::size_t>(self.m_threads);
    if (self.m_motion_part.size() < nt) self.m_motion_part.resize(nt);
    return self.m_motion_part.data();
  }

  // Below this many particles a per-particle pass runs on one thread: the fork and join of
  // a parallel region (a few microseconds) would cost more than the split saves.
  static constexpr std::size_t parallel_pass_min = 4096;

  // Runs body(thread, begin, end) over the particle slots, split in contiguous blocks over
  // the threads in slot order (static: the same split for the same team, so results are
  // reproducible), or as one block on the calling thread. m_particle_team: the number of
  // blocks of the last pass.
  static bool parallel_pass(const Scene& self) noexcept {
    return LITHODEM_HAS_OPENMP && self.m_threads > 1 &&
           self.m_particles.size() >= parallel_pass_min;
  }
  template <class Body>
  static void for_particles(Scene& self, Body&& body) {
    const std::size_t n = self.m_particles.size();
    body(0, std::size_t(0), n);
    self.m_particle_team = 1;
  }

  // The damping policy on every particle: split over the threads when the policy can damp a
  // range of slots (apply(particles, begin, end)), per-thread powers summed in thread order.
  static scalar apply_damping(Scene& self) {
    // A policy may say it does nothing this time (local damping with alpha = 0).
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      if (!self.m_damping.active()) return scalar(0);
    }
    if constexpr (ranged_damping) {
      if (parallel_pass(self)) {
        motion_partial* const part = motion_partials(self);
        for_particles(self, [&](int t, std::size_t begin, std::size_t end) {
          part[t].sum = static_cast<scalar>(self.m_damping.apply(self.m_particles, begin, end));
        });
        scalar power = 0;
        for (int t = 0; t < self.m_particle_team; ++t) power += part[t].sum;
        return power;
      }
    }
    return static_cast<scalar>(self.m_damping.apply(self.m_particles));
  }

  // The walls move with the particles: by h x their velocity; their largest displacement
  // counts towards the rebuild schedule.
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/particle_pass.hpp
// ---- begin include/lithodem/scene/thread_team.hpp
/// \file thread_team.hpp
/// \brief How a thread team shares a scene's force pass: the split of the pair stores and of
/// the particles, the shared particles, their pair records and gather lists, and the shares
/// that follow the threads' measured speeds. Used by lithodem::simulation.
///
/// Thread t evaluates the contacts [c0, c1) and bonds [b0, b1), one contiguous range of each
/// in list order, and integrates the particles [p0, p1). A particle all of whose pairs lie in
/// one thread's ranges (nearly all when ids follow space, as sample preparation numbers them)
/// gets its pair forces straight from that thread, in pair order. A shared particle (pairs in
/// two threads' ranges: a band at each boundary) gets nothing straight: the pairs write their
/// records (contact/kernel.hpp, pair_record), and after a barrier the thread that integrates
/// it adds them in pair order (gather). Either way every particle sees the one-thread order
/// (pairs, contacts before bonds, then its wall contacts in store order), so the forces do not
/// depend on the split nor on the team size, and the split may follow the threads' speeds.
#ifndef LITHODEM_SCENE_THREAD_TEAM_HPP
#define LITHODEM_SCENE_THREAD_TEAM_HPP


#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace lithodem {

/// The plan of a thread team's force pass (see the file comment).
template <class Space>
class thread_team {
 public:
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  static constexpr int dim = Space::dim;
  static constexpr std::size_t ang_dim = contact::kernel::pair_record<Space>::ang_dim;
  static constexpr std::size_t record_stride = contact::kernel::pair_record<Space>::stride;

  /// One thread's ranges: contacts [c0, c1), bonds [b0, b1), particles [p0, p1).
  struct range {
    std::size_t c0 = 0, c1 = 0, b0 = 0, b1 = 0, p0 = 0, p1 = 0;
  };

  /// Each thread's share of the last plan (fractions summing to 1; empty before one).
  std::vector<double> shares() const {
    std::vector<double> out;
    for (std::size_t t = 0; t + 1 < m_cum.size(); ++t) out.push_back(m_cum[t + 1] - m_cum[t]);
    return out;
  }
  /// Fixes the shares (one positive weight per thread, checked by the caller), or, given an
  /// empty vector, returns to shares that follow the measured speeds; replans at the next
  /// pass.
  void fix_shares(std::vector<double> shares) {
    m_fixed_shares = std::move(shares);
    m_share.clear();
    m_cum.clear();
  }
  /// True when the last plan was made for a team of nteam threads.
  bool planned_for(std::size_t nteam) const noexcept { return m_cum.size() == nteam + 1; }
  /// First slot of block t of n slots under the current split.
  std::size_t share_bound(std::size_t t, std::size_t n) const noexcept {
    const std::size_t team = m_cum.size() - 1;
    if (t >= team) return n;
    return std::min(n, static_cast<std::size_t>(m_cum[t] * static_cast<double>(n)));
  }

  /// Plans a pass of `team` threads over n particles, nc contacts and nb bonds. The split:
  /// fixed shares (fix_shares), even ones while `even` (the energy ledger's sums are per
  /// thread: a fixed split keeps them reproducible), or the measured ones (update_shares).
  /// It is replanned when the pair stores changed (`topology` counts the scene's changes of
  /// the stores' slots; the sizes guard the rest) or a bound would move by more than
  /// replan_tolerance. each_pair(f) calls f(k, i, j) for every pair the pass evaluates, in
  /// pair order: contacts k < nc (those evaluated with a bond left out), then bonds at
  /// k = nc + b.
  template <class EachPair>
  void plan(int team, bool even, std::size_t n, std::size_t nc, std::size_t nb,
            std::uint64_t topology, EachPair&& each_pair) {
    plan_gather(n, nc, nb, topology, each_pair);
    const std::size_t nteam = static_cast<std::size_t>(team);
    const bool adaptive = m_fixed_shares.size() != nteam && !even;
    if (!adaptive && m_fixed_shares.size() == nteam) {
      m_share = m_fixed_shares;
    } else if (!adaptive || m_share.size() != nteam) {
      m_share.assign(nteam, 1.0 / static_cast<double>(team));
    }
    double sum = 0;
    for (double x : m_share) sum += x;
    m_want.resize(nteam + 1);
    double acc = 0;
    m_want[0] = 0;
    for (std::size_t t = 0; t < nteam; ++t) {
      acc += m_share[t];
      m_want[t + 1] = acc / sum;
    }
    m_want[nteam] = 1;
    bool replan = m_plan_topology != m_gather_topology || m_cum.size() != nteam + 1;
    const double tolerance = adaptive ? replan_tolerance : 0.0;
    for (std::size_t t = 0; !replan && t <= nteam; ++t) {
      replan = std::abs(m_want[t] - m_cum[t]) > tolerance;
    }
    if (!replan) return;
    m_cum = m_want;
    m_plan_topology = m_gather_topology;
    m_ranges.resize(nteam);
    for (std::size_t t = 0; t < nteam; ++t) {
      range& rg = m_ranges[t];
      rg.c0 = share_bound(t, nc), rg.c1 = share_bound(t + 1, nc);
      rg.b0 = share_bound(t, nb), rg.b1 = share_bound(t + 1, nb);
      rg.p0 = share_bound(t, n), rg.p1 = share_bound(t + 1, n);
    }
    // The shared particles, listed by the block that integrates them (slot order).
    m_shared.assign(n, 0);
    m_shared_list.clear();
    m_shared_off.assign(nteam + 1, 0);
    auto thread_of = [&](std::size_t k, std::size_t range::*lo) {
      std::size_t t = 0;
      while (t + 1 < nteam && k >= m_ranges[t + 1].*lo) ++t;
      return t;
    };
    std::size_t block = 0;
    for (std::size_t s = 0; s < n; ++s) {
      while (block + 1 < nteam && s >= m_ranges[block + 1].p0) {
        m_shared_off[++block] = m_shared_list.size();
      }
      const pair_span& sp = m_span[s];
      if (sp.c_hi == 0 && sp.b_hi == 0) continue;  // no pairs
      const std::size_t t =
          sp.c_hi > 0 ? thread_of(sp.c_lo, &range::c0) : thread_of(sp.b_lo, &range::b0);
      const range& rg = m_ranges[t];
      const bool inside = (sp.c_hi == 0 || (sp.c_lo >= rg.c0 && sp.c_hi <= rg.c1)) &&
                          (sp.b_hi == 0 || (sp.b_lo >= rg.b0 && sp.b_hi <= rg.b1));
      if (!inside) {
        m_shared[s] = 1;
        m_shared_list.push_back(static_cast<std::uint32_t>(s));
      }
    }
    while (block + 1 <= nteam) m_shared_off[++block] = m_shared_list.size();
  }

  /// After a pass: moves each thread's share towards its measured speed (work share over
  /// busy time), a twentieth of the way per pass, so that a core that runs slower for a
  /// while (a shared machine, a busy sibling) gets less. Results do not depend on the shares.
  void update_shares(int team, bool even) {
    const std::size_t nteam = static_cast<std::size_t>(team);
    if (m_fixed_shares.size() == nteam || even || m_share.size() != nteam) return;
    double speed_sum = 0;
    for (std::size_t t = 0; t < nteam; ++t) speed_sum += m_share[t] / std::max(m_busy[t], 1e-9);
    const double floor = 0.1 / static_cast<double>(team);
    double sum = 0;
    for (std::size_t t = 0; t < nteam; ++t) {
      const double target = m_share[t] / std::max(m_busy[t], 1e-9) / speed_sum;
      m_share[t] = std::max(floor, m_share[t] + 0.05 * (target - m_share[t]));
      sum += m_share[t];
    }
    for (double& x : m_share) x /= sum;
  }

  /// Makes room for the busy times of nt threads.
  void reserve_threads(int nt) {
    if (static_cast<int>(m_busy.size()) < nt) m_busy.resize(static_cast<std::size_t>(nt));
  }
  /// Thread t's busy time in the last pass (s), written by thread t.
  double& busy(std::size_t t) noexcept { return m_busy[t]; }
  /// Thread t's ranges under the current plan.
  const range& range_of(std::size_t t) const noexcept { return m_ranges[t]; }
  /// The pair records (record_stride scalars per pair: contacts, then bonds at nc + b).
  scalar* records() noexcept { return m_records.data(); }
  /// Per particle slot: 1 where the forces are gathered from the records.
  const std::uint8_t* shared() const noexcept { return m_shared.data(); }
  /// Number of shared particles under the current plan.
  std::size_t shared_count() const noexcept { return m_shared_list.size(); }

  /// Adds the pair records of the shared particles that thread t integrates to F and T,
  /// each in its gather list's order.
  void gather(std::size_t t, vec* F, angvel* T) const {
    const std::size_t l0 = m_shared_off[t], l1 = m_shared_off[t + 1];
    const std::uint32_t* const off = m_gather_off.data();
    const std::uint32_t* const e = m_gather.data();
    const scalar* const rec = m_records.data();
    // The force on i is minus the force on j: -1 x f is exact, and x + (-f) is x - f.
    const scalar sign[2] = {scalar(-1), scalar(1)};
    for (std::size_t l = l0; l < l1; ++l) {
      const std::uint32_t p = m_shared_list[l];
      vec f = F[p];
      angvel tq = T[p];
      for (std::uint32_t k = off[p]; k < off[p + 1]; ++k) {
        const std::uint32_t role = e[k] & 1u;
        const scalar* const q = rec + record_stride * (e[k] >> 1);
        f += sign[role] * Eigen::Map<const vec>(q);
        if constexpr (dim == 2) {
          tq += q[dim + role];
        } else {
          tq += Eigen::Map<const angvel>(q + dim + ang_dim * role);
        }
      }
      F[p] = f;
      T[p] = tq;
    }
  }

 private:
  static constexpr double replan_tolerance = 0.02;

  // Each particle's pairs: contact indices [c_lo, c_hi) and bond indices [b_lo, b_hi) span
  // them (hi = 0: none), and its gather list holds them in pair order (contacts, then bonds
  // at nc + bond), each entry 2 k + 1 where the particle is j of pair k and 2 k where it is
  // i. Rebuilt when the stores change.
  struct pair_span {
    std::uint32_t c_lo = 0, c_hi = 0, b_lo = 0, b_hi = 0;
  };
  template <class EachPair>
  void plan_gather(std::size_t n, std::size_t nc, std::size_t nb, std::uint64_t topology,
                   EachPair& each_pair) {
    if (m_gather_seen == topology && m_gather_n == n && m_gather_nc == nc && m_gather_nb == nb)
      return;
    m_gather_off.assign(n + 1, 0);
    m_span.assign(n, pair_span{});
    auto cover = [&](slot_index s, std::size_t k) {
      pair_span& sp = m_span[s];
      const bool bond = k >= nc;
      std::uint32_t& lo = bond ? sp.b_lo : sp.c_lo;
      std::uint32_t& hi = bond ? sp.b_hi : sp.c_hi;
      const std::uint32_t local = static_cast<std::uint32_t>(bond ? k - nc : k);
      if (hi == 0) lo = local;  // pairs come in order: the first is the lowest
      hi = local + 1;
    };
    each_pair([&](std::size_t k, slot_index i, slot_index j) {
      ++m_gather_off[std::size_t(i) + 1];
      ++m_gather_off[std::size_t(j) + 1];
      cover(i, k);
      cover(j, k);
    });
    for (std::size_t s = 0; s < n; ++s) m_gather_off[s + 1] += m_gather_off[s];
    m_gather.resize(m_gather_off[n]);
    m_gather_cursor.assign(m_gather_off.begin(), m_gather_off.end() - 1);
    each_pair([&](std::size_t k, slot_index i, slot_index j) {
      m_gather[m_gather_cursor[i]++] = static_cast<std::uint32_t>(2 * k);
      m_gather[m_gather_cursor[j]++] = static_cast<std::uint32_t>(2 * k + 1);
    });
    m_records.resize(record_stride * (nc + nb));
    ++m_gather_topology;
    m_gather_seen = topology;
    m_gather_n = n;
    m_gather_nc = nc;
    m_gather_nb = nb;
  }

  std::vector<scalar> m_records;
  std::vector<std::uint32_t> m_gather_off, m_gather, m_gather_cursor;
  std::uint64_t m_gather_topology = 0;              // counts plan_gather's rebuilds
  std::uint64_t m_gather_seen = ~std::uint64_t(0);  // the scene's topology at the last one
  std::size_t m_gather_n = 0, m_gather_nc = 0, m_gather_nb = 0;
  std::vector<pair_span> m_span;
  std::vector<std::uint8_t> m_shared;
  std::vector<std::uint32_t> m_shared_list;
  std::vector<std::size_t> m_shared_off;
  std::uint64_t m_plan_topology = ~std::uint64_t(0);
  std::vector<double> m_share, m_fixed_shares, m_want, m_cum, m_busy;
  std::vector<range> m_ranges;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/thread_team.hpp

#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace lithodem {

/// What one wall contact adds to its wall, kept per contact by a team's pass and summed in
/// store order after it (force_pass::sum_wall_records), as one thread sums them.
template <class Space>
struct wall_record {
  typename Space::vec force = Space::vec::Zero();  ///< force on the wall (N)
  typename Space::scalar stiffness = 0;            ///< normal stiffness (N/m)
  bool on = false;                                 ///< touching
};

// The bodies differ with OpenMP: the scene's inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// The force pass of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct force_pass {
  using Space = typename Scene::space_type;
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  using angvel = typename Scene::angvel;
  using law_type = typename Scene::law_type;
  using contact_state = typename Scene::contact_state;
  using bond_state = typename Scene::bond_state;
  using damping_type = typename Scene::damping_type;
  using pass_acc = force_acc<Space>;
  using wall_record = lithodem::wall_record<Space>;
  using action = pair_action<Space, law_type>;
  using scatter_sink = typename action::scatter_sink;
  using team_sink = typename action::team_sink;
  template <class Sink>
  static constexpr bool mixed = action::template mixed<Sink>;
  static constexpr std::size_t record_stride = action::record_stride;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;
  static constexpr bool has_pair_kernel = Scene::has_pair_kernel;
  static constexpr bool has_bond_kernel = Scene::has_bond_kernel;

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN static void contact_range(Scene& self, std::size_t begin, std::size_t end,
                                             Sink sink, pass_acc& acc, scalar dt) {
    // Everything the loop reads is held in locals: Eigen stores F and T through SSE vector
    // types, which may alias anything, so members would be reloaded for every pair (every
    // array pointer, every law parameter). A small trivially copyable law is copied for the
    // same reason.
    using law_ref =
        std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                           const law_type, const law_type&>;
    law_ref law = self.m_law;
    const vec* const x = self.m_particles.positions().data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const scalar* const r = self.m_particles.radii().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const slot_index* const si = self.m_contacts.slots_i().data();
    const slot_index* const sj = self.m_contacts.slots_j().data();
    constexpr bool stateful = contact_store<contact_state>::stores_state;
    contact_state* const states = self.m_contacts.states().data();  // null for a stateless law
    auto state_of = [states](std::size_t c) {
      if constexpr (stateful) {
        return states[c];
      } else {
        (void)states, (void)c;
        return contact_state{};
      }
    };
    const scalar guard = self.m_guard_overlap;
    // One pair on the scalar path; 1 when it touches.
    auto one = [&](std::size_t c) -> int {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) return 0;  // evaluated with its bond
      }
      const slot_index i = si[c], j = sj[c];
      const vec dx = x[j] - x[i];
      const scalar d2 = dx.squaredNorm();
      const scalar rs = r[i] + r[j];
      if (d2 >= rs * rs) {
        if constexpr (Commit && stateful) {
          // Open (or opening) pair: the law resets the history and reports, as friction work,
          // the energy its springs held; the ledger books it (only computed while tracking).
          if constexpr (Track) {
            const auto g = pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j],
                                                                          dx, std::sqrt(d2));
            acc.friction += static_cast<double>(
                law.contact(g,
                            pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j],
                                                                             g),
                            dt, state_of(c))
                    .friction_work);
          }
          states[c] = contact_state{};
        }
        sink.none(c, i, j);
        return 0;
      }
      const scalar d = std::sqrt(d2);
      const auto g =
          pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
      const auto k = pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
      if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min)) note_overlap(acc, c, g);
      const auto res = law.contact(g, k, dt, state_of(c));
      if constexpr (Commit && stateful) states[c] = res.next;
      sink.pair(c, i, j, g, res.f);
      if constexpr (Track) {
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
      return 1;
    };
    std::size_t touching = 0;
    if constexpr (Commit && !Track && has_pair_kernel) {
      // The law's pair kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
      using kernel_type = typename law_type::pair_kernel;
      if (self.m_vectorised && kernel_type::applies(law)) {
        contact::kernel::pair_batch<Space, contact_state> b;
        b.x = x;
        b.v = v;
        b.w = w;
        b.r = r;
        b.inv_mass = im;
        b.si = si;
        b.sj = sj;
        b.states = states;
        b.F = sink.F;
        b.T = sink.T;
        if constexpr (mixed<Sink>) {
          b.rec = sink.rec;
          b.shared = sink.shared;
        }
        b.dt = dt;
        b.guard = guard;
        acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
        return;
      }
    }
    for (std::size_t c = begin; c < end; ++c) touching += static_cast<std::size_t>(one(c));
    acc.touching += touching;
  }

  // The contact loop without the energy bookkeeping unless the ledger is on: the law's
  // friction and dashpot work are then dead code, which the inlined law drops.
  template <bool Commit, class Sink>
  static void contacts_of(Scene& self, std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                          scalar dt) {
    if (self.m_track) {
      contact_range<Commit, true>(self, begin, end, sink, acc, dt);
    } else {
      contact_range<Commit, false>(self, begin, end, sink, acc, dt);
    }
  }

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN static void bond_loop(Scene& self, std::size_t begin, std::size_t end, Sink sink,
                                         pass_acc& acc, scalar dt) {
    if constexpr (has_bonds) {
      using law_ref =
          std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                             const law_type, const law_type&>;
      law_ref law = self.m_law;
      const vec* const x = self.m_particles.positions().data();
      const vec* const v = self.m_particles.velocities().data();
      const angvel* const w = self.m_particles.omegas().data();
      const scalar* const r = self.m_particles.radii().data();
      const scalar* const im = self.m_particles.inverse_inertial_masses().data();
      const slot_index* const si = self.m_bonds.slots_i().data();
      const slot_index* const sj = self.m_bonds.slots_j().data();
      const std::uint32_t* const bc = self.m_bond_contact.data();
      bond_state* const bstates = self.m_bonds.states().data();
      contact_state* const cstates = self.m_contacts.states().data();
      const scalar guard = self.m_guard_overlap;
      // One bond on the scalar path; 1 when it counts as touching.
      auto one = [&](std::size_t b) -> int {
        const slot_index i = si[b], j = sj[b];
        const vec dx = x[j] - x[i];
        const scalar d = dx.norm();
        const auto g =
            pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
        const auto k = pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
        const std::uint32_t c = bc[b];
        constexpr bool stateful = contact_store<contact_state>::stores_state;
        contact_state prev_c{};
        if constexpr (stateful) {
          if (c != npos32) prev_c = cstates[c];
        }
        if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(b) | 0x80000000u, g);
        const auto res = law.bonded(g, k, dt, prev_c, bstates[b]);
        if constexpr (Commit) {
          if constexpr (stateful) {
            if (c != npos32) cstates[c] = res.next_contact;
          }
          if (res.broken == contact::failure_mode::none) {
            bstates[b] = res.next_bond;
          } else {
            acc.breaks.push_back({static_cast<std::uint32_t>(b), res.broken,
                                  static_cast<double>(res.released_energy),
                                  vec(x[i] + g.lever_i * g.normal)});
            acc.breakage += static_cast<double>(res.released_energy);
          }
        }
        sink.pair(b, i, j, g, res.f);
        if constexpr (Track) {
          acc.friction += static_cast<double>(res.friction_work);
          acc.dashpot += static_cast<double>(res.dashpot_work);
        }
        return g.overlap > 0 || res.broken == contact::failure_mode::none ? 1 : 0;
      };
      if constexpr (Commit && !Track && has_bond_kernel) {
        // The law's bond kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
        using kernel_type = typename law_type::bond_kernel;
        if (self.m_vectorised && kernel_type::applies(law)) {
          contact::kernel::bond_batch<Space, contact_state, bond_state> b;
          b.x = x;
          b.v = v;
          b.w = w;
          b.r = r;
          b.inv_mass = im;
          b.si = si;
          b.sj = sj;
          b.contact = bc;
          b.contacts = cstates;
          b.bonds = bstates;
          b.F = sink.F;
          b.T = sink.T;
          if constexpr (mixed<Sink>) {
            b.rec = sink.rec;
            b.shared = sink.shared;
          }
          b.dt = dt;
          b.guard = guard;
          b.no_contact = npos32;
          acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
          return;
        }
      }
      std::size_t touching = 0;
      for (std::size_t b = begin; b < end; ++b) touching += static_cast<std::size_t>(one(b));
      acc.touching += touching;
    } else {
      (void)begin, (void)end, (void)sink, (void)acc, (void)dt;
    }
  }

  template <bool Commit, class Sink>
  static void bond_range(Scene& self, std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                         scalar dt) {
    if (self.m_track) {
      bond_loop<Commit, true>(self, begin, end, sink, acc, dt);
    } else {
      bond_loop<Commit, false>(self, begin, end, sink, acc, dt);
    }
  }

  template <bool Commit>
  static void wall_pass(Scene& self, vec* F, angvel* T, pass_acc& acc, scalar dt, scalar offset,
                        double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums(self);
      wall_range<Commit>(self, 0, self.m_particles.size(), F, T, acc, dt, offset, wall_power,
                         nullptr);
    } else {
      (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power;
    }
  }

  static void reset_wall_sums(Scene& self) {
    if constexpr (has_walls) {
      for (auto& wl : self.m_walls) {
        wl.force = vec::Zero();
        wl.stiffness = 0;
        wl.contacts = 0;
      }
    }
  }

  // The wall contacts whose particle slot lies in [lo, hi), in store order: their forces on
  // the particles, and the walls' force, stiffness, contact count and power added to the
  // walls and wall_power, or written to rec[contact] when rec is not null.
  template <bool Commit>
  static void wall_range(Scene& self, std::size_t lo, std::size_t hi, vec* F, angvel* T,
                         pass_acc& acc, scalar dt, scalar offset, double& wall_power,
                         wall_record* rec) {
    if constexpr (has_walls) {
      const auto& v = self.m_particles.velocities();
      const auto& w = self.m_particles.omegas();
      const auto& keys = self.m_wall_contacts.keys();
      const slot_index* si = self.m_wall_contacts.slots_i().data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        const slot_index i = si[c];
        if (i < lo || i >= hi) continue;
        const auto& wl = self.m_walls[keys[c].lo];
        const auto g = action::wall_geometry(self.m_particles, wl, i, offset);
        if (!(g.overlap > 0)) {
          if constexpr (Commit && contact_store<contact_state>::stores_state) {
            // Open wall contact: book the energy of the reset history (see contact_range).
            if (self.m_track) {
              contact::pair_kinematics<Space> k0;
              k0.v_rel = wl.velocity -
                         (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
              k0.omega_rel = -w[i];
              acc.friction += static_cast<double>(
                  self.m_law.contact(g, k0, dt, self.m_wall_contacts.state(c)).friction_work);
            }
            self.m_wall_contacts.states()[c] = contact_state{};
          }
          if (rec) rec[c].on = false;
          continue;
        }
        contact::pair_kinematics<Space> k;
        k.v_rel = wl.velocity -
                  (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
        k.omega_rel = -w[i];
        if (LITHODEM_UNLIKELY(g.overlap > self.m_guard_overlap * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(c) | 0x40000000u, g);
        const auto res = self.m_law.contact(g, k, dt, self.m_wall_contacts.state(c));
        if constexpr (Commit) self.m_wall_contacts.set_state(c, res.next);
        F[i] -= res.f.force;
        T[i] -= g.lever_i * geom::cross<Space>(g.normal, res.f.force) + res.f.moment;
        if (rec) {
          rec[c].force = res.f.force;
          rec[c].stiffness = self.m_law.stiffness(g).normal;
          rec[c].on = true;
        } else {
          add_to_wall(self.m_walls[keys[c].lo], res.f.force, self.m_law.stiffness(g).normal,
                      wall_power);
        }
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
    } else {
      (void)lo, (void)hi, (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power,
          (void)rec;
    }
  }

  // One touching wall contact's share of its wall's sums and of the walls' power.
  template <class Wall>
  LITHODEM_ALWAYS_INLINE static void add_to_wall(Wall& wl, const vec& f, scalar stiffness,
                                                 double& wall_power) {
    wl.force += f;
    wl.stiffness += stiffness;
    ++wl.contacts;
    wall_power -= static_cast<double>(f.dot(wl.velocity));
  }

  // The walls' sums from a team's wall records, in store order (the one-thread order).
  static void sum_wall_records(Scene& self, double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums(self);
      const auto& keys = self.m_wall_contacts.keys();
      const wall_record* const rec = self.m_wall_rec.data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        if (rec[c].on)
          add_to_wall(self.m_walls[keys[c].lo], rec[c].force, rec[c].stiffness, wall_power);
      }
    } else {
      (void)wall_power;
    }
  }

  static void note_overlap(pass_acc& acc, std::uint32_t index,
                           const contact::pair_geometry<Space>& g) {
    const scalar ratio = g.overlap / g.radius_min;
    if (ratio > acc.bad_ratio) {
      acc.bad_ratio = ratio;
      acc.bad_overlap = index;
    }
  }

  template <class F>
  static void each_team_pair(const Scene& self, F&& f) {
    const std::size_t nc = self.m_contacts.size();
    const slot_index* const csi = self.m_contacts.slots_i().data();
    const slot_index* const csj = self.m_contacts.slots_j().data();
    for (std::size_t c = 0; c < nc; ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      f(c, csi[c], csj[c]);
    }
    if constexpr (has_bonds) {
      const slot_index* const bsi = self.m_bonds.slots_i().data();
      const slot_index* const bsj = self.m_bonds.slots_j().data();
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) f(nc + b, bsi[b], bsj[b]);
    }
  }
  static void plan_team(Scene& self, int team) {
    self.m_team.plan(team, self.m_track, self.m_particles.size(), self.m_contacts.size(),
                     self.bond_count(), self.m_topology,
                     [&self](auto&& f) { each_team_pair(self, f); });
  }

  static void ensure_thread_buffers(Scene& self, int nt) {
    if (static_cast<int>(self.m_acc_t.size()) < nt)
      self.m_acc_t.resize(static_cast<std::size_t>(nt));
    self.m_team.reserve_threads(nt);
  }

  /// Forces and torques of the current state. dt: time over which incremental springs
  // advance (0 for a re-evaluation without motion); offset: wall position offset (trial).
  // kick_h > 0: a team also kicks its blocks by kick_h after their damping where it can
  // (returns true then; the caller kicks otherwise).
  template <bool Commit>
  static bool run(Scene& self, scalar dt, scalar offset, scalar kick_h = scalar(0)) {
    if (self.m_needs_rebuild) detection_refresh<Scene>::rebuild(self);
    auto& F = self.m_particles.forces();
    auto& T = self.m_particles.torques();
    vec* const f0 = F.data();
    angvel* const t0 = T.data();
    const scalar* const m0 = self.m_particles.masses().data();
    const vec g0 = self.m_gravity;
    auto apply_loads = [&] {
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;  // particle removed
        F[s] += l.force;
        T[s] += l.torque;
      }
    };
    const int nt = self.m_threads;
    // A team sets gravity on its own particle blocks inside the force region (one parallel
    // region fewer per evaluation); one thread does it here.
    if (!(LITHODEM_HAS_OPENMP && nt > 1)) {
      particle_pass<Scene>::init_force_block(f0, t0, m0, g0, 0, self.m_particles.size());
      apply_loads();
    }
    ensure_thread_buffers(self, nt);
    for (int t = 0; t < nt; ++t) self.m_acc_t[t].reset();
    const std::size_t nc = self.m_contacts.size();
    const std::size_t nb = self.bond_count();
    double wall_power = 0;
    bool walls_done = false;  // the team's pass took the wall contacts
    // The fused kick needs the damping on the threads' blocks first: a policy that damps a
    // range of slots, or none this time.
    constexpr bool ranged_damping = particle_pass<Scene>::ranged_damping;
    bool damping_on = true;
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      damping_on = self.m_damping.active();
    }
    const bool fuse_kick = Commit && kick_h > 0 && nt > 1 && (ranged_damping || !damping_on);
    if (fuse_kick)
      particle_pass<Scene>::motion_partials(self);  // one partial per thread (the damping powers)
    bool kicked = false;
    scalar damping_power = 0;
    self.m_team_pass = nt > 1;
    if (nt == 1) {
      const scatter_sink direct{F.data(), T.data()};
      contacts_of<Commit>(self, 0, nc, direct, self.m_acc_t[0], dt);
      bond_range<Commit>(self, 0, nb, direct, self.m_acc_t[0], dt);
    } else {
#if LITHODEM_HAS_OPENMP
      if constexpr (has_walls) self.m_wall_rec.resize(self.m_wall_contacts.size());
      // The team may be smaller than requested (nested inside a user's parallel region,
      // OMP_THREAD_LIMIT, OMP_DYNAMIC): split the work by the team actually running.
      int team = nt;
#pragma omp parallel num_threads(nt)
      {
        // The single's closing barrier publishes the plan to the team.
#pragma omp single
        {
          team = omp_get_num_threads();
          plan_team(self, team);
        }
        const int t = omp_get_thread_num();
        const std::size_t ut = static_cast<std::size_t>(t);
        const typename thread_team<Space>::range rg = self.m_team.range_of(ut);
        const double w0 = omp_get_wtime();
        // Gravity on this thread's block, then (after every block is set) the loads.
        particle_pass<Scene>::init_force_block(f0, t0, m0, g0, rg.p0, rg.p1);
#pragma omp barrier
        if (!self.m_loads.empty()) {
#pragma omp single
          apply_loads();
        }
        const team_sink cs{F.data(), T.data(), self.m_team.records(), self.m_team.shared()};
        contacts_of<Commit>(self, rg.c0, rg.c1, cs, self.m_acc_t[t], dt);
        const team_sink bs{F.data(), T.data(), self.m_team.records() + record_stride * nc,
                           self.m_team.shared()};
        bond_range<Commit>(self, rg.b0, rg.b1, bs, self.m_acc_t[t], dt);
        const double w1 = omp_get_wtime();
#pragma omp barrier
        const double w2 = omp_get_wtime();
        self.m_team.gather(ut, F.data(), T.data());
        if constexpr (has_walls) {
          double unused = 0;  // the walls' power is summed from the records
          wall_range<Commit>(self, rg.p0, rg.p1, F.data(), T.data(), self.m_acc_t[t], dt, offset,
                             unused, self.m_wall_rec.data());
        }
        if (fuse_kick) {
          if constexpr (ranged_damping) {
            if (damping_on)
              self.m_motion_part[ut].sum =
                  static_cast<scalar>(self.m_damping.apply(self.m_particles, rg.p0, rg.p1));
          }
          particle_pass<Scene>::kick_block(self.m_particles.velocities().data(),
                                           self.m_particles.omegas().data(), F.data(), T.data(),
                                           self.m_particles.inverse_inertial_masses().data(),
                                           self.m_particles.inverse_inertial_inertias().data(),
                                           self.m_particles.fixities().data(), kick_h, rg.p0,
                                           rg.p1);
        }
        self.m_team.busy(ut) = (w1 - w0) + (omp_get_wtime() - w2);
      }
      for (int t = team; t < nt; ++t) self.m_acc_t[t].reset();
      walls_done = true;
      if (fuse_kick) {
        kicked = true;
        if (damping_on) {
          for (int t = 0; t < team; ++t)
            damping_power += self.m_motion_part[static_cast<std::size_t>(t)].sum;
        }
      }
      sum_wall_records(self, wall_power);
      self.m_team.update_shares(team, self.m_track);
#endif
    }
    pass_acc& acc = commit_pass<Scene>::merge_threads(self, nt);
    if (!walls_done) wall_pass<Commit>(self, F.data(), T.data(), acc, dt, offset, wall_power);
    if (!kicked) damping_power = particle_pass<Scene>::apply_damping(self);
    if (acc.bad_overlap != npos32)
      instability_guard<Scene>::report_overlap(self, acc.bad_overlap, acc.bad_ratio, dt > 0);
    if constexpr (Commit) commit_pass<Scene>::commit(self, acc, dt, damping_power, wall_power);
    return kicked;
  }
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/force_pass.hpp
// ---- begin include/lithodem/scene/packed_state.hpp
/// \file packed_state.hpp
/// \brief lithodem::packed_state: the scene's dynamic state as one flat vector, for
/// integrators that step a state vector themselves (multi-stage Runge-Kutta, Boost.Odeint;
/// integrate/odeint.hpp). Per particle: position (dim), orientation (2D: angle; 3D: unit
/// quaternion w, x, y, z), velocity (dim), angular velocity (2D: 1; 3D: 3), in slot order.
/// The integrator protocol's pack_state, unpack_state, state_derivative and
/// finish_external_step (scene/step_view.hpp) run here.
#ifndef LITHODEM_SCENE_PACKED_STATE_HPP
#define LITHODEM_SCENE_PACKED_STATE_HPP


#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace lithodem {

/// The packed state of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct packed_state {
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  static constexpr int dim = Scene::dim;

  /// Number of scalars in the packed state (x, rotation, v, omega).
  static std::size_t state_size(const Scene& self) noexcept {
    constexpr std::size_t rot = dim == 2 ? 1 : 4;
    return self.m_particles.size() * (2 * dim + rot + (dim == 2 ? 1 : 3));
  }
  /// Packs positions, orientations, velocities and angular velocities into y.
  template <class Vector>
  static void pack_state(const Scene& self, Vector& y) {
    y.resize(state_size(self));
    std::size_t k = 0;
    const auto& x = self.m_particles.positions();
    const auto& q = self.m_particles.rotations();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) y[k++] = x[s][d];
      if constexpr (dim == 2) {
        y[k++] = q[s];
      } else {
        y[k++] = q[s].w();
        y[k++] = q[s].x();
        y[k++] = q[s].y();
        y[k++] = q[s].z();
      }
      for (int d = 0; d < dim; ++d) y[k++] = v[s][d];
      if constexpr (dim == 2) {
        y[k++] = w[s];
      } else {
        for (int d = 0; d < 3; ++d) y[k++] = w[s][d];
      }
    }
  }
  /// Writes a packed state back into the particle store (quaternions normalised).
  template <class Vector>
  static void unpack_state(Scene& self, const Vector& y) {
    std::size_t k = 0;
    auto& x = self.m_particles.positions();
    auto& q = self.m_particles.rotations();
    auto& v = self.m_particles.velocities();
    auto& w = self.m_particles.omegas();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) x[s][d] = y[k++];
      if constexpr (dim == 2) {
        q[s] = y[k++];
      } else {
        q[s] = Eigen::Quaternion<scalar>(y[k], y[k + 1], y[k + 2], y[k + 3]).normalized();
        k += 4;
      }
      for (int d = 0; d < dim; ++d) v[s][d] = y[k++];
      if constexpr (dim == 2) {
        w[s] = y[k++];
      } else {
        for (int d = 0; d < 3; ++d) w[s][d] = y[k++];
      }
    }
  }
  /// Time derivative of the packed state from the forces in the store.
  template <class Vector>
  static void state_derivative(const Scene& self, Vector& dydt) {
    dydt.resize(state_size(self));
    std::size_t k = 0;
    const auto& q = self.m_particles.rotations();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& f = self.m_particles.forces();
    const auto& t = self.m_particles.torques();
    const auto& im = self.m_particles.inverse_inertial_masses();
    const auto& ii = self.m_particles.inverse_inertial_inertias();
    const auto& fx = self.m_particles.fixities();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      for (int d = 0; d < dim; ++d) dydt[k++] = v[s][d];
      if constexpr (dim == 2) {
        dydt[k++] = w[s];
      } else {
        const Eigen::Quaternion<scalar> wq(0, w[s][0], w[s][1], w[s][2]);
        const Eigen::Quaternion<scalar> qd = wq * q[s];
        dydt[k++] = scalar(0.5) * qd.w();
        dydt[k++] = scalar(0.5) * qd.x();
        dydt[k++] = scalar(0.5) * qd.y();
        dydt[k++] = scalar(0.5) * qd.z();
      }
      for (int d = 0; d < dim; ++d) dydt[k++] = (fx[s] & (1u << d)) ? scalar(0) : f[s][d] * im[s];
      const bool rot_fixed = fx[s] & fix_rotation;
      if constexpr (dim == 2) {
        dydt[k++] = rot_fixed ? scalar(0) : t[s] * ii[s];
      } else {
        for (int d = 0; d < 3; ++d) dydt[k++] = rot_fixed ? scalar(0) : t[s][d] * ii[s];
      }
    }
  }
  /// Book-keeping after an integrator moved the particles itself from y0 over one step of h:
  /// walls move, displacement is accounted for detection, the instability guard runs.
  template <class Vector>
  static void finish_external_step(Scene& self, const Vector& y0, scalar h) {
    scalar dmax2 = 0, vmax2 = 0, spin2 = 0, sum = 0;
    const auto& x = self.m_particles.positions();
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& rad = self.m_particles.radii();
    const std::size_t stride = state_size(self) / std::max<std::size_t>(1, self.m_particles.size());
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      vec x0;
      for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
      dmax2 = std::max(dmax2, (x[s] - x0).squaredNorm());
      const scalar v2 = v[s].squaredNorm(), w2 = geom::angvel_norm2(w[s]);
      vmax2 = std::max(vmax2, v2);
      spin2 = std::max(spin2, w2 * rad[s] * rad[s]);
      sum += v2 + w2 + (x[s] - x0).squaredNorm();
      if (self.m_track)
        self.m_acc.body_force_work +=
            static_cast<double>(self.m_particles.masses()[s] * self.m_gravity.dot(x[s] - x0));
    }
    if (self.m_track) {
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;
        vec x0;
        for (int d = 0; d < dim; ++d) x0[d] = y0[s * stride + d];
        self.m_acc.body_force_work += static_cast<double>(l.force.dot(x[s] - x0));
      }
    }
    instability_guard<Scene>::guard_motion(self, std::max(vmax2, dmax2 / (h * h)), spin2, sum, h);
    wall_motion<Scene>::move_walls(self, h);
    self.m_last_vmax = std::sqrt(vmax2);
    detection_refresh<Scene>::note_displacement(self, std::sqrt(dmax2));
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/packed_state.hpp
// ---- begin include/lithodem/scene/state_measures.hpp
/// \file state_measures.hpp
/// \brief lithodem::state_measures: what the scene reports about its state on demand, off
/// the step: the energy ledger with its kinetic and elastic terms computed now, and the mean
/// contact force (of lithodem::simulation::mechanical_ratio()). The laws are evaluated
/// without advancing their history.
#ifndef LITHODEM_SCENE_STATE_MEASURES_HPP
#define LITHODEM_SCENE_STATE_MEASURES_HPP


#include <cstddef>
#include <cstdint>

namespace lithodem {

/// The on-demand measures of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct state_measures {
  using scalar = typename Scene::scalar;
  using contact_state = typename Scene::contact_state;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  /// The energy ledger now: the accumulated terms and the kinetic and elastic energy (J).
  static energy_ledger energy(Scene& self) {
    if (self.m_needs_rebuild) self.rebuild();
    energy_ledger e = self.m_acc;
    const auto& v = self.m_particles.velocities();
    const auto& w = self.m_particles.omegas();
    const auto& im = self.m_particles.inverse_inertial_masses();
    const auto& ii = self.m_particles.inverse_inertial_inertias();
    for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
      e.kinetic_translation += 0.5 * static_cast<double>(v[s].squaredNorm() / im[s]);
      e.kinetic_rotation += 0.5 * static_cast<double>(geom::angvel_norm2(w[s]) / ii[s]);
    }
    const auto& cs = self.m_contacts;
    for (std::size_t c = 0; c < cs.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const auto g = self.geometry(cs.slots_i()[c], cs.slots_j()[c]);
      if (g.overlap > 0)
        e.elastic_contact += static_cast<double>(self.m_law.elastic_energy(g, cs.state(c)));
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const auto g = self.geometry(self.m_bonds.slots_i()[b], self.m_bonds.slots_j()[b]);
        e.elastic_bond += static_cast<double>(self.m_law.bond_energy(g, self.m_bonds.states()[b]));
        const std::uint32_t c = self.m_bond_contact[b];
        if (c != npos32 && g.overlap > 0)
          e.elastic_contact += static_cast<double>(self.m_law.elastic_energy(g, cs.state(c)));
      }
    }
    if constexpr (has_walls) {
      for (std::size_t c = 0; c < self.m_wall_contacts.size(); ++c) {
        const auto& key = self.m_wall_contacts.keys()[c];
        const auto g =
            self.wall_geometry(self.m_walls[key.lo], self.m_wall_contacts.slots_i()[c], 0);
        if (g.overlap > 0)
          e.elastic_contact +=
              static_cast<double>(self.m_law.elastic_energy(g, self.m_wall_contacts.state(c)));
      }
    }
    return e;
  }

  /// Mean contact force magnitude (N) over touching contacts, bonds and wall contacts.
  static double mean_contact_force(Scene& self) {
    if (self.m_needs_rebuild) self.rebuild();
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t c = 0; c < self.m_contacts.size(); ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      const slot_index i = self.m_contacts.slots_i()[c], j = self.m_contacts.slots_j()[c];
      const auto g = self.geometry(i, j);
      if (!(g.overlap > 0)) continue;
      sum += static_cast<double>(
          self.m_law.contact(g, self.make_kinematics(i, j, g), scalar(0), self.m_contacts.state(c))
              .f.force.norm());
      ++count;
    }
    if constexpr (has_bonds) {
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) {
        const slot_index i = self.m_bonds.slots_i()[b], j = self.m_bonds.slots_j()[b];
        const auto g = self.geometry(i, j);
        const std::uint32_t c = self.m_bond_contact[b];
        const contact_state cs = c != npos32 ? self.m_contacts.state(c) : contact_state{};
        sum += static_cast<double>(
            self.m_law
                .bonded(g, self.make_kinematics(i, j, g), scalar(0), cs, self.m_bonds.states()[b])
                .f.force.norm());
        ++count;
      }
    }
    if constexpr (has_walls) {
      for (const auto& w : self.m_walls) {
        sum += static_cast<double>(w.force.norm());
        count += w.contacts > 0 ? w.contacts : 0;
      }
    }
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/state_measures.hpp
// ---- begin include/lithodem/scene/state_visit.hpp
/// \file state_visit.hpp
/// \brief lithodem::state_visit: the scene's checkpoint hooks. One visitor walks every part of
/// the dynamic state by name (the stores' arrays, then the scalars and flags), so that a
/// writer (io/checkpoint.hpp, lab/state_archive.hpp) and a reader see the same list in the
/// same order; after a read the particle store rebuilds its id map and the thread team its
/// plan. A new member of the scene that a resumed run needs belongs here.
#ifndef LITHODEM_SCENE_STATE_VISIT_HPP
#define LITHODEM_SCENE_STATE_VISIT_HPP


namespace lithodem {

/// The checkpoint hooks of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct state_visit {
  using scalar = typename Scene::scalar;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  /// Visits the complete dynamic state of self (checkpointing; io/checkpoint.hpp). The visitor has
  /// `array(name, std::vector<T>&)` and `value(name, T&)`.
  template <class Visitor>
  static void visit(Scene& self, Visitor& v) {
    auto arr = [&](const char* name, auto& vecref) { v.array(name, vecref); };
    self.m_particles.visit_arrays(arr);
    self.m_contacts.visit_arrays("contacts", arr);
    if constexpr (has_bonds) {
      self.m_bonds.visit_arrays("bonds", arr);
      v.array("bond_contact", self.m_bond_contact);
      v.array("contact_bond", self.m_contact_bond);
    }
    if constexpr (has_walls) {
      v.array("walls", self.m_walls);
      self.m_wall_contacts.visit_arrays("wall_contacts", arr);
    }
    self.m_events.visit_arrays(arr);
    particle_id next_id = self.m_particles.id_bound();
    scalar mass_scale = self.m_particles.mass_scale();
    v.value("next_id", next_id);
    v.value("mass_scale", mass_scale);
    v.value("domain", self.m_domain);
    v.value("domain_fixed", self.m_domain_fixed);
    v.value("gravity", self.m_gravity);
    v.array("loads", self.m_loads);
    v.value("dt", self.m_dt);
    v.value("safety", self.m_safety);
    v.value("time", self.m_time);
    v.value("step", self.m_step);
    v.value("skin", self.m_skin);
    v.value("skin_auto", self.m_skin_auto);
    v.value("disp_accum", self.m_disp_accum);
    v.value("wall_disp_accum", self.m_wall_disp_accum);
    v.value("last_vmax", self.m_last_vmax);
    v.value("r_min", self.m_r_min);
    v.value("needs_rebuild", self.m_needs_rebuild);
    v.value("forces_valid", self.m_forces_valid);
    v.value("touching", self.m_touching);
    v.value("rebuilds", self.m_rebuilds);
    v.value("track", self.m_track);
    v.value("ledger", self.m_acc);
    v.value("guard_disp", self.m_guard_disp);
    v.value("guard_overlap", self.m_guard_overlap);
    self.m_particles.restore_after_read(next_id, mass_scale);
    ++self.m_topology;  // the stores may have been read
  }
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/state_visit.hpp
// ---- begin include/lithodem/scene/step_view.hpp
/// \file step_view.hpp
/// \brief lithodem::step_view: what an integrator sees of a scene. The scene hands one to its
/// integrator's `step(System& sys)` each step; the calls it forwards (the integrator
/// protocol of integrate/concepts.hpp) are private to the scene, so users of the scene do not
/// see them.
///
/// - `begin_step()`: makes the forces of the current state available
/// - `kick(h)`: v += h F/m, omega += h T/I on the free degrees of freedom
/// - `drift(h)`: x += h v, rotation += h omega, walls move; instability guard
/// - `kick_drift(hk, hd)`: kick(hk) then drift(hd), one pass
/// - `evaluate_forces()`: forces at the current state, contact states committed
/// - `evaluate_forces_and_kick(h)`: evaluate_forces() then kick(h), one pass
/// - `end_step()`: time and step counter advance, servo walls update
/// - `state_size()`, `pack_state(y)`, `unpack_state(y)`, `state_derivative(dydt)`: the packed
///   state (x, rotation, v, omega) for multi-stage integrators
/// - `evaluate_trial_forces(offset)`: forces at a trial state, nothing committed
/// - `finish_external_step(y0, h)`: book-keeping after the integrator moved the particles
/// - `time_step()`, `time()`, `scene()`: the step (s), the simulated time (s), the scene (read
///   only)
#ifndef LITHODEM_SCENE_STEP_VIEW_HPP
#define LITHODEM_SCENE_STEP_VIEW_HPP

#include <cstddef>

namespace lithodem {

/// The integrator's view of a scene (see the file comment). Cheap to copy: one reference.
template <class Scene>
class step_view {
 public:
  using scene_type = Scene;
  using scalar = typename Scene::scalar;

  explicit step_view(Scene& scene) noexcept : m_scene(scene) {}

  /// The time step (s).
  scalar time_step() const noexcept { return m_scene.time_step(); }
  /// Simulated time (s).
  double time() const noexcept { return m_scene.time(); }
  /// The scene, read only (particles, contacts, walls, settings).
  const Scene& scene() const noexcept { return m_scene; }

  /// Makes the forces of the current state available (evaluates them, without advancing the
  /// contact history, if the scene changed since the last evaluation).
  void begin_step() { m_scene.begin_step(); }
  /// v += h F / m and omega += h T / I on the free degrees of freedom.
  void kick(scalar h) { m_scene.kick(h); }
  /// x += h v, rotation += h omega, walls move; checks the state (instability guard) and
  /// schedules a detection rebuild when needed.
  void drift(scalar h) { m_scene.drift(h); }
  /// kick(hk) then drift(hd) in one pass (the same bits).
  void kick_drift(scalar hk, scalar hd) { m_scene.kick_drift(hk, hd); }
  /// Forces at the current state; contact states are committed (the step's evaluation).
  void evaluate_forces() { m_scene.evaluate_forces(); }
  /// evaluate_forces() then kick(h) in one pass (the same bits).
  void evaluate_forces_and_kick(scalar h) { m_scene.evaluate_forces_and_kick(h); }
  /// Advances time and the step counter, updates servo walls.
  void end_step() { m_scene.end_step(); }

  /// Number of scalars in the packed state (x, rotation, v, omega).
  std::size_t state_size() const noexcept { return m_scene.state_size(); }
  /// Packs positions, orientations, velocities and angular velocities into y.
  template <class Vector>
  void pack_state(Vector& y) const {
    m_scene.pack_state(y);
  }
  /// Writes a packed state back into the particle store (quaternions normalised).
  template <class Vector>
  void unpack_state(const Vector& y) {
    m_scene.unpack_state(y);
  }
  /// Forces at a trial state without committing contact states: incremental springs see
  /// the motion of the last `offset` seconds, walls sit at their committed position plus
  /// velocity x offset.
  void evaluate_trial_forces(scalar offset) { m_scene.evaluate_trial_forces(offset); }
  /// Time derivative of the packed state from the forces in the store.
  template <class Vector>
  void state_derivative(Vector& dydt) const {
    m_scene.state_derivative(dydt);
  }
  /// Book-keeping after the integrator moved the particles itself from y0 over one step of
  /// h: walls move, displacement is accounted for detection, the instability guard runs.
  template <class Vector>
  void finish_external_step(const Vector& y0, scalar h) {
    m_scene.finish_external_step(y0, h);
  }

 private:
  Scene& m_scene;
};

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/step_view.hpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem {

/// Whether set_time_step() accepts a step above the critical-step estimate.
enum class time_step_check : std::uint8_t {
  checked,  ///< throw if dt exceeds the critical-step estimate
  /// Accept it. The instability guard still watches the run, but it catches only blow-ups
  /// that move a particle far in one step or overlap a pair deeply: an unstable mode capped by
  /// slip, or a pair flying apart with energy made from nothing, shows only in the energy
  /// ledger (docs/stability.md).
  allow_above_critical,
};

// The scene's bodies differ with OpenMP: its own inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// A DEM scene.
/// \tparam Space        lithodem::space<D, S> (dim2, dim3, dim2f, dim3f).
/// \tparam DetectPolicy detection policy (detect::brute_force, detect::cell_grid, detect::rtree).
/// \tparam LawPolicy    contact law policy (contact::linear, contact::linear_rolling, bonded laws).
/// \tparam Integrator   integrator (integrate::velocity_verlet, symplectic_euler, odeint_*).
/// \tparam Damping      damping (damping::none, damping::local).
/// \tparam WallPolicy   boundary::rigid_walls (default) or boundary::no_walls.
template <class Space, class DetectPolicy, class LawPolicy,
          class Integrator = integrate::velocity_verlet, class Damping = integrate::no_damping,
          class WallPolicy = boundary::rigid_walls>
class simulation {
  static_assert(is_space_v<Space>,
                "simulation: the first template argument must be a lithodem::space, e.g. "
                "lithodem::dim2 or lithodem::space<3, float>");
  static constexpr bool s_law_ok = contact::diagnose_contact_law<LawPolicy, Space>();
  static constexpr bool s_detect_ok = detect::diagnose_detector<DetectPolicy, Space>();
  static constexpr bool s_integrator_ok = integrate::diagnose_integrator<Integrator, Space>();
  static constexpr bool s_damping_ok = integrate::diagnose_damping<Damping, Space>();
  static constexpr bool s_walls_ok = requires {
    { WallPolicy::enabled } -> std::convertible_to<bool>;
  };
  static_assert(s_walls_ok,
                "wall policy: needs 'static constexpr bool enabled' (use boundary::rigid_walls "
                "or boundary::no_walls)");

 public:
  using space_type = Space;
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  using orientation = typename Space::orientation;
  static constexpr int dim = Space::dim;

  using law_type = typename detail::select_law<LawPolicy, Space, s_law_ok>::type;
  using law_params = typename law_type::params_type;
  using contact_state = typename law_type::contact_state;
  using detector_type = typename detail::select_detector<DetectPolicy, Space, s_detect_ok>::type;
  using integrator_type =
      typename detail::select_integrator<Integrator, Space, s_integrator_ok>::type;
  using damping_type = std::conditional_t<s_damping_ok, Damping, integrate::no_damping>;
  using wall_type = boundary::wall<Space>;

  /// True when the law carries bonds (bond store, bond loop, breakage events).
  static constexpr bool has_bonds = contact::bonded_law<law_type>;
  /// True when the scene has walls.
  static constexpr bool has_walls = detail::walls_enabled<WallPolicy, s_walls_ok>::value;
  using bond_state = typename detail::bond_state_of<law_type, has_bonds>::type;

 private:
  static constexpr bool s_kernels_ok = contact::kernel::diagnose_kernels<law_type>();

 public:
  /// True when the contact loop can hand its pairs to the law's pair kernel
  /// (contact/kernel.hpp: the law's member pair_kernel, e.g. the two-pair SSE2 kernel of
  /// contact::linear in 2D, double); unbonded laws only. At run time it is used while
  /// vectorised() is on, the kernel applies() to the law and the energy ledger is off.
  static constexpr bool has_pair_kernel =
      s_kernels_ok && contact::kernel::has_pair_kernel<law_type> && !has_bonds;
  /// True when the bond loop can hand its bonds to the law's bond kernel (the law's member
  /// bond_kernel, e.g. the two-bond SSE2 kernel of contact::jiang_bond in 2D, double), under
  /// the same run-time rules.
  static constexpr bool has_bond_kernel =
      s_kernels_ok && has_bonds && contact::kernel::has_bond_kernel<law_type>;

  /// A scene with the given law parameters, damping and integrator.
  explicit simulation(const law_params& params = {}, damping_type damping = {},
                      integrator_type integrator = {})
      : m_law(params), m_damping(damping), m_integrator(std::move(integrator)) {
    m_damping.validate();
  }

  // ------------------------------------------------------------------ set-up

  /// Sets the detection domain. Particles outside it make the next rebuild throw. Without a
  /// domain the scene uses the bounding box of its particles.
  void set_domain(const box<Space>& b) {
    check::finite_vector("domain.lo", b.lo);
    check::finite_vector("domain.hi", b.hi);
    for (int d = 0; d < dim; ++d) {
      if (!(b.hi[d] > b.lo[d]))
        throw invalid_parameter("domain.hi[" + std::to_string(d) + "]", b.hi[d],
                                "> domain.lo[" + std::to_string(d) +
                                    "] (= " + std::to_string(b.lo[d]) + ")");
    }
    m_domain = b;
    m_domain_fixed = true;
    invalidate();
  }
  /// The detection domain (the automatic one after the first rebuild if none was set).
  const box<Space>& domain() const noexcept { return m_domain; }

  /// Adds a particle of radius r (m) and density rho (kg/m^3); returns its stable id.
  /// \throws invalid_parameter for non-positive radius or density, or non-finite state.
  particle_id add_particle(const vec& x, scalar radius, scalar density, const vec& v = vec::Zero(),
                           const angvel& w = geom::zero_angvel<Space>()) {
    check::positive("particle.radius", radius);
    check::positive("particle.density", density);
    const scalar m = particle_store<Space>::mass_of(radius, density);
    return add_particle_with_mass(x, radius, m, particle_store<Space>::inertia_of(radius, m), v, w);
  }
  /// Adds a particle with explicit mass (kg) and moment of inertia (kg m^2).
  particle_id add_particle_with_mass(const vec& x, scalar radius, scalar mass, scalar inertia,
                                     const vec& v = vec::Zero(),
                                     const angvel& w = geom::zero_angvel<Space>()) {
    const particle_id id = m_particles.add(x, radius, mass, inertia, v, w);
    invalidate();
    return id;
  }
  /// Removes the particles for which pred(slot) is true; their contacts and bonds go too.
  template <class Pred>
  std::size_t remove_particles(Pred&& pred) {
    const std::size_t n = m_particles.remove_if(std::forward<Pred>(pred));
    if (n > 0) {
      if constexpr (has_bonds)
        m_bonds.refresh_slots([&](particle_id id) { return m_particles.slot_of(id); });
      invalidate();
    }
    return n;
  }
  /// The particles. After moving particles or changing radii by hand, call invalidate().
  particle_store<Space>& particles() noexcept { return m_particles; }
  const particle_store<Space>& particles() const noexcept { return m_particles; }
  /// Marks contacts and forces stale: the next step rebuilds detection and re-evaluates
  /// forces without advancing the contact history.
  void invalidate() noexcept {
    m_needs_rebuild = true;
    m_forces_valid = false;
  }

  /// Adds a wall; returns its index.
  std::size_t add_wall(const wall_type& w) requires has_walls {
    w.validate();
    m_walls.push_back(w);
    invalidate();
    return m_walls.size() - 1;
  }
  /// Removes wall k (later walls shift down by one); the other walls keep their contacts.
  void remove_wall(std::size_t k) requires has_walls {
    if (k >= m_walls.size())
      throw invalid_parameter("wall index", static_cast<double>(k),
                              "[0, " + std::to_string(m_walls.size()) + ")");
    m_walls.erase(m_walls.begin() + static_cast<std::ptrdiff_t>(k));
    std::vector<pair_candidate> kept;
    std::vector<contact_state> states;
    const auto& keys = m_wall_contacts.keys();
    for (std::size_t c = 0; c < keys.size(); ++c) {
      if (keys[c].lo == k) continue;
      pair_key nk = keys[c];
      if (nk.lo > k) --nk.lo;
      kept.push_back({nk, m_wall_contacts.slots_i()[c], m_wall_contacts.slots_j()[c]});
      states.push_back(m_wall_contacts.state(c));
    }
    m_wall_contacts.clear();
    m_wall_contacts.merge(kept);
    for (std::size_t c = 0; c < kept.size(); ++c) m_wall_contacts.set_state(c, states[c]);
    invalidate();
  }
  /// Wall k.
  wall_type& wall(std::size_t k) requires has_walls { return m_walls.at(k); }
  const wall_type& wall(std::size_t k) const requires has_walls { return m_walls.at(k); }
  /// All walls.
  std::vector<wall_type>& walls() requires has_walls { return m_walls; }
  const std::vector<wall_type>& walls() const requires has_walls { return m_walls; }

  /// Body force per unit mass (m/s^2), acting on the physical mass.
  void set_gravity(const vec& g) {
    check::finite_vector("gravity", g);
    m_gravity = g;
    m_forces_valid = false;
  }
  /// Current gravity (m/s^2).
  const vec& gravity() const noexcept { return m_gravity; }

  /// Applies a constant external force (N) and torque (N m) to particle \p id, added at every
  /// force evaluation until changed or cleared. Replaces an earlier load on the same particle.
  void apply_load(particle_id id, const vec& force,
                  const angvel& torque = geom::zero_angvel<Space>()) {
    if (m_particles.slot_of(id) == npos32)
      throw invalid_parameter("apply_load.id", id, "the id of an existing particle");
    check::finite_vector("apply_load.force", force);
    check::finite_vector("apply_load.torque", torque);
    for (auto& l : m_loads) {
      if (l.id == id) {
        l.force = force;
        l.torque = torque;
        m_forces_valid = false;
        return;
      }
    }
    m_loads.push_back({id, force, torque});
    m_forces_valid = false;
  }
  /// Removes every external load.
  void clear_loads() noexcept {
    m_loads.clear();
    m_forces_valid = false;
  }
  /// The external loads (particle id, force, torque).
  struct load {
    particle_id id;  ///< loaded particle
    vec force;       ///< force (N)
    angvel torque;   ///< torque (N m)
  };
  const std::vector<load>& loads() const noexcept { return m_loads; }

  /// The contact law.
  const law_type& law() const noexcept { return m_law; }
  /// Replaces the law parameters (validated).
  void set_law_params(const law_params& p) {
    m_law = law_type(p);
    m_forces_valid = false;
  }
  /// The damping policy (its parameters may be changed between steps; validate() is called).
  const damping_type& damping() const noexcept { return m_damping; }
  /// Replaces the damping policy.
  void set_damping(const damping_type& d) {
    d.validate();
    m_damping = d;
    m_forces_valid = false;
  }
  /// The integrator.
  integrator_type& integrator() noexcept { return m_integrator; }

  // ------------------------------------------------------------------ bonds

  /// Installs a bond, with stress-free reference geometry, at every pair whose gap is at
  /// most gap_tolerance (m) (0: touching pairs only). Already bonded pairs are kept. Returns
  /// the number of new bonds.
  std::size_t install_bonds(scalar gap_tolerance = 0) requires has_bonds {
    check::non_negative("install_bonds.gap_tolerance", gap_tolerance);
    m_pairs.clear();
    prepare_domain();
    // The detectors keep pairs strictly closer than r_a + r_b + skin: search a little wider so
    // that exactly touching pairs are found at gap_tolerance = 0; the test below decides, and
    // accepts gaps of a few rounding errors (a touching lattice built with sqrt(3)).
    const scalar slack = scalar(16) * std::numeric_limits<scalar>::epsilon();
    m_detector.find_pairs(m_particles, m_domain,
                          gap_tolerance * scalar(1.0001) + scalar(1e-6) * m_particles.min_radius(),
                          m_pairs);
    std::vector<pair_candidate> bonded;
    std::vector<bond_state> states;
    const auto& x = m_particles.positions();
    const auto& r = m_particles.radii();
    const auto& ids = m_particles.ids();
    for (const auto& p : m_pairs) {
      const vec dx = x[p.b] - x[p.a];
      const scalar d = dx.norm();
      const scalar rs = r[p.a] + r[p.b];
      if (d - rs > gap_tolerance + slack * rs) continue;
      bonded.push_back(candidate_of(p.a, p.b, ids));
      const auto& c = bonded.back();
      states.push_back(m_law.install(geometry(c.slot_i, c.slot_j)));
    }
    const std::size_t added = m_bonds.insert(bonded, states);
    invalidate();
    return added;
  }
  /// Installs one bond between two particles, whatever their distance.
  bool install_bond(particle_id a, particle_id b) requires has_bonds {
    const slot_index sa = m_particles.slot_of(a), sb = m_particles.slot_of(b);
    if (sa == npos32)
      throw invalid_parameter("install_bond.a", a, "the id of an existing particle");
    if (sb == npos32 || a == b)
      throw invalid_parameter("install_bond.b", b, "the id of another existing particle");
    const pair_candidate c = candidate_of(sa, sb, m_particles.ids());
    const std::vector<pair_candidate> one{c};
    const std::vector<bond_state> st{m_law.install(geometry(c.slot_i, c.slot_j))};
    const bool added = m_bonds.insert(one, st) == 1;
    invalidate();
    return added;
  }
  /// The intact bonds.
  const bond_store<bond_state>& bonds() const requires has_bonds { return m_bonds; }
  /// Number of intact bonds (0 for a law without bonds).
  std::size_t bond_count() const noexcept {
    if constexpr (has_bonds) return m_bonds.size();
    return 0;
  }
  /// Breakage events so far.
  const event_log<Space>& events() const noexcept { return m_events; }
  /// Forgets the breakage events recorded so far (the bonds stay broken).
  void clear_events() noexcept { m_events.clear(); }

  // ------------------------------------------------------------------ time step

  /// Critical time step (s) of the current configuration: a Gershgorin bound of the largest
  /// eigenfrequency of the stiffness matrix, built from every touching contact and bond
  /// (normal, tangential with the rotation coupling, rolling) and, for particles without a
  /// contact, one contact with an identical partner; dt_c = 2/omega_max, reduced by
  /// sqrt(1 + zeta^2) - zeta for dashpots of damping ratio zeta. See docs/conventions.md.
  scalar critical_time_step() {
    if (m_needs_rebuild) rebuild();
    return estimate_critical_step().dt;
  }
  /// Sets the time step (s).
  /// \throws invalid_parameter if dt <= 0, or dt exceeds the critical-step estimate without
  /// time_step_check::allow_above_critical.
  void set_time_step(scalar dt, time_step_check chk = time_step_check::checked) {
    check::positive("time_step", dt);
    // Always estimate: the instability guard suggests safety x this estimate, also for a step
    // set above it on purpose.
    const scalar crit = critical_time_step();
    if (chk == time_step_check::checked) {
      if (dt > crit) {
        std::ostringstream os;
        os.precision(6);
        os << "(0, " << crit
           << "] s (the critical-step estimate); pass time_step_check::allow_above_critical "
              "to override";
        throw invalid_parameter("time_step", dt, os.str());
      }
    }
    m_dt = dt;
  }
  /// Sets the time step to safety x the critical-step estimate; returns it.
  /// \throws invalid_parameter when the estimate is not finite: a scene with no free particle
  ///         (empty, or every particle fixed) has no critical step; set one with
  ///         set_time_step().
  scalar set_time_step_from_critical(scalar safety = scalar(0.5)) {
    check::in_closed("time_step_safety", safety, 1e-9, 1.0);
    const scalar crit = critical_time_step();
    if (!(std::isfinite(crit) && crit > 0)) {
      std::ostringstream os;
      os << "finite and > 0, but none of the scene's " << m_particles.size()
         << " particles is free to move (an empty scene, or every particle fixed): add free "
            "particles first, or set the step with set_time_step(dt)";
      throw invalid_parameter("critical time step estimate (s)", static_cast<double>(crit),
                              os.str());
    }
    m_safety = safety;
    m_dt = safety * crit;
    return m_dt;
  }
  /// Current time step (s), 0 until set.
  scalar time_step() const noexcept { return m_dt; }
  /// Simulated time (s).
  double time() const noexcept { return m_time; }
  /// Number of steps taken.
  std::uint64_t step_count() const noexcept { return m_step; }

  // ------------------------------------------------------------------ settings

  /// Verlet skin (m): pairs closer than r_a + r_b + skin are candidates; detection is rebuilt
  /// when some particle may have moved by more than skin/2. Default: 0.3 x smallest radius.
  void set_skin(scalar s) {
    check::positive("skin", s);
    m_skin = s;
    m_skin_auto = false;
    m_needs_rebuild = true;
  }
  /// Current skin (m).
  scalar skin() const noexcept { return m_skin; }
  /// Density scaling (>= 1 for quasi-static runs): inertial masses become factor x physical.
  void set_density_scaling(scalar factor) {
    m_particles.set_mass_scale(factor);
    m_forces_valid = false;
  }
  /// Number of threads of the force loop and of the per-particle passes (integration,
  /// force initialisation; 1 unless compiled with OpenMP). The trajectory is the same bits
  /// for any thread count and any split of the work (thread_shares()) where the compiler
  /// forms no fused multiply-add (generic x86-64 builds; with -march=native to rounding);
  /// with the energy ledger on, its sums are per thread and agree to rounding.
  void set_threads(int n) {
#if LITHODEM_HAS_OPENMP
    if (n < 1) throw invalid_parameter("threads", n, ">= 1");
#else
    if (n != 1) throw invalid_parameter("threads", n, "1 (lithodem was compiled without OpenMP)");
#endif
    m_threads = n;
    // A detector that can search on several threads (detect::cell_grid) gets the same count.
    if constexpr (requires(detector_type & d) { d.set_threads(1); }) m_detector.set_threads(n);
  }
  /// Number of threads of the force loop and of the per-particle passes.
  int threads() const noexcept { return m_threads; }
  /// Lets the contact and bond loops use their two-pair SSE2 kernels where they apply
  /// (has_pair_kernel, has_bond_kernel; on by default). The kernels compute the scalar path's
  /// IEEE operations in the same order: switching them off changes no bit of the trajectory
  /// (in builds that do not contract a x b + c into fused multiply-adds), only the speed.
  void set_vectorised(bool on) noexcept { m_vectorised = on; }
  /// True when the two-pair kernels may be used (see set_vectorised()).
  bool vectorised() const noexcept { return m_vectorised; }
  /// Instability guard: a particle moving more than displacement_ratio x the smallest radius
  /// in one step, or an overlap above overlap_ratio x the smaller radius, stops the run.
  void set_guard(scalar displacement_ratio, scalar overlap_ratio) {
    check::positive("guard.displacement_ratio", displacement_ratio);
    check::positive("guard.overlap_ratio", overlap_ratio);
    m_guard_disp = displacement_ratio;
    m_guard_overlap = overlap_ratio;
  }
  /// Precision check: every detection rebuild throws domain_error when the spacing of the
  /// scalar at the particle farthest from the origin, epsilon x max |x_d|, exceeds ratio x the
  /// smallest radius. The default, 1e-4, resolves a contact overlap of 1 % of a radius to 1 %:
  /// in float it allows coordinates up to about 840 x the smallest radius, in double about
  /// 4.5e11 x. +infinity turns the check off. See docs/stability.md.
  /// \throws invalid_parameter unless ratio > 0.
  void set_precision_limit(scalar ratio) {
    if (!(ratio > 0))
      throw invalid_parameter("precision_limit", static_cast<double>(ratio),
                              "> 0 (+infinity turns the check off)");
    m_precision_limit = ratio;
  }
  /// The precision limit (see set_precision_limit()).
  scalar precision_limit() const noexcept { return m_precision_limit; }

  /// Starts (or restarts) the energy ledger: accumulated terms reset, reference = balance now.
  void enable_energy_ledger(bool on = true) {
    m_track = on;
    m_acc = {};
    if (on) {
      if (!m_forces_valid) evaluate_initial_forces();
      m_acc.reference = 0;
      m_acc.reference = energy().balance();
    }
  }
  /// True while the energy ledger is accumulating.
  bool energy_ledger_enabled() const noexcept { return m_track; }
  /// The energy ledger now (kinetic and elastic terms computed on the spot).
  energy_ledger energy() { return state_measures<simulation>::energy(*this); }

  // ------------------------------------------------------------------ running

  /// Advances one time step with the integrator.
  void step() {
    static_assert(integrate::integrator_steps<integrator_type, step_view<simulation>>,
                  "integrator: needs 'template <class System> void step(System& sys)' (see "
                  "integrate/concepts.hpp for the system interface)");
    if constexpr (integrate::integrator_steps<integrator_type, step_view<simulation>>) {
      step_view<simulation> view(*this);
      m_integrator.step(view);
    }
  }
  /// Advances n steps.
  void run(std::uint64_t n) {
    for (std::uint64_t k = 0; k < n; ++k) step();
  }
  /// Advances n steps, calling observer(*this) after each.
  template <class Observer>
  void run(std::uint64_t n, Observer&& observer) {
    for (std::uint64_t k = 0; k < n; ++k) {
      step();
      observer(*this);
    }
  }

  /// The contact store (candidate pairs of the last rebuild and their states).
  const contact_store<contact_state>& contacts() const noexcept { return m_contacts; }
  /// The wall-contact store (keys: lo = wall index, hi = particle id).
  const contact_store<contact_state>& wall_contacts() const requires has_walls {
    return m_wall_contacts;
  }
  /// Number of touching particle pairs (bonded ones included) at the last force evaluation.
  std::size_t touching_contacts() const noexcept { return m_touching; }
  /// Number of detection rebuilds so far.
  std::uint64_t rebuild_count() const noexcept { return m_rebuilds; }
  /// Each thread's share of the last multi-thread force pass (fractions of the contacts,
  /// bonds and particles, summing to 1; empty before one). Unless fixed (set_thread_shares)
  /// or the energy ledger is on (even shares), the shares follow the threads' measured
  /// speeds. The forces do not depend on them: a team adds each particle's pair forces in
  /// the one-thread order, so results are the same bits for any shares and thread count.
  std::vector<double> thread_shares() const { return m_team.shares(); }
  /// Particles whose pair forces the last multi-thread force pass gathered from the pair
  /// records because their pairs lie in more than one thread's share (0 after a one-thread
  /// pass). A diagnostic of particle order: with ids that follow space (as sample
  /// preparation numbers them) a band of a few rows at each boundary, with ids scattered
  /// over space nearly every particle (correct, slower).
  std::size_t shared_particles() const noexcept { return m_team_pass ? m_team.shared_count() : 0; }
  /// Fixes the threads' shares of the force pass and of the per-particle passes (one
  /// positive weight per thread, normalised; used while the team has that many threads), or,
  /// given an empty vector, returns to shares that follow the measured speeds (the default).
  void set_thread_shares(std::vector<double> shares) {
    for (std::size_t t = 0; t < shares.size(); ++t) {
      if (!(shares[t] > 0) || !std::isfinite(shares[t]))
        throw invalid_parameter("thread_shares[" + std::to_string(t) + "]", shares[t],
                                "finite and > 0");
    }
    m_team.fix_shares(std::move(shares));  // replan at the next pass
  }
  /// Mean contact force magnitude (N) over touching contacts, bonds and wall contacts, from
  /// the current state (the laws are evaluated without advancing their history).
  double mean_contact_force() { return state_measures<simulation>::mean_contact_force(*this); }
  /// PFC's mechanical ratio: mean magnitude of the particles' resultant forces (last force
  /// evaluation) over the mean contact force. Tends to 0 at static equilibrium; particles
  /// without contacts (rattlers) carry no resultant force without gravity and so do not hold
  /// it up, unlike a kinetic-energy criterion. Returns 0 when nothing touches and nothing is
  /// pushed, +infinity when resultant forces act but no contact force does.
  double mechanical_ratio() {
    if (!m_forces_valid) evaluate_initial_forces();
    const auto& f = m_particles.forces();
    double sum = 0;
    for (std::size_t s = 0; s < m_particles.size(); ++s) sum += static_cast<double>(f[s].norm());
    const double mean_f =
        m_particles.size() > 0 ? sum / static_cast<double>(m_particles.size()) : 0.0;
    const double mean_c = mean_contact_force();
    if (mean_c > 0) return mean_f / mean_c;
    // No contact force to compare with: at rest only if nothing is pushed either (a pair
    // whose dashpot cancels its spring must not count as equilibrium).
    return mean_f > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  }

  /// Brings the contact store up to date with the current positions now.
  void update_contacts() {
    if (m_needs_rebuild) rebuild();
  }

  /// Geometry of the pair (slot_i, slot_j) at the current positions (i must be the smaller id).
  contact::pair_geometry<Space> geometry(slot_index i, slot_index j) const {
    const auto& x = m_particles.positions();
    const vec dx = x[j] - x[i];
    const scalar d = dx.norm();
    return make_geometry(i, j, dx, d);
  }

  // ------------------------------------------------------------------ integrator protocol
  // Private: the scene hands its integrator a step_view (scene/step_view.hpp), which forwards
  // these calls; users of the scene do not see them.

 private:
  friend class step_view<simulation>;

  // The calls are documented on step_view; the passes run in particle_pass, force_pass and
  // packed_state.
  void begin_step() {
    if (!(m_dt > 0 && std::isfinite(m_dt)))
      throw invalid_parameter("time_step", m_dt,
                              "finite and > 0: call set_time_step() or "
                              "set_time_step_from_critical() first");
    if constexpr (has_walls) {
      // Walls may be reconfigured through wall(k) between steps (servo set-up): check them.
      for (const auto& w : m_walls) w.validate();
    }
    if (!m_forces_valid) evaluate_initial_forces();
  }
  void kick(scalar h) { particle_pass<simulation>::kick(*this, h); }
  void drift(scalar h) { particle_pass<simulation>::drift(*this, h); }
  // The same operations on each particle in the same order as kick(hk), drift(hd): the same
  // bits, one pass.
  void kick_drift(scalar hk, scalar hd) { particle_pass<simulation>::kick_drift(*this, hk, hd); }
  void evaluate_forces() {
    compute_forces<true>(m_dt, scalar(0));
    m_forces_valid = true;
  }
  // evaluate_forces() then kick(h), the same bits: a thread team kicks its particle blocks
  // inside the force pass (after their damping), one parallel region fewer per step.
  void evaluate_forces_and_kick(scalar h) {
    const bool kicked = compute_forces<true>(m_dt, scalar(0), h);
    m_forces_valid = true;
    if (!kicked) kick(h);
  }
  void end_step() {
    m_time += static_cast<double>(m_dt);
    ++m_step;
    update_servos();
  }
  std::size_t state_size() const noexcept { return packed_state<simulation>::state_size(*this); }
  template <class Vector>
  void pack_state(Vector& y) const {
    packed_state<simulation>::pack_state(*this, y);
  }
  template <class Vector>
  void unpack_state(const Vector& y) {
    packed_state<simulation>::unpack_state(*this, y);
  }
  // Incremental springs see the motion of the last `offset` seconds; walls sit at their
  // committed position plus velocity x offset; nothing is committed.
  void evaluate_trial_forces(scalar offset) { compute_forces<false>(offset, offset); }
  template <class Vector>
  void state_derivative(Vector& dydt) const {
    packed_state<simulation>::state_derivative(*this, dydt);
  }
  template <class Vector>
  void finish_external_step(const Vector& y0, scalar h) {
    packed_state<simulation>::finish_external_step(*this, y0, h);
  }

 public:
  // ------------------------------------------------------------------ checkpoint

  /// Visits the complete dynamic state (checkpointing; io/checkpoint.hpp). The visitor has
  /// `array(name, std::vector<T>&)` and `value(name, T&)`.
  template <class Visitor>
  void visit_state(Visitor& v) {
    state_visit<simulation>::visit(*this, v);
  }

 private:
  // The scene's parts, each a friend reaching the stores below (docs/architecture.md); named
  // in full, since a friend declared by its plain name here would be a new template of this
  // inline namespace.
  template <class>
  friend struct lithodem::particle_pass;
  template <class>
  friend struct lithodem::force_pass;
  template <class>
  friend struct lithodem::commit_pass;
  template <class>
  friend struct lithodem::instability_guard;
  template <class>
  friend struct lithodem::detection_refresh;
  template <class>
  friend struct lithodem::packed_state;
  template <class>
  friend struct lithodem::state_visit;
  template <class>
  friend struct lithodem::state_measures;
  template <class>
  friend struct lithodem::critical_step_of;
  template <class>
  friend struct lithodem::wall_motion;

  using pass_acc = force_acc<Space>;
  using motion_partial = lithodem::motion_partial<scalar>;
  using wall_record = lithodem::wall_record<Space>;
  using action = pair_action<Space, law_type>;

  static pair_candidate candidate_of(slot_index a, slot_index b,
                                     const std::vector<particle_id>& ids) {
    return ids[a] < ids[b] ? pair_candidate{pair_key{ids[a], ids[b]}, a, b}
                           : pair_candidate{pair_key{ids[b], ids[a]}, b, a};
  }

  LITHODEM_ALWAYS_INLINE contact::pair_geometry<Space> make_geometry(slot_index i, slot_index j,
                                                                     const vec& dx,
                                                                     scalar d) const {
    const auto& r = m_particles.radii();
    const auto& im = m_particles.inverse_inertial_masses();
    return action::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
  }

  LITHODEM_ALWAYS_INLINE contact::pair_kinematics<Space> make_kinematics(
      slot_index i, slot_index j, const contact::pair_geometry<Space>& g) const {
    const auto& v = m_particles.velocities();
    const auto& w = m_particles.omegas();
    return action::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
  }

  contact::pair_geometry<Space> wall_geometry(const wall_type& wl, slot_index i,
                                              scalar offset) const {
    return action::wall_geometry(m_particles, wl, i, offset);
  }

  // One evaluation of the forces (scene/force_pass.hpp), committed (Commit) or trial. dt: time
  // over which incremental springs advance (0 for a re-evaluation without motion); offset:
  // wall position offset (trial). kick_h > 0: a team also kicks its blocks by kick_h after
  // their damping where it can (returns true then; the caller kicks otherwise).
  template <bool Commit>
  bool compute_forces(scalar dt, scalar offset, scalar kick_h = scalar(0)) {
    return force_pass<simulation>::template run<Commit>(*this, dt, offset, kick_h);
  }

  void update_servos() { wall_motion<simulation>::update_servos(*this); }

  void evaluate_initial_forces() {
    compute_forces<true>(scalar(0), scalar(0));
    m_forces_valid = true;
  }

  // Detection (scene/detection_refresh.hpp).
  void prepare_domain() { detection_refresh<simulation>::prepare_domain(*this); }
  void rebuild() { detection_refresh<simulation>::rebuild(*this); }
  void relink_bonds() { detection_refresh<simulation>::relink_bonds(*this); }
  // (scene/critical_step.hpp).
  typename critical_step_estimate<Space>::result estimate_critical_step() {
    return critical_step_of<simulation>::estimate(*this);
  }

  law_type m_law;
  detector_type m_detector;
  LITHODEM_NO_UNIQUE_ADDRESS damping_type m_damping;
  integrator_type m_integrator;
  particle_store<Space> m_particles;
  contact_store<contact_state> m_contacts;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<bond_store<bond_state>, has_bonds> m_bonds;
  std::vector<std::uint32_t> m_bond_contact, m_contact_bond;
  event_log<Space> m_events;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<std::vector<wall_type>, has_walls> m_walls;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<contact_store<contact_state>, has_walls> m_wall_contacts;

  box<Space> m_domain;
  bool m_domain_fixed = false;
  vec m_gravity = vec::Zero();
  std::vector<load> m_loads;
  scalar m_dt = 0;
  scalar m_safety = scalar(0.5);
  double m_time = 0;
  std::uint64_t m_step = 0;
  scalar m_skin = 0;
  bool m_skin_auto = true;
  scalar m_disp_accum = 0;
  scalar m_wall_disp_accum = 0;
  scalar m_last_vmax = 0;
  scalar m_last_critical = 0;
  scalar m_r_min = 0;
  bool m_needs_rebuild = true;
  bool m_forces_valid = false;
  std::size_t m_touching = 0;
  std::uint64_t m_rebuilds = 0;
  int m_threads = 1;
  bool m_vectorised = true;
  int m_particle_team = 1;  // blocks of the last per-particle pass (for_particles)
  std::vector<motion_partial> m_motion_part;
  bool m_track = false;
  energy_ledger m_acc;
  scalar m_guard_disp = scalar(0.5);
  scalar m_guard_overlap = scalar(0.5);
  scalar m_precision_limit = scalar(1e-4);

  std::vector<detect::slot_pair> m_pairs;
  std::vector<pair_candidate> m_candidates;
  candidate_sorter m_sort;
  std::vector<pass_acc> m_acc_t = std::vector<pass_acc>(1);
  // A team's force pass (compute_forces): its plan (scene/thread_team.hpp) and the wall
  // records (none in a scene without walls).
  thread_team<Space> m_team;
  LITHODEM_NO_UNIQUE_ADDRESS detail::maybe<std::vector<wall_record>, has_walls> m_wall_rec;
  bool m_team_pass = false;
  std::uint64_t m_topology = 0;  // changes of the pair stores' slots (thread_team::plan)
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
// ---- end include/lithodem/scene/simulation.hpp

// ---- begin include/lithodem/sample/consolidation.hpp
/// \file consolidation.hpp
/// \brief Vertical consolidation of a 2D packing between servo-controlled top and bottom
/// walls, with fixed lateral walls, followed by bond installation at the contacts.
///
/// The paper (section 3.2): "Bonds were subsequently assigned to the contacts during the
/// vertical consolidation process, in which a vertical stress of 529 kPa was applied by moving
/// top and bottom rigid walls towards each other." consolidate() loads the packing into a
/// scene of the test's own contact law (so the overlaps correspond to the real stiffness),
/// servo-controls both walls to the target stress until the stress is within tolerance and
/// the sample is at rest, then installs stress-free bonds at every contact (gap <= tolerance)
/// when the law carries bonds. The walls stay in place; a laboratory test decides what to do
/// with them next.
#ifndef LITHODEM_SAMPLE_CONSOLIDATION_HPP
#define LITHODEM_SAMPLE_CONSOLIDATION_HPP

// ---- begin include/lithodem/sample/equilibrate.hpp
/// \file equilibrate.hpp
/// \brief Runs a scene until it is at rest: PFC's mechanical ratio (mean resultant force over
/// mean contact force) falls below a tolerance, checked every few hundred steps.
#ifndef LITHODEM_SAMPLE_EQUILIBRATE_HPP
#define LITHODEM_SAMPLE_EQUILIBRATE_HPP


#include <cstdint>

namespace lithodem::sample {

/// When a scene counts as at rest.
struct rest_criterion {
  double mechanical_ratio = 1e-3;     ///< mean resultant / mean contact force below this
  std::uint64_t check_every = 200;    ///< steps between checks
  std::uint64_t max_steps = 2000000;  ///< give up after this many steps
};

/// Result of equilibrate().
struct rest_result {
  bool at_rest = false;         ///< the criterion was met
  std::uint64_t steps = 0;      ///< steps taken
  double mechanical_ratio = 0;  ///< mechanical ratio at the end
};

/// Steps the scene until its mechanical ratio < criterion.mechanical_ratio or max_steps is
/// reached. A scene without contacts never counts as at rest.
template <class Sim>
rest_result equilibrate(Sim& sim, const rest_criterion& c = {}) {
  if (c.check_every == 0) throw invalid_parameter("rest_criterion.check_every", 0, ">= 1");
  check::positive("rest_criterion.mechanical_ratio", c.mechanical_ratio);
  rest_result r;
  while (r.steps < c.max_steps) {
    sim.run(c.check_every);
    r.steps += c.check_every;
    r.mechanical_ratio = sim.mechanical_ratio();
    if (sim.touching_contacts() > 0 && r.mechanical_ratio < c.mechanical_ratio) {
      r.at_rest = true;
      break;
    }
  }
  return r;
}

}  // namespace lithodem::sample

#endif
// ---- end include/lithodem/sample/equilibrate.hpp
// ---- begin include/lithodem/sample/packing.hpp
/// \file packing.hpp
/// \brief A packing: particle centres and radii inside a rectangular sample region.
///
/// The plain data a preparation method produces and a laboratory test starts from. It holds
/// no contact or bond state; a prepared, consolidated and bonded sample is saved as a
/// simulation checkpoint (io/checkpoint.hpp) instead.
#ifndef LITHODEM_SAMPLE_PACKING_HPP
#define LITHODEM_SAMPLE_PACKING_HPP


#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <utility>
#include <vector>

namespace lithodem::sample {

/// Particle centres (m), radii (m) and the sample region they fill.
template <class Space>
struct packing {
  using vec = typename Space::vec;
  std::vector<vec> positions;  ///< centres (m)
  std::vector<double> radii;   ///< radii (m)
  box<Space> region;           ///< the sample's rectangle (2D) or box (3D) (m)
  double density = 2700;       ///< particle density (kg/m^3)

  /// Number of particles.
  std::size_t size() const noexcept { return radii.size(); }

  /// Total solid area (2D) or volume (3D) (m^2 or m^3).
  double solid_measure() const noexcept {
    double a = 0;
    for (double r : radii)
      a += Space::dim == 2 ? std::numbers::pi * r * r : 4.0 / 3.0 * std::numbers::pi * r * r * r;
    return a;
  }
  /// Porosity of the region: 1 - solid / region measure.
  double porosity() const noexcept {
    const auto e = region.extent();
    double m = 1;
    for (int d = 0; d < Space::dim; ++d) m *= static_cast<double>(e[d]);
    return 1.0 - solid_measure() / m;
  }
  /// Void ratio of the region: voids / solids.
  double void_ratio() const noexcept {
    const double n = porosity();
    return n / (1.0 - n);
  }
};

/// Adds every particle of a packing to a simulation (at rest, with the packing's density).
template <class Sim, class Space = typename Sim::space_type>
void add_to(Sim& sim, const packing<Space>& p) {
  using scalar = typename Space::scalar;
  for (std::size_t k = 0; k < p.size(); ++k)
    sim.add_particle(p.positions[k], static_cast<scalar>(p.radii[k]),
                     static_cast<scalar>(p.density));
}

/// The packing of a simulation's current particles within a region.
template <class Sim, class Space = typename Sim::space_type>
packing<Space> packing_of(const Sim& sim, const box<Space>& region, double density) {
  packing<Space> p;
  p.region = region;
  p.density = density;
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  p.positions.assign(x.begin(), x.end());
  p.radii.assign(r.begin(), r.end());
  return p;
}

/// The largest overlap of a 2D packing, as a fraction of the smaller radius of the pair: over
/// every two discs (r_a + r_b - distance) / min(r_a, r_b), and over every disc and each side
/// of the region (r - distance to the side) / r; 0 when nothing overlaps. A measure of how
/// far a soft packing is pressed beyond touching (the scene's overlap guard stops a run at
/// 0.5 by default). Discs are bucketed in cells of the largest diameter, so the cost is
/// linear in the number of discs.
inline double max_overlap_ratio(const packing<dim2>& p) {
  if (p.size() == 0) return 0;
  const double r_max = *std::max_element(p.radii.begin(), p.radii.end());
  const auto lo = p.region.lo;
  const auto ext = p.region.extent();
  double worst = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double r = p.radii[k];
    for (int d = 0; d < 2; ++d) {
      const double x = static_cast<double>(p.positions[k][d]);
      worst = std::max(worst, (r - (x - static_cast<double>(lo[d]))) / r);
      worst = std::max(worst, (r - (static_cast<double>(lo[d] + ext[d]) - x)) / r);
    }
  }
  const double cell = 2 * r_max;
  double x_min = static_cast<double>(p.positions[0][0]),
         y_min = static_cast<double>(p.positions[0][1]);
  double x_max = x_min, y_max = y_min;
  for (const auto& x : p.positions) {
    x_min = std::min(x_min, static_cast<double>(x[0]));
    x_max = std::max(x_max, static_cast<double>(x[0]));
    y_min = std::min(y_min, static_cast<double>(x[1]));
    y_max = std::max(y_max, static_cast<double>(x[1]));
  }
  const std::size_t nx = static_cast<std::size_t>((x_max - x_min) / cell) + 1;
  const std::size_t ny = static_cast<std::size_t>((y_max - y_min) / cell) + 1;
  std::vector<std::vector<std::size_t>> grid(nx * ny);
  auto cell_of = [&](std::size_t k) {
    const auto i =
        static_cast<std::size_t>((static_cast<double>(p.positions[k][0]) - x_min) / cell);
    const auto j =
        static_cast<std::size_t>((static_cast<double>(p.positions[k][1]) - y_min) / cell);
    return std::pair<std::size_t, std::size_t>{std::min(i, nx - 1), std::min(j, ny - 1)};
  };
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto [i, j] = cell_of(k);
    grid[j * nx + i].push_back(k);
  }
  for (std::size_t a = 0; a < p.size(); ++a) {
    const auto [i, j] = cell_of(a);
    for (std::size_t jj = j > 0 ? j - 1 : 0; jj <= std::min(ny - 1, j + 1); ++jj)
      for (std::size_t ii = i > 0 ? i - 1 : 0; ii <= std::min(nx - 1, i + 1); ++ii)
        for (std::size_t b : grid[jj * nx + ii]) {
          if (b <= a) continue;
          const double d = static_cast<double>((p.positions[a] - p.positions[b]).norm());
          const double ov = p.radii[a] + p.radii[b] - d;
          if (ov > 0) worst = std::max(worst, ov / std::min(p.radii[a], p.radii[b]));
        }
  }
  return worst;
}

}  // namespace lithodem::sample

#endif
// ---- end include/lithodem/sample/packing.hpp
// ---- begin include/lithodem/sample/undercompaction.hpp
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

// ---- begin include/lithodem/sample/psd.hpp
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

// ---- begin include/lithodem/sample/random.hpp
/// \file random.hpp
/// \brief Random draws whose results the code below specifies: uniform doubles in [0, 1),
/// bounded integers and a shuffle, so that a seed gives the same sample with any compiler and
/// any standard library.
///
/// The std engines (std::mt19937, std::mt19937_64) are specified bit for bit by the standard;
/// the std distributions and std::shuffle are not (libstdc++ and libc++ give different
/// numbers from the same engine). Everything here is written out in terms of the engine's raw
/// output and integer or exact floating-point arithmetic only:
///
/// - the engine's output is taken as 64 bits: one call of a 64-bit engine, or two calls of a
///   32-bit engine (the first gives the high half);
/// - uniform_01: the top 53 of those bits times 2^-53, exact in IEEE double (every value is
///   a multiple of 2^-53 in [0, 1 - 2^-53]);
/// - uniform_below(n): rejection of the 64-bit values at or above the largest multiple of n,
///   then the remainder modulo n (no bias, no floating point);
/// - shuffle: Fisher-Yates from the last element down, element i swapped with
///   uniform_below(i + 1).
/// See docs/samples.md, "Random numbers".
#ifndef LITHODEM_SAMPLE_RANDOM_HPP
#define LITHODEM_SAMPLE_RANDOM_HPP

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <limits>
#include <utility>

namespace lithodem::sample {

/// 64 random bits from a std-style engine whose outputs span exactly [0, 2^32 - 1] or
/// [0, 2^64 - 1] (std::mt19937, std::mt19937_64).
template <class Rng>
std::uint64_t random_bits64(Rng& rng) {
  using result = typename Rng::result_type;
  static_assert(Rng::min() == 0, "random_bits64: the engine's min() must be 0");
  static_assert(Rng::max() == std::numeric_limits<std::uint64_t>::max() ||
                    Rng::max() == std::numeric_limits<std::uint32_t>::max(),
                "random_bits64: the engine's max() must be 2^32 - 1 or 2^64 - 1 "
                "(e.g. std::mt19937 or std::mt19937_64)");
  if constexpr (static_cast<std::uint64_t>(Rng::max()) ==
                std::numeric_limits<std::uint64_t>::max()) {
    return static_cast<std::uint64_t>(static_cast<result>(rng()));
  } else {
    const auto hi = static_cast<std::uint64_t>(static_cast<result>(rng()));
    const auto lo = static_cast<std::uint64_t>(static_cast<result>(rng()));
    return (hi << 32) | lo;
  }
}

/// A uniform double in [0, 1): the top 53 of 64 random bits times 2^-53 (exact).
template <class Rng>
double uniform_01(Rng& rng) {
  return static_cast<double>(random_bits64(rng) >> 11) * 0x1.0p-53;
}

/// A uniform integer in [0, n), n >= 1, without bias: 64-bit values at or above the largest
/// multiple of n are drawn again (at most half the draws for any n).
template <class Rng>
std::uint64_t uniform_below(Rng& rng, std::uint64_t n) {
  if (n <= 1) return 0;
  // 2^64 mod n, computed in 64 bits: (2^64 - n) mod n.
  const std::uint64_t excess = (std::uint64_t{0} - n) % n;
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - excess;  // inclusive
  std::uint64_t x = random_bits64(rng);
  while (x > limit) x = random_bits64(rng);
  return x % n;
}

/// Fisher-Yates shuffle of [first, last): for i from the last index down to 1, element i is
/// swapped with element uniform_below(i + 1).
template <class RandomIt, class Rng>
void shuffle(RandomIt first, RandomIt last, Rng& rng) {
  const auto n = static_cast<std::uint64_t>(std::distance(first, last));
  for (std::uint64_t i = n; i > 1; --i) {
    const std::uint64_t j = uniform_below(rng, i);
    if (j != i - 1) {
      using std::swap;
      swap(first[static_cast<std::ptrdiff_t>(i - 1)], first[static_cast<std::ptrdiff_t>(j)]);
    }
  }
}

}  // namespace lithodem::sample

#endif  // LITHODEM_SAMPLE_RANDOM_HPP
// ---- end include/lithodem/sample/random.hpp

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
// ---- end include/lithodem/sample/psd.hpp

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
// ---- end include/lithodem/sample/undercompaction.hpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace lithodem::sample {

/// Parameters of the vertical consolidation.
struct consolidation_params {
  double vertical_stress =
      529.0 * units::kPa;           ///< target vertical stress (Pa), the paper's 529 kPa
  double tolerance = 0.005;         ///< relative stress tolerance of top and bottom walls
  double relaxation = 0.2;          ///< servo relaxation factor (0, 1]
  double max_wall_step = 1e-5;      ///< servo speed limit: wall advance per step / smallest radius
  double isotropic_fraction = 0.1;  ///< stage 1 isotropic stress / vertical_stress, (0, 1]
  bool match_pressure = true;  ///< first bring the packing to stress/k_n in its generation scene
  /// Relative stress tolerance of that pressure matching, (0, 1). The consolidation stages
  /// set the final stress to `tolerance` anyway; a looser match (0.1) is many times faster
  /// near jamming (stress/k_n ~ 1e-6), where the walls creep to their target.
  double match_tolerance = 0.01;
  /// The matched stress over stage 1's target, in [1, 1e4]: the packing is handed over at
  /// this multiple of stage 1's stress and stage 1 unloads the rest with the real contacts.
  /// Near jamming the generation's low-friction packing rearranges under its walls, and
  /// matching it at stage 1's own stress (1) takes 5-10 times the steps of matching at 10 x
  /// (docs/samples.md, "Preparation time").
  double match_fraction = 10.0;
  /// Mechanical ratio below which the matched packing counts as at rest, (0, 1). Stage 1
  /// brings the handed-over packing to rest with the real contacts anyway (below
  /// `mechanical_ratio`), so the match may end earlier (lab::rock_sample_params: 1e-2).
  double match_mechanical_ratio = 1e-3;
  undercompaction_params generation;  ///< the generation scene (stiffness, friction, damping)
  double time_step_safety = 0.5;      ///< time step / critical-step estimate
  double bond_gap_tolerance = 0.0;    ///< bonds at pairs with gap <= this (m)
  std::uint64_t check_every = 200;    ///< steps between convergence checks
  std::uint64_t max_steps = 3000000;  ///< give up (throw) after this many steps
  double mechanical_ratio = 1e-3;     ///< at rest: mean resultant / mean contact force below this

  /// Throws invalid_parameter naming the first bad parameter.
  void validate() const {
    check::positive("consolidation.vertical_stress", vertical_stress);
    check::in_open("consolidation.tolerance", tolerance, 0.0, 1.0);
    check::in_closed("consolidation.relaxation", relaxation, 1e-6, 1.0);
    check::positive("consolidation.max_wall_step", max_wall_step);
    check::in_closed("consolidation.time_step_safety", time_step_safety, 1e-6, 1.0);
    check::non_negative("consolidation.bond_gap_tolerance", bond_gap_tolerance);
    if (check_every == 0) throw invalid_parameter("consolidation.check_every", 0, ">= 1");
    check::positive("consolidation.mechanical_ratio", mechanical_ratio);
    check::in_closed("consolidation.isotropic_fraction", isotropic_fraction, 1e-6, 1.0);
    check::in_open("consolidation.match_tolerance", match_tolerance, 0.0, 1.0);
    check::in_closed("consolidation.match_fraction", match_fraction, 1.0, 1e4);
    check::in_open("consolidation.match_mechanical_ratio", match_mechanical_ratio, 0.0, 1.0);
  }
};

/// Indices of the four walls consolidate() creates.
struct box_walls {
  std::size_t bottom = 0;  ///< floor, normal +y
  std::size_t top = 1;     ///< top wall, normal -y
  std::size_t left = 2;    ///< left wall, normal +x
  std::size_t right = 3;   ///< right wall, normal -x
};

/// Result of consolidate().
struct consolidation_result {
  box_walls walls;              ///< wall indices
  double top_stress = 0;        ///< final stress on the top wall (Pa)
  double bottom_stress = 0;     ///< final stress on the bottom wall (Pa)
  double lateral_stress = 0;    ///< mean final stress on the lateral walls (Pa)
  double width = 0;             ///< sample width between the lateral walls (m)
  double height = 0;            ///< sample height between the walls (m)
  std::size_t bonds = 0;        ///< bonds installed
  std::uint64_t steps = 0;      ///< time steps taken
  double mechanical_ratio = 0;  ///< mechanical ratio at the end
};

/// Consolidates \p p in the (empty) scene \p sim, then installs bonds if the law has them.
/// \throws lithodem::error if the stress does not converge within max_steps.
template <class Sim>
consolidation_result consolidate(Sim& sim, const packing<typename Sim::space_type>& p,
                                 const consolidation_params& c = {},
                                 const std::function<void(const std::string&)>& report = {}) {
  static_assert(Sim::dim == 2, "consolidate: 2D samples");
  static_assert(Sim::has_walls, "consolidate: the scene needs walls (boundary::rigid_walls)");
  c.validate();
  if (sim.particles().size() != 0)
    throw invalid_parameter("consolidate: particles already in the scene",
                            static_cast<double>(sim.particles().size()), "0 (an empty scene)");
  using vec = typename Sim::vec;
  using wall = typename Sim::wall_type;
  // The packing comes from a generation with softer contacts. Bring it, in that soft scene,
  // to the same dimensionless pressure stress / k_n as the target state, so that the real
  // stiffness turns it into (nearly) the target stress with the same contact network.
  // Without this step the hand-over starts tens of times above the target, and unloading
  // opens all but the strongest force chains, leaving floating particles.
  double kn_real = 0;
  {
    contact::pair_geometry<typename Sim::space_type> g{};
    const double r = 0.5 * (*std::min_element(p.radii.begin(), p.radii.end()) +
                            *std::max_element(p.radii.begin(), p.radii.end()));
    g.normal = vec::UnitX();
    g.distance = 2 * r;
    g.radius_i = g.radius_j = g.radius_common = g.radius_min = g.lever_i = g.lever_j = r;
    g.mass_eff = 1;
    kn_real = static_cast<double>(sim.law().stiffness(g).normal);
  }
  const packing<typename Sim::space_type> q =
      c.match_pressure
          ? compress_isotropic(p,
                               c.match_fraction * c.isotropic_fraction * c.vertical_stress *
                                   c.generation.stiffness / kn_real,
                               c.generation, c.match_mechanical_ratio, c.max_steps,
                               c.match_tolerance, report)
          : p;
  add_to(sim, q);
  const double W = q.region.extent()[0], H = q.region.extent()[1];
  const vec lo = q.region.lo;
  consolidation_result out;
  out.walls.bottom = sim.add_wall(wall::plane(lo, vec(0, 1)));
  out.walls.top = sim.add_wall(wall::plane(vec(lo[0], lo[1] + H), vec(0, -1)));
  out.walls.left = sim.add_wall(wall::plane(lo, vec(1, 0)));
  out.walls.right = sim.add_wall(wall::plane(vec(lo[0] + W, lo[1]), vec(-1, 0)));
  for (std::size_t k : {out.walls.bottom, out.walls.top}) {
    auto& w = sim.wall(k);
    w.control = boundary::wall_control::servo;
    w.relaxation = c.relaxation;
    w.area = W;
  }
  const double rmax = *std::max_element(q.radii.begin(), q.radii.end());
  sim.set_domain(box<typename Sim::space_type>{vec(lo[0] - 2 * rmax, lo[1] - 0.5 * H),
                                               vec(lo[0] + W + 2 * rmax, lo[1] + 1.5 * H)});
  sim.set_time_step_from_critical(c.time_step_safety);
  const double r_min = *std::min_element(q.radii.begin(), q.radii.end());
  auto limit_speed = [&] {
    for (auto& w : sim.walls()) w.max_speed = c.max_wall_step * r_min / sim.time_step();
  };
  limit_speed();
  // Stage 1: all four walls servo-controlled to isotropic_fraction x the target. The packing comes
  // from a generation with other (softer) contacts, so under the real stiffness it starts far
  // above the target stress; this stage lets the locked-in stresses relax instead of being
  // trapped by fixed lateral walls. The wall speed is capped (max_wall_step) so that the
  // unloading stays quasi-static: a fast release sends an unloading wave through the sample
  // that throws particles apart and leaves a loose network of a few force chains.
  // Stage 2: lateral walls fixed, top and bottom walls servo-controlled: the paper's vertical
  // consolidation, which builds the at-rest lateral stress.
  for (int stage = 1; stage <= 2; ++stage) {
    const double target = stage == 1 ? c.isotropic_fraction * c.vertical_stress : c.vertical_stress;
    for (std::size_t k : {out.walls.bottom, out.walls.top}) sim.wall(k).target_stress = target;
    for (std::size_t k : {out.walls.left, out.walls.right}) {
      auto& w = sim.wall(k);
      w.control = stage == 1 ? boundary::wall_control::servo : boundary::wall_control::velocity;
      w.velocity = vec::Zero();
      w.target_stress = target;
      w.relaxation = c.relaxation;
    }
    std::uint64_t checks = 0, stage_steps = 0;
    bool converged = false;
    while (!converged && stage_steps < c.max_steps) {
      sim.run(c.check_every);
      stage_steps += c.check_every;
      const double h = sim.wall(out.walls.top).point[1] - sim.wall(out.walls.bottom).point[1];
      const double w = sim.wall(out.walls.right).point[0] - sim.wall(out.walls.left).point[0];
      sim.wall(out.walls.left).area = h;
      sim.wall(out.walls.right).area = h;
      sim.wall(out.walls.top).area = w;
      sim.wall(out.walls.bottom).area = w;
      if (++checks % 10 == 0) {
        sim.set_time_step_from_critical(c.time_step_safety);
        limit_speed();
      }
      auto near = [&](std::size_t k) {
        return std::abs(sim.wall(k).stress() - target) <= c.tolerance * target;
      };
      // A progress line every 100,000 steps: at the paper's size a stage takes many of them.
      if (report && stage_steps / 100000 != (stage_steps - c.check_every) / 100000) {
        report("consolidation stage " + std::to_string(stage) + ": " + std::to_string(stage_steps) +
               " steps, top " + std::to_string(sim.wall(out.walls.top).stress()) + " Pa, bottom " +
               std::to_string(sim.wall(out.walls.bottom).stress()) + " Pa, target " +
               std::to_string(target) + " Pa");
      }
      bool stress_ok = near(out.walls.top) && near(out.walls.bottom);
      if (stage == 1) stress_ok = stress_ok && near(out.walls.left) && near(out.walls.right);
      if (!stress_ok) continue;
      out.mechanical_ratio = sim.mechanical_ratio();
      converged = out.mechanical_ratio < c.mechanical_ratio;
    }
    out.steps += stage_steps;
    if (!converged) {
      throw error("lithodem: consolidation stage " + std::to_string(stage) + " did not reach " +
                  std::to_string(target) + " Pa at rest within " + std::to_string(c.max_steps) +
                  " steps (top " + std::to_string(sim.wall(out.walls.top).stress()) +
                  " Pa, bottom " + std::to_string(sim.wall(out.walls.bottom).stress()) +
                  " Pa): raise consolidation.max_steps or the servo relaxation");
    }
    if (report) {
      report("consolidation stage " + std::to_string(stage) + ": " + std::to_string(stage_steps) +
             " steps, top " + std::to_string(sim.wall(out.walls.top).stress()) + " Pa, lateral " +
             std::to_string(sim.wall(out.walls.left).stress()) + " Pa");
    }
  }
  out.top_stress = sim.wall(out.walls.top).stress();
  out.bottom_stress = sim.wall(out.walls.bottom).stress();
  out.lateral_stress =
      0.5 * (sim.wall(out.walls.left).stress() + sim.wall(out.walls.right).stress());
  out.width = sim.wall(out.walls.right).point[0] - sim.wall(out.walls.left).point[0];
  out.height = sim.wall(out.walls.top).point[1] - sim.wall(out.walls.bottom).point[1];
  // Hold the walls where they are while the bonds form.
  for (std::size_t k : {out.walls.bottom, out.walls.top}) {
    sim.wall(k).control = boundary::wall_control::velocity;
    sim.wall(k).velocity = vec::Zero();
  }
  if constexpr (Sim::has_bonds) out.bonds = sim.install_bonds(c.bond_gap_tolerance);
  if (report) {
    report("consolidation: " + std::to_string(out.steps) + " steps, top " +
           std::to_string(out.top_stress) + " Pa, bottom " + std::to_string(out.bottom_stress) +
           " Pa, lateral " + std::to_string(out.lateral_stress) + " Pa, " +
           std::to_string(out.bonds) + " bonds");
  }
  return out;
}

}  // namespace lithodem::sample

#endif
// ---- end include/lithodem/sample/consolidation.hpp
// ---- begin include/lithodem/sample/homogeneity.hpp
/// \file homogeneity.hpp
/// \brief Local void ratios of a 2D packing: per horizontal layer and per sub-region, with
/// their spread. Solid areas are exact disc-rectangle intersection areas.
#ifndef LITHODEM_SAMPLE_HOMOGENEITY_HPP
#define LITHODEM_SAMPLE_HOMOGENEITY_HPP


#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

namespace lithodem::sample {

/// Exact area (m^2) of the intersection of the disc (cx, cy, r) with the rectangle
/// [x0, x1] x [y0, y1]: the vertical chord length min(y1, s) - max(y0, -s), s = sqrt(r^2 - x^2),
/// is integrated piecewise with the antiderivative of s, G(x) = (x s + r^2 asin(x/r)) / 2.
inline double disc_rectangle_area(double cx, double cy, double r, double x0, double x1, double y0,
                                  double y1) {
  const double a = y0 - cy, b = y1 - cy;
  const double xl = std::max(x0 - cx, -r), xr = std::min(x1 - cx, r);
  if (!(xr > xl) || !(b > a) || b <= -r || a >= r) return 0.0;
  auto s = [r](double x) { return std::sqrt(std::max(0.0, r * r - x * x)); };
  auto G = [r, &s](double x) {
    const double t = std::clamp(x / r, -1.0, 1.0);
    return 0.5 * (x * s(x) + r * r * std::asin(t));
  };
  double cuts[6] = {xl, xr, 0, 0, 0, 0};
  int nc = 2;
  for (double y : {a, b}) {
    if (std::abs(y) < r) {
      const double c = std::sqrt(r * r - y * y);
      for (double x : {-c, c})
        if (x > xl && x < xr) cuts[nc++] = x;
    }
  }
  for (int k = 1; k < nc; ++k)  // insertion sort of at most 6 breakpoints
    for (int m = k; m > 0 && cuts[m - 1] > cuts[m]; --m) std::swap(cuts[m - 1], cuts[m]);
  double area = 0;
  for (int k = 0; k + 1 < nc; ++k) {
    const double u = cuts[k], v = cuts[k + 1];
    if (!(v > u)) continue;
    const double m = 0.5 * (u + v), sm = s(m);
    const bool top_is_b = b<sm, bottom_is_a = a> - sm;
    const double top = top_is_b ? b : sm, bottom = bottom_is_a ? a : -sm;
    if (!(top > bottom)) continue;
    const double int_top = top_is_b ? b * (v - u) : G(v) - G(u);
    const double int_bottom = bottom_is_a ? a * (v - u) : -(G(v) - G(u));
    area += int_top - int_bottom;
  }
  return area;
}

/// Statistics of a set of local void ratios.
struct spread {
  double mean = 0;     ///< mean void ratio
  double std_dev = 0;  ///< standard deviation
  double min = 0;      ///< smallest value
  double max = 0;      ///< largest value
  /// Coefficient of variation std/mean.
  double cov() const noexcept { return mean != 0 ? std_dev / mean : 0.0; }
};

/// Local void ratios of a packing.
struct homogeneity_report {
  double void_ratio = 0;                 ///< void ratio of the whole region
  double porosity = 0;                   ///< porosity of the whole region
  std::vector<double> layer_void_ratio;  ///< bottom to top, equal-height strips
  spread layers;                         ///< spread of the layer values
  std::size_t nx = 0, ny = 0;            ///< sub-region grid
  std::vector<double> cell_void_ratio;   ///< row-major (x fastest), bottom row first
  spread cells;                          ///< spread of the sub-region values
};

namespace detail {
inline spread spread_of(const std::vector<double>& v) {
  spread s;
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.std_dev += (x - s.mean) * (x - s.mean);
  s.std_dev = std::sqrt(s.std_dev / static_cast<double>(v.size()));
  return s;
}
}  // namespace detail

/// Void ratio (voids / solids) of the rectangle [x0, x1] x [y0, y1] of a 2D packing.
template <class Space>
double rectangle_void_ratio(const packing<Space>& p, double x0, double x1, double y0, double y1) {
  static_assert(Space::dim == 2, "rectangle_void_ratio: 2D packings only");
  double solid = 0;
  for (std::size_t k = 0; k < p.size(); ++k)
    solid += disc_rectangle_area(p.positions[k][0], p.positions[k][1], p.radii[k], x0, x1, y0, y1);
  const double total = (x1 - x0) * (y1 - y0);
  return solid > 0 ? (total - solid) / solid : std::numeric_limits<double>::infinity();
}

/// Void ratio per layer (n_layers horizontal strips) and per sub-region (nx x ny grid).
template <class Space>
homogeneity_report measure_homogeneity(const packing<Space>& p, std::size_t n_layers,
                                       std::size_t nx, std::size_t ny) {
  static_assert(Space::dim == 2, "measure_homogeneity: 2D packings only");
  if (n_layers < 1) throw invalid_parameter("homogeneity.n_layers", 0, ">= 1");
  if (nx < 1) throw invalid_parameter("homogeneity.nx", 0, ">= 1");
  if (ny < 1) throw invalid_parameter("homogeneity.ny", 0, ">= 1");
  homogeneity_report h;
  const double x0 = p.region.lo[0], x1 = p.region.hi[0];
  const double y0 = p.region.lo[1], y1 = p.region.hi[1];
  h.void_ratio = rectangle_void_ratio(p, x0, x1, y0, y1);
  h.porosity = h.void_ratio / (1.0 + h.void_ratio);
  for (std::size_t l = 0; l < n_layers; ++l) {
    const double a = y0 + (y1 - y0) * static_cast<double>(l) / static_cast<double>(n_layers);
    const double b = y0 + (y1 - y0) * static_cast<double>(l + 1) / static_cast<double>(n_layers);
    h.layer_void_ratio.push_back(rectangle_void_ratio(p, x0, x1, a, b));
  }
  h.layers = detail::spread_of(h.layer_void_ratio);
  h.nx = nx;
  h.ny = ny;
  for (std::size_t j = 0; j < ny; ++j) {
    for (std::size_t i = 0; i < nx; ++i) {
      const double xa = x0 + (x1 - x0) * static_cast<double>(i) / static_cast<double>(nx);
      const double xb = x0 + (x1 - x0) * static_cast<double>(i + 1) / static_cast<double>(nx);
      const double ya = y0 + (y1 - y0) * static_cast<double>(j) / static_cast<double>(ny);
      const double yb = y0 + (y1 - y0) * static_cast<double>(j + 1) / static_cast<double>(ny);
      h.cell_void_ratio.push_back(rectangle_void_ratio(p, xa, xb, ya, yb));
    }
  }
  h.cells = detail::spread_of(h.cell_void_ratio);
  return h;
}

}  // namespace lithodem::sample

#endif
// ---- end include/lithodem/sample/homogeneity.hpp

// ---- begin include/lithodem/lab/direct_tension.hpp
/// \file direct_tension.hpp
/// \brief The direct tension test of a 2D specimen (lab/specimen.hpp): the gripped ends are
/// pulled apart at a controlled strain rate until the specimen fails.
///
///     auto spec = lab::make_tension_specimen(sim, region);       // cut and grips
///     lab::direct_tension test(sim, spec, params);                // set-up
///     while (!test.finished()) test.advance(10000);               // loading
///     const lab::test_summary s = test.summary();
///
/// Procedure (docs/lab-tests.md):
/// 1. Set-up (constructor). The specimen, without walls and without grips yet, comes to rest
///    (sample::equilibrate): the stress locked in by the consolidation is released by the
///    cut and by the removal of the walls and balances through the bonds. Then every grip
///    particle gets fix_all with the prescribed velocity of its grip: (0, -v) at the bottom,
///    (0, +v) at the top, no rotation, v = eps_dot L0 / 2 with L0 the free length between the
///    grips, reached by a linear ramp over the first ramp_strain. Gauges are chosen in the neck and
///    the first record is taken.
/// 2. Loading (advance()): records every record_strain of axial strain, stop rule after each.
/// 3. Evaluation (summary()).
///
/// Measurements (tension positive): the grip force is the constraint reaction of the grip,
/// i.e. the sum of the forces the specimen exerts on the gripped particles (local damping
/// does not act on prescribed components, integrate/damping.hpp), so the bottom stress is
/// sum F_y / B and the top one -sum F_y / B with B the narrowest (neck) width; the axial
/// strain is the change of the distance between the grips' mean heights over L0; the gauge
/// and lateral strains are measured in the neck.
#ifndef LITHODEM_LAB_DIRECT_TENSION_HPP
#define LITHODEM_LAB_DIRECT_TENSION_HPP

// ---- begin include/lithodem/io/checkpoint.hpp
/// \file checkpoint.hpp
/// \brief Binary checkpoints of a scene: save the complete dynamic state, load it back, and
/// resume a run that ends bit-identical to an uninterrupted one.
///
///     lithodem::io::save_checkpoint(sim, "run.ckpt");
///     ...
///     scene resumed(params, damping);             // same type, same parameters
///     lithodem::io::load_checkpoint(resumed, "run.ckpt");
///     resumed.run(n);                             // same bits as the uninterrupted run
///
/// What is saved is what simulation::visit_state() visits: particles (positions, velocities,
/// orientations, forces of the last evaluation, masses, fixities, ids), the contact store with
/// its per-contact states, bonds and their states, walls and wall contacts, breakage events,
/// gravity, loads, time step, time, step count, Verlet-skin bookkeeping and the energy ledger.
/// Not saved, because they are part of how the scene is constructed: the type (dimension,
/// scalar, policies), the contact-law parameters, the damping parameters and the thread count.
/// Load into a scene built the same way; a different thread count gives a different rounding
/// of the parallel force sums (results then agree to rounding, not bit for bit).
///
/// File layout (native byte order, which the header records; every integer fixed-size):
///
///     header   char[8] "LITHOCKP", u32 format version (1), u32 byte-order mark 0x01020304,
///              u32 dimension, u32 sizeof(scalar), u32 sizeof(vec), u32 sizeof(angvel),
///              u32 sizeof(orientation), u32 sizeof(contact_state), u32 sizeof(bond_state)
///              (0 without bonds), u32 sizeof(wall) (0 without walls), u8 has_bonds,
///              u8 has_walls, u8[2] zero, u64 step, f64 time, u64 particles, u64 entries
///     entries  u32 name length, name, u8 kind (0 value, 1 array), u64 element size,
///              u64 element count (1 for a value), count x element size bytes
///     trailer  char[8] "LITHOEND", u64 hash of every byte before the trailer
///
/// Entries appear in visit order; each array of a standard-layout type is written bytewise.
/// Loading checks the header against the scene type (a mismatch names both values), reads
/// and hashes the whole file, checks every entry's name, kind and element size against the
/// scene before touching it, checks the content (one element per particle in every particle
/// array, finite values, radii, masses and inverse masses > 0, time step > 0, unique ids,
/// contact and bond slots and ids in range, header and entries in agreement), and only then
/// replaces the state: a wrong, truncated or corrupted file throws io_error and leaves the
/// scene unchanged. Saving writes `<path>.tmp` and renames it, so an interrupted save never
/// destroys the previous checkpoint.
#ifndef LITHODEM_IO_CHECKPOINT_HPP
#define LITHODEM_IO_CHECKPOINT_HPP

// ---- begin include/lithodem/io/number_format.hpp
/// \file number_format.hpp
/// \brief Exact text formatting and parsing of numbers for lithodem's text formats (CSV,
/// VTK ASCII, packing files).
///
/// Floating-point values are written in the shortest form that reads back to the same bits
/// (std::to_chars without a precision), so a value written by lithodem and read back with
/// parse_number() is bit-identical; integers are written exactly. Non-finite values are
/// written as "nan", "inf" and "-inf", which numpy, pandas and parse_number() all accept.
/// Formatting is locale-independent (std::to_chars never uses the locale).
#ifndef LITHODEM_IO_NUMBER_FORMAT_HPP
#define LITHODEM_IO_NUMBER_FORMAT_HPP

#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace lithodem::io {

/// Appends \p v to \p out in its shortest round-trip form (floating point) or exactly
/// (integers, bool as 0/1).
template <class T>
requires std::is_arithmetic_v<T>
void append_number(std::string& out, T v) {
  if constexpr (std::is_same_v<T, bool>) {
    out.push_back(v ? '1' : '0');
  } else {
    // 32 characters hold any double ("-1.2345678901234567e-308" is 24) and any 64-bit integer.
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    // to_chars cannot fail with this buffer size; keep the output sane if it ever did.
    if (res.ec != std::errc{}) {
      out += "nan";
      return;
    }
    out.append(buf, res.ptr);
  }
}

/// \p v as a string (see append_number()).
template <class T>
requires std::is_arithmetic_v<T> std::string format_number(T v) {
  std::string s;
  append_number(s, v);
  return s;
}

/// Parses the whole of \p text as a number of type T. Accepts an optional leading '+', and
/// "nan", "inf", "infinity" (any case) for floating-point types. Returns nullopt if \p text is
/// empty, has trailing characters, or does not fit T.
template <class T>
requires std::is_arithmetic_v<T> &&
    (!std::is_same_v<T, bool>)std::optional<T> parse_number(std::string_view text) noexcept {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  T v{};
  const char* first = text.data();
  const char* last = text.data() + text.size();
  std::from_chars_result res;
  if constexpr (std::is_floating_point_v<T>) {
    res = std::from_chars(first, last, v, std::chars_format::general);
  } else {
    res = std::from_chars(first, last, v);
  }
  if (res.ec != std::errc{} || res.ptr != last) return std::nullopt;
  return v;
}

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/number_format.hpp

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace lithodem::io {

/// Version of the checkpoint format written by this library.
inline constexpr std::uint32_t checkpoint_format_version = 1;

/// What the header of a checkpoint file says.
struct checkpoint_info {
  std::uint32_t format_version = 0;      ///< format version of the file
  std::uint32_t dimension = 0;           ///< 2 or 3
  std::uint32_t scalar_size = 0;         ///< sizeof(scalar): 4 (float) or 8 (double)
  std::uint32_t vec_size = 0;            ///< sizeof(vec)
  std::uint32_t angvel_size = 0;         ///< sizeof(angvel)
  std::uint32_t orientation_size = 0;    ///< sizeof(orientation)
  std::uint32_t contact_state_size = 0;  ///< sizeof(contact_state)
  std::uint32_t bond_state_size = 0;     ///< sizeof(bond_state), 0 without bonds
  std::uint32_t wall_size = 0;           ///< sizeof(wall), 0 without walls
  bool has_bonds = false;                ///< written by a bonded law
  bool has_walls = false;                ///< written by a scene with walls
  std::uint64_t step = 0;                ///< step count when saved
  double time = 0;                       ///< simulated time when saved (s)
  std::uint64_t particles = 0;           ///< number of particles
  std::uint64_t entries = 0;             ///< number of state entries
};

namespace detail {

inline constexpr char checkpoint_magic[8] = {'L', 'I', 'T', 'H', 'O', 'C', 'K', 'P'};
inline constexpr char checkpoint_end[8] = {'L', 'I', 'T', 'H', 'O', 'E', 'N', 'D'};
inline constexpr std::uint32_t checkpoint_byte_order_mark = 0x01020304u;
// Names longer than this are corruption, not a state entry.
inline constexpr std::uint32_t checkpoint_max_name = 4096;

// Every state entry is written bytewise: it must be lithodem::bytewise_copyable (scalars,
// Eigen fixed-size vectors and quaternions, plain structs of those).
template <class T>
inline constexpr bool checkpoint_bytewise = bytewise_copyable<T>;

// FNV-1a over 64-bit little words (8x faster than bytewise FNV on large arrays), fed in
// chunks of any size: the result depends only on the byte sequence.
class checkpoint_hash {
 public:
  void update(const void* data, std::size_t n) noexcept {
    const auto* p = static_cast<const unsigned char*>(data);
    if (m_fill > 0) {
      const std::size_t take = n < 8 - m_fill ? n : 8 - m_fill;
      std::memcpy(m_buf + m_fill, p, take);
      m_fill += static_cast<unsigned>(take);
      p += take;
      n -= take;
      if (m_fill < 8) return;
      mix(m_buf);
      m_fill = 0;
    }
    for (; n >= 8; p += 8, n -= 8) mix(p);
    std::memcpy(m_buf, p, n);  // n < 8, m_fill == 0
    m_fill = static_cast<unsigned>(n);
  }
  std::uint64_t value() const noexcept {
    std::uint64_t h = m_h;
    for (unsigned k = 0; k < m_fill; ++k) h = (h ^ m_buf[k]) * prime;
    return (h ^ m_fill) * prime;
  }

 private:
  static constexpr std::uint64_t prime = 0x100000001b3ull;
  void mix(const unsigned char* p) noexcept {
    std::uint64_t w = 0;
    for (int k = 7; k >= 0; --k) w = (w << 8) | p[k];  // byte order independent
    m_h = (m_h ^ w) * prime;
  }
  std::uint64_t m_h = 0xcbf29ce484222325ull;
  unsigned char m_buf[8] = {};
  unsigned m_fill = 0;
};

inline std::string checkpoint_errno() { return std::strerror(errno); }

// Sequential writer that hashes what it writes.
class checkpoint_sink {
 public:
  checkpoint_sink(std::ofstream& out, const std::filesystem::path& path)
      : m_out(out), m_path(path) {}
  void bytes(const void* p, std::size_t n) {
    m_hash.update(p, n);
    m_out.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    if (!m_out)
      throw io_error("lithodem: writing checkpoint '" + m_path.string() +
                     "' failed: " + checkpoint_errno());
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof(T));
  }
  std::uint64_t hash() const noexcept { return m_hash.value(); }

 private:
  std::ofstream& m_out;
  const std::filesystem::path& m_path;
  checkpoint_hash m_hash;
};

// Counts the entries a scene visits.
struct checkpoint_counter {
  std::uint64_t n = 0;
  template <class T>
  void array(const char*, std::vector<T>&) {
    ++n;
  }
  template <class T>
  void value(const char*, T&) {
    ++n;
  }
};

// Writes each visited entry.
struct checkpoint_writer {
  checkpoint_sink& sink;
  template <class T>
  void array(const char* name, std::vector<T>& v) {
    static_assert(checkpoint_bytewise<T>,
                  "checkpoint: every state array must hold a trivially copyable type");
    entry(name, 1, sizeof(T), v.size(), v.data());
  }
  template <class T>
  void value(const char* name, T& v) {
    static_assert(checkpoint_bytewise<T>,
                  "checkpoint: every state value must be a trivially copyable type");
    entry(name, 0, sizeof(T), 1, &v);
  }
  void entry(const char* name, std::uint8_t kind, std::uint64_t elem, std::uint64_t count,
             const void* data) {
    const auto len = static_cast<std::uint32_t>(std::strlen(name));
    sink.pod(len);
    sink.bytes(name, len);
    sink.pod(kind);
    sink.pod(elem);
    sink.pod(count);
    if (count > 0) sink.bytes(data, static_cast<std::size_t>(elem * count));
  }
};

// One entry of a checkpoint file, located but not yet read.
struct checkpoint_entry {
  std::string name;
  std::uint8_t kind = 0;
  std::uint64_t element_size = 0;
  std::uint64_t count = 0;
  std::uint64_t offset = 0;  // of the payload, from the start of the file
};

// Sequential reader with bounds and hash.
class checkpoint_source {
 public:
  checkpoint_source(std::ifstream& in, const std::filesystem::path& path, std::uint64_t size)
      : m_in(in), m_path(path), m_size(size) {}
  void bytes(void* p, std::size_t n, const char* what) {
    if (m_pos + n > m_size)
      throw io_error("lithodem: checkpoint '" + m_path.string() +
                     "' is truncated: " + std::to_string(m_size) + " bytes, but reading " + what +
                     " needs bytes up to " + std::to_string(m_pos + n));
    m_in.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (!m_in)
      throw io_error("lithodem: reading checkpoint '" + m_path.string() + "' failed at byte " +
                     std::to_string(m_pos) + ": " + checkpoint_errno());
    m_hash.update(p, n);
    m_pos += n;
  }
  template <class T>
  T pod(const char* what) {
    T v;
    bytes(&v, sizeof(T), what);
    return v;
  }
  // Hashes n bytes without keeping them.
  void skip(std::uint64_t n, const std::string& what) {
    if (n > m_size - m_pos)
      throw io_error("lithodem: checkpoint '" + m_path.string() + "' is truncated: " + what +
                     " needs " + std::to_string(n) + " bytes from byte " + std::to_string(m_pos) +
                     ", the file has " + std::to_string(m_size - m_pos) + " left");
    char buf[1 << 16];
    while (n > 0) {
      const std::size_t k = n < sizeof(buf) ? static_cast<std::size_t>(n) : sizeof(buf);
      bytes(buf, k, what.c_str());
      n -= k;
    }
  }
  std::uint64_t position() const noexcept { return m_pos; }
  std::uint64_t remaining() const noexcept { return m_size - m_pos; }
  std::uint64_t hash() const noexcept { return m_hash.value(); }

 private:
  std::ifstream& m_in;
  const std::filesystem::path& m_path;
  std::uint64_t m_size;
  std::uint64_t m_pos = 0;
  checkpoint_hash m_hash;
};

template <class Sim>
checkpoint_info checkpoint_info_of(const Sim& sim) {
  checkpoint_info h;
  h.format_version = checkpoint_format_version;
  h.dimension = static_cast<std::uint32_t>(Sim::dim);
  h.scalar_size = sizeof(typename Sim::scalar);
  h.vec_size = sizeof(typename Sim::vec);
  h.angvel_size = sizeof(typename Sim::angvel);
  h.orientation_size = sizeof(typename Sim::orientation);
  h.contact_state_size = sizeof(typename Sim::contact_state);
  h.bond_state_size =
      Sim::has_bonds ? static_cast<std::uint32_t>(sizeof(typename Sim::bond_state)) : 0u;
  h.wall_size = Sim::has_walls ? static_cast<std::uint32_t>(sizeof(typename Sim::wall_type)) : 0u;
  h.has_bonds = Sim::has_bonds;
  h.has_walls = Sim::has_walls;
  h.step = sim.step_count();
  h.time = sim.time();
  h.particles = sim.particles().size();
  return h;
}

inline checkpoint_info read_checkpoint_header(checkpoint_source& src,
                                              const std::filesystem::path& path) {
  char magic[8];
  src.bytes(magic, 8, "the header");
  if (std::memcmp(magic, checkpoint_magic, 8) != 0)
    throw io_error("lithodem: '" + path.string() +
                   "' is not a lithodem checkpoint (bad magic number)");
  checkpoint_info h;
  h.format_version = src.pod<std::uint32_t>("the header");
  const auto bom = src.pod<std::uint32_t>("the header");
  if (bom != checkpoint_byte_order_mark)
    throw io_error(
        "lithodem: checkpoint '" + path.string() +
        "' was written on a machine of the other byte order; lithodem cannot read it here");
  if (h.format_version != checkpoint_format_version)
    throw io_error("lithodem: checkpoint '" + path.string() + "' has format version " +
                   std::to_string(h.format_version) + ", this lithodem reads version " +
                   std::to_string(checkpoint_format_version));
  h.dimension = src.pod<std::uint32_t>("the header");
  h.scalar_size = src.pod<std::uint32_t>("the header");
  h.vec_size = src.pod<std::uint32_t>("the header");
  h.angvel_size = src.pod<std::uint32_t>("the header");
  h.orientation_size = src.pod<std::uint32_t>("the header");
  h.contact_state_size = src.pod<std::uint32_t>("the header");
  h.bond_state_size = src.pod<std::uint32_t>("the header");
  h.wall_size = src.pod<std::uint32_t>("the header");
  h.has_bonds = src.pod<std::uint8_t>("the header") != 0;
  h.has_walls = src.pod<std::uint8_t>("the header") != 0;
  (void)src.pod<std::uint16_t>("the header");
  h.step = src.pod<std::uint64_t>("the header");
  h.time = src.pod<double>("the header");
  h.particles = src.pod<std::uint64_t>("the header");
  h.entries = src.pod<std::uint64_t>("the header");
  return h;
}

inline std::string scalar_name(std::uint32_t size) {
  return size == 4 ? "float" : size == 8 ? "double" : std::to_string(size) + "-byte scalar";
}

// Throws io_error naming the first header field that differs from the scene's.
inline void check_compatible(const checkpoint_info& file, const checkpoint_info& scene,
                             const std::filesystem::path& path) {
  const std::string pre = "lithodem: checkpoint '" + path.string() + "' does not fit this scene: ";
  auto field = [&](const char* what, std::uint64_t f, std::uint64_t s, const char* hint) {
    if (f != s)
      throw io_error(pre + what + " is " + std::to_string(f) + " in the file and " +
                     std::to_string(s) + " in this scene (" + hint + ")");
  };
  field("the dimension", file.dimension, scene.dimension, "a 2D and a 3D scene do not mix");
  if (file.scalar_size != scene.scalar_size)
    throw io_error(pre + "the file holds " + scalar_name(file.scalar_size) +
                   " scalars, this scene uses " + scalar_name(scene.scalar_size) +
                   " (dim2/dim3 are double, dim2f/dim3f float)");
  if (file.has_bonds != scene.has_bonds)
    throw io_error(pre + (file.has_bonds
                              ? "the file has bonds, this scene's contact law has none"
                              : "this scene's contact law has bonds, the file has none"));
  if (file.has_walls != scene.has_walls)
    throw io_error(pre + (file.has_walls
                              ? "the file has walls, this scene has boundary::no_walls"
                              : "this scene has walls, the file was written without walls"));
  field("sizeof(vec)", file.vec_size, scene.vec_size, "different vector type");
  field("sizeof(angvel)", file.angvel_size, scene.angvel_size, "different angular-velocity type");
  field("sizeof(orientation)", file.orientation_size, scene.orientation_size,
        "different orientation type");
  field("sizeof(contact_state)", file.contact_state_size, scene.contact_state_size,
        "the contact law differs");
  field("sizeof(bond_state)", file.bond_state_size, scene.bond_state_size,
        "the bonded law differs");
  field("sizeof(wall)", file.wall_size, scene.wall_size, "the wall type differs");
}

// Compares the scene's visit sequence with the file's entries without modifying anything.
struct checkpoint_checker {
  const std::vector<checkpoint_entry>& entries;
  const std::filesystem::path& path;
  std::size_t next = 0;

  template <class T>
  void array(const char* name, std::vector<T>&) {
    check(name, 1, sizeof(T));
  }
  template <class T>
  void value(const char* name, T&) {
    check(name, 0, sizeof(T));
  }
  void check(const char* name, std::uint8_t kind, std::uint64_t elem) {
    const std::string pre =
        "lithodem: checkpoint '" + path.string() + "' does not fit this scene: ";
    if (next >= entries.size())
      throw io_error(pre + "the file ends after " + std::to_string(entries.size()) +
                     " entries, this scene also has '" + name + "'");
    const auto& e = entries[next++];
    if (e.name != name)
      throw io_error(pre + "entry " + std::to_string(next - 1) + " is '" + e.name +
                     "' in the file, '" + name + "' in this scene");
    if (e.kind != kind)
      throw io_error(pre + "'" + e.name + "' is " + (e.kind ? "an array" : "a value") +
                     " in the file and " + (kind ? "an array" : "a value") + " in this scene");
    if (e.element_size != elem)
      throw io_error(pre + "the elements of '" + e.name + "' have " +
                     std::to_string(e.element_size) + " bytes in the file and " +
                     std::to_string(elem) + " in this scene");
    if (kind == 0 && e.count != 1)
      throw io_error(pre + "value '" + e.name + "' has " + std::to_string(e.count) + " elements");
  }
};

// Reads each entry's payload into the scene (after checkpoint_checker accepted the file).
struct checkpoint_reader {
  const std::vector<checkpoint_entry>& entries;
  std::ifstream& in;
  const std::filesystem::path& path;
  std::size_t next = 0;

  template <class T>
  void array(const char*, std::vector<T>& v) {
    const auto& e = entries[next++];
    v.resize(static_cast<std::size_t>(e.count));
    read(e, v.data());
  }
  template <class T>
  void value(const char*, T& v) {
    read(entries[next++], &v);
  }
  void read(const checkpoint_entry& e, void* dst) {
    if (e.count == 0) return;
    in.seekg(static_cast<std::streamoff>(e.offset));
    in.read(static_cast<char*>(dst), static_cast<std::streamsize>(e.element_size * e.count));
    if (!in)
      throw io_error("lithodem: reading '" + e.name + "' from checkpoint '" + path.string() +
                     "' failed (was the file changed while loading?): " + checkpoint_errno());
  }
};

// Checks what a matching hash cannot: that the content is a state the engine can run (a
// file re-hashed after an edit, or written by a broken program, passes the hash). Runs after
// checkpoint_checker accepted the layout and before anything is read into the scene; reads
// the payloads it needs from the file. Throws io_error naming the entry, the element and the
// value.
template <class Sim>
void check_checkpoint_content(const std::vector<checkpoint_entry>& entries, std::ifstream& in,
                              const std::filesystem::path& path, const checkpoint_info& h) {
  using scalar = typename Sim::scalar;
  const std::string pre = "lithodem: checkpoint '" + path.string() + "' is corrupted: ";
  auto find = [&](std::string_view name) -> const checkpoint_entry* {
    for (const auto& e : entries)
      if (e.name == name) return &e;
    return nullptr;
  };
  // The payload of entry `name` as elements of T (empty if the scene has no such entry).
  auto load = [&]<class T>(std::string_view name, std::vector<T>& v) {
    v.clear();
    const checkpoint_entry* e = find(name);
    if (!e || e->count == 0) return;
    if (e->element_size % sizeof(T) != 0)
      throw io_error(pre + "entry '" + e->name + "' has elements of " +
                     std::to_string(e->element_size) + " bytes");
    v.resize(static_cast<std::size_t>(e->count * (e->element_size / sizeof(T))));
    in.seekg(static_cast<std::streamoff>(e->offset));
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
    if (!in)
      throw io_error("lithodem: reading '" + e->name + "' from checkpoint '" + path.string() +
                     "' failed (was the file changed while loading?): " + checkpoint_errno());
  };
  auto count = [&](std::string_view name) -> std::uint64_t {
    const checkpoint_entry* e = find(name);
    return e ? e->count : 0;
  };
  auto value_text = [](auto x) { return format_number(x); };

  // One element per particle in every particle array, as many as the header announces.
  const std::uint64_t n = count("position");
  if (n != h.particles)
    throw io_error(pre + "its header announces " + std::to_string(h.particles) +
                   " particles, 'position' holds " + std::to_string(n));
  for (const char* name : {"velocity", "force", "rotation", "omega", "torque", "radius", "mass",
                           "inertia", "inv_mass", "inv_inertia", "fixity", "id"}) {
    if (count(name) != n)
      throw io_error(pre + "'" + name + "' holds " + std::to_string(count(name)) +
                     " elements, 'position' " + std::to_string(n) + " (one per particle)");
  }
  std::vector<scalar> xs;
  for (const char* name : {"position", "velocity", "force", "rotation", "omega", "torque"}) {
    load(name, xs);
    const std::size_t per = xs.size() / (n ? n : 1);
    for (std::size_t k = 0; k < xs.size(); ++k)
      if (!std::isfinite(xs[k]))
        throw io_error(pre + "'" + name + "' of particle slot " + std::to_string(k / per) +
                       " is not finite (" + value_text(xs[k]) + ")");
  }
  for (const char* name : {"radius", "mass", "inertia", "inv_mass", "inv_inertia"}) {
    load(name, xs);
    for (std::size_t k = 0; k < xs.size(); ++k)
      if (!(std::isfinite(xs[k]) && xs[k] > 0))
        throw io_error(pre + "'" + name + "' of particle slot " + std::to_string(k) + " is " +
                       value_text(xs[k]) + ", it must be finite and > 0");
  }
  auto scalar_value = [&](const char* name, bool positive) {
    load(name, xs);
    for (const scalar x : xs)
      if (!std::isfinite(x) || (positive && !(x > 0)) || (!positive && x < 0))
        throw io_error(pre + "'" + name + "' is " + value_text(x) + ", it must be finite and " +
                       (positive ? "> 0" : ">= 0"));
  };
  scalar_value("mass_scale", true);
  scalar_value("dt", true);
  scalar_value("safety", true);
  scalar_value("skin", false);
  for (const char* name : {"gravity", "domain"}) {
    load(name, xs);
    for (const scalar x : xs)
      if (!std::isfinite(x)) throw io_error(pre + "'" + name + "' is not finite");
  }
  // A bool is one byte, 0 or 1; another value is undefined behaviour once loaded.
  std::vector<std::uint8_t> flag;
  for (const char* name : {"domain_fixed", "skin_auto", "needs_rebuild", "forces_valid", "track"}) {
    load(name, flag);
    for (const std::uint8_t b : flag)
      if (b > 1)
        throw io_error(pre + "'" + name + "' is the byte " + std::to_string(b) +
                       ", a bool must be 0 or 1");
  }
  load("needs_rebuild", flag);
  const bool needs_rebuild = !flag.empty() && flag[0] == 1;
  if constexpr (Sim::has_walls) {
    std::vector<typename Sim::wall_type> walls;
    load("walls", walls);
    for (std::size_t k = 0; k < walls.size(); ++k) {
      const auto control = static_cast<unsigned>(walls[k].control);
      if (control > 1)
        throw io_error(pre + "wall " + std::to_string(k) + " has control " +
                       std::to_string(control) + " (0 velocity, 1 servo)");
      try {
        walls[k].validate();
      } catch (const invalid_parameter& e) {
        throw io_error(pre + "wall " + std::to_string(k) + ": " + e.what());
      }
    }
  }
  std::vector<double> time;
  load("time", time);
  std::vector<std::uint64_t> step;
  load("step", step);
  if (time.size() != 1 || std::memcmp(&time[0], &h.time, sizeof(double)) != 0 ||
      !std::isfinite(time[0]))
    throw io_error(pre + "its header says time " + value_text(h.time) + ", its 'time' entry " +
                   (time.empty() ? std::string("is missing") : value_text(time[0])));
  if (step.size() != 1 || step[0] != h.step)
    throw io_error(pre + "its header says step " + std::to_string(h.step) + ", its 'step' entry " +
                   (step.empty() ? std::string("is missing") : std::to_string(step[0])));

  // Ids: unique and below next_id (which sizes the id -> slot map).
  std::vector<particle_id> ids, next;
  load("id", ids);
  load("next_id", next);
  const std::uint64_t next_id = next.empty() ? 0 : next[0];
  if (next_id > 1024 * (n + 1))
    throw io_error(pre + "'next_id' is " + std::to_string(next_id) + " for " + std::to_string(n) +
                   " particles (at most 1024 x (particles + 1))");
  std::vector<std::uint32_t> slot_of(static_cast<std::size_t>(next_id), npos32);
  for (std::size_t s = 0; s < ids.size(); ++s) {
    if (ids[s] >= next_id)
      throw io_error(pre + "'id' of particle slot " + std::to_string(s) + " is " +
                     std::to_string(ids[s]) + ", not below 'next_id' " + std::to_string(next_id));
    if (slot_of[ids[s]] != npos32)
      throw io_error(pre + "particle id " + std::to_string(ids[s]) + " appears twice (slots " +
                     std::to_string(slot_of[ids[s]]) + " and " + std::to_string(s) + ")");
    slot_of[ids[s]] = static_cast<std::uint32_t>(s);
  }

  // Pair stores: parallel arrays, keys strictly increasing, slots and ids in range.
  std::vector<pair_key> keys;
  std::vector<slot_index> si, sj;
  auto pairs = [&](const std::string& store, std::uint64_t lo_bound, const char* lo_what) {
    load(store + ".keys", keys);
    load(store + ".slot_i", si);
    load(store + ".slot_j", sj);
    const std::uint64_t m = keys.size();
    for (const char* part : {".slot_i", ".slot_j", ".states"}) {
      const checkpoint_entry* e = find(store + part);
      if (e && e->count != m)
        throw io_error(pre + "'" + store + part + "' holds " + std::to_string(e->count) +
                       " elements, '" + store + ".keys' " + std::to_string(m));
    }
    for (std::size_t c = 0; c < m; ++c) {
      const std::string at = "'" + store + "' entry " + std::to_string(c);
      if (si[c] >= n || sj[c] >= n)
        throw io_error(pre + at + " names particle slots " + std::to_string(si[c]) + " and " +
                       std::to_string(sj[c]) + ", the file has " + std::to_string(n) +
                       " particles");
      if (keys[c].lo >= lo_bound || keys[c].hi >= next_id)
        throw io_error(pre + at + " has key (" + std::to_string(keys[c].lo) + ", " +
                       std::to_string(keys[c].hi) + "), " + lo_what + " below " +
                       std::to_string(lo_bound) + " and a particle id below " +
                       std::to_string(next_id) + " expected");
      if (c > 0 && !(keys[c - 1] < keys[c]))
        throw io_error(pre + at + " is out of order (keys must be strictly increasing)");
    }
    return m;
  };
  const std::uint64_t contacts = pairs("contacts", next_id, "a particle id");
  if constexpr (Sim::has_bonds) {
    const std::uint64_t bonds = pairs("bonds", next_id, "a particle id");
    auto links = [&](const char* name, std::uint64_t size, std::uint64_t bound, const char* of) {
      std::vector<std::uint32_t> v;
      load(name, v);
      // Out of step with the stores (empty after install_bonds) only while a rebuild, which
      // relinks them, is pending.
      if (v.size() != size && !needs_rebuild)
        throw io_error(pre + "'" + name + "' holds " + std::to_string(v.size()) +
                       " elements, expected " + std::to_string(size) + " (or a pending rebuild)");
      if (v.size() != size) return;
      for (std::size_t k = 0; k < v.size(); ++k)
        if (v[k] != npos32 && v[k] >= bound)
          throw io_error(pre + "'" + name + "' entry " + std::to_string(k) + " is " +
                         std::to_string(v[k]) + ", the file has " + std::to_string(bound) + " " +
                         of);
    };
    links("bond_contact", bonds, contacts, "contacts");
    links("contact_bond", contacts, bonds, "bonds");
  }
  if constexpr (Sim::has_walls) pairs("wall_contacts", count("walls"), "a wall index");
  if (count("event_counts") != 5)
    throw io_error(pre + "'event_counts' holds " + std::to_string(count("event_counts")) +
                   " elements, expected 5 (one per failure mode)");
}

inline std::ifstream open_checkpoint(const std::filesystem::path& path, std::uint64_t& size) {
  std::error_code ec;
  size = std::filesystem::file_size(path, ec);
  if (ec)
    throw io_error("lithodem: cannot open checkpoint '" + path.string() + "': " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open checkpoint '" + path.string() +
                   "' for reading: " + checkpoint_errno());
  return in;
}

}  // namespace detail

/// Reads the header of a checkpoint file (cheap: the entries are not read).
/// \throws io_error for a missing file, a file that is not a checkpoint, another format
/// version or byte order, or a truncated header.
inline checkpoint_info read_checkpoint_info(const std::filesystem::path& path) {
  std::uint64_t size = 0;
  std::ifstream in = detail::open_checkpoint(path, size);
  detail::checkpoint_source src(in, path, size);
  return detail::read_checkpoint_header(src, path);
}

/// Saves the complete dynamic state of \p sim to \p path (see the file comment for what is
/// saved). The scene is not changed (visit_state needs a mutable reference).
/// \throws io_error if the file cannot be written.
template <class Sim>
void save_checkpoint(Sim& sim, const std::filesystem::path& path) {
  const checkpoint_info h = [&] {
    checkpoint_info i = detail::checkpoint_info_of(sim);
    detail::checkpoint_counter counter;
    sim.visit_state(counter);
    i.entries = counter.n;
    return i;
  }();
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw io_error("lithodem: cannot open checkpoint '" + tmp.string() +
                     "' for writing: " + detail::checkpoint_errno());
    try {
      detail::checkpoint_sink sink(out, tmp);
      sink.bytes(detail::checkpoint_magic, 8);
      sink.pod(h.format_version);
      sink.pod(detail::checkpoint_byte_order_mark);
      sink.pod(h.dimension);
      sink.pod(h.scalar_size);
      sink.pod(h.vec_size);
      sink.pod(h.angvel_size);
      sink.pod(h.orientation_size);
      sink.pod(h.contact_state_size);
      sink.pod(h.bond_state_size);
      sink.pod(h.wall_size);
      sink.pod(static_cast<std::uint8_t>(h.has_bonds));
      sink.pod(static_cast<std::uint8_t>(h.has_walls));
      sink.pod(std::uint16_t{0});
      sink.pod(h.step);
      sink.pod(h.time);
      sink.pod(h.particles);
      sink.pod(h.entries);
      detail::checkpoint_writer writer{sink};
      sim.visit_state(writer);
      const std::uint64_t hash = sink.hash();
      out.write(detail::checkpoint_end, 8);
      out.write(reinterpret_cast<const char*>(&hash), sizeof(hash));
      out.flush();
      if (!out)
        throw io_error("lithodem: writing checkpoint '" + tmp.string() +
                       "' failed: " + detail::checkpoint_errno());
    } catch (...) {
      out.close();
      std::error_code ignore;
      std::filesystem::remove(tmp, ignore);
      throw;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw io_error("lithodem: cannot move checkpoint '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
  }
}

/// Replaces the dynamic state of \p sim by the one saved in \p path. \p sim must have the
/// same type and should be constructed with the same law, damping and thread settings as
/// the saved scene; its particles, contacts, walls and counters are all replaced.
/// \throws io_error, leaving \p sim unchanged, if the file is missing, is not a checkpoint,
/// has another format version or byte order, was written by a scene of another dimension,
/// scalar, law state or wall setting, is truncated or corrupted, or holds a state the engine
/// cannot run (an index, id or count out of range, a non-finite value, a radius, mass or time
/// step not > 0; the message names the entry and the element).
template <class Sim>
void load_checkpoint(Sim& sim, const std::filesystem::path& path) {
  std::uint64_t size = 0;
  std::ifstream in = detail::open_checkpoint(path, size);
  detail::checkpoint_source src(in, path, size);
  const checkpoint_info h = detail::read_checkpoint_header(src, path);
  detail::check_compatible(h, detail::checkpoint_info_of(sim), path);

  // Pass 1: locate every entry and hash the whole file.
  std::vector<detail::checkpoint_entry> entries;
  if (h.entries > src.remaining() / 21)  // each entry takes at least 21 bytes
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is truncated or corrupted: it announces " + std::to_string(h.entries) +
                   " entries in " + std::to_string(src.remaining()) + " bytes");
  entries.reserve(static_cast<std::size_t>(h.entries));
  for (std::uint64_t k = 0; k < h.entries; ++k) {
    detail::checkpoint_entry e;
    const std::string what = "entry " + std::to_string(k);
    const auto len = src.pod<std::uint32_t>(what.c_str());
    if (len == 0 || len > detail::checkpoint_max_name)
      throw io_error("lithodem: checkpoint '" + path.string() + "' is corrupted: " + what +
                     " has a name of " + std::to_string(len) + " bytes");
    e.name.resize(len);
    src.bytes(e.name.data(), len, what.c_str());
    e.kind = src.pod<std::uint8_t>(what.c_str());
    e.element_size = src.pod<std::uint64_t>(what.c_str());
    e.count = src.pod<std::uint64_t>(what.c_str());
    if (e.kind > 1 || e.element_size == 0 ||
        (e.count > 0 && e.element_size > ~std::uint64_t{0} / e.count))
      throw io_error("lithodem: checkpoint '" + path.string() + "' is corrupted: entry '" + e.name +
                     "' has kind " + std::to_string(e.kind) + ", element size " +
                     std::to_string(e.element_size) + " and count " + std::to_string(e.count));
    e.offset = src.position();
    src.skip(e.element_size * e.count, "entry '" + e.name + "'");
    entries.push_back(std::move(e));
  }
  const std::uint64_t hash = src.hash();
  char end[8];
  src.bytes(end, 8, "the trailer");
  const auto stored = src.pod<std::uint64_t>("the trailer");
  if (std::memcmp(end, detail::checkpoint_end, 8) != 0)
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is corrupted: no end marker after the last entry");
  if (stored != hash)
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is corrupted: its content does not match the hash in its trailer");
  if (src.remaining() != 0)
    throw io_error("lithodem: checkpoint '" + path.string() + "' has " +
                   std::to_string(src.remaining()) + " unexpected bytes after its trailer");

  // Pass 2: the scene must visit exactly these entries (names, kinds, element sizes).
  detail::checkpoint_checker checker{entries, path};
  sim.visit_state(checker);
  if (checker.next != entries.size())
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' does not fit this scene: the file has " + std::to_string(entries.size()) +
                   " entries, this scene " + std::to_string(checker.next) +
                   " (first extra entry: '" + entries[checker.next].name + "')");

  // Pass 3: the content must be a state the engine can run.
  in.clear();
  detail::check_checkpoint_content<Sim>(entries, in, path, h);

  // Pass 4: read.
  in.clear();
  detail::checkpoint_reader reader{entries, in, path};
  sim.visit_state(reader);
}

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/checkpoint.hpp
// ---- begin include/lithodem/lab/gauges.hpp
/// \file gauges.hpp
/// \brief Strain gauges made of particles: the sides of a 2D sample (lateral strain) and two
/// horizontal bands inside it (local axial strain).
///
/// A gauge chooses its particles once, by id, when the test starts, and then follows them
/// (Lagrangian markers, like the targets of a laboratory extensometer), so that it measures
/// the deformation of material points and not the motion of whichever particle happens to be
/// outermost.
/// - side_gauge: the height range is cut into horizontal slices; in each slice the particle
///   with the smallest x - r is a left marker and the one with the largest x + r a right
///   marker. The width is mean(x + r over the right markers) - mean(x - r over the left
///   markers), and the lateral strain is its change over its initial value.
/// - axial_gauge: two bands, the particles whose centre lies within half_band of the heights
///   y_a and y_b; the gauge length is the difference of the bands' mean heights.
#ifndef LITHODEM_LAB_GAUGES_HPP
#define LITHODEM_LAB_GAUGES_HPP


#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

namespace detail {

// Slot of a gauge particle; a gauge whose particle was removed cannot measure.
template <class Sim>
slot_index gauge_slot(const Sim& sim, particle_id id, const char* gauge) {
  const slot_index s = sim.particles().slot_of(id);
  if (s == npos32)
    throw invalid_parameter(std::string(gauge) + ": particle id", static_cast<double>(id),
                            "a particle still in the scene (a gauge particle was removed)");
  return s;
}

}  // namespace detail

/// The two sides of a 2D sample over a height range.
class side_gauge {
 public:
  side_gauge() = default;

  /// Chooses the markers among the particles with centres in [y_lo, y_hi], in \p slices
  /// equal horizontal slices (each slice with particles gives one left and one right
  /// marker). \throws invalid_parameter for an empty range, zero slices or no particle.
  template <class Sim>
  static side_gauge select(const Sim& sim, double y_lo, double y_hi, std::size_t slices) {
    check::finite("side_gauge.y_lo", y_lo);
    check::finite("side_gauge.y_hi", y_hi);
    check::less_than("side_gauge.y_lo", y_lo, "side_gauge.y_hi", y_hi);
    if (slices < 1) throw invalid_parameter("side_gauge.slices", 0, ">= 1");
    const auto& x = sim.particles().positions();
    const auto& r = sim.particles().radii();
    const auto& ids = sim.particles().ids();
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> lo(slices, inf), hi(slices, -inf);
    std::vector<std::size_t> left(slices, 0), right(slices, 0);
    for (std::size_t s = 0; s < x.size(); ++s) {
      const double y = static_cast<double>(x[s][1]);
      if (y < y_lo || y > y_hi) continue;
      const auto k = std::min(slices - 1, static_cast<std::size_t>((y - y_lo) / (y_hi - y_lo) *
                                                                   static_cast<double>(slices)));
      const double a = static_cast<double>(x[s][0] - r[s]), b = static_cast<double>(x[s][0] + r[s]);
      if (a < lo[k]) {
        lo[k] = a;
        left[k] = s;
      }
      if (b > hi[k]) {
        hi[k] = b;
        right[k] = s;
      }
    }
    side_gauge g;
    for (std::size_t k = 0; k < slices; ++k) {
      if (lo[k] == inf) continue;
      g.m_left.push_back(ids[left[k]]);
      g.m_right.push_back(ids[right[k]]);
    }
    if (g.m_left.empty())
      throw invalid_parameter("side_gauge: particles with centres in [y_lo, y_hi]", 0, ">= 1");
    g.m_width0 = g.width(sim);
    return g;
  }

  /// Current width (m): mean right edge minus mean left edge of the markers.
  template <class Sim>
  double width(const Sim& sim) const {
    const auto& x = sim.particles().positions();
    const auto& r = sim.particles().radii();
    double a = 0, b = 0;
    for (particle_id id : m_left) {
      const slot_index s = detail::gauge_slot(sim, id, "side_gauge");
      a += static_cast<double>(x[s][0] - r[s]);
    }
    for (particle_id id : m_right) {
      const slot_index s = detail::gauge_slot(sim, id, "side_gauge");
      b += static_cast<double>(x[s][0] + r[s]);
    }
    return b / static_cast<double>(m_right.size()) - a / static_cast<double>(m_left.size());
  }
  /// Width when the markers were chosen (m).
  double initial_width() const noexcept { return m_width0; }
  /// Change of width over the initial width (-), extension positive.
  template <class Sim>
  double extension(const Sim& sim) const {
    return (width(sim) - m_width0) / m_width0;
  }
  /// Ids of the left markers, bottom to top.
  const std::vector<particle_id>& left() const noexcept { return m_left; }
  /// Ids of the right markers, bottom to top.
  const std::vector<particle_id>& right() const noexcept { return m_right; }

  /// Visits the state (lab/state_archive.hpp).
  template <class Visitor>
  void visit(Visitor& v, const std::string& prefix) {
    v.array(prefix + ".left", m_left);
    v.array(prefix + ".right", m_right);
    v.value(prefix + ".width0", m_width0);
  }

 private:
  std::vector<particle_id> m_left, m_right;
  double m_width0 = 0;
};

/// Two horizontal bands of particles whose distance is a gauge length.
class axial_gauge {
 public:
  axial_gauge() = default;

  /// Bands of the particles with |y - y_a| <= half_band and |y - y_b| <= half_band.
  /// \throws invalid_parameter for y_b <= y_a, a non-positive band or an empty band.
  template <class Sim>
  static axial_gauge select(const Sim& sim, double y_a, double y_b, double half_band) {
    check::finite("axial_gauge.y_a", y_a);
    check::less_than("axial_gauge.y_a", y_a, "axial_gauge.y_b", y_b);
    check::positive("axial_gauge.half_band", half_band);
    const auto& x = sim.particles().positions();
    const auto& ids = sim.particles().ids();
    axial_gauge g;
    for (std::size_t s = 0; s < x.size(); ++s) {
      const double y = static_cast<double>(x[s][1]);
      if (std::abs(y - y_a) <= half_band) g.m_lower.push_back(ids[s]);
      if (std::abs(y - y_b) <= half_band) g.m_upper.push_back(ids[s]);
    }
    if (g.m_lower.empty())
      throw invalid_parameter("axial_gauge: particles in the lower band", 0, ">= 1");
    if (g.m_upper.empty())
      throw invalid_parameter("axial_gauge: particles in the upper band", 0, ">= 1");
    g.m_length0 = g.length(sim);
    return g;
  }

  /// Current gauge length (m): mean height of the upper band minus that of the lower band.
  template <class Sim>
  double length(const Sim& sim) const {
    const auto& x = sim.particles().positions();
    double a = 0, b = 0;
    for (particle_id id : m_lower)
      a += static_cast<double>(x[detail::gauge_slot(sim, id, "axial_gauge")][1]);
    for (particle_id id : m_upper)
      b += static_cast<double>(x[detail::gauge_slot(sim, id, "axial_gauge")][1]);
    return b / static_cast<double>(m_upper.size()) - a / static_cast<double>(m_lower.size());
  }
  /// Gauge length when the bands were chosen (m).
  double initial_length() const noexcept { return m_length0; }
  /// Change of the gauge length over its initial value (-), extension positive.
  template <class Sim>
  double extension(const Sim& sim) const {
    return (length(sim) - m_length0) / m_length0;
  }
  /// Ids of the lower band.
  const std::vector<particle_id>& lower() const noexcept { return m_lower; }
  /// Ids of the upper band.
  const std::vector<particle_id>& upper() const noexcept { return m_upper; }

  /// Visits the state (lab/state_archive.hpp).
  template <class Visitor>
  void visit(Visitor& v, const std::string& prefix) {
    v.array(prefix + ".lower", m_lower);
    v.array(prefix + ".upper", m_upper);
    v.value(prefix + ".length0", m_length0);
  }

 private:
  std::vector<particle_id> m_lower, m_upper;
  double m_length0 = 0;
};

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/gauges.hpp
// ---- begin include/lithodem/lab/loading_test.hpp
/// \file loading_test.hpp
/// \brief The loading stage that the lab tests share: the speed ramp, the record every
/// record_strain, the stop rule, the time-step re-estimate, save/resume and the accessors.
///
/// lab::uniaxial_compression and lab::direct_tension derive from loading_test (CRTP) and
/// supply what differs between them: what they drive (platens, grips), how they measure a
/// record, and which strain triggers one. Both load a 2D sample at both ends, symmetrically,
/// at v = eps_dot L0 / 2 each, reached by a linear ramp over the first ramp_strain; a ramp
/// over t_r strains the sample by eps_dot t_r / 2, so t_r = 2 ramp_strain / eps_dot.
///
/// What the derived test provides (it befriends its base, which calls these):
///
///     static constexpr const char* test_name;   // archive kind and messages
///     void set_loading_speed();                 // ends at ramp_fraction() x full speed
///     double loading_strain() const;            // strain that triggers a record (every step)
///     void measure(test_record& r) const;       // axial, gauge and lateral strains,
///                                               // stress_bottom and stress_top
///     void stop_loading();                      // halts the ends once the test has stopped
///     Derived(Sim& sim, State st);              // resume(): the test from a saved state
///     static void check_resumed_state(const Sim&, const State&, const std::string& file);
///                                               // resume(): the derived state fits the scene
///
/// \p State holds at least the fields of compression_state / tension_state that the loop
/// uses (params, setup, failures, bonds0, time0, ramp_time, next_record, records_since_dt,
/// stopped, lateral, gauge, records) and visit() for lab/state_archive.hpp.
#ifndef LITHODEM_LAB_LOADING_TEST_HPP
#define LITHODEM_LAB_LOADING_TEST_HPP

// ---- begin include/lithodem/lab/measurements.hpp
/// \file measurements.hpp
/// \brief What a laboratory test records and how it is evaluated: the stress-strain record,
/// Young's modulus and Poisson's ratio from the initial linear part, the peak, the post-peak
/// stop rule, the quasi-static checks and bond failures by mode against strain.
///
/// Definitions (the weathering paper, section 4.1; docs/lab-tests.md):
/// - Strains and stresses are positive in the loading sense of each test: compression
///   positive in uniaxial compression, extension positive in direct tension. The lateral
///   strain uses the same sign, so it is negative while the sample bulges (compression) or
///   contracts (tension), and Poisson's ratio is nu = -d eps_lat / d eps_ax in both tests.
/// - Axial stress: "computed from the unbalanced forces on top and bottom of the sample
///   averaged by the sample width": the mean of the two end forces (platens or grips) over
///   the width (the narrowest width for a direct-tension specimen).
/// - Axial strain: from the platen (grip) displacement over the initial distance between
///   them. A second, local measure (the gauge strain, lab/gauges.hpp) follows two bands of
///   particles inside the sample, as strain gauges on a laboratory specimen do: it excludes
///   the compliance of the platen contacts.
/// - E: "inferred from the slope of the initial linear segment of the stress-strain curve":
///   the least-squares slope of stress against axial strain over the records of the
///   pre-peak branch whose stress lies between fit_range::low and fit_range::high times the
///   peak stress (default 10 % to 50 %, where the curve of a bonded sample is straight: below
///   10 % the seating of the platens, above 50 % the first bond failures bend it).
/// - nu: "the ratio of the incremental lateral strain to the incremental axial strain": minus
///   the least-squares slope of lateral against axial strain over the same records.
/// - Peak: the largest axial stress recorded and the axial strain there.
/// - Bond failures: the bonds broken since the start of loading, by mode, at every record;
///   the failure rate is their number over the bonds intact at the start of loading (Fig. 15b:
///   tension against shear-rolling).
/// - Quasi-static checks: the force balance of the two ends, |sigma_a - sigma_b| over their
///   mean, on the pre-peak records above fit_range::low x peak, and the inertial number
///   I = eps_dot d sqrt(rho / p) (GDR MiDi 2004) at the peak, with d the mean particle
///   diameter, rho the inertial density (density scaling included) and p = sigma_peak / 2
///   the mean stress of a uniaxial 2D state.
#ifndef LITHODEM_LAB_MEASUREMENTS_HPP
#define LITHODEM_LAB_MEASUREMENTS_HPP

// ---- begin include/lithodem/io/csv.hpp
/// \file csv.hpp
/// \brief CSV time series: a writer for long runs and a reader (for tests and post-processing).
///
/// Format (RFC 4180 with a header line): the first line names the columns, each following
/// line is one row with exactly one cell per column, separated by the delimiter (',' by
/// default), ended by '\n'. Column names carry their unit as a suffix by convention
/// (`time_s`, `step`, `wall0_stress_Pa`, `kinetic_energy_J`), so that a file is
/// self-describing. Numbers are written in their shortest exact form (io/number_format.hpp):
/// a double read back from the file has the same bits. Text cells containing the delimiter, a
/// quote or a line break are quoted, with quotes doubled.
///
/// The writer buffers rows in the stream and flushes on flush(), every `flush_every` rows if
/// set, and on destruction, so a crashed run loses at most the unflushed rows. Opened in
/// append mode on an existing file it checks that the header is the same and drops a
/// partially written last line, so a run resumed from a checkpoint (io/checkpoint.hpp) can
/// continue its time series; truncate_csv_after() removes the rows written after the
/// checkpoint was taken.
#ifndef LITHODEM_IO_CSV_HPP
#define LITHODEM_IO_CSV_HPP


#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace lithodem::io {

/// One cell of a CSV row: a floating-point number, an integer or a text.
class csv_cell {
 public:
  /// A floating-point cell (written in its shortest exact form).
  template <class T>
  requires std::is_floating_point_v<T> csv_cell(T v)
  noexcept
      : m_kind(kind::floating), m_double(static_cast<double>(v)) {}  // NOLINT: implicit by design
  /// An integer cell (written exactly).
  template <class T>
  requires(std::is_integral_v<T> && !std::is_same_v<T, bool> && std::is_signed_v<T>) csv_cell(T v)
  noexcept : m_kind(kind::signed_int), m_int(static_cast<std::int64_t>(v)) {}  // NOLINT
  /// An unsigned integer cell (written exactly).
  template <class T>
  requires(std::is_integral_v<T> && !std::is_same_v<T, bool> && std::is_unsigned_v<T>) csv_cell(T v)
  noexcept : m_kind(kind::unsigned_int), m_uint(static_cast<std::uint64_t>(v)) {}  // NOLINT
  /// A boolean cell, written as 0 or 1.
  csv_cell(bool v) noexcept : m_kind(kind::unsigned_int), m_uint(v ? 1u : 0u) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(std::string_view s) : m_kind(kind::text), m_text(s) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(const char* s) : m_kind(kind::text), m_text(s) {}  // NOLINT
  /// A text cell (quoted when needed).
  csv_cell(const std::string& s) : m_kind(kind::text), m_text(s) {}  // NOLINT

  /// Appends the cell's text to \p out.
  void append_to(std::string& out, char delimiter) const {
    switch (m_kind) {
      case kind::floating: append_number(out, m_double); break;
      case kind::signed_int: append_number(out, m_int); break;
      case kind::unsigned_int: append_number(out, m_uint); break;
      case kind::text: append_text(out, m_text, delimiter); break;
    }
  }

  /// Appends \p s, quoted if it contains the delimiter, a quote, a line break or leading or
  /// trailing blanks (which some readers would strip).
  static void append_text(std::string& out, std::string_view s, char delimiter) {
    const bool quote =
        s.find_first_of(std::string{delimiter, '"', '\n', '\r'}) != std::string_view::npos ||
        (!s.empty() && (s.front() == ' ' || s.back() == ' '));
    if (!quote) {
      out.append(s);
      return;
    }
    out.push_back('"');
    for (char c : s) {
      if (c == '"') out.push_back('"');
      out.push_back(c);
    }
    out.push_back('"');
  }

 private:
  enum class kind : std::uint8_t { floating, signed_int, unsigned_int, text };
  kind m_kind;
  double m_double = 0;
  std::int64_t m_int = 0;
  std::uint64_t m_uint = 0;
  std::string m_text;
};

/// Options of csv_writer.
struct csv_options {
  char delimiter = ',';         ///< cell separator (',' ';' or '\t' are usual)
  bool append = false;          ///< continue an existing file with the same header
  std::size_t flush_every = 0;  ///< flush after this many rows (0: only on flush() and close)
};

namespace detail {

inline std::string csv_errno_text() { return std::strerror(errno); }

// Splits one CSV record starting at text[pos]; advances pos past the record's line break.
// Handles quoted cells with doubled quotes and line breaks inside quotes. Returns false at
// end of input. Throws io_error for an unterminated quote.
inline bool csv_split_record(std::string_view text, std::size_t& pos, char delimiter,
                             std::vector<std::string>& cells, std::size_t& line,
                             std::string_view source) {
  cells.clear();
  if (pos >= text.size()) return false;
  const std::size_t start_line = line;
  std::string cell;
  bool in_quotes = false;
  bool was_quoted = false;
  while (pos < text.size()) {
    const char c = text[pos];
    if (in_quotes) {
      if (c == '"') {
        if (pos + 1 < text.size() && text[pos + 1] == '"') {
          cell.push_back('"');
          pos += 2;
          continue;
        }
        in_quotes = false;
        ++pos;
        continue;
      }
      if (c == '\n') ++line;
      cell.push_back(c);
      ++pos;
      continue;
    }
    if (c == '"' && cell.empty() && !was_quoted) {
      in_quotes = true;
      was_quoted = true;
      ++pos;
      continue;
    }
    if (c == delimiter) {
      cells.push_back(std::move(cell));
      cell.clear();
      was_quoted = false;
      ++pos;
      continue;
    }
    if (c == '\r' && pos + 1 < text.size() && text[pos + 1] == '\n') {
      ++pos;
      continue;
    }
    if (c == '\n') {
      ++pos;
      ++line;
      cells.push_back(std::move(cell));
      return true;
    }
    cell.push_back(c);
    ++pos;
  }
  if (in_quotes)
    throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(start_line) +
                   ": unterminated quoted CSV cell");
  cells.push_back(std::move(cell));
  ++line;
  return true;
}

inline std::string csv_read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open CSV file '" + path.string() +
                   "' for reading: " + csv_errno_text());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace detail

/// Writes a CSV time series row by row.
class csv_writer {
 public:
  /// Creates (or, with options.append, continues) the file \p path with these columns.
  /// \throws invalid_parameter for an empty column list, an empty or duplicate column name or
  /// a name containing the delimiter, a quote or a line break.
  /// \throws io_error if the file cannot be opened, or (append) its header differs.
  csv_writer(const std::filesystem::path& path, std::vector<std::string> columns,
             csv_options options = {})
      : m_path(path), m_columns(std::move(columns)), m_options(options) {
    if (m_options.delimiter == '"' || m_options.delimiter == '\n' || m_options.delimiter == '\r')
      throw invalid_parameter("csv.delimiter", static_cast<double>(m_options.delimiter),
                              "a character other than a quote or a line break");
    if (m_columns.empty()) throw invalid_parameter("csv.columns.size", 0, ">= 1");
    for (std::size_t c = 0; c < m_columns.size(); ++c) {
      const std::string& name = m_columns[c];
      const std::string pname = "csv.columns[" + std::to_string(c) + "]";
      if (name.empty())
        throw invalid_parameter(pname + ".size", 0, ">= 1 (a column needs a name, e.g. time_s)");
      if (name.find_first_of(std::string{m_options.delimiter, '"', '\n', '\r'}) !=
          std::string::npos)
        throw invalid_parameter(pname + " ('" + name + "') position of a forbidden character",
                                static_cast<double>(name.find_first_of(
                                    std::string{m_options.delimiter, '"', '\n', '\r'})),
                                "none: a column name may not contain the delimiter, a quote or "
                                "a line break");
      for (std::size_t k = 0; k < c; ++k) {
        if (m_columns[k] == name)
          throw invalid_parameter(pname + " ('" + name + "') duplicates column",
                                  static_cast<double>(k), "unique column names");
      }
    }
    std::string header;
    for (std::size_t c = 0; c < m_columns.size(); ++c) {
      if (c) header.push_back(m_options.delimiter);
      header += m_columns[c];
    }
    bool write_header = true;
    if (m_options.append && std::filesystem::exists(path) && std::filesystem::file_size(path) > 0) {
      const std::string text = detail::csv_read_all(path);
      const std::size_t eol = text.find('\n');
      std::string first = text.substr(0, eol);
      if (!first.empty() && first.back() == '\r') first.pop_back();
      if (first != header)
        throw io_error("lithodem: cannot append to CSV file '" + path.string() +
                       "': its header is '" + first + "', this writer's is '" + header + "'");
      if (eol == std::string::npos) {
        // Only the header, without its line break: write it again, whole.
        std::filesystem::resize_file(path, 0);
      } else {
        // Drop a partially written last row (a run killed in the middle of a write).
        const std::size_t keep = text.back() == '\n' ? text.size() : text.rfind('\n') + 1;
        if (keep < text.size()) std::filesystem::resize_file(path, keep);
        std::size_t lines = 0;
        for (std::size_t k = 0; k < keep; ++k) lines += text[k] == '\n';
        m_rows = lines - 1;
        write_header = false;
      }
    }
    m_out.open(path, m_options.append ? std::ios::binary | std::ios::app
                                      : std::ios::binary | std::ios::trunc);
    if (!m_out)
      throw io_error("lithodem: cannot open CSV file '" + path.string() +
                     "' for writing: " + detail::csv_errno_text());
    if (write_header) {
      header.push_back('\n');
      m_out << header;
      m_out.flush();
      check_stream();
    }
  }

  csv_writer(const csv_writer&) = delete;
  csv_writer& operator=(const csv_writer&) = delete;
  csv_writer(csv_writer&&) = default;
  csv_writer& operator=(csv_writer&&) = default;
  /// Flushes the remaining rows.
  ~csv_writer() {
    if (m_out.is_open()) m_out.flush();
  }

  /// Appends one row, one cell per column: `w.row({sim.time(), sim.step_count(), stress})`.
  /// \throws invalid_parameter if the number of cells differs from the number of columns.
  /// \throws io_error if the write fails.
  void row(std::initializer_list<csv_cell> cells) { write_row(cells.begin(), cells.size()); }
  /// Appends one row of numbers.
  void row(std::span<const double> values) {
    m_line.clear();
    check_size(values.size());
    for (std::size_t c = 0; c < values.size(); ++c) {
      if (c) m_line.push_back(m_options.delimiter);
      append_number(m_line, values[c]);
    }
    emit();
  }
  /// Appends one row of cells.
  void row(const std::vector<csv_cell>& cells) { write_row(cells.data(), cells.size()); }

  /// Writes the buffered rows to the file.
  void flush() {
    m_out.flush();
    check_stream();
  }

  /// Column names.
  const std::vector<std::string>& columns() const noexcept { return m_columns; }
  /// Number of data rows in the file (rows found when appending included).
  std::size_t rows() const noexcept { return m_rows; }
  /// The file.
  const std::filesystem::path& path() const noexcept { return m_path; }

 private:
  void write_row(const csv_cell* cells, std::size_t n) {
    check_size(n);
    m_line.clear();
    for (std::size_t c = 0; c < n; ++c) {
      if (c) m_line.push_back(m_options.delimiter);
      cells[c].append_to(m_line, m_options.delimiter);
    }
    emit();
  }
  void check_size(std::size_t n) const {
    if (n != m_columns.size())
      throw invalid_parameter("csv row size (file '" + m_path.string() + "')",
                              static_cast<double>(n),
                              "== the number of columns (" + std::to_string(m_columns.size()) +
                                  ")");
  }
  void emit() {
    m_line.push_back('\n');
    m_out.write(m_line.data(), static_cast<std::streamsize>(m_line.size()));
    ++m_rows;
    if (m_options.flush_every > 0 && m_rows % m_options.flush_every == 0) m_out.flush();
    check_stream();
  }
  void check_stream() const {
    if (!m_out)
      throw io_error("lithodem: writing CSV file '" + m_path.string() +
                     "' failed: " + detail::csv_errno_text());
  }

  std::filesystem::path m_path;
  std::vector<std::string> m_columns;
  csv_options m_options;
  std::ofstream m_out;
  std::string m_line;  // reused row buffer: no allocation per row once it has grown
  std::size_t m_rows = 0;
};

/// A CSV file read into memory: column names and text cells.
class csv_table {
 public:
  /// A table with these columns and rows (rows must have one cell per column).
  csv_table(std::vector<std::string> columns, std::vector<std::vector<std::string>> cells,
            std::string source = "CSV")
      : m_columns(std::move(columns)), m_cells(std::move(cells)), m_source(std::move(source)) {}

  /// Column names.
  const std::vector<std::string>& columns() const noexcept { return m_columns; }
  /// Number of data rows.
  std::size_t rows() const noexcept { return m_cells.size(); }
  /// Text of cell (row, column).
  const std::string& text(std::size_t row, std::size_t column) const {
    return m_cells.at(row).at(column);
  }
  /// True if the table has a column of this name.
  bool has_column(std::string_view name) const noexcept {
    for (const auto& c : m_columns)
      if (c == name) return true;
    return false;
  }
  /// Index of a column. \throws io_error naming the available columns if there is none.
  std::size_t column_index(std::string_view name) const {
    for (std::size_t c = 0; c < m_columns.size(); ++c)
      if (m_columns[c] == name) return c;
    std::string list;
    for (const auto& c : m_columns) list += (list.empty() ? "" : ", ") + c;
    throw io_error("lithodem: " + m_source + " has no column '" + std::string(name) +
                   "' (columns: " + list + ")");
  }
  /// Cell (row, column) as a number. \throws io_error naming the data line and column if the
  /// cell is not a number.
  double number(std::size_t row, std::size_t column) const {
    const std::string& t = text(row, column);
    const auto v = parse_number<double>(t);
    if (!v)
      throw io_error("lithodem: " + m_source + ": data row " + std::to_string(row + 1) + " (line " +
                     std::to_string(row + 2) + "), column '" + m_columns[column] + "': '" + t +
                     "' is not a number");
    return *v;
  }
  /// A whole column as numbers.
  std::vector<double> column(std::string_view name) const {
    const std::size_t c = column_index(name);
    std::vector<double> out(rows());
    for (std::size_t r = 0; r < rows(); ++r) out[r] = number(r, c);
    return out;
  }

 private:
  std::vector<std::string> m_columns;
  std::vector<std::vector<std::string>> m_cells;
  std::string m_source;
};

/// Parses CSV text with a header line. \p source names the text in error messages.
/// \throws io_error for an empty text, a row whose cell count differs from the header's, or
/// an unterminated quote (with its line number).
inline csv_table parse_csv(std::string_view text, char delimiter = ',',
                           std::string_view source = "CSV text") {
  std::size_t pos = 0, line = 1;
  std::vector<std::string> header;
  if (!detail::csv_split_record(text, pos, delimiter, header, line, source))
    throw io_error("lithodem: " + std::string(source) + " is empty (no header line)");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> cells;
  for (;;) {
    const std::size_t record_line = line;
    if (!detail::csv_split_record(text, pos, delimiter, cells, line, source)) break;
    if (cells.size() == 1 && cells[0].empty()) continue;  // blank line
    if (cells.size() != header.size())
      throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(record_line) + ": " +
                     std::to_string(cells.size()) + " cells, the header has " +
                     std::to_string(header.size()));
    rows.push_back(cells);
  }
  return csv_table(std::move(header), std::move(rows), std::string(source));
}

/// Reads a CSV file with a header line. \throws io_error (see parse_csv()).
inline csv_table read_csv(const std::filesystem::path& path, char delimiter = ',') {
  return parse_csv(detail::csv_read_all(path), delimiter, "CSV file '" + path.string() + "'");
}

/// Removes every data row from the first one whose numeric cell in \p column is greater
/// than \p value (the rows a run wrote after the checkpoint it is resumed from), and a
/// partial last line. Returns the number of complete rows removed. \throws io_error if the file
/// cannot be read or written or has no such column.
inline std::size_t truncate_csv_after(const std::filesystem::path& path, std::string_view column,
                                      double value, char delimiter = ',') {
  const std::string text = detail::csv_read_all(path);
  const std::string source = "CSV file '" + path.string() + "'";
  std::size_t pos = 0, line = 1;
  std::vector<std::string> cells;
  if (!detail::csv_split_record(text, pos, delimiter, cells, line, source))
    throw io_error("lithodem: " + source + " is empty (no header line)");
  const csv_table header(cells, {}, source);
  const std::size_t col = header.column_index(column);
  std::size_t keep = pos;
  std::size_t removed = 0;
  bool cut = false;
  while (pos < text.size()) {
    const std::size_t record_start = pos;
    const std::size_t record_line = line;
    detail::csv_split_record(text, pos, delimiter, cells, line, source);
    const bool complete = text[pos - 1] == '\n';
    if (cells.size() == 1 && cells[0].empty()) {
      if (!cut) keep = pos;
      continue;
    }
    if (!complete) break;  // partial last line: dropped
    if (cut) {
      ++removed;
      continue;
    }
    if (col >= cells.size())
      throw io_error("lithodem: " + source + ":" + std::to_string(record_line) + ": too few cells");
    const auto v = parse_number<double>(cells[col]);
    if (!v)
      throw io_error("lithodem: " + source + ":" + std::to_string(record_line) + ": '" +
                     cells[col] + "' in column '" + std::string(column) + "' is not a number");
    if (*v > value) {
      cut = true;
      keep = record_start;
      ++removed;
      continue;
    }
    keep = pos;
  }
  std::filesystem::resize_file(path, keep);
  return removed;
}

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/csv.hpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace lithodem::lab {

/// One recorded state of a loading test (SI; positive in the loading sense, see the file
/// comment).
struct test_record {
  std::uint64_t step = 0;                ///< step count of the scene
  double time = 0;                       ///< simulated time (s)
  double axial_strain = 0;               ///< from the platen (grip) displacement (-)
  double gauge_strain = 0;               ///< from the two gauge bands inside the sample (-)
  double lateral_strain = 0;             ///< from the sample's sides (-)
  double axial_stress = 0;               ///< mean of the two end stresses (Pa)
  double stress_bottom = 0;              ///< stress from the bottom platen or grip (Pa)
  double stress_top = 0;                 ///< stress from the top platen or grip (Pa)
  std::uint64_t broken_tension = 0;      ///< bonds broken in tension since loading began
  std::uint64_t broken_compression = 0;  ///< bonds broken in compression since loading began
  std::uint64_t broken_shear = 0;        ///< bonds broken in shear since loading began
  std::uint64_t broken_rolling = 0;      ///< bonds broken in rolling since loading began

  /// Bonds broken since loading began, all modes.
  std::uint64_t broken() const noexcept {
    return broken_tension + broken_compression + broken_shear + broken_rolling;
  }
};

/// The stress window of the elastic fit, as fractions of the peak stress.
struct fit_range {
  double low = 0.1;   ///< lower end / peak stress, [0, high)
  double high = 0.5;  ///< upper end / peak stress, (low, 1]

  /// \throws invalid_parameter naming the bad fraction.
  void validate() const {
    check::in_half_open("fit_range.low", low, 0.0, 1.0);
    check::in_closed("fit_range.high", high, 0.0, 1.0);
    check::less_than("fit_range.low", low, "fit_range.high", high);
  }
};

/// When a loading test stops.
struct stop_rule {
  /// Stop once the stress has fallen below this fraction of the peak after the peak, (0, 1).
  double post_peak_fraction = 0.7;
  /// The drop counts only if the peak is not among the first this many records (a transient
  /// at the start of loading is not a failure), >= 1.
  std::size_t min_records_before_peak = 10;
  /// Stop at this axial strain in any case (-), > 0.
  double max_strain = 0.02;
  /// Refuse a test whose loading to max_strain would take more steps than this, and stop one
  /// with an error that has taken this many (a time step that shrank far), >= 1.
  std::uint64_t max_steps = 1000000000;

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::in_open("stop_rule.post_peak_fraction", post_peak_fraction, 0.0, 1.0);
    if (min_records_before_peak < 1)
      throw invalid_parameter("stop_rule.min_records_before_peak", 0, ">= 1");
    check::positive("stop_rule.max_strain", max_strain);
    if (max_steps < 1) throw invalid_parameter("stop_rule.max_steps", 0, ">= 1");
  }
};

/// Why a loading test stopped.
enum class stop_reason : std::uint8_t {
  running = 0,     ///< not stopped yet
  post_peak_drop,  ///< the stress fell below post_peak_fraction x peak after the peak
  max_strain,      ///< stop_rule::max_strain reached
};

/// Lower-case name of a stop reason.
inline const char* to_string(stop_reason r) noexcept {
  switch (r) {
    case stop_reason::running: return "running";
    case stop_reason::post_peak_drop: return "post_peak_drop";
    case stop_reason::max_strain: return "max_strain";
  }
  return "unknown";
}

/// The peak of a record.
struct peak_point {
  std::size_t index = 0;  ///< record index
  double stress = 0;      ///< peak axial stress (Pa)
  double strain = 0;      ///< axial strain at the peak (-)
};

/// The largest axial stress of the records (the first one if several are equal).
/// \throws invalid_parameter for an empty record.
inline peak_point find_peak(const std::vector<test_record>& r) {
  if (r.empty()) throw invalid_parameter("records.size", 0, ">= 1");
  peak_point p;
  p.stress = r[0].axial_stress;
  p.strain = r[0].axial_strain;
  for (std::size_t k = 1; k < r.size(); ++k) {
    if (r[k].axial_stress > p.stress) {
      p = {k, r[k].axial_stress, r[k].axial_strain};
    }
  }
  return p;
}

/// Evaluates the stop rule on the records so far (call after each new record).
inline stop_reason check_stop(const std::vector<test_record>& r, const stop_rule& rule) {
  if (r.empty()) return stop_reason::running;
  const test_record& last = r.back();
  if (last.axial_strain >= rule.max_strain) return stop_reason::max_strain;
  const peak_point p = find_peak(r);
  if (p.index >= rule.min_records_before_peak && p.index + 1 < r.size() && p.stress > 0 &&
      last.axial_stress < rule.post_peak_fraction * p.stress)
    return stop_reason::post_peak_drop;
  return stop_reason::running;
}

/// Least-squares straight line y = intercept + slope x.
struct line_fit {
  double slope = 0;        ///< dy/dx
  double intercept = 0;    ///< y at x = 0
  double r_squared = 0;    ///< coefficient of determination (1 for collinear points)
  std::size_t points = 0;  ///< number of points used
};

/// Fits a line to (x[k], y[k]). \throws invalid_parameter for fewer than two points, sizes
/// that differ or x values that are all equal.
inline line_fit fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw invalid_parameter("fit_line.y.size", static_cast<double>(y.size()),
                            "equal to x.size() (" + std::to_string(x.size()) + ")");
  if (x.size() < 2)
    throw invalid_parameter("fit_line.points", static_cast<double>(x.size()), ">= 2");
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    mx += x[k];
    my += y[k];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxx += (x[k] - mx) * (x[k] - mx);
    sxy += (x[k] - mx) * (y[k] - my);
    syy += (y[k] - my) * (y[k] - my);
  }
  if (!(sxx > 0)) throw invalid_parameter("fit_line.x spread", sxx, "> 0 (the x values differ)");
  line_fit f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.r_squared = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
  f.points = x.size();
  return f;
}

/// Elastic constants from the initial linear part of the curve.
struct elastic_fit {
  double E = 0;                ///< Young's modulus from the axial (platen/grip) strain (Pa)
  double nu = 0;               ///< Poisson's ratio -d eps_lat / d eps_ax (-)
  double E_gauge = 0;          ///< Young's modulus from the gauge strain (Pa)
  double nu_gauge = 0;         ///< Poisson's ratio -d eps_lat / d eps_gauge (-)
  double r_squared = 0;        ///< of the stress-axial strain line
  double r_squared_gauge = 0;  ///< of the stress-gauge strain line
  std::size_t first = 0;       ///< first record of the fit
  std::size_t last = 0;        ///< last record of the fit
  double stress_low = 0;       ///< stress at the first record (Pa)
  double stress_high = 0;      ///< stress at the last record (Pa)
  std::size_t points = 0;      ///< records used
};

/// E and nu over the records of the pre-peak branch with stress in [low, high] x peak: from
/// the first record at or above the lower bound to the last record before the peak at or
/// below the upper bound. \throws invalid_parameter if fewer than three records fall in
/// the window (record more densely, or widen the range).
inline elastic_fit fit_elastic(const std::vector<test_record>& r, const fit_range& range = {}) {
  range.validate();
  const peak_point p = find_peak(r);
  const double lo = range.low * p.stress, hi = range.high * p.stress;
  std::size_t first = p.index + 1;
  for (std::size_t k = 0; k <= p.index; ++k) {
    if (r[k].axial_stress >= lo) {
      first = k;
      break;
    }
  }
  std::size_t last = first;
  bool found = false;
  for (std::size_t k = first; k <= p.index && first <= p.index; ++k) {
    if (r[k].axial_stress <= hi) {
      last = k;
      found = true;
    }
  }
  const std::size_t count = found ? last - first + 1 : 0;
  if (count < 3)
    throw invalid_parameter("fit_elastic: records in the fit window", static_cast<double>(count),
                            ">= 3 (record the curve more densely or widen fit_range)");
  std::vector<double> s, ea, eg, el;
  for (std::size_t k = first; k <= last; ++k) {
    s.push_back(r[k].axial_stress);
    ea.push_back(r[k].axial_strain);
    eg.push_back(r[k].gauge_strain);
    el.push_back(r[k].lateral_strain);
  }
  elastic_fit f;
  const line_fit se = fit_line(ea, s);
  f.E = se.slope;
  f.r_squared = se.r_squared;
  f.nu = -fit_line(ea, el).slope;
  const line_fit sg = fit_line(eg, s);
  f.E_gauge = sg.slope;
  f.r_squared_gauge = sg.r_squared;
  f.nu_gauge = -fit_line(eg, el).slope;
  f.first = first;
  f.last = last;
  f.stress_low = r[first].axial_stress;
  f.stress_high = r[last].axial_stress;
  f.points = count;
  return f;
}

/// Force balance of the two ends: max |sigma_bottom - sigma_top| / |mean| over the pre-peak
/// records whose stress is at least low_fraction x peak (0 if there is none).
inline double max_force_imbalance(const std::vector<test_record>& r, double low_fraction = 0.1) {
  if (r.empty()) return 0;
  const peak_point p = find_peak(r);
  double worst = 0;
  for (std::size_t k = 0; k <= p.index; ++k) {
    const double m = 0.5 * (r[k].stress_bottom + r[k].stress_top);
    if (!(r[k].axial_stress >= low_fraction * p.stress) || !(std::abs(m) > 0)) continue;
    worst = std::max(worst, std::abs(r[k].stress_bottom - r[k].stress_top) / std::abs(m));
  }
  return worst;
}

/// Inertial number I = strain_rate d sqrt(rho / p) (GDR MiDi 2004) of a test at mean stress
/// p (Pa), mean particle diameter d (m) and inertial density rho (kg/m^3); infinity for
/// p <= 0.
inline double inertial_number(double strain_rate, double diameter, double density,
                              double mean_stress) {
  if (!(mean_stress > 0)) return std::numeric_limits<double>::infinity();
  return std::abs(strain_rate) * diameter * std::sqrt(density / mean_stress);
}

/// Limits of the quasi-static checks.
struct quasi_static_limits {
  double force_imbalance = 0.05;  ///< largest accepted end-force imbalance (-)
  double inertial_number = 1e-3;  ///< largest accepted inertial number (-)
};

/// The evaluation of a loading test.
struct test_summary {
  elastic_fit elastic;                         ///< E and nu (valid if elastic_ok)
  bool elastic_ok = false;                     ///< the fit window held enough records
  peak_point peak;                             ///< peak stress and strain
  double force_imbalance = 0;                  ///< max end-force imbalance before the peak (-)
  double force_imbalance_at_peak = 0;          ///< the imbalance at the peak record (-)
  double inertial_number = 0;                  ///< at the peak (-)
  bool quasi_static = false;                   ///< both checks within quasi_static_limits
  std::uint64_t bonds_at_start = 0;            ///< intact bonds when loading began
  std::uint64_t broken_tension = 0;            ///< bonds broken in tension during loading
  std::uint64_t broken_compression = 0;        ///< bonds broken in compression during loading
  std::uint64_t broken_shear = 0;              ///< bonds broken in shear during loading
  std::uint64_t broken_rolling = 0;            ///< bonds broken in rolling during loading
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
};

/// Evaluates a record. \p strain_rate (1/s), \p diameter (mean particle diameter, m) and
/// \p density (inertial, kg/m^3) enter the inertial number.
inline test_summary summarize(const std::vector<test_record>& r, const fit_range& range,
                              const quasi_static_limits& limits, double strain_rate,
                              double diameter, double density, std::uint64_t bonds_at_start,
                              stop_reason stopped) {
  test_summary s;
  s.peak = find_peak(r);
  try {
    s.elastic = fit_elastic(r, range);
    s.elastic_ok = true;
  } catch (const invalid_parameter&) {
    s.elastic_ok = false;  // too few records in the window: reported, not fatal
  }
  s.force_imbalance = max_force_imbalance(r, range.low);
  const test_record& pk = r[s.peak.index];
  const double m = 0.5 * (pk.stress_bottom + pk.stress_top);
  s.force_imbalance_at_peak =
      std::abs(m) > 0 ? std::abs(pk.stress_bottom - pk.stress_top) / std::abs(m) : 0.0;
  s.inertial_number = inertial_number(strain_rate, diameter, density, 0.5 * s.peak.stress);
  s.quasi_static =
      s.force_imbalance <= limits.force_imbalance && s.inertial_number <= limits.inertial_number;
  s.bonds_at_start = bonds_at_start;
  s.broken_tension = r.back().broken_tension;
  s.broken_compression = r.back().broken_compression;
  s.broken_shear = r.back().broken_shear;
  s.broken_rolling = r.back().broken_rolling;
  s.stopped = stopped;
  return s;
}

/// How a loading test was set up and run (reported with its summary).
struct test_setup {
  double width = 0;                  ///< width the stress is taken over (m): sample or neck width
  double length = 0;                 ///< initial distance between the platens or grips (m)
  double strain_rate = 0;            ///< prescribed axial strain rate (1/s)
  double end_velocity = 0;           ///< speed of each platen or grip (m/s)
  double time_step = 0;              ///< time step when loading began (s)
  double mass_scale = 1;             ///< density-scaling factor of the scene (-)
  double mean_diameter = 0;          ///< mean particle diameter (m)
  double inertial_density = 0;       ///< mean particle density times the mass scale (kg/m^3)
  bool at_rest = false;              ///< the sample came to rest before loading
  std::uint64_t rest_steps = 0;      ///< steps taken to bring it to rest
  double rest_mechanical_ratio = 0;  ///< mechanical ratio when loading began
  std::uint64_t loading_steps = 0;   ///< steps of the loading so far

  /// Lists the members for lab/state_archive.hpp, which then writes the padding after
  /// at_rest as zeros (the same state gives the same bytes).
  template <class F>
  void archive_fields(F& f) const {
    f(width);
    f(length);
    f(strain_rate);
    f(end_velocity);
    f(time_step);
    f(mass_scale);
    f(mean_diameter);
    f(inertial_density);
    f(at_rest);
    f(rest_steps);
    f(rest_mechanical_ratio);
    f(loading_steps);
  }
};

/// Refuses a test whose loaded ends move by too little per step for the scene's scalar to
/// resolve. Positions are resolved to epsilon x |x|; an increment below half of that is
/// rounded away, and the lateral motion of the sides (about nu W / L of the ends' motion) is
/// ten times smaller than the ends'. In float, the paper's basalt at 5 /s (time step ~1e-8 s)
/// moves the platens of a 3 cm sample by about 1e-9 m per step, below the 3.5e-9 m to which
/// float resolves a coordinate of 3 cm: nu came out at 0.81 and E 43 % low without any other
/// symptom (docs/speed-accuracy.md). Required: the end
/// displacement per step at least 1000 x the resolution (lateral increments then carry a
/// rounding error below about 1 %).
/// \throws domain_error naming both numbers and what to change.
template <class Scalar>
void check_motion_resolution(double end_step, double coordinate, const char* test) {
  static_assert(std::is_floating_point_v<Scalar>);
  const double resolution =
      static_cast<double>(std::numeric_limits<Scalar>::epsilon()) * std::abs(coordinate);
  if (end_step >= 1000.0 * resolution) return;
  std::ostringstream os;
  os.precision(3);
  os << "lithodem: " << test << ": the loaded ends move " << end_step << " m per step, but "
     << (std::is_same_v<Scalar, float> ? "float" : "this scalar's") << " positions near "
     << coordinate << " m are resolved only to " << resolution
     << " m (required: a step >= 1000 x the resolution); use a double space (dim2), or move the "
        "sample to the origin";
  throw domain_error(os.str());
}

/// The farthest coordinate of a scene's detection domain from the origin (m).
template <class Sim>
double farthest_coordinate(const Sim& sim) {
  const auto& d = sim.domain();
  return std::max(static_cast<double>(d.lo.cwiseAbs().maxCoeff()),
                  static_cast<double>(d.hi.cwiseAbs().maxCoeff()));
}

/// Mean diameter (m), largest radius (m) and mean inertial density (kg/m^3, density
/// scaling included) of a 2D scene's particles.
struct particle_scales {
  double mean_diameter = 0;     ///< mean of 2 r (m)
  double max_radius = 0;        ///< largest radius (m)
  double inertial_density = 0;  ///< mean of mass_scale x mass / (pi r^2 x unit thickness)

  /// The scales of \p sim's particles. \throws invalid_parameter for an empty scene.
  template <class Sim>
  static particle_scales of(const Sim& sim) {
    static_assert(Sim::dim == 2, "particle_scales: 2D scenes");
    const auto& p = sim.particles();
    if (p.size() == 0) throw invalid_parameter("particle_scales: particles", 0, ">= 1");
    particle_scales s;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double r = static_cast<double>(p.radii()[k]);
      s.mean_diameter += 2 * r;
      s.max_radius = std::max(s.max_radius, r);
      s.inertial_density +=
          static_cast<double>(p.masses()[k]) / (std::numbers::pi * r * r * units::unit_thickness);
    }
    s.mean_diameter /= static_cast<double>(p.size());
    s.inertial_density *= static_cast<double>(p.mass_scale()) / static_cast<double>(p.size());
    return s;
  }
};

/// Bonds broken by mode since a baseline (the start of loading), from the scene's event log.
struct failure_counter {
  std::uint64_t base[5] = {0, 0, 0, 0, 0};  ///< counts of each failure_mode at the baseline
  std::uint64_t events = 0;                 ///< size of the event log at the baseline

  /// Takes the baseline now.
  template <class Sim>
  static failure_counter start(const Sim& sim) {
    failure_counter c;
    for (int m = 0; m < 5; ++m)
      c.base[m] = sim.events().count(static_cast<contact::failure_mode>(m));
    c.events = sim.events().size();
    return c;
  }
  /// Writes the counts since the baseline into \p r.
  template <class Sim>
  void fill(const Sim& sim, test_record& r) const {
    using contact::failure_mode;
    auto n = [&](failure_mode m) { return sim.events().count(m) - base[static_cast<int>(m)]; };
    r.broken_tension = n(failure_mode::tension);
    r.broken_compression = n(failure_mode::compression);
    r.broken_shear = n(failure_mode::shear);
    r.broken_rolling = n(failure_mode::rolling);
  }
};

/// Column names of write_records_csv().
inline std::vector<std::string> record_csv_columns() {
  return {"step",
          "time_s",
          "axial_strain",
          "gauge_strain",
          "lateral_strain",
          "axial_stress_Pa",
          "stress_bottom_Pa",
          "stress_top_Pa",
          "broken_tension",
          "broken_compression",
          "broken_shear",
          "broken_rolling",
          "tension_failure_rate",
          "shear_rolling_failure_rate"};
}

/// Writes one record as a row of \p w (columns of record_csv_columns(); the failure rates are
/// broken bonds over \p bonds_at_start). Rows streamed one by one and write_records_csv()
/// give the same bytes.
inline void write_record_row(io::csv_writer& w, const test_record& x,
                             std::uint64_t bonds_at_start) {
  const double b0 = bonds_at_start > 0 ? static_cast<double>(bonds_at_start) : 1.0;
  w.row({x.step, x.time, x.axial_strain, x.gauge_strain, x.lateral_strain, x.axial_stress,
         x.stress_bottom, x.stress_top, x.broken_tension, x.broken_compression, x.broken_shear,
         x.broken_rolling, static_cast<double>(x.broken_tension) / b0,
         static_cast<double>(x.broken_shear + x.broken_rolling) / b0});
}

/// Writes the record as CSV (columns of record_csv_columns(); strains dimensionless, the
/// failure rates are broken bonds over \p bonds_at_start).
/// \throws io_error if the file cannot be written.
inline void write_records_csv(const std::filesystem::path& path, const std::vector<test_record>& r,
                              std::uint64_t bonds_at_start) {
  io::csv_writer w(path, record_csv_columns());
  for (const auto& x : r) write_record_row(w, x, bonds_at_start);
  w.flush();
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/measurements.hpp
// ---- begin include/lithodem/lab/state_archive.hpp
/// \file state_archive.hpp
/// \brief A small binary archive of named values and arrays: the state of a laboratory test
/// (its record, gauges, loading settings) saved next to the scene's checkpoint so that a test
/// resumed from both ends bit-identical to an uninterrupted one.
///
/// The scene itself is saved by io/checkpoint.hpp; a lab test's own state (what it measured
/// so far and how it measures) lives in the test object and is written here, in the same
/// spirit: every entry is named and sized, native byte order (recorded), and the file ends
/// with a hash of its content, so a wrong, truncated or corrupted file is refused with an
/// io_error before anything is changed.
///
///     file    char[8] "LITHOLAB", u32 version (1), u32 byte-order mark 0x01020304,
///             u32 kind length, kind (e.g. "uniaxial_compression"), entries, trailer
///     entry   u32 name length, name, u64 element size, u64 count, count x size bytes
///     trailer char[8] "LITHOEND", u64 FNV-1a hash of every byte before the trailer
///
/// A state object exposes `template <class V> void visit(V& v)` calling `v.value(name, x)` and
/// `v.array(name, std::vector<T>&)` for trivially copyable T (lithodem::bytewise_copyable),
/// in a fixed order.
///
/// A value is written as its bytes (sizeof(T) each). A struct with padding between or after
/// its members (a bool before a double) would carry whatever those bytes held in memory, so
/// that two saves of the same state could differ: such a struct lists its members with
/// `template <class F> void archive_fields(F& f) const { f(a); f(b); ... }`, and the writer
/// copies them into zeroed bytes (padding written as 0). The reader checks every bool member
/// listed that way to hold 0 or 1.
#ifndef LITHODEM_LAB_STATE_ARCHIVE_HPP
#define LITHODEM_LAB_STATE_ARCHIVE_HPP


#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

namespace lithodem::lab {

namespace detail {

inline constexpr char archive_magic[8] = {'L', 'I', 'T', 'H', 'O', 'L', 'A', 'B'};
inline constexpr char archive_end[8] = {'L', 'I', 'T', 'H', 'O', 'E', 'N', 'D'};
inline constexpr std::uint32_t archive_version = 1;
inline constexpr std::uint32_t archive_bom = 0x01020304u;

// FNV-1a, 64 bit (Fowler, Noll, Vo), over bytes.
inline std::uint64_t fnv1a(const unsigned char* p, std::size_t n) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 0x100000001b3ull;
  return h;
}

// A visitor of archive_fields() that does nothing: what the concept below tries.
struct any_field {
  template <class M>
  void operator()(const M&) noexcept {}
};

// A struct that lists its members for the archive (see the file comment).
template <class T>
concept has_archive_fields = requires(const T& t, any_field& f) {
  t.archive_fields(f);
};

// Copies the members listed by archive_fields() of the object at `from` into the bytes at
// `to` (same layout), leaving the padding as it was there (zero).
struct field_copier {
  const unsigned char* from;
  unsigned char* to;
  template <class M>
  void operator()(const M& m) {
    const auto offset = reinterpret_cast<const unsigned char*>(&m) - from;
    if constexpr (has_archive_fields<M>) {
      field_copier inner{reinterpret_cast<const unsigned char*>(&m), to + offset};
      m.archive_fields(inner);
    } else {
      std::memcpy(to + offset, &m, sizeof(M));
    }
  }
};

// Checks that every bool member listed by archive_fields() holds 0 or 1 in the bytes at
// `bytes` (laid out as the object at `base`); a 2 would be undefined behaviour once read.
struct bool_checker {
  const unsigned char* base;
  const unsigned char* bytes;
  bool ok = true;
  template <class M>
  void operator()(const M& m) {
    const auto offset = reinterpret_cast<const unsigned char*>(&m) - base;
    if constexpr (has_archive_fields<M>) {
      bool_checker inner{reinterpret_cast<const unsigned char*>(&m), bytes + offset};
      m.archive_fields(inner);
      ok = ok && inner.ok;
    } else if constexpr (std::is_same_v<M, bool>) {
      ok = ok && bytes[offset] <= 1;
    }
  }
};

// Collects the bytes of an archive in memory.
struct archive_writer {
  std::vector<unsigned char> bytes;
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), c, c + n);
  }
  template <class T>
  void pod(const T& v) {
    raw(&v, sizeof(T));
  }
  void text(const std::string& s) {
    pod(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  // The bytes of one element: as in memory, or with zeroed padding (has_archive_fields).
  template <class T>
  void element(const T& v) {
    if constexpr (has_archive_fields<T>) {
      unsigned char b[sizeof(T)] = {};
      field_copier c{reinterpret_cast<const unsigned char*>(&v), b};
      v.archive_fields(c);
      raw(b, sizeof(T));
    } else {
      raw(&v, sizeof(T));
    }
  }
  template <class T>
  void value(const std::string& name, const T& v) {
    static_assert(bytewise_copyable<T>, "state_archive: values must be trivially copyable");
    text(name);
    pod(static_cast<std::uint64_t>(sizeof(T)));
    pod(std::uint64_t{1});
    element(v);
  }
  template <class T>
  void array(const std::string& name, const std::vector<T>& v) {
    static_assert(bytewise_copyable<T>, "state_archive: arrays must hold trivially copyable types");
    text(name);
    pod(static_cast<std::uint64_t>(sizeof(T)));
    pod(static_cast<std::uint64_t>(v.size()));
    if constexpr (has_archive_fields<T>) {
      for (const T& e : v) element(e);
    } else if (!v.empty()) {
      raw(v.data(), v.size() * sizeof(T));
    }
  }
};

// Reads an archive from memory, checking every entry against what the visitor expects.
struct archive_reader {
  const std::vector<unsigned char>& bytes;
  std::size_t pos;
  std::size_t end;
  const std::string& source;
  void need(std::size_t n) const {
    if (n > end - pos) throw io_error("lithodem: lab state '" + source + "' is truncated");
  }
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  std::string text() {
    const auto n = pod<std::uint32_t>();
    if (n > 4096)
      throw io_error("lithodem: lab state '" + source + "' is corrupted (name length " +
                     std::to_string(n) + ")");
    need(n);
    std::string s(reinterpret_cast<const char*>(bytes.data() + pos), n);
    pos += n;
    return s;
  }
  void header(const std::string& name, std::uint64_t elem, bool is_array, std::uint64_t& count) {
    const std::string got = text();
    if (got != name)
      throw io_error("lithodem: lab state '" + source + "': entry '" + got + "' where '" + name +
                     "' was expected (a state of another version or test)");
    const auto size = pod<std::uint64_t>();
    if (size != elem)
      throw io_error("lithodem: lab state '" + source + "': entry '" + name + "' has elements of " +
                     std::to_string(size) + " bytes, this program's have " + std::to_string(elem));
    count = pod<std::uint64_t>();
    if (!is_array && count != 1)
      throw io_error("lithodem: lab state '" + source + "': value '" + name + "' has " +
                     std::to_string(count) + " elements");
    if (elem > 0 && count > (end - pos) / elem)
      throw io_error("lithodem: lab state '" + source + "' is truncated in entry '" + name + "'");
  }
  // Refuses a bool member of a listed struct that holds neither 0 nor 1.
  template <class T>
  void check_bools(const std::string& name, std::uint64_t count) const {
    if constexpr (has_archive_fields<T>) {
      const T probe{};
      for (std::uint64_t k = 0; k < count; ++k) {
        bool_checker c{reinterpret_cast<const unsigned char*>(&probe),
                       bytes.data() + pos + static_cast<std::size_t>(k) * sizeof(T)};
        probe.archive_fields(c);
        if (!c.ok)
          throw io_error("lithodem: lab state '" + source + "' is corrupted: entry '" + name +
                         "' (element " + std::to_string(k) +
                         ") holds a truth value other than 0 or 1");
      }
    }
  }
  template <class T>
  void value(const std::string& name, T& v) {
    std::uint64_t count = 0;
    header(name, sizeof(T), false, count);
    check_bools<T>(name, 1);
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
  }
  template <class T>
  void array(const std::string& name, std::vector<T>& v) {
    std::uint64_t count = 0;
    header(name, sizeof(T), true, count);
    check_bools<T>(name, count);
    v.resize(static_cast<std::size_t>(count));
    if (count > 0)
      std::memcpy(v.data(), bytes.data() + pos, static_cast<std::size_t>(count) * sizeof(T));
    pos += static_cast<std::size_t>(count) * sizeof(T);
  }
};

}  // namespace detail

/// Writes the state visited by \p state.visit() to \p path under the label \p kind (written
/// to <path>.tmp, then renamed). \throws io_error if the file cannot be written.
template <class State>
void save_state(State& state, const std::string& kind, const std::filesystem::path& path) {
  detail::archive_writer w;
  w.raw(detail::archive_magic, 8);
  w.pod(detail::archive_version);
  w.pod(detail::archive_bom);
  w.text(kind);
  state.visit(w);
  const std::uint64_t h = detail::fnv1a(w.bytes.data(), w.bytes.size());
  w.raw(detail::archive_end, 8);
  w.pod(h);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw io_error("lithodem: cannot write lab state '" + tmp.string() + "'");
    out.write(reinterpret_cast<const char*>(w.bytes.data()),
              static_cast<std::streamsize>(w.bytes.size()));
    out.flush();
    if (!out) throw io_error("lithodem: writing lab state '" + tmp.string() + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw io_error("lithodem: cannot rename '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
}

/// Reads a state written by save_state() into \p state (through its visit()). The whole
/// file is checked (magic, version, byte order, kind, hash, every entry's name and size)
/// before \p state is assigned: on io_error \p state is unchanged.
template <class State>
void load_state(State& state, const std::string& kind, const std::filesystem::path& path) {
  const std::string src = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io_error("lithodem: cannot open lab state '" + src + "'");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (bytes.size() < 8 + 4 + 4 + 4 + 16 || std::memcmp(bytes.data(), detail::archive_magic, 8) != 0)
    throw io_error("lithodem: '" + src + "' is not a lithodem lab state");
  const std::size_t body = bytes.size() - 16;
  if (std::memcmp(bytes.data() + body, detail::archive_end, 8) != 0)
    throw io_error("lithodem: lab state '" + src + "' is truncated (no end marker)");
  std::uint64_t h = 0;
  std::memcpy(&h, bytes.data() + body + 8, 8);
  if (h != detail::fnv1a(bytes.data(), body))
    throw io_error("lithodem: lab state '" + src + "' is corrupted (hash mismatch)");
  detail::archive_reader r{bytes, 8, body, src};
  const auto version = r.pod<std::uint32_t>();
  if (version != detail::archive_version)
    throw io_error("lithodem: lab state '" + src + "' has format version " +
                   std::to_string(version) + ", this program reads " +
                   std::to_string(detail::archive_version));
  if (r.pod<std::uint32_t>() != detail::archive_bom)
    throw io_error("lithodem: lab state '" + src + "' was written with another byte order");
  const std::string k = r.text();
  if (k != kind)
    throw io_error("lithodem: lab state '" + src + "' is of a '" + k + "' test, not '" + kind +
                   "'");
  State copy = state;
  copy.visit(r);
  if (r.pos != body) throw io_error("lithodem: lab state '" + src + "' has trailing entries");
  state = std::move(copy);
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/state_archive.hpp

#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace lithodem::lab {

namespace detail {

// What save() writes into <path>.lab: the pairing with the checkpoint, the caller's note,
// then the test's state.
template <class State>
struct saved_test {
  std::uint64_t step = 0;
  double time = 0;
  std::uint64_t run_id = 0;
  std::uint64_t checkpoint_hash = 0;
  std::vector<char> note;
  State state;
  template <class V>
  void visit(V& v) {
    v.value("pair_step", step);
    v.value("pair_time", time);
    v.value("run_id", run_id);
    v.value("checkpoint_hash", checkpoint_hash);
    v.array("note", note);
    state.visit(v);
  }
};

// The hash in a checkpoint's trailer (its last 8 bytes; load_checkpoint() checks it against
// the content).
inline std::uint64_t checkpoint_trailer_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t h = 0;
  if (in) in.seekg(-static_cast<std::streamoff>(sizeof h), std::ios::end);
  if (!in || !in.read(reinterpret_cast<char*>(&h), sizeof h))
    throw io_error("lithodem: cannot read the trailer of checkpoint '" + path.string() + "'");
  return h;
}

// A run id: the clock and the address space mixed (not a secret, only distinct per test).
inline std::uint64_t new_run_id() {
  std::uint64_t h =
      static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count());
  h ^= std::random_device{}() + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
  return h;
}

}  // namespace detail

/// The loading stage of a lab test on scene \p Sim with saved state \p State; \p Derived is
/// the test (see the file comment for what it supplies).
template <class Derived, class Sim, class State>
class loading_test {
 public:
  /// The test's state (what save() writes besides the scene).
  using state_type = State;

  /// Continues the test saved by save() at \p path: loads the scene's checkpoint into \p sim
  /// (built with the same type, law and damping) and the test's state from <path>.lab.
  /// The two files are one unit: the state records the step, the time and the content hash
  /// of the checkpoint it was saved with, and a pair that disagrees (a save interrupted
  /// between its two renames, or files of two saves) is refused naming both files and steps.
  /// The state's content is checked before the checkpoint is read (settings that
  /// validate(), finite and positive measures, records and counts not beyond the checkpoint's
  /// step and time, a known stop reason) and against the loaded scene (failure counts not
  /// above the scene's event log, gauge particles present, the test's walls or grips).
  /// \throws io_error if either file is missing, damaged, does not fit, the two are not one
  /// pair, or the content is inconsistent (the message names the field, its value and what is
  /// valid); \p sim is unchanged unless the error is found against the loaded scene, when it
  /// holds the checkpoint's scene and no test is made.
  static Derived resume(Sim& sim, const std::filesystem::path& path) {
    detail::saved_test<State> saved;
    load_state(saved, Derived::test_name, state_path(path));
    check_pair(saved, path);
    const std::string lab = state_path(path).string();
    check_saved_state(saved.state, saved.step, saved.time, lab);
    io::load_checkpoint(sim, path);
    check_state_against_scene(sim, saved.state, lab);
    Derived::check_resumed_state(sim, saved.state, lab);
    Derived d(sim, std::move(saved.state));
    loading_test& base = d;
    base.m_run_id = saved.run_id;
    base.m_note.assign(saved.note.begin(), saved.note.end());
    return d;
  }

  /// Saves the scene (checkpoint at \p path) and the test's state (<path>.lab) as one unit,
  /// with \p note (any text, e.g. the options of the program that runs the test; note()
  /// after resume()). The checkpoint is written to <path>.new, then the state (through
  /// <path>.lab.tmp, renamed into place), then <path>.new is renamed to \p path: a kill at any
  /// point leaves either the previous pair, or a pair that resume() refuses (the complete new
  /// checkpoint then lies in <path>.new).
  /// \throws io_error if a file cannot be written.
  void save(const std::filesystem::path& path, std::string_view note = {}) {
    const std::filesystem::path fresh = path.string() + ".new";
    io::save_checkpoint(*m_sim, fresh);
    detail::saved_test<State> s;
    s.step = m_sim->step_count();
    s.time = static_cast<double>(m_sim->time());
    s.run_id = m_run_id;
    s.checkpoint_hash = detail::checkpoint_trailer_hash(fresh);
    s.note.assign(note.begin(), note.end());
    s.state = m_state;
    save_state(s, Derived::test_name, state_path(path));
    std::error_code ec;
    std::filesystem::rename(fresh, path, ec);
    if (ec)
      throw io_error("lithodem: cannot move checkpoint '" + fresh.string() + "' to '" +
                     path.string() + "': " + ec.message());
  }

  /// The note given to the save() this test was resumed from (empty for a new test).
  const std::string& note() const noexcept { return m_note; }
  /// An identifier of this test drawn when it was set up, kept over save() and resume().
  std::uint64_t run_id() const noexcept { return m_run_id; }

  /// Advances the loading by at most \p max_steps steps, stopping early when the test has
  /// finished. Returns finished().
  bool advance(std::uint64_t max_steps = std::numeric_limits<std::uint64_t>::max()) {
    auto& st = m_state;
    Sim& sim = *m_sim;
    for (std::uint64_t k = 0; k < max_steps && st.stopped == stop_reason::running; ++k) {
      if (st.setup.loading_steps >= st.params.stop.max_steps)
        throw error(
            "lithodem: " + std::string(Derived::test_name) +
            ": the loading did not reach its stop rule (a post-peak drop to " +
            std::to_string(st.params.stop.post_peak_fraction) +
            " of the peak, or the axial strain " + std::to_string(st.params.stop.max_strain) +
            ") within stop.max_steps = " + std::to_string(st.params.stop.max_steps) +
            " steps (the time step is now " + std::to_string(static_cast<double>(sim.time_step())) +
            " s): raise the strain rate or stop.max_steps");
      // The speed follows the ramp and is set at full speed at the first steps past its end:
      // the last step inside the ramp leaves the ends at a fraction below 1 (the applied rate
      // fell short of the requested one), and a ramp shorter than one step leaves them at rest.
      if (sim.time() - st.time0 < st.ramp_time + 2 * static_cast<double>(sim.time_step()))
        derived().set_loading_speed();
      sim.step();
      ++st.setup.loading_steps;
      if (derived().loading_strain() >= st.next_record) {
        record();
        st.next_record += st.params.record_strain;
        st.stopped = check_stop(st.records, st.params.stop);
        if (st.params.time_step_every > 0 && ++st.records_since_dt >= st.params.time_step_every) {
          st.records_since_dt = 0;
          sim.set_time_step_from_critical(st.params.time_step_safety);
        }
      }
    }
    if (st.stopped != stop_reason::running) derived().stop_loading();
    return finished();
  }

  /// True once the stop rule has stopped the test.
  bool finished() const noexcept { return m_state.stopped != stop_reason::running; }
  /// Why the test stopped (stop_reason::running while it runs).
  stop_reason stopped() const noexcept { return m_state.stopped; }
  /// The record so far.
  const std::vector<test_record>& records() const noexcept { return m_state.records; }
  /// How the test was set up.
  const test_setup& setup() const noexcept { return m_state.setup; }
  /// Bonds intact when loading began.
  std::uint64_t bonds_at_start() const noexcept { return m_state.bonds0; }
  /// Index in sim.events() of the first breakage during loading.
  std::size_t first_loading_event() const noexcept {
    return static_cast<std::size_t>(m_state.failures.events);
  }
  /// The gauges.
  const side_gauge& lateral_gauge() const noexcept { return m_state.lateral; }
  const axial_gauge& strain_gauge() const noexcept { return m_state.gauge; }
  /// The full state (what save() writes besides the scene).
  const State& state() const noexcept { return m_state; }

  /// Evaluates the record (E, nu, peak, failures, quasi-static checks).
  test_summary summary() const {
    const auto& st = m_state;
    return summarize(st.records, st.params.fit, st.params.limits, st.params.strain_rate,
                     st.setup.mean_diameter, st.setup.inertial_density, st.bonds0, st.stopped);
  }

  /// Path of the test-state file that accompanies the checkpoint \p path.
  static std::filesystem::path state_path(const std::filesystem::path& path) {
    return std::filesystem::path(path.string() + ".lab");
  }

 protected:
  explicit loading_test(Sim& sim) : m_sim(&sim), m_run_id(detail::new_run_id()) {}
  loading_test(Sim& sim, State st) : m_sim(&sim), m_state(std::move(st)) {}

  // Set-up steps, in the order a test calls them.

  // Particle scales of the sample into the setup (before the rest: the mass scale is the
  // one the sample is loaded with).
  particle_scales take_scales() {
    const particle_scales sc = particle_scales::of(*m_sim);
    m_state.setup.mean_diameter = sc.mean_diameter;
    m_state.setup.inertial_density = sc.inertial_density;
    m_state.setup.mass_scale = static_cast<double>(m_sim->particles().mass_scale());
    return sc;
  }

  // The released sample comes to rest (sample::equilibrate).
  void come_to_rest() {
    const sample::rest_result rest = sample::equilibrate(*m_sim, m_state.params.rest);
    m_state.setup.at_rest = rest.at_rest;
    m_state.setup.rest_steps = rest.steps;
    m_state.setup.rest_mechanical_ratio = rest.mechanical_ratio;
  }

  // Loading begins now: the ramp starts, the ends get their first speed, the time step is
  // estimated for the loaded scene and checked against the end speed. setup.end_velocity
  // must be set.
  void start_ramp() {
    auto& st = m_state;
    st.time0 = m_sim->time();
    st.ramp_time = 2 * st.params.ramp_strain / st.params.strain_rate;
    derived().set_loading_speed();
    m_sim->set_time_step_from_critical(st.params.time_step_safety);
    st.setup.time_step = static_cast<double>(m_sim->time_step());
    // The plan: steps to the maximum strain at full speed. A rate or time step that makes it
    // astronomical (1e-9 /s) is refused now, not found after days.
    const double planned = st.params.stop.max_strain / (st.params.strain_rate * st.setup.time_step);
    if (!(planned <= static_cast<double>(st.params.stop.max_steps)))
      throw invalid_parameter(std::string(Derived::test_name) + ".strain_rate",
                              st.params.strain_rate,
                              "a rate whose loading to the maximum strain " +
                                  std::to_string(st.params.stop.max_strain) +
                                  " takes at most stop.max_steps = " +
                                  std::to_string(st.params.stop.max_steps) + " steps (at the " +
                                  "time step " + std::to_string(st.setup.time_step) + " s it " +
                                  "would take " + std::to_string(planned) +
                                  "): raise the strain rate or stop.max_steps");
    check_motion_resolution<typename Sim::scalar>(st.setup.end_velocity * st.setup.time_step,
                                                  farthest_coordinate(*m_sim), Derived::test_name);
  }

  // The failure baseline and the first record, once the gauges are chosen.
  void start_loading() {
    auto& st = m_state;
    st.failures = failure_counter::start(*m_sim);
    st.bonds0 = m_sim->bond_count();
    st.setup.loading_steps = 0;
    record();
    st.next_record = st.params.record_strain;
  }

  // Fraction of the full speed at the current time: linear over the ramp, then 1.
  double ramp_fraction() const {
    const double t = m_sim->time() - m_state.time0;
    return m_state.ramp_time > 0 && t < m_state.ramp_time ? t / m_state.ramp_time : 1.0;
  }

  Sim* m_sim;
  State m_state;

 private:
  std::uint64_t m_run_id = 0;
  std::string m_note;

  // Refuses a damaged state: \p what (a field) with \p value and what is valid.
  [[noreturn]] static void refuse(const std::string& lab, const std::string& what,
                                  const std::string& value, const std::string& valid) {
    throw io_error("lithodem: the test state '" + lab + "' is inconsistent: " + what + " = " +
                   value + ", valid: " + valid);
  }
  static std::string number(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  }

  // The content a test can run from, checked before the checkpoint is read: the pair's step
  // and time bound every count and time of the state.
  static void check_saved_state(const State& st, std::uint64_t step, double time,
                                const std::string& lab) {
    try {
      st.params.validate();
    } catch (const invalid_parameter& e) {
      throw io_error("lithodem: the test state '" + lab +
                     "' is inconsistent: its settings: " + e.what());
    }
    const test_setup& su = st.setup;
    auto positive = [&](const char* what, double v) {
      if (!(std::isfinite(v) && v > 0)) refuse(lab, what, number(v), "finite and > 0");
    };
    auto finite = [&](const char* what, double v) {
      if (!std::isfinite(v)) refuse(lab, what, number(v), "a finite number");
    };
    positive("setup.width", su.width);
    positive("setup.length", su.length);
    positive("setup.strain_rate", su.strain_rate);
    if (su.strain_rate != st.params.strain_rate)
      refuse(lab, "setup.strain_rate", number(su.strain_rate),
             "the settings' strain rate " + number(st.params.strain_rate));
    if (!(std::isfinite(su.end_velocity) && su.end_velocity >= 0))
      refuse(lab, "setup.end_velocity", number(su.end_velocity), "finite and >= 0");
    positive("setup.time_step", su.time_step);
    positive("setup.mass_scale", su.mass_scale);
    positive("setup.mean_diameter", su.mean_diameter);
    positive("setup.inertial_density", su.inertial_density);
    finite("setup.rest_mechanical_ratio", su.rest_mechanical_ratio);
    const std::string steps = "[0, " + std::to_string(step) + "] (the checkpoint's step)";
    if (su.loading_steps > step)
      refuse(lab, "setup.loading_steps", std::to_string(su.loading_steps), steps);
    if (!(std::isfinite(st.time0) && st.time0 >= 0 && st.time0 <= time))
      refuse(lab, "time0", number(st.time0), "[0, " + number(time) + "] s (the checkpoint's time)");
    if (!(std::isfinite(st.ramp_time) && st.ramp_time >= 0))
      refuse(lab, "ramp_time", number(st.ramp_time), "finite and >= 0");
    finite("next_record", st.next_record);
    if (static_cast<unsigned>(st.stopped) > static_cast<unsigned>(stop_reason::max_strain))
      refuse(lab, "stopped", std::to_string(static_cast<unsigned>(st.stopped)),
             "0 (running), 1 (post-peak drop) or 2 (maximum strain)");
    if (st.records.empty()) refuse(lab, "records", "0 records", "at least the first record");
    if (st.records_since_dt > st.records.size())
      refuse(lab, "records_since_dt", std::to_string(st.records_since_dt),
             "[0, " + std::to_string(st.records.size()) + "] (the records)");
    std::uint64_t previous = 0;
    for (std::size_t k = 0; k < st.records.size(); ++k) {
      const test_record& r = st.records[k];
      const std::string at = "records[" + std::to_string(k) + "]";
      if (r.step > step || r.step < previous)
        refuse(lab, at + ".step", std::to_string(r.step),
               "[" + std::to_string(previous) + ", " + std::to_string(step) +
                   "] (after the record before it, not after the checkpoint)");
      previous = r.step;
      for (const double v : {r.time, r.axial_strain, r.gauge_strain, r.lateral_strain,
                             r.axial_stress, r.stress_bottom, r.stress_top})
        if (!std::isfinite(v)) refuse(lab, at, "a non-finite value " + number(v), "finite values");
      if (r.time > time)
        refuse(lab, at + ".time", number(r.time), "at most the checkpoint's time " + number(time));
    }
    check_gauge_lists(lab, "lateral", st.lateral.left(), st.lateral.right(),
                      st.lateral.initial_width());
    check_gauge_lists(lab, "gauge", st.gauge.lower(), st.gauge.upper(), st.gauge.initial_length());
  }

  static void check_gauge_lists(const std::string& lab, const std::string& name,
                                const std::vector<particle_id>& a,
                                const std::vector<particle_id>& b, double initial) {
    if (a.empty() || b.empty())
      refuse(lab, name, std::to_string(a.size()) + " and " + std::to_string(b.size()) + " markers",
             "at least one on each side");
    if (!(std::isfinite(initial) && initial > 0))
      refuse(lab, name + " initial length", number(initial), "finite and > 0");
  }

  // What the state says about the scene it was saved with, checked on the loaded scene.
  static void check_state_against_scene(const Sim& sim, const State& st, const std::string& lab) {
    const auto events = sim.events().size();
    if (st.failures.events > events)
      refuse(lab, "failures.events", std::to_string(st.failures.events),
             "[0, " + std::to_string(events) + "] (the checkpoint's bond events)");
    for (int m = 0; m < 5; ++m) {
      const auto n = sim.events().count(static_cast<contact::failure_mode>(m));
      if (st.failures.base[m] > n)
        refuse(lab, "failures.base[" + std::to_string(m) + "]", std::to_string(st.failures.base[m]),
               "[0, " + std::to_string(n) + "] (the checkpoint's breakages of that mode)");
    }
    auto present = [&](const std::string& what, const std::vector<particle_id>& ids) {
      for (const particle_id id : ids)
        if (sim.particles().slot_of(id) == npos32)
          refuse(lab, what + " particle id", std::to_string(id),
                 "a particle of the checkpoint (" + std::to_string(sim.particles().size()) +
                     " particles)");
    };
    present("lateral gauge", st.lateral.left());
    present("lateral gauge", st.lateral.right());
    present("axial gauge", st.gauge.lower());
    present("axial gauge", st.gauge.upper());
  }

  // The state file and the checkpoint must come from the same save().
  static void check_pair(const detail::saved_test<State>& s, const std::filesystem::path& path) {
    const io::checkpoint_info info = io::read_checkpoint_info(path);
    const std::string lab = state_path(path).string();
    if (info.step != s.step || info.time != s.time)
      throw io_error("lithodem: the test state '" + lab + "' (step " + std::to_string(s.step) +
                     ") and the checkpoint '" + path.string() + "' (step " +
                     std::to_string(info.step) +
                     ") are not one pair: a save was interrupted between them or the files come "
                     "from different saves (a complete newer checkpoint may be in '" +
                     path.string() + ".new')");
    if (detail::checkpoint_trailer_hash(path) != s.checkpoint_hash)
      throw io_error("lithodem: the test state '" + lab + "' and the checkpoint '" + path.string() +
                     "' (both at step " + std::to_string(s.step) +
                     ") are not one pair: the checkpoint is not the one saved with the state");
  }

  Derived& derived() noexcept { return static_cast<Derived&>(*this); }
  const Derived& derived() const noexcept { return static_cast<const Derived&>(*this); }

  void record() {
    auto& st = m_state;
    const Sim& sim = *m_sim;
    test_record r;
    r.step = sim.step_count();
    r.time = sim.time();
    derived().measure(r);
    r.axial_stress = 0.5 * (r.stress_bottom + r.stress_top);
    st.failures.fill(sim, r);
    st.records.push_back(r);
  }
};

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/loading_test.hpp
// ---- begin include/lithodem/lab/specimen.hpp
/// \file specimen.hpp
/// \brief The direct-tension specimen: a rectangular bonded sample with particles removed
/// from notch polygons (Boost.Geometry) so that its middle is narrowed (the weathering paper's
/// Fig. 8b), and grip bands at both ends through which tension is applied.
///
/// The paper: "the sample for direct tension tests is processed by partially removing
/// particles (Fig. 8b)". make_tension_specimen() removes every wall (a tension specimen is
/// held by its grips), removes the particles whose centre lies in or on one of the notch
/// polygons, then the particles left without any bond (debris of the cut, which no grip
/// could pull), and chooses the grips: the particles whose centre lies in the bottom and top
/// bands of height grip_length x H. The direct_tension test fixes the grips (fix_all) and
/// moves them apart at a prescribed velocity; their reaction is the grip force.
///
/// The default geometry, dog_bone_params{}, is a dog-bone: two symmetric trapezoidal notches
/// cut from the sides leave a straight neck of width neck_width x W over neck_length x H in
/// the middle, joined to the full-width ends by tapers of taper_length x H. Any other cut is a
/// list of polygons passed to cut_particles().
#ifndef LITHODEM_LAB_SPECIMEN_HPP
#define LITHODEM_LAB_SPECIMEN_HPP


// Only the parts of Boost.Geometry the cut needs (the whole library costs seconds of
// compile time in every translation unit).
#include <boost/geometry/algorithms/area.hpp>
#include <boost/geometry/algorithms/correct.hpp>
#include <boost/geometry/algorithms/covered_by.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace lithodem::lab {

/// A point of the specimen plane (m).
using point2 = boost::geometry::model::d2::point_xy<double>;
/// A polygon of the specimen plane (m); closed, clockwise once boost::geometry::correct() ran.
using polygon2 = boost::geometry::model::polygon<point2>;

/// A polygon through the given corners (in any order of traversal; corrected here).
/// \throws invalid_parameter for fewer than three corners or a polygon of zero area.
inline polygon2 make_polygon(const std::vector<point2>& corners) {
  if (corners.size() < 3)
    throw invalid_parameter("polygon corners", static_cast<double>(corners.size()), ">= 3");
  polygon2 p;
  for (const auto& c : corners) {
    check::finite("polygon corner x", c.x());
    check::finite("polygon corner y", c.y());
    boost::geometry::append(p.outer(), c);
  }
  boost::geometry::correct(p);
  const double a = boost::geometry::area(p);
  if (!(a > 0)) throw invalid_parameter("polygon area", a, "> 0 (corners not all on one line)");
  return p;
}

/// Geometry of the default direct-tension specimen, as fractions of the sample's width W and
/// height H.
struct dog_bone_params {
  double neck_width =
      0.5;  ///< width of the narrow middle / W, (0, 1]; 1: no notch (a rectangular specimen)
  double neck_length = 0.2;    ///< length of the straight narrow part / H, >= 0
  double taper_length = 0.15;  ///< length of each taper between neck and full width / H, >= 0
  double grip_length = 0.15;   ///< height of each gripped end band / H, (0, 0.5)

  /// \throws invalid_parameter naming the bad fraction; the notch must leave the grips whole.
  void validate() const {
    check::in_closed("dog_bone.neck_width", neck_width, 1e-6, 1.0);
    check::non_negative("dog_bone.neck_length", neck_length);
    check::non_negative("dog_bone.taper_length", taper_length);
    check::in_open("dog_bone.grip_length", grip_length, 0.0, 0.5);
    if (neck_width < 1.0) {
      const double cut = neck_length + 2 * taper_length;
      if (!(cut > 0))
        throw invalid_parameter("dog_bone.neck_length + 2 taper_length", cut,
                                "> 0 when neck_width < 1");
      if (cut > 1.0 - 2 * grip_length)
        throw invalid_parameter("dog_bone.neck_length + 2 taper_length", cut,
                                "<= 1 - 2 grip_length (= " + std::to_string(1.0 - 2 * grip_length) +
                                    "): the notches may not reach the grips");
    }
  }
};

/// The two notch polygons of a dog-bone cut from the rectangle \p region (empty for
/// neck_width = 1). Each notch reaches a little beyond the side of the region so that the
/// particles touching the side are removed too.
inline std::vector<polygon2> dog_bone_notches(const box<dim2>& region, const dog_bone_params& p) {
  p.validate();
  std::vector<polygon2> out;
  if (p.neck_width >= 1.0) return out;
  const double x0 = region.lo[0], x1 = region.hi[0], y0 = region.lo[1], y1 = region.hi[1];
  const double W = x1 - x0, H = y1 - y0;
  check::positive("tension specimen region width", W);
  check::positive("tension specimen region height", H);
  const double depth = 0.5 * (1.0 - p.neck_width) * W;  // per side
  const double ym = 0.5 * (y0 + y1);
  const double a = 0.5 * p.neck_length * H, t = p.taper_length * H;
  const double beyond = 0.25 * W;  // outside the region: catches particles on its side
  for (int side = 0; side < 2; ++side) {
    const double edge = side == 0 ? x0 : x1, dir = side == 0 ? 1.0 : -1.0;
    const double out_x = edge - dir * beyond, tip_x = edge + dir * depth;
    std::vector<point2> c{{out_x, ym - a - t}, {edge, ym - a - t}, {tip_x, ym - a},
                          {tip_x, ym + a},     {edge, ym + a + t}, {out_x, ym + a + t}};
    out.push_back(make_polygon(c));
  }
  return out;
}

/// Removes the particles whose centre lies in or on one of the polygons; returns how many.
template <class Sim>
std::size_t cut_particles(Sim& sim, const std::vector<polygon2>& polygons) {
  static_assert(Sim::dim == 2, "cut_particles: 2D samples");
  if (polygons.empty()) return 0;
  const auto& x = sim.particles().positions();
  return sim.remove_particles([&](slot_index s) {
    const point2 c(static_cast<double>(x[s][0]), static_cast<double>(x[s][1]));
    for (const auto& poly : polygons)
      if (boost::geometry::covered_by(c, poly)) return true;
    return false;
  });
}

/// Removes the particles that carry no bond (bonded laws only; returns 0 otherwise).
template <class Sim>
std::size_t remove_unbonded_particles(Sim& sim) {
  if constexpr (Sim::has_bonds) {
    const std::size_t n = sim.particles().size();
    std::vector<char> bonded(n, 0);
    // Bond keys are particle ids, valid whatever the state of the bond store's slot cache.
    for (const auto& key : sim.bonds().keys()) {
      const slot_index a = sim.particles().slot_of(key.lo), c = sim.particles().slot_of(key.hi);
      if (a != npos32) bonded[a] = 1;
      if (c != npos32) bonded[c] = 1;
    }
    return sim.remove_particles([&](slot_index s) { return bonded[s] == 0; });
  } else {
    (void)sim;
    return 0;
  }
}

/// A direct-tension specimen in a scene.
struct tension_specimen {
  box<dim2> region;                      ///< the sample rectangle before the cut (m)
  dog_bone_params shape;                 ///< the geometry it was cut with
  std::vector<polygon2> notches;         ///< the notch polygons (m)
  std::vector<particle_id> bottom_grip;  ///< ids of the bottom grip band
  std::vector<particle_id> top_grip;     ///< ids of the top grip band
  double neck_width = 0;             ///< narrowest width (m): the stress is the grip force over it
  double neck_lo = 0;                ///< bottom of the straight neck (m)
  double neck_hi = 0;                ///< top of the straight neck (m)
  double free_length = 0;            ///< distance between the grip bands' inner edges (m)
  std::size_t removed_by_cut = 0;    ///< particles inside the notches
  std::size_t removed_unbonded = 0;  ///< particles left without a bond by the cut

  /// Height of the middle of the specimen (m).
  double mid_height() const noexcept { return 0.5 * (region.lo[1] + region.hi[1]); }
};

/// Makes a direct-tension specimen from the bonded sample filling \p region: removes the
/// walls, cuts the notches of \p shape, removes particles left without a bond and chooses
/// the grip bands (without fixing them: the test does that when loading starts).
/// \throws invalid_parameter for a bad shape, or a grip band without particles.
template <class Sim>
tension_specimen make_tension_specimen(Sim& sim, const box<dim2>& region,
                                       const dog_bone_params& shape = {}) {
  static_assert(Sim::dim == 2, "make_tension_specimen: 2D samples");
  shape.validate();
  tension_specimen sp;
  sp.region = region;
  sp.shape = shape;
  if constexpr (Sim::has_walls) {
    while (!sim.walls().empty()) sim.remove_wall(sim.walls().size() - 1);
  }
  sp.notches = dog_bone_notches(region, shape);
  sp.removed_by_cut = cut_particles(sim, sp.notches);
  if (sp.removed_by_cut > 0) sp.removed_unbonded = remove_unbonded_particles(sim);
  const double W = region.hi[0] - region.lo[0], H = region.hi[1] - region.lo[1];
  const double g = shape.grip_length * H;
  const double ym = sp.mid_height();
  sp.neck_width = shape.neck_width * W;
  if (shape.neck_width < 1.0) {
    sp.neck_lo = ym - 0.5 * shape.neck_length * H;
    sp.neck_hi = ym + 0.5 * shape.neck_length * H;
  } else {
    // A rectangular specimen: the "neck" is the middle half of the free length.
    sp.neck_lo = ym - 0.25 * (H - 2 * g);
    sp.neck_hi = ym + 0.25 * (H - 2 * g);
  }
  sp.free_length = H - 2 * g;
  const auto& x = sim.particles().positions();
  const auto& ids = sim.particles().ids();
  for (std::size_t s = 0; s < x.size(); ++s) {
    const double y = static_cast<double>(x[s][1]);
    if (y < region.lo[1] + g) sp.bottom_grip.push_back(ids[s]);
    if (y > region.hi[1] - g) sp.top_grip.push_back(ids[s]);
  }
  if (sp.bottom_grip.empty())
    throw invalid_parameter("tension specimen: particles in the bottom grip", 0, ">= 1");
  if (sp.top_grip.empty())
    throw invalid_parameter("tension specimen: particles in the top grip", 0, ">= 1");
  sim.invalidate();
  return sp;
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/specimen.hpp

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Settings of the direct tension test.
struct tension_params {
  double strain_rate = 5.0;       ///< axial strain rate eps_dot (1/s), > 0
  double record_strain = 5.0e-6;  ///< axial strain between records (-), > 0
  /// The grip speed rises linearly from 0 to its full value while the axial strain grows by
  /// this much (-), >= 0 (0: full speed at once; see compression_params::ramp_strain).
  double ramp_strain = 1.0e-5;
  stop_rule stop{
      0.3, 10, 0.01};  ///< stop once the stress fell to 30 % of the peak (a crack across the neck)
  fit_range fit{0.1, 0.5};        ///< stress window of E and nu (fractions of the peak)
  quasi_static_limits limits;     ///< quasi-static acceptance
  double time_step_safety = 0.5;  ///< time step / critical-step estimate, (0, 1]
  std::uint64_t time_step_every =
      50;  ///< re-estimate the time step every this many records (0: never)
  sample::rest_criterion rest{1e-3, 200, 400000};  ///< when the released specimen is at rest
  double gauge_fraction = 0.8;    ///< gauge bands at mid-height -/+ f/2 x neck length, (0, 1]
  double lateral_fraction = 1.0;  ///< side markers over the middle f of the neck, (0, 1]

  /// \throws invalid_parameter naming the first bad field.
  void validate() const {
    check::positive("tension.strain_rate", strain_rate);
    check::positive("tension.record_strain", record_strain);
    check::non_negative("tension.ramp_strain", ramp_strain);
    stop.validate();
    fit.validate();
    check::in_closed("tension.time_step_safety", time_step_safety, 1e-6, 1.0);
    if (rest.check_every == 0) throw invalid_parameter("tension.rest.check_every", 0, ">= 1");
    check::positive("tension.rest.mechanical_ratio", rest.mechanical_ratio);
    check::in_closed("tension.gauge_fraction", gauge_fraction, 1e-6, 1.0);
    check::in_closed("tension.lateral_fraction", lateral_fraction, 1e-6, 1.0);
    if (record_strain > stop.max_strain)
      throw invalid_parameter("tension.record_strain", record_strain,
                              "<= stop.max_strain (" + std::to_string(stop.max_strain) + ")");
  }
};

/// The state of a direct tension test (what save() writes besides the scene).
struct tension_state {
  tension_params params;                           ///< the settings it runs with
  test_setup setup;                                ///< geometry and loading
  std::vector<particle_id> bottom_grip, top_grip;  ///< grip particles
  double grip_distance0 = 0;  ///< distance of the grips' mean heights when loading began (m)
  double neck_width = 0;      ///< narrowest width (m)
  failure_counter failures;   ///< failure counts at the start of loading
  std::uint64_t bonds0 = 0;   ///< intact bonds when loading began
  double time0 = 0;           ///< simulated time when loading began (s)
  double ramp_time = 0;       ///< duration of the speed ramp (s)
  double next_record = 0;     ///< axial strain of the next record
  std::uint64_t records_since_dt = 0;          ///< records since the last time-step estimate
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
  side_gauge lateral;                          ///< markers on the sides of the neck
  axial_gauge gauge;                           ///< gauge bands in the neck
  std::vector<test_record> records;            ///< the record so far

  /// Visits every field (lab/state_archive.hpp).
  template <class V>
  void visit(V& v) {
    v.value("params", params);
    v.value("setup", setup);
    v.array("bottom_grip", bottom_grip);
    v.array("top_grip", top_grip);
    v.value("grip_distance0", grip_distance0);
    v.value("neck_width", neck_width);
    v.value("failures", failures);
    v.value("bonds0", bonds0);
    v.value("time0", time0);
    v.value("ramp_time", ramp_time);
    v.value("next_record", next_record);
    v.value("records_since_dt", records_since_dt);
    v.value("stopped", stopped);
    lateral.visit(v, "lateral");
    gauge.visit(v, "gauge");
    v.array("records", records);
  }
};

/// A direct tension test on a specimen made by make_tension_specimen(). The loading loop,
/// save/resume and the common accessors are those of loading_test.
template <class Sim>
class direct_tension : public loading_test<direct_tension<Sim>, Sim, tension_state> {
  static_assert(Sim::dim == 2, "direct_tension: 2D samples");
  using base = loading_test<direct_tension<Sim>, Sim, tension_state>;
  friend base;

 public:
  /// Archive kind of the saved state, and the name in messages.
  static constexpr const char* test_name = "direct_tension";

  /// Sets the test up: the specimen comes to rest, the grips are fixed and set moving, the
  /// gauges are chosen in the neck and the first record is taken.
  /// \throws invalid_parameter for bad settings, or a neck too short for the gauge bands.
  direct_tension(Sim& sim, const tension_specimen& specimen, const tension_params& params = {})
      : base(sim) {
    params.validate();
    auto& st = this->m_state;
    st.params = params;
    st.neck_width = specimen.neck_width;
    check::positive("direct_tension: neck width", st.neck_width);
    st.bottom_grip = specimen.bottom_grip;
    st.top_grip = specimen.top_grip;
    const particle_scales sc = this->take_scales();
    st.setup.width = specimen.neck_width;
    sim.set_time_step_from_critical(params.time_step_safety);
    this->come_to_rest();
    st.setup.length = specimen.free_length;
    st.setup.strain_rate = params.strain_rate;
    st.setup.end_velocity = 0.5 * params.strain_rate * specimen.free_length;
    this->start_ramp();
    st.grip_distance0 = grip_distance();
    // Gauges in the neck, centred at mid-height.
    const double ym = 0.5 * (specimen.neck_lo + specimen.neck_hi),
                 L = specimen.neck_hi - specimen.neck_lo;
    const double ya = ym - 0.5 * params.gauge_fraction * L,
                 yb = ym + 0.5 * params.gauge_fraction * L;
    if (!(yb - ya > 2 * sc.max_radius))
      throw invalid_parameter("direct_tension: gauge length (gauge_fraction x neck length, m)",
                              yb - ya,
                              "> 2 x the largest radius (" + std::to_string(2 * sc.max_radius) +
                                  " m): lengthen the neck or raise gauge_fraction");
    st.gauge = axial_gauge::select(sim, ya, yb, sc.max_radius);
    const double lat = params.lateral_fraction * L;
    st.lateral = side_gauge::select(sim, ym - 0.5 * lat, ym + 0.5 * lat,
                                    std::max<std::size_t>(1, static_cast<std::size_t>(
                                                                 lat / (2 * sc.max_radius))));
    sim.invalidate();  // velocities of the grips changed by hand
    this->start_loading();
  }

  /// Axial strain now: change of the grip distance over the free length between the grips
  /// (the grips are rigid, so all of it stretches the free part) (-).
  double axial_strain() const {
    return (grip_distance() - this->m_state.grip_distance0) / this->m_state.setup.length;
  }

 private:
  direct_tension(Sim& sim, tension_state st) : base(sim, std::move(st)) {}

  // resume(): both grips hold particles of the loaded scene; the neck and grip distance are
  // finite lengths.
  static void check_resumed_state(const Sim& sim, const tension_state& st,
                                  const std::string& file) {
    auto bad = [&](const std::string& what) {
      throw io_error("lithodem: the test state '" + file + "' is inconsistent: " + what);
    };
    if (st.bottom_grip.empty() || st.top_grip.empty())
      bad("grips of " + std::to_string(st.bottom_grip.size()) + " and " +
          std::to_string(st.top_grip.size()) + " particles, valid: at least one each");
    for (const auto* grip : {&st.bottom_grip, &st.top_grip})
      for (const particle_id id : *grip)
        if (sim.particles().slot_of(id) == npos32)
          bad("grip particle id = " + std::to_string(id) + ", valid: a particle of the checkpoint");
    if (!(std::isfinite(st.neck_width) && st.neck_width > 0))
      bad("neck_width = " + std::to_string(st.neck_width) + " m, valid: finite and > 0");
    if (!std::isfinite(st.grip_distance0))
      bad("grip_distance0 = " + std::to_string(st.grip_distance0) + " m, valid: finite");
  }

  // The grips move at exactly -/+ v(t): the strain that triggers a record follows from the
  // time (cheap, every step); the record takes the measured one.
  double loading_strain() const {
    const auto& st = this->m_state;
    const double t = this->m_sim->time() - st.time0, tr = st.ramp_time;
    const double travel = t < tr ? 0.5 * t * t / tr : t - 0.5 * tr;  // in full-speed seconds
    return travel * 2 * st.setup.end_velocity / st.setup.length;
  }

  // Grip speed: the full speed, scaled down linearly during the ramp.
  void set_loading_speed() {
    const auto& st = this->m_state;
    const double f = this->ramp_fraction();
    set_grips(-f * st.setup.end_velocity, st.bottom_grip);
    set_grips(f * st.setup.end_velocity, st.top_grip);
  }

  void stop_loading() {
    set_grips(0.0, this->m_state.bottom_grip);
    set_grips(0.0, this->m_state.top_grip);
  }

  void set_grips(double vy, const std::vector<particle_id>& grip) {
    auto& p = this->m_sim->particles();
    for (particle_id id : grip) {
      const slot_index s = detail::gauge_slot(*this->m_sim, id, "direct_tension grip");
      p.fixities()[s] = fix_all;
      p.velocities()[s] = typename Sim::vec(0, vy);
      p.omegas()[s] = 0;
    }
  }

  double mean_height(const std::vector<particle_id>& grip) const {
    const Sim& sim = *this->m_sim;
    const auto& x = sim.particles().positions();
    double y = 0;
    for (particle_id id : grip)
      y += static_cast<double>(x[detail::gauge_slot(sim, id, "direct_tension grip")][1]);
    return y / static_cast<double>(grip.size());
  }
  double grip_distance() const {
    return mean_height(this->m_state.top_grip) - mean_height(this->m_state.bottom_grip);
  }

  // Sum of the y forces the specimen exerts on a grip (the constraint reaction).
  double grip_force(const std::vector<particle_id>& grip) const {
    const Sim& sim = *this->m_sim;
    const auto& f = sim.particles().forces();
    double fy = 0;
    for (particle_id id : grip)
      fy += static_cast<double>(f[detail::gauge_slot(sim, id, "direct_tension grip")][1]);
    return fy;
  }

  void measure(test_record& r) const {
    const auto& st = this->m_state;
    const Sim& sim = *this->m_sim;
    r.axial_strain = axial_strain();
    r.gauge_strain = st.gauge.extension(sim);
    r.lateral_strain = st.lateral.extension(sim);
    r.stress_bottom = grip_force(st.bottom_grip) / (st.neck_width * units::unit_thickness);
    r.stress_top = -grip_force(st.top_grip) / (st.neck_width * units::unit_thickness);
  }
};

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/direct_tension.hpp
// ---- begin include/lithodem/lab/failure_pictures.hpp
/// \file failure_pictures.hpp
/// \brief SVG pictures of a 2D bonded sample like the weathering paper's Fig. 16: the
/// post-failure sample, the bond network and the failed bonds coloured by mode; and a picture
/// of a specimen with its grips (Fig. 8b).
///
/// SVG 1.1, one file each, openable in any browser or image viewer. The sample is drawn to
/// scale with y up; each panel is panel_width pixels wide.
/// - Post-failure sample: every particle as a disc, coloured by its damage, the fraction of
///   the bonds it had when loading began that broke during loading: grey for none, then from
///   orange to dark red.
/// - Bond network: every intact bond as a line between the particle centres (cracks show as
///   gaps).
/// - Failed bonds: particle outlines and each bond broken during loading as a line between
///   the centres of its particles (at its contact point if one of them was removed), red for
///   tension, blue for shear, cyan for rolling, black for compression, with a legend and the
///   counts.
/// The bonds broken "during loading" are the breakage events from index first_event of
/// sim.events() on (lab tests report it as first_loading_event()).
#ifndef LITHODEM_LAB_FAILURE_PICTURES_HPP
#define LITHODEM_LAB_FAILURE_PICTURES_HPP


#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Layout of the pictures.
struct picture_options {
  double panel_width = 320;  ///< width of one panel (px), > 0
  double margin = 14;        ///< margin around a panel (px), >= 0
  double title_height = 22;  ///< room for a panel title (px), >= 0

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::positive("picture_options.panel_width", panel_width);
    check::non_negative("picture_options.margin", margin);
    check::non_negative("picture_options.title_height", title_height);
  }
};

namespace detail {

// Fixed-point text for SVG coordinates (a tenth of a pixel is plenty, and keeps a picture of
// 10,000 particles small) and for line widths (hundredths: hairlines are thinner than 0.1).
inline std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
inline std::string width(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// Maps the sample's plane onto one panel.
struct panel_frame {
  double x_min = 0, y_max = 0, scale = 1, left = 0, top = 0, width = 0, height = 0;
  double x(double v) const { return left + (v - x_min) * scale; }
  double y(double v) const { return top + (y_max - v) * scale; }
};

template <class Sim>
panel_frame frame_of(const Sim& sim, const picture_options& o, double left) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  if (x.empty()) throw invalid_parameter("failure pictures: particles", 0, ">= 1");
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (std::size_t s = 0; s < x.size(); ++s) {
    x0 = std::min(x0, static_cast<double>(x[s][0] - r[s]));
    x1 = std::max(x1, static_cast<double>(x[s][0] + r[s]));
    y0 = std::min(y0, static_cast<double>(x[s][1] - r[s]));
    y1 = std::max(y1, static_cast<double>(x[s][1] + r[s]));
  }
  panel_frame f;
  f.x_min = x0;
  f.y_max = y1;
  f.scale = o.panel_width / std::max(x1 - x0, 1e-300);
  f.left = left + o.margin;
  f.top = o.margin + o.title_height;
  f.width = o.panel_width;
  f.height = (y1 - y0) * f.scale;
  return f;
}

inline const char* mode_colour(contact::failure_mode m) noexcept {
  switch (m) {
    case contact::failure_mode::tension: return "#d62728";
    case contact::failure_mode::shear: return "#1f4fb4";
    case contact::failure_mode::rolling: return "#17a2b8";
    case contact::failure_mode::compression: return "#000000";
    case contact::failure_mode::none: break;
  }
  return "#888888";
}

// Damage colour: grey for 0, orange (#fdae61) to dark red (#a50026) over (0, 1].
inline std::string damage_colour(double f) {
  if (!(f > 0)) return "#d4d4d4";
  f = std::min(f, 1.0);
  const int r = static_cast<int>(std::lround(0xfd + (0xa5 - 0xfd) * f));
  const int g = static_cast<int>(std::lround(0xae + (0x00 - 0xae) * f));
  const int b = static_cast<int>(std::lround(0x61 + (0x26 - 0x61) * f));
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", r, g, b);
  return buf;
}

class svg_document {
 public:
  void begin(double w, double h) {
    m_text = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg "
             "xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
             px(w) + "\" height=\"" + px(h) + "\" viewBox=\"0 0 " + px(w) + " " + px(h) + "\">\n" +
             "<rect x=\"0\" y=\"0\" width=\"" + px(w) + "\" height=\"" + px(h) +
             "\" fill=\"#ffffff\"/>\n";
  }
  void raw(const std::string& s) { m_text += s; }
  void circle(double cx, double cy, double r, const std::string& fill, const std::string& stroke,
              double sw) {
    m_text += "<circle cx=\"" + px(cx) + "\" cy=\"" + px(cy) + "\" r=\"" + width(r) + "\" fill=\"" +
              fill + "\"";
    if (!stroke.empty()) m_text += " stroke=\"" + stroke + "\" stroke-width=\"" + width(sw) + "\"";
    m_text += "/>\n";
  }
  void line(double x0, double y0, double x1, double y1, const std::string& stroke, double sw) {
    m_text += "<line x1=\"" + px(x0) + "\" y1=\"" + px(y0) + "\" x2=\"" + px(x1) + "\" y2=\"" +
              px(y1) + "\" stroke=\"" + stroke + "\" stroke-width=\"" + width(sw) +
              "\" stroke-linecap=\"round\"/>\n";
  }
  void text(double x, double y, const std::string& s, double size,
            const std::string& fill = "#000000") {
    m_text += "<text x=\"" + px(x) + "\" y=\"" + px(y) +
              "\" font-family=\"sans-serif\" font-size=\"" + px(size) + "\" fill=\"" + fill +
              "\">" + s + "</text>\n";
  }
  void write(const std::filesystem::path& path) {
    m_text += "</svg>\n";
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw io_error("lithodem: cannot write picture '" + path.string() + "'");
    out << m_text;
    out.flush();
    if (!out) throw io_error("lithodem: writing picture '" + path.string() + "' failed");
  }

 private:
  std::string m_text;
};

template <class Sim>
double mean_radius(const Sim& sim) {
  double s = 0;
  for (auto r : sim.particles().radii()) s += static_cast<double>(r);
  return s / static_cast<double>(std::max<std::size_t>(1, sim.particles().size()));
}

// Damage of every slot: broken (since first_event) / (broken + intact) bonds.
template <class Sim>
std::vector<double> damage_of(const Sim& sim, std::size_t first_event) {
  const std::size_t n = sim.particles().size();
  std::vector<double> broken(n, 0), intact(n, 0), d(n, 0);
  const auto& ev = sim.events().events();
  for (std::size_t k = first_event; k < ev.size(); ++k) {
    for (particle_id id : {ev[k].id_i, ev[k].id_j}) {
      const slot_index s = sim.particles().slot_of(id);
      if (s != npos32) broken[s] += 1;
    }
  }
  if constexpr (Sim::has_bonds) {
    for (const auto& key : sim.bonds().keys()) {
      for (particle_id id : {key.lo, key.hi}) {
        const slot_index s = sim.particles().slot_of(id);
        if (s != npos32) intact[s] += 1;
      }
    }
  }
  for (std::size_t s = 0; s < n; ++s)
    d[s] = broken[s] + intact[s] > 0 ? broken[s] / (broken[s] + intact[s]) : 0.0;
  return d;
}

template <class Sim>
void draw_sample(svg_document& doc, const Sim& sim, const panel_frame& f, std::size_t first_event) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  const std::vector<double> dmg = damage_of(sim, first_event);
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, damage_colour(dmg[s]), "#555555", 0.15);
}

template <class Sim>
void draw_bonds(svg_document& doc, const Sim& sim, const panel_frame& f) {
  if constexpr (Sim::has_bonds) {
    const auto& x = sim.particles().positions();
    const double sw = std::max(0.3, 0.22 * mean_radius(sim) * f.scale);
    for (const auto& key : sim.bonds().keys()) {
      const slot_index a = sim.particles().slot_of(key.lo), b = sim.particles().slot_of(key.hi);
      if (a == npos32 || b == npos32) continue;
      doc.line(f.x(static_cast<double>(x[a][0])), f.y(static_cast<double>(x[a][1])),
               f.x(static_cast<double>(x[b][0])), f.y(static_cast<double>(x[b][1])), "#202020", sw);
    }
  } else {
    (void)doc, (void)sim, (void)f;
  }
}

template <class Sim>
void draw_failed(svg_document& doc, const Sim& sim, const panel_frame& f, std::size_t first_event) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, "none", "#c8c8c8", 0.3);
  const auto& ev = sim.events().events();
  const double rm = mean_radius(sim) * f.scale;
  const double sw = std::max(0.6, 0.45 * rm);
  std::size_t counts[5] = {0, 0, 0, 0, 0};
  for (std::size_t k = first_event; k < ev.size(); ++k) {
    const auto& e = ev[k];
    ++counts[static_cast<int>(e.mode)];
    const slot_index a = sim.particles().slot_of(e.id_i), b = sim.particles().slot_of(e.id_j);
    if (a != npos32 && b != npos32) {
      doc.line(f.x(static_cast<double>(x[a][0])), f.y(static_cast<double>(x[a][1])),
               f.x(static_cast<double>(x[b][0])), f.y(static_cast<double>(x[b][1])),
               mode_colour(e.mode), sw);
    } else {
      doc.circle(f.x(static_cast<double>(e.position[0])), f.y(static_cast<double>(e.position[1])),
                 0.5 * rm, mode_colour(e.mode), "", 0);
    }
  }
  // Legend with counts, below the panel.
  double ly = f.top + f.height + 14;
  const contact::failure_mode modes[4] = {contact::failure_mode::tension,
                                          contact::failure_mode::shear,
                                          contact::failure_mode::rolling,
                                          contact::failure_mode::compression};
  double lx = f.left;
  for (auto m : modes) {
    doc.line(lx, ly - 4, lx + 14, ly - 4, mode_colour(m), 3);
    const std::string label =
        std::string(contact::to_string(m)) + " " + std::to_string(counts[static_cast<int>(m)]);
    doc.text(lx + 18, ly, label, 10);
    lx += 18 + 7.0 * static_cast<double>(label.size()) + 8;
    if (lx > f.left + f.width - 40) {
      lx = f.left;
      ly += 14;
    }
  }
}

constexpr double legend_room = 36;

}  // namespace detail

/// The post-failure sample: particles coloured by damage (see the file comment).
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_sample_svg(const Sim& sim, const std::filesystem::path& path, std::size_t first_event,
                      const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12, "post-failure sample (colour: broken bond fraction)", 12);
  detail::draw_sample(doc, sim, f, first_event);
  doc.write(path);
}

/// The network of intact bonds.
template <class Sim>
void write_bond_network_svg(const Sim& sim, const std::filesystem::path& path,
                            const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12,
           "bond network (" + std::to_string(sim.bond_count()) + " intact bonds)", 12);
  detail::draw_bonds(doc, sim, f);
  doc.write(path);
}

/// The bonds broken during loading, coloured by mode, with a legend.
template <class Sim>
void write_failed_bonds_svg(const Sim& sim, const std::filesystem::path& path,
                            std::size_t first_event, const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin + detail::legend_room);
  doc.text(f.left, o.margin + 12, "failed bonds by mode", 12);
  detail::draw_failed(doc, sim, f, first_event);
  doc.write(path);
}

/// The three panels side by side, like Fig. 16 of the weathering paper: post-failure
/// sample, bond network, failed bonds by mode.
template <class Sim>
void write_failure_figure_svg(const Sim& sim, const std::filesystem::path& path,
                              std::size_t first_event, const picture_options& o = {}) {
  o.validate();
  const double step = o.panel_width + 2 * o.margin;
  const detail::panel_frame f0 = detail::frame_of(sim, o, 0), f1 = detail::frame_of(sim, o, step),
                            f2 = detail::frame_of(sim, o, 2 * step);
  detail::svg_document doc;
  doc.begin(3 * step, f0.top + f0.height + o.margin + detail::legend_room);
  doc.text(f0.left, o.margin + 12, "post-failure sample", 12);
  doc.text(f1.left, o.margin + 12, "bond network", 12);
  doc.text(f2.left, o.margin + 12, "failed bonds by mode", 12);
  detail::draw_sample(doc, sim, f0, first_event);
  detail::draw_bonds(doc, sim, f1);
  detail::draw_failed(doc, sim, f2, first_event);
  doc.write(path);
}

/// A specimen before loading: particles in grey, the particles of \p highlighted (e.g. the
/// grips of a tension specimen) in blue.
template <class Sim>
void write_specimen_svg(const Sim& sim, const std::filesystem::path& path,
                        const std::vector<particle_id>& highlighted, const std::string& title,
                        const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  std::vector<char> mark(sim.particles().size(), 0);
  for (particle_id id : highlighted) {
    const slot_index s = sim.particles().slot_of(id);
    if (s != npos32) mark[s] = 1;
  }
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12, title, 12);
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, mark[s] ? "#6f8fbf" : "#d4d4d4", "#555555",
               0.15);
  doc.write(path);
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/failure_pictures.hpp
// ---- begin include/lithodem/lab/jiang_parameters.hpp
/// \file jiang_parameters.hpp
/// \brief From the weathering chain's micro-parameters (weathering/jiang_micro_parameters.hpp)
/// to the parameters of the Jiang bond law (contact/jiang_bond.hpp): the adapter the
/// weathering module leaves to its users.
///
/// The mapping (docs/contact-laws.md, "Using the weathering paper's micro-parameters"):
///   kn, ks             <- k_n, k_s (Eqs. 12-13), N/m per unit thickness
///   tensile_strength   <- R_t (Eq. 11), N
///   compressive_strength <- R_c = R_t / (R_t/R_c) (Eq. 14), N
///   friction, rolling_coefficient, bond_friction, bond_rolling_coefficient
///                      <- mu_p, beta_p, mu_b, beta_b (Table 3)
/// The bond springs get k_n^b = bond_stiffness_ratio k_n and k_s^b = bond_stiffness_ratio k_s
/// (default 1: cement as stiff as the grain contact, the law's default). The density
/// (Table 3) is a property of the particles, not of the law: it goes to the sample
/// generation (undercompaction_params::density).
#ifndef LITHODEM_LAB_JIANG_PARAMETERS_HPP
#define LITHODEM_LAB_JIANG_PARAMETERS_HPP

// ---- begin include/lithodem/weathering/datasets.hpp
/// \file datasets.hpp
/// \brief The weathering data of the seed paper as built-in datasets (SI): Table 1 (porous
/// rhyolite, Oguchi et al. 1999) and Table 2 (basalt by weathering grade, Gupta & Rao 2000),
/// and the unweathered rocks derived from them.
///
/// The printed numbers appear here once, in the units of the tables, converted to SI through
/// core/units.hpp.
#ifndef LITHODEM_WEATHERING_DATASETS_HPP
#define LITHODEM_WEATHERING_DATASETS_HPP

#include <algorithm>
#include <array>
// ---- begin include/lithodem/weathering/macro_laws.hpp
/// \file macro_laws.hpp
/// \brief Macro weathering laws: rock properties against weathering time, Eqs. (1)-(4) of the
/// seed paper ("DEM investigation of weathered rocks using a novel bond contact model").
///
/// Two functional forms, each a value type carrying its constants and its range of validity:
/// - exponential_decay_law, y/y0 = exp(-b t): Eqs. (1) sigma_c, (2) sigma_t, (3) E;
/// - linear_law, y = a + s t: Eq. (4) nu.
/// Users make their own by constructing these with other constants (e.g. from
/// weathering::fit_exponential_decay) or by writing a type that models weathering::macro_law.
/// Times are in s (SI); the paper's constants are per ka and are converted with units::ka.
#ifndef LITHODEM_WEATHERING_MACRO_LAWS_HPP
#define LITHODEM_WEATHERING_MACRO_LAWS_HPP

#include <cmath>
#include <concepts>
#include <limits>
// ---- begin include/lithodem/weathering/validity.hpp
/// \file validity.hpp
/// \brief Ranges of weathering time over which a weathering law holds, and the error raised
/// outside them.
///
/// Every law of the weathering chain (macro laws, Eqs. (1)-(4) of the seed paper; macro-micro
/// relations, Eqs. (5)-(10); micro laws, Eqs. (11)-(14)) holds on a range of weathering time
/// only: the span of the data it was fitted to, the calibration range of a relation, or the
/// side of a pole. Asking for a time outside raises weathering::out_of_range_error, which names
/// the law and the supported range, so that the chain never returns an extrapolated, negative or
/// infinite parameter silently.
#ifndef LITHODEM_WEATHERING_VALIDITY_HPP
#define LITHODEM_WEATHERING_VALIDITY_HPP

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace lithodem::weathering {

/// An interval of weathering time (s): [lo, hi] by default; an end is open when the range stops
/// at a pole or at a zero of a micro-parameter, which does not belong to it.
struct time_range {
  double lo = 0.0;                                      ///< first supported time (s)
  double hi = std::numeric_limits<double>::infinity();  ///< last supported time (s)
  bool hi_open = false;                                 ///< true: hi itself is excluded
  bool lo_open = false;                                 ///< true: lo itself is excluded

  /// The range [lo_ka, hi_ka] given in ka (closed).
  static time_range in_ka(double lo_ka, double hi_ka) {
    return {units::from_ka(lo_ka), units::from_ka(hi_ka), false};
  }
  /// True when t (s) lies in the range.
  bool contains(double t) const noexcept {
    return (lo_open ? t > lo : t >= lo) && (hi_open ? t < hi : t <= hi);
  }
  /// True when no time lies in the range.
  bool empty() const noexcept { return !(lo < hi || (lo == hi && !hi_open && !lo_open)); }
  /// The intersection with another range.
  time_range intersect(const time_range& o) const noexcept {
    time_range r;
    if (lo > o.lo) {
      r.lo = lo;
      r.lo_open = lo_open;
    } else if (o.lo > lo) {
      r.lo = o.lo;
      r.lo_open = o.lo_open;
    } else {
      r.lo = lo;
      r.lo_open = lo_open || o.lo_open;
    }
    if (hi < o.hi) {
      r.hi = hi;
      r.hi_open = hi_open;
    } else if (o.hi < hi) {
      r.hi = o.hi;
      r.hi_open = o.hi_open;
    } else {
      r.hi = hi;
      r.hi_open = hi_open || o.hi_open;
    }
    return r;
  }
  /// The range in ka as text, e.g. "[0, 12] ka" (for messages and reports).
  std::string to_string_ka() const {
    std::ostringstream os;
    os.precision(6);
    if (empty()) return "empty";
    os << (lo_open ? "(" : "[") << units::to_ka(lo) << ", " << units::to_ka(hi)
       << (hi_open ? ")" : "]") << " ka";
    return os.str();
  }
};

/// A weathering time outside the range where a law of the chain holds. The message names the
/// law, the time and the supported range (in ka, the unit the laws are printed in).
class out_of_range_error : public lithodem::error {
 public:
  /// \param law       the law that fails, e.g. "Eq. (4) nu = 0.19 + 5.83e-3 t/ka".
  /// \param time      the weathering time asked for (s).
  /// \param supported the range of time the law (or the whole chain) supports.
  /// \param detail    what goes wrong there, e.g. "ks/kn = 0.28 leaves [0.3, 0.9]" (may be empty).
  out_of_range_error(std::string law, double time, time_range supported, std::string detail = {})
      : error(format(law, time, supported, detail)), m_law(std::move(law)), m_time(time),
        m_supported(supported) {}
  /// The law that fails.
  const std::string& law() const noexcept { return m_law; }
  /// The weathering time asked for (s).
  double time() const noexcept { return m_time; }
  /// The supported range of weathering time.
  const time_range& supported() const noexcept { return m_supported; }

 private:
  static std::string format(const std::string& law, double t, const time_range& r,
                            const std::string& detail) {
    std::ostringstream os;
    os.precision(6);
    os << "lithodem: weathering time t = " << units::to_ka(t) << " ka is outside the range of "
       << law << ": supported range is " << r.to_string_ka();
    if (!detail.empty()) os << " (" << detail << ")";
    return os.str();
  }
  std::string m_law;
  double m_time;
  time_range m_supported;
};

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/validity.hpp
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

namespace lithodem::weathering {

/// A law y(t) of weathering time t (s) with a validity range.
/// - value(t): y at t; throws out_of_range_error outside validity();
/// - extrapolate(t): the same formula without the range check (for estimators and plots);
/// - time_at(y): the inverse, the time at which the formula gives y (unchecked; the laws used
///   by the chain are monotone, which is what makes the inverse unique);
/// - validity(): the supported range; label(): the law in words, used in error messages.
template <class L>
concept macro_law = requires(const L& l, double x) {
  { l.value(x) } -> std::convertible_to<double>;
  { l.extrapolate(x) } -> std::convertible_to<double>;
  { l.time_at(x) } -> std::convertible_to<double>;
  { l.validity() } -> std::convertible_to<time_range>;
  { l.label() } -> std::convertible_to<std::string_view>;
};

/// Normalised exponential decay y/y0 = exp(-b t), the form of Eqs. (1)-(3) (after Sunamura
/// 1996). y0 is the unweathered value and belongs to the rock, not to the law, so value() is
/// the ratio y/y0.
class exponential_decay_law {
 public:
  /// \param label    the law in words (names it in error messages).
  /// \param rate     b (1/s), finite and >= 0.
  /// \param validity range of weathering time where the law holds.
  exponential_decay_law(std::string label, double rate, time_range validity)
      : m_label(std::move(label)), m_rate(rate), m_validity(validity) {
    check::non_negative(m_label + ".rate", rate);
    check::finite(m_label + ".validity.lo", validity.lo);
    if (validity.empty())
      throw invalid_parameter(m_label + ".validity.hi", validity.hi, ">= validity.lo");
  }

  /// y/y0 at t (s). \throws out_of_range_error outside validity().
  double value(double t) const {
    check::finite("weathering time t (s)", t);
    if (!m_validity.contains(t)) throw out_of_range_error(m_label, t, m_validity);
    return extrapolate(t);
  }
  /// exp(-b t) without the range check.
  double extrapolate(double t) const noexcept { return std::exp(-m_rate * t); }
  /// The time at which y/y0 = ratio: t = -ln(ratio)/b (unchecked). Needs b > 0 and ratio > 0.
  double time_at(double ratio) const {
    check::positive(m_label + " ratio y/y0", ratio);
    if (!(m_rate > 0)) throw invalid_parameter(m_label + ".rate", m_rate, "> 0 to invert the law");
    return 0.0 - std::log(ratio) / m_rate;  // 0.0 - : ratio 1 gives +0, not -0
  }
  /// b (1/s).
  double rate() const noexcept { return m_rate; }
  /// b per ka (1/ka), the unit the paper prints.
  double rate_per_ka() const noexcept { return m_rate * units::ka; }
  /// Range where the law holds.
  const time_range& validity() const noexcept { return m_validity; }
  /// The law in words.
  const std::string& label() const noexcept { return m_label; }

 private:
  std::string m_label;
  double m_rate;
  time_range m_validity;
};

/// Linear law y = a + s t, the form of Eq. (4) (Poisson's ratio).
class linear_law {
 public:
  /// \param label     the law in words.
  /// \param intercept a, the value at t = 0.
  /// \param slope     s (1/s).
  /// \param validity  range of weathering time where the law holds.
  linear_law(std::string label, double intercept, double slope, time_range validity)
      : m_label(std::move(label)), m_intercept(intercept), m_slope(slope), m_validity(validity) {
    check::finite(m_label + ".intercept", intercept);
    check::finite(m_label + ".slope", slope);
    check::finite(m_label + ".validity.lo", validity.lo);
    if (validity.empty())
      throw invalid_parameter(m_label + ".validity.hi", validity.hi, ">= validity.lo");
  }

  /// y at t (s). \throws out_of_range_error outside validity().
  double value(double t) const {
    check::finite("weathering time t (s)", t);
    if (!m_validity.contains(t)) throw out_of_range_error(m_label, t, m_validity);
    return extrapolate(t);
  }
  /// a + s t without the range check.
  double extrapolate(double t) const noexcept { return m_intercept + m_slope * t; }
  /// The time at which the law gives y: (y - a)/s (unchecked); NaN for a constant law.
  double time_at(double y) const noexcept {
    if (m_slope == 0.0) return std::numeric_limits<double>::quiet_NaN();
    return (y - m_intercept) / m_slope;
  }
  /// a.
  double intercept() const noexcept { return m_intercept; }
  /// s (1/s).
  double slope() const noexcept { return m_slope; }
  /// s per ka (1/ka), the unit the paper prints.
  double slope_per_ka() const noexcept { return m_slope * units::ka; }
  /// Range where the law holds.
  const time_range& validity() const noexcept { return m_validity; }
  /// The law in words.
  const std::string& label() const noexcept { return m_label; }

 private:
  std::string m_label;
  double m_intercept;
  double m_slope;
  time_range m_validity;
};

static_assert(macro_law<exponential_decay_law>);
static_assert(macro_law<linear_law>);

/// The four macro laws the chain needs: normalised sigma_c, sigma_t and E, and absolute nu.
/// The types default to the paper's forms; any type modelling macro_law drops in.
template <macro_law Compressive = exponential_decay_law, macro_law Tensile = exponential_decay_law,
          macro_law Modulus = exponential_decay_law, macro_law Poisson = linear_law>
struct basic_macro_law_set {
  using compressive_type = Compressive;
  using tensile_type = Tensile;
  using modulus_type = Modulus;
  using poisson_type = Poisson;

  Compressive compressive_strength;  ///< sigma_c/sigma_c0 against t, Eq. (1)
  Tensile tensile_strength;          ///< sigma_t/sigma_t0 against t, Eq. (2)
  Modulus elastic_modulus;           ///< E/E0 against t, Eq. (3)
  Poisson poisson_ratio;             ///< nu against t, Eq. (4)

  /// Where all four laws hold.
  time_range validity() const {
    return time_range(compressive_strength.validity())
        .intersect(tensile_strength.validity())
        .intersect(elastic_modulus.validity())
        .intersect(poisson_ratio.validity());
  }
};

/// The paper's law set type (three exponential decays and a linear law).
using macro_law_set = basic_macro_law_set<>;

/// Unweathered (t = 0) properties of a rock, the normalisers of Eqs. (1)-(3) (SI).
struct unweathered_rock {
  double sigma_c0 = 0.0;  ///< unconfined compressive strength sigma_c0 (Pa), > 0
  double sigma_t0 = 0.0;  ///< tensile strength sigma_t0 (Pa), > 0
  double E0 = 0.0;        ///< elastic modulus E0 (Pa), > 0

  /// \throws invalid_parameter naming the first property that is not finite and > 0.
  void validate() const {
    check::positive("unweathered_rock.sigma_c0 (Pa)", sigma_c0);
    check::positive("unweathered_rock.sigma_t0 (Pa)", sigma_t0);
    check::positive("unweathered_rock.E0 (Pa)", E0);
  }
};

/// Macro properties of a (weathered) rock (SI).
struct macro_properties {
  double E = 0.0;        ///< elastic modulus (Pa)
  double nu = 0.0;       ///< Poisson's ratio (-)
  double sigma_c = 0.0;  ///< unconfined compressive strength (Pa)
  double sigma_t = 0.0;  ///< tensile strength (Pa)
};

/// Eqs. (1)-(4) at weathering time t (s) for a rock.
/// \throws out_of_range_error when t is outside a law's validity.
template <class LawSet>
macro_properties predict_macro(const LawSet& laws, const unweathered_rock& rock, double t) {
  rock.validate();
  macro_properties m;
  m.sigma_c = rock.sigma_c0 * laws.compressive_strength.value(t);  // Eq. (1)
  m.sigma_t = rock.sigma_t0 * laws.tensile_strength.value(t);      // Eq. (2)
  m.E = rock.E0 * laws.elastic_modulus.value(t);                   // Eq. (3)
  m.nu = laws.poisson_ratio.value(t);                              // Eq. (4)
  return m;
}

/// The laws as printed in the seed paper (constants per ka converted to per s).
namespace paper {

/// Validity of Eqs. (1) and (2): the span of Table 1 (data up to 40 ka), extended down to the
/// unweathered state t = 0 that the normalisation by sigma_c0, sigma_t0 stands for. The paper
/// itself extrapolates them to 95 ka to date Table 2 (see estimate_weathering_time).
inline time_range strength_law_validity() { return time_range::in_ka(0.0, 40.0); }
/// Validity of Eq. (3): the span of Table 2's estimated times, 0-95 ka.
inline time_range modulus_law_validity() { return time_range::in_ka(0.0, 95.0); }
/// Validity of Eq. (4): printed "t < 12 ka". Read as [0, 12] ka: the line passes through the
/// BW0 and BW1 points (0 and 12 ka) and the paper's own DEM series runs at 12 ka.
inline time_range poisson_law_validity() { return time_range::in_ka(0.0, 12.0); }

/// Eq. (1): sigma_c/sigma_c0 = exp(-0.0404 t), t in ka.
inline exponential_decay_law eq1_compressive_strength() {
  return {"Eq. (1) sigma_c/sigma_c0 = exp(-0.0404 t/ka)", 0.0404 / units::ka,
          strength_law_validity()};
}
/// Eq. (2): sigma_t/sigma_t0 = exp(-0.0643 t), t in ka.
inline exponential_decay_law eq2_tensile_strength() {
  return {"Eq. (2) sigma_t/sigma_t0 = exp(-0.0643 t/ka)", 0.0643 / units::ka,
          strength_law_validity()};
}
/// Eq. (3): E/E0 = exp(-0.066 t), t in ka.
inline exponential_decay_law eq3_elastic_modulus() {
  return {"Eq. (3) E/E0 = exp(-0.066 t/ka)", 0.066 / units::ka, modulus_law_validity()};
}
/// Eq. (4): nu = 0.19 + 5.83e-3 t (t < 12 ka), t in ka.
inline linear_law eq4_poisson_ratio() {
  return {"Eq. (4) nu = 0.19 + 5.83e-3 t/ka", 0.19, 5.83e-3 / units::ka, poisson_law_validity()};
}
/// Eqs. (1)-(4) together.
inline macro_law_set macro_laws() {
  return {eq1_compressive_strength(), eq2_tensile_strength(), eq3_elastic_modulus(),
          eq4_poisson_ratio()};
}

}  // namespace paper
}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/macro_laws.hpp
#include <optional>
#include <string_view>

namespace lithodem::weathering {

/// One row of Table 1: strengths of porous rhyolite at a dated weathering time.
struct rhyolite_record {
  double time = 0.0;     ///< weathering time (s)
  double sigma_c = 0.0;  ///< unconfined compressive strength (Pa)
  double sigma_t = 0.0;  ///< tensile strength (Pa)
};

/// One row of Table 2: basalt at a weathering grade.
struct basalt_record {
  std::string_view grade;       ///< weathering grade, "BW0" (fresh) to "BW4"
  double sigma_t = 0.0;         ///< tensile strength (Pa)
  double sigma_c = 0.0;         ///< unconfined compressive strength (Pa)
  double E = 0.0;               ///< tangent modulus (Pa)
  std::optional<double> nu;     ///< Poisson's ratio (-); absent for BW4 (printed "-")
  double estimated_time = 0.0;  ///< the paper's estimated weathering time (s)
};

/// Table 1 (Oguchi et al. 1999): porous rhyolite, four dated lava domes.
inline std::array<rhyolite_record, 4> table1_rhyolite() {
  using units::from_ka;
  using units::from_MPa;
  return {{{from_ka(1.1), from_MPa(15.3), from_MPa(1.97)},
           {from_ka(2.6), from_MPa(13.7), from_MPa(2.11)},
           {from_ka(20.0), from_MPa(5.9), from_MPa(0.47)},
           {from_ka(40.0), from_MPa(4.0), from_MPa(0.24)}}};
}

/// Table 2 (Gupta & Rao 2000): basalt by weathering grade, with the paper's estimated times.
inline std::array<basalt_record, 4> table2_basalt() {
  using units::from_GPa;
  using units::from_ka;
  using units::from_MPa;
  return {{{"BW0", from_MPa(27.46), from_MPa(172.55), from_GPa(46.51), 0.19, from_ka(0.0)},
           {"BW1", from_MPa(16.25), from_MPa(93.2), from_GPa(20.63), 0.26, from_ka(12.0)},
           {"BW3", from_MPa(1.9), from_MPa(17.8), from_GPa(2.77), 0.27, from_ka(50.0)},
           {"BW4", from_MPa(0.21), from_MPa(3.4), from_GPa(0.63), std::nullopt, from_ka(95.0)}}};
}

/// Unweathered basalt: Table 2's BW0 row (the fresh grade is the t = 0 state).
inline unweathered_rock basalt_unweathered() {
  const basalt_record bw0 = table2_basalt()[0];
  return {bw0.sigma_c, bw0.sigma_t, bw0.E};
}

/// Default unweathered modulus of the porous rhyolite (Pa). Table 1 has no modulus and the paper
/// gives none, so this is the modulus ratio E0/sigma_c0 of the fresh basalt (Table 2, BW0:
/// 46.51 GPa / 172.55 MPa = 269.5) applied to the rhyolite's sigma_c0 (15.3 MPa), i.e. about
/// 4.12 GPa. It is a modulus-ratio estimate (Deere & Miller's classification by E/sigma_c), not a
/// measurement: pass a measured E0 when you have one.
inline double rhyolite_default_E0() {
  const basalt_record bw0 = table2_basalt()[0];
  double sc0 = 0.0;
  for (const auto& r : table1_rhyolite()) sc0 = std::max(sc0, r.sigma_c);
  return bw0.E / bw0.sigma_c * sc0;
}

/// Unweathered porous rhyolite. sigma_c0 and sigma_t0 are the maxima of Table 1 (15.3 MPa at
/// 1.1 ka and 2.11 MPa at 2.6 ka): the paper calls them "the maximum compressive and tensile
/// strengths", and normalising by the maxima is what reproduces Eq. (1) (see fitting.hpp).
/// \param E0 unweathered modulus (Pa); default rhyolite_default_E0().
inline unweathered_rock rhyolite_unweathered(double E0 = rhyolite_default_E0()) {
  double sc0 = 0.0;
  double st0 = 0.0;
  for (const auto& r : table1_rhyolite()) {
    sc0 = std::max(sc0, r.sigma_c);
    st0 = std::max(st0, r.sigma_t);
  }
  unweathered_rock rock{sc0, st0, E0};
  rock.validate();
  return rock;
}

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/datasets.hpp
// ---- begin include/lithodem/weathering/jiang_micro_parameters.hpp
/// \file jiang_micro_parameters.hpp
/// \brief The micro-parameters of the Jiang bond contact model that the weathering chain
/// produces for a rock at a given weathering time, with the fixed values of Table 3.
///
/// Independent of the bond law's own parameter type on purpose: the weathering module knows the
/// paper's parameter names and units; an adapter maps this struct onto the contact law.
/// SI, 2D per unit out-of-plane thickness (units::unit_thickness = 1 m), as in PFC2D.
#ifndef LITHODEM_WEATHERING_JIANG_MICRO_PARAMETERS_HPP
#define LITHODEM_WEATHERING_JIANG_MICRO_PARAMETERS_HPP


namespace lithodem::weathering {

/// The micro-parameters that weathering does not change: Table 3 of the seed paper (after
/// Jiang et al. 2013), the defaults.
struct jiang_fixed_parameters {
  double density = 2700.0;  ///< particle density (kg/m^3)
  double mu_p = 1.0;        ///< inter-particle friction coefficient mu_p (-)
  double beta_p = 1.5;      ///< inter-particle rolling resistance coefficient beta_p (-)
  double mu_b = 0.5;        ///< inter-bond friction coefficient mu_b (-)
  double beta_b = 0.5;      ///< inter-bond rolling resistance coefficient beta_b (-)

  /// \throws invalid_parameter naming the first value out of range.
  void validate() const {
    check::positive("jiang_fixed_parameters.density (kg/m^3)", density);
    check::non_negative("jiang_fixed_parameters.mu_p", mu_p);
    check::non_negative("jiang_fixed_parameters.beta_p", beta_p);
    check::non_negative("jiang_fixed_parameters.mu_b", mu_b);
    check::non_negative("jiang_fixed_parameters.beta_b", beta_b);
  }
};

/// Full parameter set of the Jiang bond law for one weathered rock (SI, per 1 m thickness).
struct jiang_micro_parameters {
  double kn = 0.0;  ///< normal contact stiffness k_n (N/m), Eq. (13)
  double ks = 0.0;  ///< tangential contact stiffness k_s = (k_s/k_n) k_n (N/m), Eqs. (12), (13)
  double rt = 0.0;  ///< bond tensile strength R_t (N), Eq. (11)
  double rc = 0.0;  ///< bond compressive strength R_c = R_t/(R_t/R_c) (N), Eqs. (11), (14)
  double density = jiang_fixed_parameters{}.density;  ///< particle density (kg/m^3), Table 3
  double mu_p = jiang_fixed_parameters{}.mu_p;        ///< inter-particle friction, Table 3
  double beta_p = jiang_fixed_parameters{}.beta_p;  ///< inter-particle rolling resistance, Table 3
  double mu_b = jiang_fixed_parameters{}.mu_b;      ///< inter-bond friction, Table 3
  double beta_b = jiang_fixed_parameters{}.beta_b;  ///< inter-bond rolling resistance, Table 3

  /// k_s/k_n (-).
  double ks_over_kn() const noexcept { return ks / kn; }
  /// R_t/R_c (-).
  double rt_over_rc() const noexcept { return rt / rc; }
};

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/jiang_micro_parameters.hpp
// ---- begin include/lithodem/weathering/micro_laws.hpp
/// \file micro_laws.hpp
/// \brief Micro weathering laws, Eqs. (11)-(14) of the seed paper, derived in code from the macro
/// laws (1)-(4) and the macro-micro relations (5)-(10): micro-parameters of the Jiang bond model
/// against weathering time, and the range of time where they hold.
///
/// The derivation is the composition the paper describes ("substituting Eqs. (5), (6) and (7)
/// into Eqs. (3), (4) and (2)", then (1) and (11) into (10)):
///   (12) ks/kn(t) = Eq. (6) inverted at nu(t) of Eq. (4);
///   (13) kn(t)    = Eq. (5) inverted at E(t) = E0 x Eq. (3) and ks/kn(t);
///   (11) Rt(t)    = Eq. (7) inverted at sigma_t(t) = sigma_t0 x Eq. (2);
///   (14) Rt/Rc(t) = Eq. (10) inverted at sigma_c(t) = sigma_c0 x Eq. (1) and Rt(t);
/// so that the forward relations (5)-(10) return the macro laws (1)-(4) exactly (to rounding).
/// For the paper's law forms the composition also has a closed form,
/// derive_micro_constants(), which is what the printed (11)-(14) transcribe;
/// printed_micro_laws.hpp compares the two.
#ifndef LITHODEM_WEATHERING_MICRO_LAWS_HPP
#define LITHODEM_WEATHERING_MICRO_LAWS_HPP

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
// ---- begin include/lithodem/weathering/macro_micro_relations.hpp
/// \file macro_micro_relations.hpp
/// \brief Macro-micro relations of the DEM rock model, Eqs. (5)-(10) of the seed paper, with
/// their coefficients as a named set.
///
/// The functional forms are the paper's; the coefficients belong to one DEM model (the paper's
/// sample: 2D, PSD of Jiang et al. 2013, d50 = 1.3 mm, Jiang bond law). paper::coefficients() is
/// the paper's set; a set calibrated on lithodem's own DEM (same forms, other numbers) drops in
/// through macro_micro_coefficients or a coefficient file (coefficient_file.hpp).
///
/// Forms, with r = ks/kn and rho = Rt/Rc (SI, 2D per unit thickness 1 m):
///   (5)  E/ks = (c_E/d50) (1 - q_E kn/ks)/(ks/kn - p_E)  <=>  E = kn (c_E/d50)(r - q_E)/(r - p_E)
///   (6)  nu = (a_nu - b_nu r)/(1 + c_nu r)
///   (7)  sigma_t = Rt/(c_t d50^2)
///   (8)  sigma_c = k Rt
///   (9)  k = (k_0 - k_1 ln rho)/d50^2,  calibrated for r in [r_min, r_max]
///   (10) sigma_c = (k_0 - k_1 ln rho) Rt/d50^2            ((8) with (9))
///
/// Unit reading of the printed constants (docs/weathering.md, "Units"): the printed relations are
/// consistent only with E in GPa in (5), sigma_t in Pa in (7), sigma_c in MPa in (9)-(10), and kn,
/// ks in N/m, Rt, Rc in N, d50 in m, per 1 m of thickness. paper::coefficients() converts them
/// to SI once, with core/units.hpp, so that every coefficient here is dimensionless in SI.
#ifndef LITHODEM_WEATHERING_MACRO_MICRO_RELATIONS_HPP
#define LITHODEM_WEATHERING_MACRO_MICRO_RELATIONS_HPP

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace lithodem::weathering {

/// Coefficients of Eqs. (5)-(10) in SI (see the file comment for the forms). Every number
/// defaults to NaN so that a hand-filled or fitted set that misses one fails validate().
struct macro_micro_coefficients {
  static constexpr double unset = std::numeric_limits<double>::quiet_NaN();
  std::string name;          ///< name of the set ("paper", or the calibration it came from)
  double d50 = unset;        ///< mean particle diameter d50 of the DEM sample (m), > 0
  double modulus_c = unset;  ///< c_E of Eq. (5) (-), > 0
  double modulus_q = unset;  ///< q_E of Eq. (5): E = 0 at r = q_E; pole of kn in Eq. (13) (-)
  double modulus_p = unset;  ///< p_E of Eq. (5): pole of E at r = p_E; zero of kn in Eq. (13) (-)
  double poisson_a = unset;  ///< a_nu of Eq. (6) (-)
  double poisson_b = unset;  ///< b_nu of Eq. (6) (-)
  double poisson_c = unset;  ///< c_nu of Eq. (6) (-)
  double tensile_c = unset;  ///< c_t of Eq. (7) (-), > 0
  double compressive_k0 = unset;  ///< k_0 of Eq. (9) (-)
  double compressive_k1 = unset;  ///< k_1 of Eq. (9) (-), != 0
  double ratio_min = unset;       ///< lower end of the ks/kn calibration range of Eq. (9) (-), > 0
  double ratio_max = unset;       ///< upper end of the ks/kn calibration range of Eq. (9) (-)
  /// Lower end of the Rt/Rc range Eq. (9) was fitted on (-), in (0, 1); NaN: unknown (a set
  /// from before the range was recorded, or the paper's, which does not print it).
  double strength_ratio_min = unset;
  /// Upper end of the Rt/Rc range Eq. (9) was fitted on (-), > strength_ratio_min; NaN: unknown.
  double strength_ratio_max = unset;

  /// True when the set records the Rt/Rc range it was fitted on.
  bool has_strength_ratio_range() const noexcept {
    return !std::isnan(strength_ratio_min) && !std::isnan(strength_ratio_max);
  }
  /// True when rho = Rt/Rc lies in the fitted range [strength_ratio_min, strength_ratio_max];
  /// false when outside or when the range is unknown.
  bool strength_ratio_fitted(double rho) const noexcept {
    return has_strength_ratio_range() && rho >= strength_ratio_min && rho <= strength_ratio_max;
  }

  /// Bounds (1/m) of the scale checks on modulus_c/d50 and 1/(tensile_c d50) in validate().
  static constexpr double scale_min = 1e-6;
  static constexpr double scale_max = 1e6;

  /// \throws invalid_parameter naming the first coefficient out of range.
  void validate() const {
    const std::string n = "macro_micro_coefficients[" + name + "].";
    check::positive(n + "d50 (m)", d50);
    check::positive(n + "modulus_c", modulus_c);
    check::finite(n + "modulus_q", modulus_q);
    check::finite(n + "modulus_p", modulus_p);
    if (modulus_q == modulus_p)
      throw invalid_parameter(n + "modulus_q", modulus_q, "!= modulus_p (Eq. (5) degenerates)");
    check::finite(n + "poisson_a", poisson_a);
    check::finite(n + "poisson_b", poisson_b);
    check::finite(n + "poisson_c", poisson_c);
    check::positive(n + "tensile_c", tensile_c);
    check::finite(n + "compressive_k0", compressive_k0);
    check::finite(n + "compressive_k1", compressive_k1);
    // Eq. (9): sigma_c/sigma_t = c_t (k_0 - k_1 ln(Rt/Rc)) must grow as the bond's tensile
    // strength falls against its compressive one (ln(Rt/Rc) more negative); k_1 <= 0 turns
    // that round and, inverted in Eq. (14), asks for Rt > Rc, which no bond law accepts.
    if (!(compressive_k1 > 0.0))
      throw invalid_parameter(n + "compressive_k1", compressive_k1,
                              "> 0 (Eq. (9): sigma_c/Rt must grow as Rt/Rc falls; k_1 = 0 "
                              "cannot be solved for Rt/Rc, k_1 < 0 asks for Rt > Rc)");
    // Scale checks on the two factors that carry units. A 2D disc packing per unit thickness
    // has E/kn of order 1/m (Eq. (5): E/kn = (c_E/d50) (r - q_E)/(r - p_E)) and sigma_t d50/Rt
    // of order 1/m (Eq. (7): sigma_t d50/Rt = 1/(c_t d50)); six decades either side of 1/m
    // catch a factor given in the wrong units (GPa for Pa, m for mm) without judging a fit.
    check::in_closed(n + "modulus_c/d50 (E/kn scale of Eq. (5), 1/m)", modulus_c / d50, scale_min,
                     scale_max);
    check::in_closed(n + "1/(tensile_c d50) (sigma_t d50/Rt of Eq. (7), 1/m)",
                     1.0 / (tensile_c * d50), scale_min, scale_max);
    check::positive(n + "ratio_min", ratio_min);
    check::finite(n + "ratio_max", ratio_max);
    check::less_than(n + "ratio_min", ratio_min, n + "ratio_max", ratio_max);
    // The Rt/Rc range is optional (unknown for older sets), but both ends or neither.
    if (std::isnan(strength_ratio_min) != std::isnan(strength_ratio_max))
      throw invalid_parameter(std::isnan(strength_ratio_min) ? n + "strength_ratio_min"
                                                             : n + "strength_ratio_max",
                              std::numeric_limits<double>::quiet_NaN(),
                              "given together with the other end of the Rt/Rc range");
    if (has_strength_ratio_range()) {
      // The Jiang bond needs Rt < Rc, so a fitted Rt/Rc lies in (0, 1).
      check::in_open(n + "strength_ratio_min (Rt/Rc)", strength_ratio_min, 0.0, 1.0);
      check::in_open(n + "strength_ratio_max (Rt/Rc)", strength_ratio_max, 0.0, 1.0);
      check::less_than(n + "strength_ratio_min", strength_ratio_min, n + "strength_ratio_max",
                       strength_ratio_max);
    }
  }
};

namespace paper {

/// The paper's coefficient set, Eqs. (5)-(10), converted to SI under the one consistent unit
/// reading: (5) E in GPa, (7) sigma_t in Pa, (9) sigma_c in MPa; kn in N/m, Rt in N, d50 in m.
inline macro_micro_coefficients coefficients() {
  macro_micro_coefficients c;
  c.name = "paper";
  c.d50 = 0.0013;                             // "d50 = 0.0013 m" (printed in m), section 3.3
  c.modulus_c = 5.993e-13 * units::GPa;       // Eq. (5), E printed in GPa
  c.modulus_q = 0.277;                        // Eq. (5)
  c.modulus_p = 0.259;                        // Eq. (5)
  c.poisson_a = 0.78;                         // Eq. (6)
  c.poisson_b = 0.1156;                       // Eq. (6)
  c.poisson_c = 3.80;                         // Eq. (6)
  c.tensile_c = 1716.6;                       // Eq. (7), sigma_t printed in Pa
  c.compressive_k0 = 2.6533e-9 * units::MPa;  // Eq. (9), sigma_c printed in MPa
  c.compressive_k1 = 3.887e-10 * units::MPa;  // Eq. (9)
  c.ratio_min = 0.3;                          // Eq. (9) calibrated for ks/kn in [0.3, 0.9]
  c.ratio_max = 0.9;
  return c;
}

}  // namespace paper

/// Eqs. (5)-(10) for one coefficient set: forward (micro -> macro, what a DEM sample with these
/// micro-parameters shows) and inverted (macro -> micro, what the micro laws are built from).
class macro_micro_relations {
 public:
  /// \throws invalid_parameter when a coefficient is out of range.
  explicit macro_micro_relations(macro_micro_coefficients c) : m_c(std::move(c)) { m_c.validate(); }

  /// The coefficient set.
  const macro_micro_coefficients& coefficients() const noexcept { return m_c; }

  /// True when r = ks/kn lies in the calibration range [ratio_min, ratio_max] of Eq. (9).
  bool calibrated(double r) const noexcept { return r >= m_c.ratio_min && r <= m_c.ratio_max; }

  /// (r - q_E)/(r - p_E): E/(kn c_E/d50) in Eq. (5).
  double modulus_shape(double r) const noexcept {
    return (r - m_c.modulus_q) / (r - m_c.modulus_p);
  }

  // Forward relations, micro -> macro.

  /// Eq. (5): E (Pa) of a sample with contact stiffnesses kn, ks (N/m).
  /// \throws invalid_parameter when ks/kn is outside the calibration range.
  double elastic_modulus(double kn, double ks) const {
    check::positive("kn (N/m)", kn);
    const double r = checked_ratio(ks / kn);
    // Eq. (5): E/ks = (c_E/d50)(1 - q_E kn/ks)/(ks/kn - p_E)
    const double E =
        ks * (m_c.modulus_c / m_c.d50) * (1.0 - m_c.modulus_q / r) / (r - m_c.modulus_p);
    if (!(std::isfinite(E) && E > 0)) {
      std::ostringstream os;
      os << "outside [" << std::min(m_c.modulus_p, m_c.modulus_q) << ", "
         << std::max(m_c.modulus_p, m_c.modulus_q) << "], where Eq. (5) gives E <= 0 or a pole";
      throw invalid_parameter("ks/kn", r, os.str());
    }
    return E;
  }
  /// Eq. (6): nu of a sample with stiffness ratio r = ks/kn.
  double poisson_ratio(double r) const {
    r = checked_ratio(r);
    return (m_c.poisson_a - m_c.poisson_b * r) / (1.0 + m_c.poisson_c * r);  // Eq. (6)
  }
  /// Eq. (7): sigma_t (Pa) of a sample with bond tensile strength rt (N).
  double tensile_strength(double rt) const {
    check::positive("Rt (N)", rt);
    return rt / (m_c.tensile_c * m_c.d50 * m_c.d50);  // Eq. (7)
  }
  /// Eq. (9): k = sigma_c/Rt (1/m^2) at the strength ratio Rt/Rc.
  double k_factor(double rt_over_rc) const {
    check::positive("Rt/Rc", rt_over_rc);
    return (m_c.compressive_k0 - m_c.compressive_k1 * std::log(rt_over_rc)) /
           (m_c.d50 * m_c.d50);  // Eq. (9)
  }
  /// Eq. (10), i.e. (8) with (9): sigma_c (Pa) of a sample with bond strengths rt, rc (N).
  double compressive_strength(double rt, double rc) const {
    check::positive("Rt (N)", rt);
    check::positive("Rc (N)", rc);
    return k_factor(rt / rc) * rt;  // Eq. (8)
  }
  /// Eqs. (5)-(10): the macro response of a sample with these micro-parameters.
  macro_properties macro(const jiang_micro_parameters& m) const {
    macro_properties p;
    p.E = elastic_modulus(m.kn, m.ks);
    p.nu = poisson_ratio(m.ks / m.kn);
    p.sigma_t = tensile_strength(m.rt);
    p.sigma_c = compressive_strength(m.rt, m.rc);
    return p;
  }

  // Inverted relations, macro -> micro (unchecked against the calibration range: the micro laws
  // check it with the weathering time at hand, to name the time range in the error).

  /// Eq. (6) solved for r = ks/kn: r = (a_nu - nu)/(b_nu + c_nu nu).
  double stiffness_ratio(double nu) const noexcept {
    return (m_c.poisson_a - nu) / (m_c.poisson_b + m_c.poisson_c * nu);
  }
  /// Eq. (5) solved for kn (N/m): kn = d50 E (r - p_E)/(c_E (r - q_E)). Has a pole at r = q_E and
  /// is negative between p_E and q_E.
  double normal_stiffness(double E, double r) const noexcept {
    return m_c.d50 * E / (m_c.modulus_c * modulus_shape(r));
  }
  /// Eq. (7) solved for Rt (N): Rt = c_t d50^2 sigma_t.
  double bond_tensile_strength(double sigma_t) const noexcept {
    return m_c.tensile_c * m_c.d50 * m_c.d50 * sigma_t;
  }
  /// Eq. (10) solved for ln(Rt/Rc): (k_0 - sigma_c d50^2/Rt)/k_1.
  double log_strength_ratio(double sigma_c, double rt) const noexcept {
    return (m_c.compressive_k0 - sigma_c * m_c.d50 * m_c.d50 / rt) / m_c.compressive_k1;
  }

 private:
  double checked_ratio(double r) const {
    if (!calibrated(r)) {
      std::ostringstream os;
      os << "[" << m_c.ratio_min << ", " << m_c.ratio_max
         << "] (calibration range of Eq. (9), coefficient set '" << m_c.name << "')";
      throw invalid_parameter("ks/kn", r, os.str());
    }
    return r;
  }
  macro_micro_coefficients m_c;
};

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/macro_micro_relations.hpp
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace lithodem::weathering {

/// Constants of the closed forms of Eqs. (11)-(14) for the paper's law forms (SI):
///   (11) Rt = rt_coefficient sigma_t0 exp(-tensile_rate t)
///   (12) ks/kn = (ratio_a - ratio_b t)/(ratio_c + ratio_d t)
///   (13) kn = d50 E0 exp(-modulus_rate t)(ks/kn - kn_zero)/(kn_coefficient (ks/kn - kn_pole))
///   (14) Rt/Rc = exp(strength_offset - strength_factor (sigma_c0 e^{-compressive_rate t})
///                                                    /(sigma_t0 e^{-tensile_rate t}))
struct derived_micro_constants {
  double rt_coefficient = 0.0;    ///< (11): c_t d50^2 (m^2)
  double tensile_rate = 0.0;      ///< (11), (14): b of Eq. (2) (1/s)
  double ratio_a = 0.0;           ///< (12): a_nu - nu(0) (-)
  double ratio_b = 0.0;           ///< (12): slope of Eq. (4) (1/s)
  double ratio_c = 0.0;           ///< (12): b_nu + c_nu nu(0) (-)
  double ratio_d = 0.0;           ///< (12): c_nu x slope of Eq. (4) (1/s)
  double kn_coefficient = 0.0;    ///< (13): c_E (-)
  double modulus_rate = 0.0;      ///< (13): b of Eq. (3) (1/s)
  double kn_zero = 0.0;           ///< (13): p_E, kn = 0 at this ks/kn (-)
  double kn_pole = 0.0;           ///< (13): q_E, kn is infinite at this ks/kn (-)
  double strength_offset = 0.0;   ///< (14): k_0/k_1 (-)
  double strength_factor = 0.0;   ///< (14): 1/(c_t k_1) (-)
  double compressive_rate = 0.0;  ///< (14): b of Eq. (1) (1/s)
};

/// The closed forms of (11)-(14) for the paper's law forms, derived from the law constants and
/// the coefficient set (this is the algebra of section 3.4 of the paper, done here in code).
inline derived_micro_constants derive_micro_constants(const macro_law_set& laws,
                                                      const macro_micro_coefficients& c) {
  c.validate();
  derived_micro_constants d;
  const double nu0 = laws.poisson_ratio.intercept();
  const double s = laws.poisson_ratio.slope();
  // (7) inverted, with (2): Rt = c_t d50^2 sigma_t0 exp(-b_t t).
  d.rt_coefficient = c.tensile_c * c.d50 * c.d50;
  d.tensile_rate = laws.tensile_strength.rate();
  // (6) inverted, r = (a - nu)/(b + c nu), with (4), nu = nu0 + s t:
  // r = (a - nu0 - s t)/(b + c nu0 + c s t).
  d.ratio_a = c.poisson_a - nu0;
  d.ratio_b = s;
  d.ratio_c = c.poisson_b + c.poisson_c * nu0;
  d.ratio_d = c.poisson_c * s;
  // (5) inverted, kn = d50 E (r - p)/(c_E (r - q)), with (3).
  d.kn_coefficient = c.modulus_c;
  d.modulus_rate = laws.elastic_modulus.rate();
  d.kn_zero = c.modulus_p;
  d.kn_pole = c.modulus_q;
  // (10) with (7) inverted: sigma_c = (k0 - k1 ln rho) c_t sigma_t, so
  // ln rho = k0/k1 - (sigma_c/sigma_t)/(c_t k1).
  d.strength_offset = c.compressive_k0 / c.compressive_k1;
  d.strength_factor = 1.0 / (c.tensile_c * c.compressive_k1);
  d.compressive_rate = laws.compressive_strength.rate();
  return d;
}

/// Evaluates closed-form micro laws (derived or printed constants) at t (s), without any range
/// check: for comparisons and plots only; the chain below is the checked, derived path.
inline jiang_micro_parameters evaluate_micro_constants(const derived_micro_constants& d,
                                                       const unweathered_rock& rock, double d50,
                                                       double t) {
  jiang_micro_parameters m;
  m.rt = d.rt_coefficient * rock.sigma_t0 * std::exp(-d.tensile_rate * t);     // Eq. (11)
  const double r = (d.ratio_a - d.ratio_b * t) / (d.ratio_c + d.ratio_d * t);  // Eq. (12)
  m.kn = d50 * rock.E0 * std::exp(-d.modulus_rate * t) * (r - d.kn_zero) /
         (d.kn_coefficient * (r - d.kn_pole));  // Eq. (13)
  m.ks = r * m.kn;
  const double ratio = rock.sigma_c0 * std::exp(-d.compressive_rate * t) /
                       (rock.sigma_t0 * std::exp(-d.tensile_rate * t));
  m.rc = m.rt / std::exp(d.strength_offset - d.strength_factor * ratio);  // Eq. (14)
  return m;
}

/// What the chain does where Rt/Rc of Eq. (14) leaves the range Eq. (9) was fitted on
/// (macro_micro_coefficients::strength_ratio_min/max; a set without the range is not checked).
enum class strength_ratio_domain : std::uint8_t {
  refuse,  ///< the default: such times lie outside supported_range(); micro() throws there
  warn,    ///< extrapolate Eq. (9): the time is supported, domain_warning() names the excursion
};

/// The weathering chain for one rock: macro laws (1)-(4), macro-micro relations (5)-(10) and the
/// micro laws (11)-(14) derived from them, with the range of weathering time they support.
/// \tparam LawSet a basic_macro_law_set (any macro_law types).
template <class LawSet = macro_law_set>
class basic_weathering_chain {
 public:
  /// \param laws      the macro laws (1)-(4).
  /// \param relations the macro-micro relations (5)-(10) with their coefficient set.
  /// \param rock      the unweathered rock (normalisers of (1)-(3)).
  /// \param fixed     the micro-parameters weathering does not change (Table 3 by default).
  /// \param domain    refuse (default) or allow, with domain_warning(), Rt/Rc outside the range
  ///                  the coefficient set's Eq. (9) was fitted on.
  /// \throws invalid_parameter on a bad rock or fixed parameter.
  basic_weathering_chain(LawSet laws, macro_micro_relations relations, unweathered_rock rock,
                         jiang_fixed_parameters fixed = {},
                         strength_ratio_domain domain = strength_ratio_domain::refuse)
      : m_laws(std::move(laws)), m_rel(std::move(relations)), m_rock(rock), m_fixed(fixed),
        m_domain(domain) {
    m_rock.validate();
    m_fixed.validate();
    compute_supported_range();
  }

  /// The macro laws.
  const LawSet& laws() const noexcept { return m_laws; }
  /// The macro-micro relations.
  const macro_micro_relations& relations() const noexcept { return m_rel; }
  /// The unweathered rock.
  const unweathered_rock& rock() const noexcept { return m_rock; }
  /// The fixed (Table 3) micro-parameters.
  const jiang_fixed_parameters& fixed() const noexcept { return m_fixed; }

  /// Range of weathering time where every law of the chain holds: the first stretch of the
  /// common validity of (1)-(4) on which ks/kn stays inside the calibration range of (9), kn of
  /// (13) stays clear of its pole and its zero, and Rt, Rc stay finite and positive.
  const time_range& supported_range() const noexcept { return m_supported; }
  /// The law that ends supported_range() (for an empty range, the one that fails at its start).
  const std::string& range_limited_by() const noexcept { return m_limited_by; }
  /// How Rt/Rc outside the fitted range of Eq. (9) is treated.
  strength_ratio_domain domain() const noexcept { return m_domain; }

  /// The note a program records beside the micro-parameters at t (s): empty when Rt/Rc of
  /// Eq. (14) lies in the range Eq. (9) was fitted on; otherwise a warning that names Rt/Rc,
  /// its value and the fitted range (only reachable with strength_ratio_domain::warn), or, for
  /// a set that does not record the range, that the range is unknown.
  std::string domain_warning(double t) const {
    const auto& c = m_rel.coefficients();
    if (!c.has_strength_ratio_range())
      return "the Rt/Rc range of coefficient set '" + c.name +
             "' is unknown (the set does not record it): Eq. (9) is not checked against it";
    const double rho = rho_at(t);
    if (c.strength_ratio_fitted(rho)) return {};
    std::ostringstream os;
    os.precision(6);
    os << "WARNING: Rt/Rc = " << rho << " at t = " << units::to_ka(t)
       << " ka lies outside the range [" << c.strength_ratio_min << ", " << c.strength_ratio_max
       << "] Eq. (9) of coefficient set '" << c.name << "' was fitted on: extrapolated";
    return os.str();
  }

  /// \throws out_of_range_error naming the law that fails at t and the supported range;
  ///         invalid_parameter when t is not finite.
  void check(double t) const {
    lithodem::check::finite("weathering time t (s)", t);
    const time_range macro = m_laws.validity();
    if (!macro.contains(t)) {
      // Several laws may fail; name the one that binds on this side: the earliest end beyond
      // the range, the latest start before it.
      const bool after = t > macro.lo;
      std::string law;
      time_range range;
      bool found = false;
      auto consider = [&](const auto& l) {
        const time_range& v = l.validity();
        if (v.contains(t)) return;
        if (!found || (after ? v.hi < range.hi : v.lo > range.lo)) {
          law = std::string(l.label());
          range = v;
          found = true;
        }
      };
      consider(m_laws.compressive_strength);
      consider(m_laws.tensile_strength);
      consider(m_laws.elastic_modulus);
      consider(m_laws.poisson_ratio);
      throw out_of_range_error(law, t, range,
                               "the whole chain supports " + m_supported.to_string_ka());
    }
    if (!m_supported.contains(t)) {
      // Name the condition that fails at t (before the range starts, or after it ends); the
      // end's own condition only when t misses the range by a rounding error.
      const failure f = micro_failure(t);
      throw out_of_range_error(f.law.empty() ? m_limited_by : f.law, t, m_supported, describe(t));
    }
  }

  /// Eq. (12), derived: ks/kn at t.
  double stiffness_ratio(double t) const {
    check(t);
    return ratio_at(t);
  }
  /// Eq. (13), derived: kn (N/m) at t.
  double normal_stiffness(double t) const {
    check(t);
    return m_rel.normal_stiffness(modulus_at(t), ratio_at(t));
  }
  /// Eq. (11), derived: Rt (N) at t.
  double bond_tensile_strength(double t) const {
    check(t);
    return m_rel.bond_tensile_strength(tensile_at(t));
  }
  /// Eq. (14), derived: Rt/Rc at t.
  double strength_ratio(double t) const {
    check(t);
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    return std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));
  }

  /// Eqs. (11)-(14) at t: the full Jiang bond parameter set, with the fixed Table 3 values.
  /// \throws out_of_range_error outside supported_range().
  jiang_micro_parameters micro(double t) const {
    check(t);
    jiang_micro_parameters m;
    const double r = ratio_at(t);                     // Eq. (12)
    m.kn = m_rel.normal_stiffness(modulus_at(t), r);  // Eq. (13)
    m.ks = r * m.kn;
    m.rt = m_rel.bond_tensile_strength(tensile_at(t));                         // Eq. (11)
    const double log_rho = m_rel.log_strength_ratio(compressive_at(t), m.rt);  // Eq. (14)
    m.rc = m.rt / std::exp(log_rho);
    m.density = m_fixed.density;
    m.mu_p = m_fixed.mu_p;
    m.beta_p = m_fixed.beta_p;
    m.mu_b = m_fixed.mu_b;
    m.beta_b = m_fixed.beta_b;
    return m;
  }

  /// Eqs. (1)-(4) at t (the macro laws' prediction). \throws out_of_range_error as micro().
  macro_properties macro(double t) const {
    check(t);
    return predict_macro(m_laws, m_rock, t);
  }

  /// Eqs. (5)-(10) applied to micro-parameters: what a DEM sample with them shows.
  macro_properties macro_from_micro(const jiang_micro_parameters& m) const {
    return m_rel.macro(m);
  }

  /// The closed forms of (11)-(14) (paper's law forms only).
  derived_micro_constants closed_form() const requires std::same_as<LawSet, macro_law_set> {
    return derive_micro_constants(m_laws, m_rel.coefficients());
  }

 private:
  // Unchecked pieces of the derivation (callers have checked t).
  double compressive_at(double t) const {
    return m_rock.sigma_c0 * m_laws.compressive_strength.extrapolate(t);  // Eq. (1)
  }
  double tensile_at(double t) const {
    return m_rock.sigma_t0 * m_laws.tensile_strength.extrapolate(t);  // Eq. (2)
  }
  double modulus_at(double t) const {
    return m_rock.E0 * m_laws.elastic_modulus.extrapolate(t);  // Eq. (3)
  }
  double ratio_at(double t) const {
    return m_rel.stiffness_ratio(m_laws.poisson_ratio.extrapolate(t));  // (6) inverted at (4)
  }

  /// Labels of the micro conditions; `closed` says whether the end of a range limited by the
  /// condition belongs to it (a calibration bound does, a pole or a zero does not).
  struct failure {
    std::string law;
    bool closed = true;
  };

  std::string ratio_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (9) (calibrated for ks/kn in [" << c.ratio_min << ", " << c.ratio_max
       << "], coefficient set '" << c.name << "'; ks/kn from Eq. (12))";
    return os.str();
  }
  std::string strength_ratio_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (9) (fitted for Rt/Rc in [" << c.strength_ratio_min << ", " << c.strength_ratio_max
       << "], coefficient set '" << c.name << "'; Rt/Rc from Eq. (14))";
    return os.str();
  }
  double rho_at(double t) const {
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    return std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));  // Eq. (14)
  }
  std::string pole_label() const {
    const auto& c = m_rel.coefficients();
    std::ostringstream os;
    os.precision(6);
    os << "Eq. (13) (kn = d50 E (ks/kn - " << c.modulus_p << ")/(c_E (ks/kn - " << c.modulus_q
       << ")): pole at ks/kn = " << c.modulus_q << ", kn <= 0 between " << c.modulus_p << " and "
       << c.modulus_q << ")";
    return os.str();
  }

  /// The first micro condition that fails at t, or an empty law when all hold.
  failure micro_failure(double t) const {
    const double r = ratio_at(t);
    if (!(std::isfinite(r) && r > 0))
      return {"Eq. (12) (ks/kn from Eqs. (4) and (6) must be finite and > 0)", false};
    if (!m_rel.calibrated(r)) return {ratio_label(), true};
    const double E = modulus_at(t);
    if (!(std::isfinite(E) && E > 0))
      return {"Eq. (3) (E = E0 x the modulus law must be finite and > 0)", false};
    const double kn = m_rel.normal_stiffness(E, r);
    if (!(std::isfinite(kn) && kn > 0)) return {pole_label(), false};
    // A subnormal stiffness has lost its precision (and ks = r kn with it): the bond law and
    // the critical-step estimate would run on noise.
    constexpr double smallest = std::numeric_limits<double>::min();
    if (kn < smallest || r * kn < smallest)
      return {"Eq. (13) (kn and ks = (ks/kn) kn must be normal doubles, >= 2.2e-308 N/m; "
              "check modulus_c of coefficient set '" +
                  m_rel.coefficients().name + "')",
              false};
    const double rt = m_rel.bond_tensile_strength(tensile_at(t));
    if (!(std::isfinite(rt) && rt > 0))
      return {"Eq. (11) (Rt from Eqs. (2) and (7) must be finite and > 0)", false};
    const double rc = rt / std::exp(m_rel.log_strength_ratio(compressive_at(t), rt));
    if (!(std::isfinite(rc) && rc > 0))
      return {"Eq. (14) (Rt/Rc = exp(...) from Eqs. (1), (10), (11) must be representable: "
              "Rc finite and > 0)",
              false};
    // The Jiang bond law refuses Rt >= Rc (its envelope has no compressive branch then).
    if (!(rt < rc))
      return {"Eq. (14) (Rt/Rc from Eqs. (1), (10), (11) must be < 1, as the bond law "
              "requires; check compressive_k0 and compressive_k1 of coefficient set '" +
                  m_rel.coefficients().name + "')",
              false};
    const auto& c = m_rel.coefficients();
    if (m_domain == strength_ratio_domain::refuse && c.has_strength_ratio_range() &&
        !c.strength_ratio_fitted(rt / rc))
      return {strength_ratio_label(), true};
    return {};
  }

  std::string describe(double t) const {
    std::ostringstream os;
    os.precision(6);
    const double r = ratio_at(t);
    const auto& c = m_rel.coefficients();
    os << "there ks/kn = " << r;
    if (std::isfinite(r))
      os << " and (ks/kn - " << c.modulus_p << ")/(ks/kn - " << c.modulus_q
         << ") = " << 1.0 / m_rel.modulus_shape(r);
    if (c.has_strength_ratio_range()) {
      const double rho = rho_at(t);
      if (!c.strength_ratio_fitted(rho))
        os << "; Rt/Rc = " << rho << " leaves the fitted range [" << c.strength_ratio_min << ", "
           << c.strength_ratio_max
           << "] (strength_ratio_domain::warn extrapolates, with a warning)";
    }
    return os.str();
  }

  bool holds(double t) const { return micro_failure(t).law.empty(); }

  /// Narrows (pass, fail), a time where every condition holds and one where one fails, to two
  /// adjacent doubles by bisection, so that the range and the pointwise conditions agree
  /// exactly (this also locates the conditions without a closed-form crossing: E > 0, Rt > 0,
  /// Rc finite).
  std::pair<double, double> locate(double pass, double fail) const {
    for (int k = 0; k < 4096; ++k) {
      const double m = pass + 0.5 * (fail - pass);
      if (m == pass || m == fail) break;
      if (holds(m)) pass = m;
      else fail = m;
    }
    return {pass, fail};
  }

  /// The supported range is the first stretch of the macro laws' common validity on which every
  /// micro condition holds. ks/kn(t) is (6) inverted at nu(t): it crosses a bound r_b exactly
  /// where nu(t) = (6)(r_b). These crossing times (and where (6) inverted has its own pole) cut
  /// the validity into pieces on which the ks/kn conditions hold or fail throughout; each piece
  /// is probed at its middle and at its end, and a change located by locate(). An end at a
  /// calibration bound belongs to the range; an end at a pole or a zero does not.
  void compute_supported_range() {
    const time_range macro = m_laws.validity();
    m_supported = macro;
    if (macro.empty()) {
      m_limited_by = "Eqs. (1)-(4) (their validity ranges do not overlap)";
      return;
    }
    const auto& c = m_rel.coefficients();
    std::vector<double> pts{macro.lo};
    auto add_nu = [&](double nu) {
      if (!std::isfinite(nu)) return;
      const double tc = m_laws.poisson_ratio.time_at(nu);
      if (std::isfinite(tc) && tc > macro.lo && tc < macro.hi) pts.push_back(tc);
    };
    for (double rb : {c.ratio_min, c.ratio_max, c.modulus_p, c.modulus_q, 0.0})
      add_nu((c.poisson_a - c.poisson_b * rb) / (1.0 + c.poisson_c * rb));  // Eq. (6) at r_b
    if (c.poisson_c != 0.0) add_nu(-c.poisson_b / c.poisson_c);
    std::sort(pts.begin() + 1, pts.end());
    pts.push_back(macro.hi);
    // A probe inside (a, b); b may be infinite when a law holds for ever.
    auto middle = [](double a, double b) {
      return std::isfinite(b) ? a + 0.5 * (b - a) : a + 1.0 + std::abs(a);
    };
    // Probes of the piece (a, b]: its middle, then b (the last piece ends at hi, which belongs
    // to the validity unless open).
    auto probe_end = [&](std::size_t k) {
      return std::isfinite(pts[k + 1]) && (k + 2 < pts.size() || !macro.hi_open);
    };

    // 1. Where the range starts.
    std::size_t k = 0;
    double first = macro.lo;  // first time where every condition holds
    if (holds(macro.lo)) {
      m_supported.lo = macro.lo;
      m_supported.lo_open = macro.lo_open;
    } else {
      bool found = false;
      for (; k + 1 < pts.size(); ++k) {
        if (!(pts[k + 1] > pts[k])) continue;
        double pass = middle(pts[k], pts[k + 1]);
        double fail = pts[k];
        if (!holds(pass)) {
          if (!probe_end(k) || !holds(pts[k + 1])) continue;
          fail = pass;
          pass = pts[k + 1];
        }
        const auto [p, f] = locate(pass, fail);
        const failure why = micro_failure(f);
        first = p;
        m_supported.lo = why.closed ? p : f;
        m_supported.lo_open = !why.closed;
        found = true;
        break;
      }
      if (!found) {
        m_supported = time_range{macro.lo, macro.lo, true, true};
        m_limited_by = micro_failure(macro.lo).law;
        return;
      }
    }

    // 2. Where it ends.
    double prev = first;  // every condition holds at prev
    for (; k + 1 < pts.size(); ++k) {
      const double cut = pts[k + 1];
      if (!(cut > prev)) continue;
      const double mid = middle(prev, cut);
      if (!holds(mid)) {
        end_at(locate(prev, mid));
        return;
      }
      if (!probe_end(k)) break;
      if (!holds(cut)) {
        end_at(locate(mid, cut));
        return;
      }
      prev = cut;
    }
    // The macro laws end the range: name the one(s) whose validity ends there.
    m_limited_by.clear();
    auto name_if_end = [&](const auto& law) {
      if (law.validity().hi == macro.hi) {
        if (!m_limited_by.empty()) m_limited_by += " and ";
        m_limited_by += std::string(law.label());
      }
    };
    name_if_end(m_laws.compressive_strength);
    name_if_end(m_laws.tensile_strength);
    name_if_end(m_laws.elastic_modulus);
    name_if_end(m_laws.poisson_ratio);
  }

  /// Ends the supported range between the adjacent times (pass, fail).
  void end_at(std::pair<double, double> edge) {
    const failure f = micro_failure(edge.second);
    m_limited_by = f.law;
    m_supported.hi = f.closed ? edge.first : edge.second;
    m_supported.hi_open = !f.closed;
  }

  LawSet m_laws;
  macro_micro_relations m_rel;
  unweathered_rock m_rock;
  jiang_fixed_parameters m_fixed;
  strength_ratio_domain m_domain = strength_ratio_domain::refuse;
  time_range m_supported;
  std::string m_limited_by;
};

/// The chain with the paper's law forms.
using weathering_chain = basic_weathering_chain<>;

/// The paper's chain for a rock: Eqs. (1)-(4), the paper's coefficient set, Table 3.
inline weathering_chain paper_chain(const unweathered_rock& rock) {
  return weathering_chain(paper::macro_laws(), macro_micro_relations(paper::coefficients()), rock);
}

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/micro_laws.hpp

namespace lithodem::lab {

/// The Jiang bond parameters for the micro-parameters \p m (see the file comment).
/// \throws invalid_parameter if a value is out of the law's range (e.g. R_c <= R_t).
inline contact::jiang_bond_params jiang_bond_params_from(
    const weathering::jiang_micro_parameters& m, double bond_stiffness_ratio = 1.0) {
  check::positive("jiang_parameters.bond_stiffness_ratio", bond_stiffness_ratio);
  contact::jiang_bond_params p;
  p.kn = m.kn;
  p.ks = m.ks;
  p.friction = m.mu_p;
  p.rolling_coefficient = m.beta_p;
  p.bond_normal_stiffness_ratio = bond_stiffness_ratio;
  p.bond_shear_stiffness_ratio = bond_stiffness_ratio;
  p.tensile_strength = m.rt;
  p.compressive_strength = m.rc;
  p.bond_friction = m.mu_b;
  p.bond_rolling_coefficient = m.beta_b;
  const contact::jiang_bond_law<dim2> check_law(p);  // validates every field, naming it
  (void)check_law;
  return p;
}

/// The weathering paper's basalt (Table 2, BW0 as the unweathered state) at weathering time
/// \p t (s) through the paper's chain, Eqs. (11)-(14) with Table 3.
/// \throws out_of_range_error outside the chain's supported range.
inline weathering::jiang_micro_parameters paper_basalt_micro(double t = 0.0) {
  return weathering::paper_chain(weathering::basalt_unweathered()).micro(t);
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/jiang_parameters.hpp
// ---- begin include/lithodem/lab/quasi_static.hpp
/// \file quasi_static.hpp
/// \brief Whether a laboratory test was quasi-static, judged from its own record (without
/// running it twice), and the loading rate that a sample needs to be loaded quasi-statically.
///
/// A test is quasi-static when its result no longer depends on the loading rate: halving the
/// rate moves E and nu by less than 0.5 % and the strength by less than 1 % (issue 16). A test
/// cannot see its own half-rate twin, so it is judged by indicators that track that
/// convergence (measured in docs/speed-accuracy.md, "Quasi-static indicators"):
///
/// - **End-force balance.** |sigma_bottom - sigma_top| / |mean| on the pre-peak records at or
///   above fit_range::low x peak: the largest value, the mean over those records and the value
///   at the peak. Both ends move in lithodem's tests, so the two end forces stay balanced even
///   while a stress wave runs through the sample; the balance catches a sample whose ends
///   disagree (a weak sample, a sudden start), not the wave itself.
/// - **Inertial number** I = eps_dot d sqrt(rho / p) at the peak (GDR MiDi 2004, Eur. Phys. J.
///   E 14, 341, eq. 1), d the mean particle diameter, rho the inertial density, p = sigma_peak
///   / 2. It is built on the particle size and does not grow with the sample.
/// - **Wave transits to the peak** N = t_peak / t_wave: the loading time from the first record
///   to the peak over the time a longitudinal wave needs to cross the sample once,
///   t_wave = L / c. c = sqrt(E / rho) is the speed of a longitudinal wave in a thin bar with
///   free sides (Graff 1975, Wave Motion in Elastic Solids, section 2.1, the rod equation
///   c_0^2 = E / rho), with E the secant modulus sigma_peak / eps_peak of the test itself (a
///   lower bound of the tangent modulus, so c and N are on the low, safe side) and rho the
///   inertial density of the particles (density scaling included: scaling the masses by f
///   slows the wave by sqrt(f)). A test whose peak comes after few transits sees the stress
///   rise in steps as each wave front arrives (docs/lab-tests.md). Equivalent form: the strain
///   applied during one transit, eps_dot L / c, is eps_peak / N.
///
/// The verdict requires all checks of quasi_static_criteria; its defaults are set where the
/// 2,000-disc study converged (docs/speed-accuracy.md); they are not yet established at 10,000
/// and 40,000 discs.
#ifndef LITHODEM_LAB_QUASI_STATIC_HPP
#define LITHODEM_LAB_QUASI_STATIC_HPP


#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace lithodem::lab {

/// Limits of the quasi-static verdict (see the file comment for each indicator).
struct quasi_static_criteria {
  double max_force_imbalance = 0.05;     ///< largest pre-peak end-force imbalance, >= 0 (-)
  double mean_force_imbalance = 1.5e-3;  ///< mean pre-peak end-force imbalance, >= 0 (-)
  double inertial_number = 1e-3;         ///< largest inertial number at the peak, > 0 (-)
  double min_transits_to_peak = 150;     ///< fewest wave transits before the peak, >= 0 (-)

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::non_negative("quasi_static_criteria.max_force_imbalance", max_force_imbalance);
    check::non_negative("quasi_static_criteria.mean_force_imbalance", mean_force_imbalance);
    check::positive("quasi_static_criteria.inertial_number", inertial_number);
    check::non_negative("quasi_static_criteria.min_transits_to_peak", min_transits_to_peak);
  }
};

/// The criteria of uniaxial compression (the defaults): its strength needs the most transits
/// (2,000-disc study, docs/speed-accuracy.md: 2.2 % between 100 and 190 transits).
inline quasi_static_criteria compression_quasi_static_criteria() { return {}; }

/// The criteria of direct tension: its peak comes at a quarter of the compression strain and
/// converged after fewer transits (2,000-disc study: E 0.01 %, strength 0.5 % at 63 transits;
/// E 0.9 %, strength 1.1 % at 32).
inline quasi_static_criteria tension_quasi_static_criteria() {
  quasi_static_criteria c;
  c.min_transits_to_peak = 60;
  return c;
}

/// The criteria of the test named \p test_name ("uniaxial_compression" or "direct_tension",
/// the tests' test_name). \throws invalid_parameter for another name.
inline quasi_static_criteria quasi_static_criteria_for(std::string_view test_name) {
  if (test_name == "uniaxial_compression") return compression_quasi_static_criteria();
  if (test_name == "direct_tension") return tension_quasi_static_criteria();
  throw invalid_parameter("quasi_static_criteria_for: test_name '" + std::string(test_name) + "'",
                          0, "uniaxial_compression or direct_tension");
}

/// The indicators of a test and the verdict.
struct quasi_static_report {
  double max_force_imbalance = 0;      ///< largest pre-peak end-force imbalance (-)
  double mean_force_imbalance = 0;     ///< mean pre-peak end-force imbalance (-)
  double force_imbalance_at_peak = 0;  ///< end-force imbalance at the peak record (-)
  double inertial_number = 0;          ///< at the peak (-)
  double secant_modulus = 0;           ///< sigma_peak / eps_peak (Pa); 0 without a peak
  double wave_speed = 0;               ///< sqrt(secant_modulus / rho) (m/s)
  double transit_time = 0;             ///< length / wave_speed (s)
  double time_to_peak = 0;             ///< loading time from the first record to the peak (s)
  double transits_to_peak = 0;         ///< time_to_peak / transit_time (-)
  double transit_strain = 0;           ///< strain applied during one transit, eps_dot L / c (-)
  bool quasi_static = false;           ///< every check of the criteria holds
  std::string failed;  ///< the checks that failed, comma-separated (empty when quasi_static)
};

/// Speed of a longitudinal wave in a thin bar, c = sqrt(E / rho) (Graff 1975, section 2.1),
/// for modulus \p modulus (Pa) and density \p density (kg/m^3); 0 unless both are positive.
inline double bar_wave_speed(double modulus, double density) {
  if (!(modulus > 0) || !(density > 0)) return 0.0;
  return std::sqrt(modulus / density);
}

/// Judges the test of record \p r (the first record at the start of loading), loaded as
/// \p setup says (length, strain_rate, mean_diameter, inertial_density), against \p criteria;
/// \p low_fraction is the stress fraction of the peak above which the end forces are compared
/// (the fit window's lower end). A record without a peak above zero stress is not
/// quasi-static ("no peak"). \throws invalid_parameter for an empty record or bad criteria.
inline quasi_static_report judge_quasi_static(const std::vector<test_record>& r,
                                              const test_setup& setup,
                                              const quasi_static_criteria& criteria = {},
                                              double low_fraction = 0.1) {
  criteria.validate();
  check::in_half_open("judge_quasi_static.low_fraction", low_fraction, 0.0, 1.0);
  if (r.empty()) throw invalid_parameter("judge_quasi_static: records", 0, ">= 1");
  quasi_static_report q;
  const peak_point p = find_peak(r);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k <= p.index; ++k) {
    const double m = 0.5 * (r[k].stress_bottom + r[k].stress_top);
    if (!(r[k].axial_stress >= low_fraction * p.stress) || !(std::abs(m) > 0)) continue;
    const double f = std::abs(r[k].stress_bottom - r[k].stress_top) / std::abs(m);
    q.max_force_imbalance = std::max(q.max_force_imbalance, f);
    sum += f;
    ++n;
  }
  q.mean_force_imbalance = n > 0 ? sum / static_cast<double>(n) : 0.0;
  const test_record& pk = r[p.index];
  const double m = 0.5 * (pk.stress_bottom + pk.stress_top);
  q.force_imbalance_at_peak =
      std::abs(m) > 0 ? std::abs(pk.stress_bottom - pk.stress_top) / std::abs(m) : 0.0;
  q.inertial_number = inertial_number(setup.strain_rate, setup.mean_diameter,
                                      setup.inertial_density, 0.5 * p.stress);
  const bool has_peak = p.stress > 0 && p.strain > 0;
  if (has_peak) {
    q.secant_modulus = p.stress / p.strain;
    q.wave_speed = bar_wave_speed(q.secant_modulus, setup.inertial_density);
    q.time_to_peak = pk.time - r.front().time;
    if (q.wave_speed > 0 && setup.length > 0) {
      q.transit_time = setup.length / q.wave_speed;
      q.transits_to_peak = q.time_to_peak / q.transit_time;
      q.transit_strain = std::abs(setup.strain_rate) * q.transit_time;
    }
  }
  auto fail = [&](const char* what) {
    if (!q.failed.empty()) q.failed += ", ";
    q.failed += what;
  };
  if (!has_peak || !(q.transit_time > 0)) fail("no peak");
  if (!(q.max_force_imbalance <= criteria.max_force_imbalance)) fail("max_force_imbalance");
  if (!(q.mean_force_imbalance <= criteria.mean_force_imbalance)) fail("mean_force_imbalance");
  if (!(q.inertial_number <= criteria.inertial_number)) fail("inertial_number");
  if (!(q.transits_to_peak >= criteria.min_transits_to_peak)) fail("transits_to_peak");
  q.quasi_static = q.failed.empty();
  return q;
}

/// The largest strain rate (1/s) at which a sample of length \p length (m, between the loaded
/// ends) and wave speed \p wave_speed (m/s, bar_wave_speed() of its modulus and inertial
/// density) reaches a peak at strain \p strain_at_peak (-) after at least \p min_transits
/// wave transits: from N = t_peak / t_wave with t_peak = eps_peak / eps_dot and
/// t_wave = L / c, eps_dot = eps_peak c / (N L). The strain at the peak comes from an earlier
/// test of the rock (or its target strength over modulus). \throws invalid_parameter naming
/// the bad argument.
inline double quasi_static_rate(
    double length, double wave_speed, double strain_at_peak,
    double min_transits = quasi_static_criteria{}.min_transits_to_peak) {
  check::positive("quasi_static_rate.length", length);
  check::positive("quasi_static_rate.wave_speed", wave_speed);
  check::positive("quasi_static_rate.strain_at_peak", strain_at_peak);
  check::positive("quasi_static_rate.min_transits", min_transits);
  return strain_at_peak * wave_speed / (min_transits * length);
}

/// The rate (1/s) at which a test run at \p setup.strain_rate with indicators \p q would just
/// meet \p criteria: its rate times min(N / N_min, limit / mean imbalance), from N being
/// inversely proportional to the rate (above) and the mean imbalance about proportional to it
/// (measured: docs/speed-accuracy.md, 2,000 discs). An estimate: the strain at the peak and
/// the secant modulus move with the rate too, so the run at this rate is judged again. Above
/// the test's own rate when it passed with room. 0 when \p q has no transits.
inline double quasi_static_rate_from(const quasi_static_report& q, const test_setup& setup,
                                     const quasi_static_criteria& criteria = {}) {
  criteria.validate();
  if (!(q.transits_to_peak > 0) || !(setup.strain_rate > 0)) return 0.0;
  double f = criteria.min_transits_to_peak > 0 ? q.transits_to_peak / criteria.min_transits_to_peak
                                               : std::numeric_limits<double>::infinity();
  if (q.mean_force_imbalance > 0)
    f = std::min(f, criteria.mean_force_imbalance / q.mean_force_imbalance);
  return std::isfinite(f) ? f * setup.strain_rate : 0.0;
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/quasi_static.hpp
// ---- begin include/lithodem/lab/rock_sample.hpp
/// \file rock_sample.hpp
/// \brief The bonded rock sample of the weathering paper (section 3.2) in one call: the
/// multilayer under-compaction method, vertical consolidation under 529 kPa and bond
/// installation (sample/), at the paper's size or scaled to fewer particles; and the region
/// of a prepared (or loaded) sample.
///
/// A prepared sample is saved with io::save_checkpoint() right after prepare_rock_sample()
/// (particles, contacts, bonds and their states, walls) and loaded with
/// io::load_checkpoint() into a scene of the same type and law; sample_walls() and
/// sample_region() then recover what the tests need from the walls, which the checkpoint
/// holds.
#ifndef LITHODEM_LAB_ROCK_SAMPLE_HPP
#define LITHODEM_LAB_ROCK_SAMPLE_HPP


#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

namespace lithodem::lab {

/// The paper's sample (10,000 discs in 6.9 cm x 13.8 cm, section 3.2) scaled to \p particles
/// discs: both sides scaled by sqrt(particles / 10000), so that aspect ratio, PSD and
/// porosity stay the paper's. \throws invalid_parameter for fewer than 50 particles (a
/// sample narrower than a few particle diameters is not a rock sample).
inline sample::undercompaction_params paper_sample(std::size_t particles, std::uint64_t seed = 1) {
  if (particles < 50)
    throw invalid_parameter("paper_sample.particles", static_cast<double>(particles), ">= 50");
  sample::undercompaction_params p;
  const double scale = std::sqrt(static_cast<double>(particles) / 10000.0);
  p.width *= scale;
  p.height *= scale;
  p.particles = particles;
  p.seed = seed;
  return p;
}

/// How a bonded rock sample is made: generation, consolidation and bond installation.
struct rock_sample_params {
  sample::undercompaction_params generation = paper_sample(10000);  ///< the packing (UCM)
  sample::consolidation_params consolidation = defaults();          ///< 529 kPa, bonding
  /// Bonds are installed at every pair whose gap is at most this fraction of the mean
  /// radius (the installation gap of PFC's bonded-particle models), >= 0. At 529 kPa the
  /// overlaps of the paper's stiffness are ~1e-5 of a radius, so a packing near jamming
  /// touches at few contacts (coordination ~2 in 2D); 0.01 bonds the near-contacts too
  /// (coordination ~3.2, docs/samples.md).
  double bond_gap_ratio = 0.01;

  /// The consolidation defaults of a lab sample: sample::consolidation_params with a 30 %
  /// pressure match at a mechanical ratio of 1e-2 (many times faster than 1 % at 1e-3 near
  /// jamming; the consolidation stages set the final state to their own 0.5 % and 1e-3
  /// anyway, docs/samples.md, "Preparation time").
  static sample::consolidation_params defaults() {
    sample::consolidation_params c;
    c.match_tolerance = 0.3;
    c.match_mechanical_ratio = 1e-2;
    return c;
  }
  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    generation.validate();
    consolidation.validate();
    check::non_negative("rock_sample.bond_gap_ratio", bond_gap_ratio);
  }
};

/// Generates (multilayer under-compaction), consolidates and bonds a sample in the empty
/// scene \p sim (the consolidation's generation field is replaced by p.generation, which made
/// the packing, and its bond gap by p.bond_gap_ratio x the mean radius of the packing).
template <class Sim>
sample::consolidation_result prepare_rock_sample(
    Sim& sim, const rock_sample_params& p,
    const std::function<void(const std::string&)>& report = {}) {
  p.validate();
  const sample::undercompaction_result ucm =
      sample::multilayer_undercompaction(p.generation, report);
  sample::consolidation_params c = p.consolidation;
  c.generation = p.generation;
  double r_mean = 0;
  for (double r : ucm.sample.radii) r_mean += r;
  r_mean /= static_cast<double>(ucm.sample.size());
  c.bond_gap_tolerance = p.bond_gap_ratio * r_mean;
  return sample::consolidate(sim, ucm.sample, c, report);
}

/// The wall indices of a consolidated sample (sample::consolidate() adds bottom, top, left,
/// right in this order). \throws invalid_parameter if the scene does not have these four walls.
template <class Sim>
sample::box_walls sample_walls(const Sim& sim) {
  static_assert(Sim::has_walls, "sample_walls: a scene with walls");
  const sample::box_walls w;
  if (sim.walls().size() != 4)
    throw invalid_parameter("sample_walls: number of walls",
                            static_cast<double>(sim.walls().size()),
                            "4 (bottom, top, left, right of a consolidated sample)");
  auto expect = [&](std::size_t k, double nx, double ny, const char* name) {
    const auto& n = sim.wall(k).normal;
    if (std::abs(static_cast<double>(n[0]) - nx) > 1e-12 ||
        std::abs(static_cast<double>(n[1]) - ny) > 1e-12)
      throw invalid_parameter(std::string("sample_walls: wall ") + std::to_string(k) + " (" + name +
                                  ") normal x",
                              static_cast<double>(n[0]),
                              "the normal of a consolidated sample's " + std::string(name) +
                                  " wall");
  };
  expect(w.bottom, 0, 1, "bottom");
  expect(w.top, 0, -1, "top");
  expect(w.left, 1, 0, "left");
  expect(w.right, -1, 0, "right");
  return w;
}

/// The rectangle between the four walls of a consolidated sample (m).
template <class Sim>
box<dim2> sample_region(const Sim& sim, const sample::box_walls& w) {
  using vec = dim2::vec;
  return box<dim2>{vec(sim.wall(w.left).point[0], sim.wall(w.bottom).point[1]),
                   vec(sim.wall(w.right).point[0], sim.wall(w.top).point[1])};
}

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/rock_sample.hpp
// ---- begin include/lithodem/lab/uniaxial_compression.hpp
/// \file uniaxial_compression.hpp
/// \brief The uniaxial (unconfined) compression test of a consolidated 2D sample: lateral
/// walls removed, rigid platens driven towards each other at a controlled strain rate, until
/// the stress has dropped after the peak.
///
///     lab::uniaxial_compression test(sim, consolidation.walls, params);  // set-up
///     while (!test.finished()) test.advance(10000);                   // loading
///     const lab::test_summary s = test.summary();                     // E, nu, peak, ...
///
/// Procedure (the weathering paper, sections 3.2 and 4.1; docs/lab-tests.md):
/// 1. Set-up (constructor). The lateral walls of sample::consolidate() are removed; the top
///    and bottom walls become the platens. They are servo-controlled to a small seating
///    stress while the sample comes to rest (sample::equilibrate): the stress locked in by
///    the consolidation is released and balances through the bonds, and the platens stay in
///    contact. Gauges are chosen (lab/gauges.hpp), the failure counter is zeroed and the
///    first record is taken.
/// 2. Loading (advance()). Both platens move under velocity control at
///    v = eps_dot H0 / 2 each, reached by a linear ramp over the first ramp_strain. A record is
///    taken every record_strain of axial strain, the stop rule is checked after each record
///    (lab/measurements.hpp), and the time step is re-estimated every time_step_every records (new
///    contacts stiffen the packing).
/// 3. Evaluation (summary()): E, nu, peak, bond failures by mode, quasi-static checks.
///
/// The axial strain is (H0 - H)/H0 from the platen positions, the stress the mean of the two
/// platen stresses (wall force over the sample width W, the distance between the lateral
/// walls before they were removed). save() writes the scene's checkpoint and the test's own
/// state; resume() continues a saved test, bit-identically to an uninterrupted run. The
/// loading loop, save/resume and the accessors both lab tests share are lab/loading_test.hpp.
#ifndef LITHODEM_LAB_UNIAXIAL_COMPRESSION_HPP
#define LITHODEM_LAB_UNIAXIAL_COMPRESSION_HPP


#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Settings of the uniaxial compression test.
struct compression_params {
  double strain_rate = 5.0;       ///< axial strain rate eps_dot (1/s), > 0
  double seating_stress = 5.0e3;  ///< platen stress while the sample comes to rest (Pa), >= 0
  double record_strain = 1.0e-5;  ///< axial strain between records (-), > 0
  /// The platen speed rises linearly from 0 to its full value while the axial strain grows
  /// by this much (-), >= 0 (0: full speed at once). A sudden start sends a stress wave
  /// through the sample that unbalances the two platens for the first few 1e-5 of strain.
  double ramp_strain = 2.0e-5;
  stop_rule stop{0.7, 10, 0.02};  ///< stop after the post-peak drop to 70 % of the peak
  fit_range fit{0.1, 0.5};        ///< stress window of E and nu (fractions of the peak)
  quasi_static_limits limits;     ///< quasi-static acceptance
  double time_step_safety = 0.5;  ///< time step / critical-step estimate, (0, 1]
  std::uint64_t time_step_every =
      50;  ///< re-estimate the time step every this many records (0: never)
  double max_platen_step =
      1.0e-5;  ///< seating servo speed limit: platen advance per step / smallest radius, > 0
  sample::rest_criterion rest{1e-3, 200, 400000};  ///< when the seated sample is at rest
  double gauge_fraction = 0.5;    ///< gauge bands at heights (1 -/+ f)/2 of the sample, (0, 1)
  double lateral_fraction = 0.8;  ///< side markers over the middle f of the height, (0, 1]

  /// \throws invalid_parameter naming the first bad field.
  void validate() const {
    check::positive("compression.strain_rate", strain_rate);
    check::non_negative("compression.seating_stress", seating_stress);
    check::positive("compression.record_strain", record_strain);
    check::non_negative("compression.ramp_strain", ramp_strain);
    stop.validate();
    fit.validate();
    check::in_closed("compression.time_step_safety", time_step_safety, 1e-6, 1.0);
    check::positive("compression.max_platen_step", max_platen_step);
    if (rest.check_every == 0) throw invalid_parameter("compression.rest.check_every", 0, ">= 1");
    check::positive("compression.rest.mechanical_ratio", rest.mechanical_ratio);
    check::in_open("compression.gauge_fraction", gauge_fraction, 0.0, 1.0);
    check::in_closed("compression.lateral_fraction", lateral_fraction, 1e-6, 1.0);
    if (record_strain > stop.max_strain)
      throw invalid_parameter("compression.record_strain", record_strain,
                              "<= stop.max_strain (" + std::to_string(stop.max_strain) + ")");
  }
};

/// The state of a uniaxial compression test (what save() writes besides the scene).
struct compression_state {
  compression_params params;                   ///< the settings it runs with
  std::uint64_t bottom = 0;                    ///< wall index of the bottom platen
  std::uint64_t top = 1;                       ///< wall index of the top platen
  test_setup setup;                            ///< geometry and loading
  double bottom0 = 0, top0 = 0;                ///< platen heights when loading began (m)
  double time0 = 0;                            ///< simulated time when loading began (s)
  double ramp_time = 0;                        ///< duration of the speed ramp (s)
  failure_counter failures;                    ///< failure counts at the start of loading
  std::uint64_t bonds0 = 0;                    ///< intact bonds when loading began
  double next_record = 0;                      ///< axial strain of the next record
  std::uint64_t records_since_dt = 0;          ///< records since the last time-step estimate
  stop_reason stopped = stop_reason::running;  ///< why the test stopped
  side_gauge lateral;                          ///< markers on the sides
  axial_gauge gauge;                           ///< gauge bands
  std::vector<test_record> records;            ///< the record so far

  /// Visits every field (lab/state_archive.hpp).
  template <class V>
  void visit(V& v) {
    v.value("params", params);
    v.value("bottom", bottom);
    v.value("top", top);
    v.value("setup", setup);
    v.value("bottom0", bottom0);
    v.value("top0", top0);
    v.value("time0", time0);
    v.value("ramp_time", ramp_time);
    v.value("failures", failures);
    v.value("bonds0", bonds0);
    v.value("next_record", next_record);
    v.value("records_since_dt", records_since_dt);
    v.value("stopped", stopped);
    lateral.visit(v, "lateral");
    gauge.visit(v, "gauge");
    v.array("records", records);
  }
};

/// A uniaxial compression test on a scene consolidated by sample::consolidate(). The loading
/// loop, save/resume and the common accessors are those of loading_test.
template <class Sim>
class uniaxial_compression
    : public loading_test<uniaxial_compression<Sim>, Sim, compression_state> {
  static_assert(Sim::dim == 2, "uniaxial_compression: 2D samples");
  static_assert(Sim::has_walls, "uniaxial_compression: the scene needs walls (the platens)");
  using base = loading_test<uniaxial_compression<Sim>, Sim, compression_state>;
  friend base;

 public:
  /// Archive kind of the saved state, and the name in messages.
  static constexpr const char* test_name = "uniaxial_compression";

  /// Sets the test up on \p sim, whose walls are those of sample::consolidate() (\p walls):
  /// removes the lateral walls, seats the sample and takes the first record.
  /// \throws invalid_parameter for bad settings or wall indices.
  uniaxial_compression(Sim& sim, const sample::box_walls& walls,
                       const compression_params& params = {})
      : base(sim) {
    params.validate();
    const std::size_t nw = sim.walls().size();
    for (std::size_t k : {walls.bottom, walls.top, walls.left, walls.right})
      if (k >= nw)
        throw invalid_parameter("uniaxial_compression: wall index", static_cast<double>(k),
                                "< number of walls (" + std::to_string(nw) + ")");
    auto& st = this->m_state;
    st.params = params;
    st.setup.width = sim.wall(walls.right).point[0] - sim.wall(walls.left).point[0];
    check::positive("uniaxial_compression: sample width", st.setup.width);
    // Without the lateral walls the sample bulges, and a violent failure (weak bonds, small
    // R_t/R_c) throws fragments sideways; the consolidation's detection domain ends two radii
    // beyond the walls, and the next rebuild would refuse a fragment outside it. Widen the
    // domain by one sample width on each side (the cell grid grows, its cost per step not).
    // The box is built from the walls (a scene whose domain was never fixed or computed, a
    // sample copied into a fresh scene, has an empty one) and never shrinks a larger domain.
    {
      using scalar = typename Sim::scalar;
      using vec = typename Sim::vec;
      const auto w = static_cast<scalar>(st.setup.width);
      const scalar y0 = sim.wall(walls.bottom).point[1], y1 = sim.wall(walls.top).point[1];
      const scalar h = y1 - y0;
      check::positive("uniaxial_compression: sample height", static_cast<double>(h));
      box<typename Sim::space_type> d{vec(sim.wall(walls.left).point[0] - w, y0 - scalar(0.5) * h),
                                      vec(sim.wall(walls.right).point[0] + w,
                                          y1 + scalar(0.5) * h)};
      const auto& old = sim.domain();
      if (old.valid()) {
        d.lo = d.lo.cwiseMin(old.lo);
        d.hi = d.hi.cwiseMax(old.hi);
      }
      sim.set_domain(d);
    }
    // Remove the lateral walls, the later index first so that the earlier keeps its index.
    const std::size_t hi = std::max(walls.left, walls.right),
                      lo = std::min(walls.left, walls.right);
    sim.remove_wall(hi);
    sim.remove_wall(lo);
    auto shifted = [&](std::size_t k) { return k - (k > hi ? 1 : 0) - (k > lo ? 1 : 0); };
    st.bottom = shifted(walls.bottom);
    st.top = shifted(walls.top);
    const particle_scales sc = this->take_scales();
    sim.set_time_step_from_critical(params.time_step_safety);
    const double r_min = static_cast<double>(sim.particles().min_radius());
    for (std::size_t k : {st.bottom, st.top}) {
      auto& w = sim.wall(k);
      w.area = st.setup.width;
      w.control = boundary::wall_control::servo;
      w.target_stress = params.seating_stress;
      w.relaxation = 0.2;
      w.max_speed = params.max_platen_step * r_min / static_cast<double>(sim.time_step());
      w.velocity.setZero();
    }
    this->come_to_rest();
    // Loading: velocity control, each platen at eps_dot H0 / 2.
    st.bottom0 = sim.wall(st.bottom).point[1];
    st.top0 = sim.wall(st.top).point[1];
    st.setup.length = st.top0 - st.bottom0;
    st.setup.strain_rate = params.strain_rate;
    st.setup.end_velocity = 0.5 * params.strain_rate * st.setup.length;
    sim.wall(st.bottom).control = boundary::wall_control::velocity;
    sim.wall(st.top).control = boundary::wall_control::velocity;
    this->start_ramp();
    const double H = st.setup.length, y0 = st.bottom0;
    st.gauge = axial_gauge::select(sim, y0 + 0.5 * (1 - params.gauge_fraction) * H,
                                   y0 + 0.5 * (1 + params.gauge_fraction) * H, sc.max_radius);
    const double lat = params.lateral_fraction * H;
    st.lateral = side_gauge::select(sim, y0 + 0.5 * (H - lat), y0 + 0.5 * (H + lat),
                                    std::max<std::size_t>(1, static_cast<std::size_t>(
                                                                 lat / (2 * sc.max_radius))));
    this->start_loading();
  }

  /// Axial strain now, from the platen positions (-), compression positive.
  double axial_strain() const {
    const auto& st = this->m_state;
    const double h = this->m_sim->wall(st.top).point[1] - this->m_sim->wall(st.bottom).point[1];
    return (st.setup.length - h) / st.setup.length;
  }
  /// Wall indices of the platens.
  std::size_t bottom_platen() const noexcept {
    return static_cast<std::size_t>(this->m_state.bottom);
  }
  std::size_t top_platen() const noexcept { return static_cast<std::size_t>(this->m_state.top); }

 private:
  uniaxial_compression(Sim& sim, compression_state st) : base(sim, std::move(st)) {}

  // resume(): the platens are two distinct walls of the loaded scene.
  static void check_resumed_state(const Sim& sim, const compression_state& st,
                                  const std::string& file) {
    const auto n = sim.walls().size();
    if (st.bottom >= n || st.top >= n || st.bottom == st.top)
      throw io_error("lithodem: the test state '" + file +
                     "' is inconsistent: platen walls bottom = " + std::to_string(st.bottom) +
                     ", top = " + std::to_string(st.top) + ", valid: two distinct indices in [0, " +
                     std::to_string(n) + ") (the checkpoint's walls)");
    if (!(std::isfinite(st.bottom0) && std::isfinite(st.top0) && st.top0 > st.bottom0))
      throw io_error("lithodem: the test state '" + file +
                     "' is inconsistent: platen heights bottom0 = " + std::to_string(st.bottom0) +
                     " m, top0 = " + std::to_string(st.top0) + " m, valid: finite, top0 > bottom0");
  }

  // Platen speed: the full speed, scaled down linearly during the ramp.
  void set_loading_speed() {
    const auto& st = this->m_state;
    const double f = this->ramp_fraction();
    this->m_sim->wall(st.bottom).velocity = typename Sim::vec(0, f * st.setup.end_velocity);
    this->m_sim->wall(st.top).velocity = typename Sim::vec(0, -f * st.setup.end_velocity);
  }

  // A record is taken at every record_strain of the platen strain.
  double loading_strain() const { return axial_strain(); }

  void measure(test_record& r) const {
    const auto& st = this->m_state;
    const Sim& sim = *this->m_sim;
    r.axial_strain = axial_strain();
    r.gauge_strain = -st.gauge.extension(sim);
    r.lateral_strain = -st.lateral.extension(sim);
    r.stress_bottom = static_cast<double>(sim.wall(st.bottom).stress());
    r.stress_top = static_cast<double>(sim.wall(st.top).stress());
  }

  void stop_loading() {
    this->m_sim->wall(this->m_state.bottom).velocity.setZero();
    this->m_sim->wall(this->m_state.top).velocity.setZero();
  }
};

}  // namespace lithodem::lab

#endif
// ---- end include/lithodem/lab/uniaxial_compression.hpp

// ---- begin include/lithodem/io/bond_events_csv.hpp
/// \file bond_events_csv.hpp
/// \brief Writes (and reads back) the bond breakage log as CSV.
///
/// One header line, then one line per event in log order (by step, within a step by bond
/// key):
///     step,time_s,id_i,id_j,x_m,y_m[,z_m],mode,released_energy_J
/// following the CSV rules of io/csv.hpp: the unit is the suffix of the column name (time in
/// s, position of the contact point in m, released strain energy in J, per unit thickness in
/// 2D), mode one of tension, compression, shear, rolling. Numbers are written in their
/// shortest exact form (io/number_format.hpp), independent of the stream's locale and
/// precision, so a read-back log is bit-identical.
#ifndef LITHODEM_IO_BOND_EVENTS_CSV_HPP
#define LITHODEM_IO_BOND_EVENTS_CSV_HPP


#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace lithodem::io {

/// The CSV header of a bond-event log for a D-dimensional scene.
inline std::string bond_events_csv_header(int dim) {
  return dim == 2 ? "step,time_s,id_i,id_j,x_m,y_m,mode,released_energy_J"
                  : "step,time_s,id_i,id_j,x_m,y_m,z_m,mode,released_energy_J";
}

/// Writes one event as a line of the log (after bond_events_csv_header()): a log streamed
/// event by event and one written whole give the same bytes. The stream's precision, flags
/// and locale do not matter.
template <class Space>
void write_bond_event_row(std::ostream& os, const break_event<Space>& e) {
  std::string line;
  append_number(line, e.step);
  line += ',';
  append_number(line, static_cast<double>(e.time));
  line += ',';
  append_number(line, e.id_i);
  line += ',';
  append_number(line, e.id_j);
  for (int d = 0; d < Space::dim; ++d) {
    line += ',';
    append_number(line, static_cast<double>(e.position[d]));
  }
  line += ',';
  line += contact::to_string(e.mode);
  line += ',';
  append_number(line, static_cast<double>(e.released_energy));
  line += '\n';
  os.write(line.data(), static_cast<std::streamsize>(line.size()));
}

/// Writes the events to a stream.
template <class Space>
void write_bond_events_csv(std::ostream& os, const event_log<Space>& log) {
  os << bond_events_csv_header(Space::dim) << '\n';
  for (const auto& e : log.events()) write_bond_event_row(os, e);
}

/// Writes the events to a file.
/// \throws io_error if the file cannot be written.
template <class Space>
void write_bond_events_csv(const std::string& path, const event_log<Space>& log) {
  std::ofstream f(path);
  if (!f) throw io_error("lithodem: cannot open '" + path + "' for writing the bond-event log");
  write_bond_events_csv(f, log);
  f.flush();
  if (!f) throw io_error("lithodem: writing the bond-event log to '" + path + "' failed");
}

/// Failure mode from its name ("tension", ...).
/// \throws io_error for an unknown name.
inline contact::failure_mode failure_mode_from_string(const std::string& s) {
  using contact::failure_mode;
  for (failure_mode m : {failure_mode::none, failure_mode::tension, failure_mode::compression,
                         failure_mode::shear, failure_mode::rolling}) {
    if (s == contact::to_string(m)) return m;
  }
  throw io_error("lithodem: unknown bond failure mode '" + s +
                 "' (expected tension, compression, shear or rolling)");
}

/// Reads a log written by write_bond_events_csv.
/// \throws io_error for a wrong header or a malformed line: a field count other than the
/// header's, a number that is not finite (nan, inf, an exponent out of range), a step or id
/// that is not a non-negative integer or does not fit its type, an unknown failure mode (the
/// message names the line and the column).
template <class Space>
std::vector<break_event<Space>> read_bond_events_csv(std::istream& is) {
  std::vector<break_event<Space>> out;
  std::string line;
  if (!std::getline(is, line) || line != bond_events_csv_header(Space::dim))
    throw io_error("lithodem: bond-event CSV: expected the header '" +
                   bond_events_csv_header(Space::dim) + "'");
  std::size_t lineno = 1;
  while (std::getline(is, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    const std::size_t want = 6 + static_cast<std::size_t>(Space::dim);
    if (f.size() != want)
      throw io_error("lithodem: bond-event CSV line " + std::to_string(lineno) + ": " +
                     std::to_string(f.size()) + " fields, expected " + std::to_string(want));
    // Cells are named after their header column in messages.
    auto column = [&](std::size_t k) {
      static constexpr const char* names2[] = {"step", "time_s", "id_i", "id_j",
                                               "x_m",  "y_m",    "mode", "released_energy_J"};
      static constexpr const char* names3[] = {"step", "time_s", "id_i",
                                               "id_j", "x_m",    "y_m",
                                               "z_m",  "mode",   "released_energy_J"};
      return std::string(Space::dim == 2 ? names2[k] : names3[k]);
    };
    auto bad = [&](std::size_t k, const std::string& what) {
      throw io_error("lithodem: bond-event CSV line " + std::to_string(lineno) + ": " + column(k) +
                     " '" + f[k] + "' " + what);
    };
    // A finite double, parsed without the locale (std::from_chars); an exponent out of range
    // and "nan"/"inf" are refused as not finite.
    auto num = [&](std::size_t k) {
      const std::string& s = f[k];
      double v = 0;
      const char* first = s.c_str();
      const char* last = first + s.size();
      if (first != last && *first == '+') ++first;
      const auto res = std::from_chars(first, last, v, std::chars_format::general);
      if (res.ptr == first || res.ptr != last) bad(k, "is not a number");
      if (res.ec == std::errc::result_out_of_range || !std::isfinite(v))
        bad(k, "is not a finite number");
      return v;
    };
    // A non-negative integer up to max: digits only (no blanks, no sign), no overflow.
    auto integer = [&](std::size_t k, unsigned long long max) {
      const std::string& s = f[k];
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
        bad(k, "is not a non-negative integer");
      const auto v = parse_number<unsigned long long>(s);
      if (!v || *v > max) bad(k, "is out of range (at most " + std::to_string(max) + ")");
      return *v;
    };
    constexpr auto id_max =
        static_cast<unsigned long long>(std::numeric_limits<particle_id>::max());
    break_event<Space> e;
    e.step = static_cast<std::uint64_t>(integer(0, std::numeric_limits<std::uint64_t>::max()));
    e.time = num(1);
    e.id_i = static_cast<particle_id>(integer(2, id_max));
    e.id_j = static_cast<particle_id>(integer(3, id_max));
    for (int d = 0; d < Space::dim; ++d) {
      const double x = num(4 + static_cast<std::size_t>(d));
      e.position[d] = static_cast<typename Space::scalar>(x);
      if (!std::isfinite(e.position[d]))
        bad(4 + static_cast<std::size_t>(d), "does not fit the scene's scalar type");
    }
    const std::size_t mode = 4 + static_cast<std::size_t>(Space::dim);
    e.mode = failure_mode_from_string(f[mode]);
    if (e.mode == contact::failure_mode::none)
      bad(mode, "is not a failure mode (expected tension, compression, shear or rolling)");
    e.released_energy = num(5 + static_cast<std::size_t>(Space::dim));
    out.push_back(e);
  }
  return out;
}

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/bond_events_csv.hpp
// ---- begin include/lithodem/io/packing_file.hpp
/// \file packing_file.hpp
/// \brief The plain-text 2D packing format of the benchmark: read, write, and add a packing to
/// a scene.
///
/// Format: one disc per line, whitespace-separated fields, SI units:
///
///     # comment (a line whose first non-blank character is '#')
///     id x y r                 position (m) and radius (m)
///     id x y r vx vy omega     plus velocity (m/s) and angular velocity (rad/s, counter-clockwise)
///
/// `id` is a non-negative integer, unique in the file; blank lines are ignored; every line of
/// one file may have 4 or 7 fields independently. Numbers are written in their shortest exact
/// form, so a packing written and read back is bit-identical. A malformed line is reported
/// with the file name, the line number and what is wrong.
///
/// Masses: a 2D scene is per unit thickness, so by default add_packing() gives each disc the
/// mass rho pi r^2 (1 m) and inertia m r^2 / 2 (lithodem and PFC2D). Codes that run 2D
/// benchmarks with spheres confined to a plane (LAMMPS `atom_style sphere` with
/// `dimension 2`) use m = 4/3 pi r^3 rho and I = 2/5 m r^2; packing_mass::lammps_sphere
/// selects that convention so that lithodem integrates the same equations.
#ifndef LITHODEM_IO_PACKING_FILE_HPP
#define LITHODEM_IO_PACKING_FILE_HPP


#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace lithodem::io {

/// One disc of a packing file.
struct packing_record {
  std::uint64_t id = 0;       ///< identifier in the file (not necessarily the scene's id)
  double x = 0;               ///< centre x (m)
  double y = 0;               ///< centre y (m)
  double radius = 0;          ///< radius (m)
  bool has_velocity = false;  ///< the line carried vx vy omega
  double vx = 0;              ///< velocity x (m/s)
  double vy = 0;              ///< velocity y (m/s)
  double omega = 0;           ///< angular velocity (rad/s, counter-clockwise positive)
};

/// Mass convention of add_packing().
enum class packing_mass : std::uint8_t {
  disc,           ///< m = rho pi r^2 (1 m), I = m r^2 / 2: a disc per unit thickness (default)
  lammps_sphere,  ///< m = 4/3 pi r^3 rho, I = 2/5 m r^2: LAMMPS 2D (spheres in a plane)
};

/// Options of write_packing().
struct packing_write_options {
  bool velocities = true;  ///< write vx vy omega (7 fields) or only id x y r (4 fields)
  std::string comment{};   ///< extra comment lines (each line gets a "# " prefix)
};

namespace detail {

inline std::string packing_errno() { return std::strerror(errno); }

[[noreturn]] inline void packing_fail(std::string_view source, std::size_t line,
                                      const std::string& what) {
  throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(line) + ": " + what);
}

}  // namespace detail

/// Parses packing text; \p source names it in error messages.
/// \throws io_error naming the line for: a field count other than 4 or 7, an id that is not
/// a non-negative integer or repeats an earlier one, a field that is not a number, a
/// non-finite value, or a radius that is not > 0.
inline std::vector<packing_record> parse_packing(std::string_view text,
                                                 std::string_view source = "packing text") {
  std::vector<packing_record> out;
  std::unordered_map<std::uint64_t, std::size_t> seen;  // id -> line
  std::size_t line_no = 0;
  std::size_t pos = 0;
  std::string_view fields[8];
  static constexpr const char* names[7] = {"id", "x", "y", "r", "vx", "vy", "omega"};
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t nf = 0;
    std::size_t k = 0;
    bool too_many = false;
    while (k < line.size()) {
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
      if (k >= line.size()) break;
      const std::size_t start = k;
      while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
      if (nf < 8) {
        fields[nf] = line.substr(start, k - start);
      } else {
        too_many = true;
      }
      ++nf;
    }
    if (nf == 0) continue;                   // blank line
    if (fields[0].front() == '#') continue;  // comment
    if ((nf != 4 && nf != 7) || too_many)
      detail::packing_fail(source, line_no,
                           "expected 4 fields (id x y r) or 7 (id x y r vx vy omega), found " +
                               std::to_string(nf));
    packing_record rec;
    const auto id = parse_number<std::uint64_t>(fields[0]);
    if (!id)
      detail::packing_fail(source, line_no,
                           "field 1 (id) '" + std::string(fields[0]) +
                               "' is not a non-negative integer");
    rec.id = *id;
    double v[7] = {};
    for (std::size_t f = 1; f < nf; ++f) {
      const auto x = parse_number<double>(fields[f]);
      if (!x)
        detail::packing_fail(source, line_no,
                             "field " + std::to_string(f + 1) + " (" + names[f] + ") '" +
                                 std::string(fields[f]) + "' is not a number");
      if (!std::isfinite(*x))
        detail::packing_fail(source, line_no,
                             "field " + std::to_string(f + 1) + " (" + names[f] + ") is " +
                                 std::string(fields[f]) + ", it must be finite");
      v[f] = *x;
    }
    rec.x = v[1];
    rec.y = v[2];
    rec.radius = v[3];
    if (!(rec.radius > 0))
      detail::packing_fail(source, line_no,
                           "field 4 (r) is " + std::string(fields[3]) +
                               ": the radius must be > 0 (m)");
    if (nf == 7) {
      rec.has_velocity = true;
      rec.vx = v[4];
      rec.vy = v[5];
      rec.omega = v[6];
    }
    const auto [it, fresh] = seen.emplace(rec.id, line_no);
    if (!fresh)
      detail::packing_fail(source, line_no,
                           "id " + std::to_string(rec.id) + " was already used on line " +
                               std::to_string(it->second));
    out.push_back(rec);
  }
  return out;
}

/// Reads a packing file. \throws io_error if it cannot be read or is malformed (see
/// parse_packing()).
inline std::vector<packing_record> read_packing(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open packing file '" + path.string() +
                   "' for reading: " + detail::packing_errno());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_packing(text, "packing file '" + path.string() + "'");
}

/// Writes records to a packing file (a header comment, then one line per record).
/// \throws io_error if the file cannot be written.
inline void write_packing(const std::filesystem::path& path,
                          const std::vector<packing_record>& records,
                          const packing_write_options& options = {}) {
  std::string s = options.velocities ? "# lithodem packing: id x y r vx vy omega (m, m/s, rad/s)\n"
                                     : "# lithodem packing: id x y r (m)\n";
  std::size_t start = 0;
  while (start < options.comment.size()) {
    std::size_t eol = options.comment.find('\n', start);
    if (eol == std::string::npos) eol = options.comment.size();
    s += "# ";
    s.append(options.comment, start, eol - start);
    s += '\n';
    start = eol + 1;
  }
  s += "# particles ";
  append_number(s, records.size());
  s += '\n';
  for (const auto& r : records) {
    append_number(s, r.id);
    for (double v : {r.x, r.y, r.radius}) {
      s += ' ';
      append_number(s, v);
    }
    if (options.velocities) {
      for (double v : {r.vx, r.vy, r.omega}) {
        s += ' ';
        append_number(s, v);
      }
    }
    s += '\n';
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    throw io_error("lithodem: cannot open packing file '" + path.string() +
                   "' for writing: " + detail::packing_errno());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
  out.flush();
  if (!out)
    throw io_error("lithodem: writing packing file '" + path.string() +
                   "' failed: " + detail::packing_errno());
}

/// The particles of a 2D scene as records (id = the scene's stable id, in slot order).
template <class Sim>
std::vector<packing_record> packing_of(const Sim& sim) {
  static_assert(Sim::dim == 2, "packing files hold 2D packings (id x y r [vx vy omega])");
  const auto& p = sim.particles();
  std::vector<packing_record> out(p.size());
  for (std::size_t s = 0; s < p.size(); ++s) {
    auto& r = out[s];
    r.id = p.ids()[s];
    r.x = static_cast<double>(p.positions()[s][0]);
    r.y = static_cast<double>(p.positions()[s][1]);
    r.radius = static_cast<double>(p.radii()[s]);
    r.has_velocity = true;
    r.vx = static_cast<double>(p.velocities()[s][0]);
    r.vy = static_cast<double>(p.velocities()[s][1]);
    r.omega = static_cast<double>(p.omegas()[s]);
  }
  return out;
}

/// Writes the particles of a 2D scene to a packing file.
template <class Sim>
void write_packing(const Sim& sim, const std::filesystem::path& path,
                   const packing_write_options& options = {}) {
  write_packing(path, packing_of(sim), options);
}

/// Adds the records to a 2D scene with density \p density (kg/m^3) and the mass convention
/// \p mass; records without a velocity start at rest. Returns the scene id of each record,
/// in record order.
/// \throws invalid_parameter if density is not > 0 (before anything is added).
template <class Sim>
std::vector<particle_id> add_packing(Sim& sim, const std::vector<packing_record>& records,
                                     double density, packing_mass mass = packing_mass::disc) {
  static_assert(Sim::dim == 2, "packing files hold 2D packings (id x y r [vx vy omega])");
  using scalar = typename Sim::scalar;
  using vec = typename Sim::vec;
  check::positive("add_packing.density", density);
  std::vector<particle_id> ids;
  ids.reserve(records.size());
  for (const auto& r : records) {
    const vec x(static_cast<scalar>(r.x), static_cast<scalar>(r.y));
    const vec v(static_cast<scalar>(r.vx), static_cast<scalar>(r.vy));
    const auto w = static_cast<scalar>(r.omega);
    const auto rad = static_cast<scalar>(r.radius);
    if (mass == packing_mass::disc) {
      ids.push_back(sim.add_particle(x, rad, static_cast<scalar>(density), v, w));
    } else {
      const double m = 4.0 / 3.0 * std::numbers::pi * r.radius * r.radius * r.radius * density;
      const double inertia = 0.4 * m * r.radius * r.radius;
      ids.push_back(sim.add_particle_with_mass(x, rad, static_cast<scalar>(m),
                                               static_cast<scalar>(inertia), v, w));
    }
  }
  return ids;
}

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/packing_file.hpp
// ---- begin include/lithodem/io/progress.hpp
/// \file progress.hpp
/// \brief A progress line for long runs: step, simulated time, steps per second and the
/// expected remaining time, printed at most once per interval.
///
///     lithodem::io::progress_meter meter(std::cout, total_steps);
///     sim.run(total_steps, [&](const auto& s) { meter.update(s.step_count(), s.time()); });
///     meter.finish(sim.step_count(), sim.time());
///
/// The line looks like
///
///     step 12000/50000 (24.0%)  t = 0.012 s  15300 steps/s  remaining 2.5 s
///
/// On a terminal each update overwrites the previous line (carriage return, padded to erase a
/// longer previous line); on a file or pipe (CI logs) each update is a line of its own. The
/// rate is measured over the last reporting interval, so it follows changes of speed (a
/// packing that densifies, a rebuild storm); the remaining time is the remaining steps at
/// that rate. The clock is injectable so that tests need not wait.
#ifndef LITHODEM_IO_PROGRESS_HPP
#define LITHODEM_IO_PROGRESS_HPP


#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <iostream>
#include <ostream>
#include <string>
#include <utility>

#if defined(_WIN32)
#include <io.h>
#else
#include <unistd.h>
#endif

namespace lithodem::io {

/// How progress lines are separated.
enum class progress_style : std::uint8_t {
  automatic,  ///< carriage return when the stream is std::cout/std::cerr on a terminal, else new
              ///< lines
  carriage_return,  ///< always overwrite the line ('\r')
  new_lines,        ///< always one line per update
};

/// Options of progress_meter.
struct progress_options {
  double interval_s = 1.0;  ///< at most one line per this many wall-clock seconds (> 0)
  progress_style style = progress_style::automatic;  ///< line separation
  std::string label{};                               ///< printed before the line (e.g. "settle")
};

/// A monotonic wall clock in seconds: the default clock of progress_meter.
inline double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// True if the stream writes to a terminal (std::cout or std::cerr/std::clog attached to one).
inline bool is_terminal(const std::ostream& os) {
#if defined(_WIN32)
  if (&os == &std::cout) return _isatty(_fileno(stdout)) != 0;
  if (&os == &std::cerr || &os == &std::clog) return _isatty(_fileno(stderr)) != 0;
#else
  if (&os == &std::cout) return isatty(STDOUT_FILENO) != 0;
  if (&os == &std::cerr || &os == &std::clog) return isatty(STDERR_FILENO) != 0;
#endif
  return false;
}

/// Formats a duration (s) as "42.0 s", "3 min 05 s" or "2 h 03 min".
inline std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buf[48];
  if (seconds < 60) {
    std::snprintf(buf, sizeof(buf), "%.1f s", seconds);
  } else if (seconds < 3600) {
    const auto s = static_cast<long long>(std::llround(seconds));
    std::snprintf(buf, sizeof(buf), "%lld min %02lld s", s / 60, s % 60);
  } else {
    const auto m = static_cast<long long>(std::llround(seconds / 60));
    std::snprintf(buf, sizeof(buf), "%lld h %02lld min", m / 60, m % 60);
  }
  return buf;
}

/// Prints a progress line at most once per interval.
class progress_meter {
 public:
  /// Reports to \p os; \p total_steps is the step count at the end of the run (0: unknown, no
  /// percentage and no remaining time); \p first_step the step count at the start (a resumed
  /// run starts above 0). \p clock returns monotonic seconds (default: steady_clock).
  /// \throws invalid_parameter if options.interval_s is not > 0.
  progress_meter(std::ostream& os, std::uint64_t total_steps, progress_options options = {},
                 std::uint64_t first_step = 0, std::function<double()> clock = steady_seconds)
      : m_os(&os), m_total(total_steps), m_options(std::move(options)), m_clock(std::move(clock)) {
    check::positive("progress.interval_s", m_options.interval_s);
    switch (m_options.style) {
      case progress_style::automatic: m_cr = is_terminal(os); break;
      case progress_style::carriage_return: m_cr = true; break;
      case progress_style::new_lines: m_cr = false; break;
    }
    m_start_time = m_last_time = m_clock();
    m_start_step = m_last_step = first_step;
  }

  /// Reports the state after a step; prints if the interval has passed since the last line.
  /// Returns true if it printed.
  bool update(std::uint64_t step, double sim_time) {
    const double now = m_clock();
    if (now - m_last_time < m_options.interval_s) return false;
    // A resumed or rewound run may report a smaller step: measure from there on.
    const double steps = step >= m_last_step ? static_cast<double>(step - m_last_step) : 0.0;
    const double rate = steps / (now - m_last_time);
    print(compose(step, sim_time, rate, false, now));
    m_last_time = now;
    m_last_step = step;
    return true;
  }

  /// Prints the final line (always), with the average rate and the elapsed time, and ends it.
  void finish(std::uint64_t step, double sim_time) {
    const double now = m_clock();
    const double elapsed = now - m_start_time;
    const double steps = step >= m_start_step ? static_cast<double>(step - m_start_step) : 0.0;
    const double rate = elapsed > 0 ? steps / elapsed : 0.0;
    print(compose(step, sim_time, rate, true, now));
    if (m_cr) *m_os << '\n';
    m_os->flush();
    m_last_time = now;
    m_last_step = step;
  }

  /// True if lines are overwritten with a carriage return.
  bool overwrites() const noexcept { return m_cr; }
  /// The last line printed (without separators).
  const std::string& last_line() const noexcept { return m_last_line; }

 private:
  std::string compose(std::uint64_t step, double sim_time, double rate, bool final,
                      double now) const {
    std::string s;
    char buf[96];
    if (!m_options.label.empty()) s += m_options.label + ": ";
    if (m_total > 0) {
      const double pct = 100.0 * static_cast<double>(step) / static_cast<double>(m_total);
      std::snprintf(buf, sizeof(buf), "step %llu/%llu (%.1f%%)",
                    static_cast<unsigned long long>(step), static_cast<unsigned long long>(m_total),
                    pct);
    } else {
      std::snprintf(buf, sizeof(buf), "step %llu", static_cast<unsigned long long>(step));
    }
    s += buf;
    std::snprintf(buf, sizeof(buf), "  t = %.6g s  %.4g steps/s", sim_time, rate);
    s += buf;
    if (final) {
      s += "  elapsed " + format_duration(now - m_start_time);
    } else if (m_total > 0 && step <= m_total) {
      s += "  remaining ";
      s +=
          rate > 0 ? format_duration(static_cast<double>(m_total - step) / rate) : std::string("?");
    }
    return s;
  }

  void print(std::string line) {
    if (m_cr) {
      // Pad with blanks so that a shorter line fully covers the previous one.
      std::string out = "\r" + line;
      if (line.size() < m_last_line.size()) out.append(m_last_line.size() - line.size(), ' ');
      *m_os << out;
      m_os->flush();
    } else {
      *m_os << line << '\n';
      m_os->flush();  // a log file or pipe shows the line now, not when the buffer fills
    }
    m_last_line = std::move(line);
  }

  std::ostream* m_os;
  std::uint64_t m_total;
  progress_options m_options;
  std::function<double()> m_clock;
  bool m_cr = false;
  double m_start_time = 0, m_last_time = 0;
  std::uint64_t m_start_step = 0, m_last_step = 0;
  std::string m_last_line;
};

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/progress.hpp
// ---- begin include/lithodem/io/vtk.hpp
/// \file vtk.hpp
/// \brief VTK output for ParaView: particles, contacts and walls as XML PolyData (.vtp), and
/// .pvd collections that make a time series of them.
///
/// Files are VTK XML PolyData (file version 0.1, which every VTK since 6.0 and ParaView since
/// 4.0 reads; header_type UInt64), in one of two encodings:
/// - vtk_encoding::appended_raw (default): the XML header lists the arrays, their bytes
///   follow unencoded in one `<AppendedData encoding="raw">` block (each array preceded by
///   its byte count as UInt64), in the machine's byte order, which the header states. Small
///   and fast to write and to load.
/// - vtk_encoding::ascii: every value inline as text, in its shortest exact form
///   (io/number_format.hpp): readable, diffable, and read back bit-identical.
///
/// What each file holds (2D scenes are written in the plane z = 0, their angular velocity,
/// torque and moment as (0, 0, w)):
/// - particles: one point and one vertex cell per particle; point data `id`, `radius`,
///   `mass`, `velocity`, `angular_velocity`, `force`, `torque` (resultants of the last force
///   evaluation), `rotation_angle` (2D, rad) or `orientation` (3D, quaternion w x y z),
///   `fixity` (bit mask, see core/particle_store.hpp). In ParaView, a Glyph filter with
///   "Sphere", scale array `radius` and scale factor 2 draws the particles true to size.
/// - contacts: the particle centres as points, one line cell per touching particle pair (and,
///   for a bonded law, per intact bond, touching or not); cell data `id_i`, `id_j`,
///   `normal_force` (N, compression positive), `shear_force` (N, magnitude), `force` (on j,
///   N), `normal` (from i to j), `overlap` (m), `moment` (pure moment on j, N m) and, for a
///   bonded law, `bonded` (1 for a bond, 0 for a plain contact). The force is the contact
///   law evaluated at the current state with the committed contact history and no history
///   increment; it equals the force of the last step except for dashpot terms, which see the
///   end-of-step velocity instead of the mid-step one.
/// - walls: one line segment (2D) or polygon (3D) per wall, the infinite wall clipped to a
///   box (the detection domain by default); a wall that misses the box is drawn as a segment
///   or square of the box's diagonal centred on the point of the wall nearest to the box
///   centre, so that cell k is always wall k. Cell data `wall`, `normal`, `velocity`,
///   `force` (by the particles on the wall, N), `stress` (Pa, compression positive),
///   `contacts`, `displacement` (m), `servo`, `target_stress` (Pa).
/// - cracks: the broken bonds of an event log, one point and one vertex cell per break at
///   the bond's contact point; cell data `step`, `time` (s), `mode` (contact::failure_mode:
///   1 tension, 2 compression, 3 shear, 4 rolling), `id_i`, `id_j`, `released_energy` (J, per
///   m thickness in 2D). A crack file of a series holds every break up to its time, so the
///   cracks grow frame by frame beside the particle snapshots.
/// Every file carries field data `TimeValue` (simulated time, s, which ParaView shows as the
/// time of a single file) and `step`.
///
/// A .pvd collection lists (time, file) pairs; pvd_writer (io/pvd.hpp) rewrites it after every
/// added snapshot, so the series opens in ParaView while the run is still going or after it was
/// killed. vtk_series writes particle, contact and wall snapshots and their three
/// collections in one call.
///
/// The writers read the scene's public accessors only; they allocate and format and are
/// meant to be called every few thousand steps, not every step.
#ifndef LITHODEM_IO_VTK_HPP
#define LITHODEM_IO_VTK_HPP

// ---- begin include/lithodem/io/pvd.hpp
/// \file pvd.hpp
/// \brief ParaView .pvd collections (a time series of VTK files): reading one, and pvd_writer,
/// which rewrites the collection atomically after every added data set, so that a series opens
/// while its run is still going or after it was killed. The .vtp files themselves come from
/// io/vtk.hpp.
#ifndef LITHODEM_IO_PVD_HPP
#define LITHODEM_IO_PVD_HPP


#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace lithodem::io {

namespace detail {

inline std::string vtk_errno() { return std::strerror(errno); }

/// Escapes text for an XML attribute value.
inline std::string xml_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

/// Reverses xml_escape (and the numeric references &#NN; of ASCII characters).
inline std::string xml_unescape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s[k] != '&') {
      out.push_back(s[k]);
      continue;
    }
    const std::size_t semi = s.find(';', k);
    if (semi == std::string_view::npos) {
      out.push_back('&');
      continue;
    }
    const std::string_view ent = s.substr(k + 1, semi - k - 1);
    if (ent == "amp") out.push_back('&');
    else if (ent == "lt") out.push_back('<');
    else if (ent == "gt") out.push_back('>');
    else if (ent == "quot") out.push_back('"');
    else if (ent == "apos") out.push_back('\'');
    else if (ent.size() > 1 && ent[0] == '#') {
      const auto code = parse_number<unsigned>(ent.substr(1));
      if (code && *code < 128) out.push_back(static_cast<char>(*code));
    } else {
      out.append(s.substr(k, semi - k + 1));
    }
    k = semi;
  }
  return out;
}

}  // namespace detail

/// One data set of a .pvd collection.
struct pvd_entry {
  double time = 0;   ///< simulated time (s)
  std::string file;  ///< file name, relative to the .pvd file's folder (forward slashes)
  int part = 0;      ///< part number (data sets of one time with different parts form a multiblock)
};

/// Reads the data sets of a .pvd collection. \throws io_error if the file cannot be read, a
/// DataSet element lacks its timestep or file attribute, its timestep is not a finite number
/// or its part is not an integer.
inline std::vector<pvd_entry> read_pvd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open '" + path.string() +
                   "' for reading: " + detail::vtk_errno());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.find("type=\"Collection\"") == std::string::npos)
    throw io_error("lithodem: '" + path.string() + "' is not a VTK collection (.pvd) file");
  std::vector<pvd_entry> out;
  std::size_t pos = 0;
  while ((pos = text.find("<DataSet", pos)) != std::string::npos) {
    const std::size_t end = text.find("/>", pos);
    if (end == std::string::npos)
      throw io_error("lithodem: '" + path.string() + "': unterminated DataSet element");
    const std::string_view el(text.data() + pos, end - pos);
    auto attr = [&](std::string_view name) -> std::optional<std::string> {
      // Appended piecewise: GCC 12 warns about "..." + std::string (a false
      // -Wstringop-overflow in the inlined operator+).
      std::string key(1, ' ');
      key.append(name).append("=\"");
      const std::size_t a = el.find(key);
      if (a == std::string_view::npos) return std::nullopt;
      const std::size_t b = el.find('"', a + key.size());
      if (b == std::string_view::npos) return std::nullopt;
      return detail::xml_unescape(el.substr(a + key.size(), b - a - key.size()));
    };
    pvd_entry e;
    const auto t = attr("timestep");
    const auto f = attr("file");
    if (!t || !f || !parse_number<double>(*t))
      throw io_error("lithodem: '" + path.string() +
                     "': a DataSet element lacks a numeric timestep or a file");
    e.time = *parse_number<double>(*t);
    if (!std::isfinite(e.time))
      throw io_error("lithodem: '" + path.string() + "': DataSet '" + *f + "' has timestep '" + *t +
                     "', it must be a finite number (s)");
    e.file = *f;
    if (const auto part = attr("part")) {
      const auto p = parse_number<int>(*part);
      if (!p)
        throw io_error("lithodem: '" + path.string() + "': DataSet '" + *f + "' has part '" +
                       *part + "', it must be an integer");
      e.part = *p;
    }
    out.push_back(std::move(e));
    pos = end;
  }
  return out;
}

/// Writes a .pvd collection: a time series of VTK files for ParaView.
class pvd_writer {
 public:
  /// A collection at \p path. With \p resume, the data sets already listed in an existing
  /// file are kept (a resumed run; see drop_after()); otherwise the collection starts empty.
  explicit pvd_writer(std::filesystem::path path, bool resume = false) : m_path(std::move(path)) {
    if (resume && std::filesystem::exists(m_path)) m_entries = read_pvd(m_path);
  }

  /// Adds data set \p dataset (a path as this program sees it) at simulated time \p time and
  /// rewrites the collection. The file is listed relative to the collection's folder.
  /// \throws io_error if the collection cannot be written.
  void add(double time, const std::filesystem::path& dataset, int part = 0) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::absolute(m_path).parent_path().lexically_normal();
    const fs::path file = fs::absolute(dataset).lexically_normal();
    fs::path rel = file.lexically_relative(dir);
    if (rel.empty()) rel = file;
    m_entries.push_back({time, rel.generic_string(), part});
    write();
  }
  /// Removes the data sets later than \p time (a run resumed from a checkpoint taken then)
  /// and rewrites the collection. Returns the number removed.
  std::size_t drop_after(double time) {
    const auto n = m_entries.size();
    std::erase_if(m_entries, [&](const pvd_entry& e) { return e.time > time; });
    write();
    return n - m_entries.size();
  }
  /// Removes the data sets whose file name (the last part of their path) is \p name, without
  /// rewriting the collection (write() does). Returns the number removed.
  std::size_t erase_file(const std::string& name) {
    return std::erase_if(m_entries, [&](const pvd_entry& e) {
      return std::filesystem::path(e.file).filename().string() == name;
    });
  }
  /// Writes the collection now (to <path>.tmp, then renamed).
  void write() const {
    std::string x =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
    x += std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    x += "\">\n  <Collection>\n";
    for (const auto& e : m_entries) {
      x += "    <DataSet timestep=\"";
      append_number(x, e.time);
      x += "\" group=\"\" part=\"";
      append_number(x, e.part);
      x += "\" file=\"";
      x += detail::xml_escape(e.file);
      x += "\"/>\n";
    }
    x += "  </Collection>\n</VTKFile>\n";
    std::filesystem::path tmp = m_path;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out)
        throw io_error("lithodem: cannot open '" + tmp.string() +
                       "' for writing: " + detail::vtk_errno());
      out.write(x.data(), static_cast<std::streamsize>(x.size()));
      out.flush();
      if (!out)
        throw io_error("lithodem: writing '" + tmp.string() + "' failed: " + detail::vtk_errno());
    }
    std::error_code ec;
    std::filesystem::rename(tmp, m_path, ec);
    if (ec)
      throw io_error("lithodem: cannot move '" + tmp.string() + "' to '" + m_path.string() +
                     "': " + ec.message());
  }
  /// The data sets listed so far.
  const std::vector<pvd_entry>& entries() const noexcept { return m_entries; }
  /// The collection file.
  const std::filesystem::path& path() const noexcept { return m_path; }

 private:
  std::filesystem::path m_path;
  std::vector<pvd_entry> m_entries;
};

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/pvd.hpp

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace lithodem::io {

/// How the arrays of a .vtp file are stored.
enum class vtk_encoding : std::uint8_t {
  appended_raw,  ///< binary, unencoded, in one AppendedData block (default)
  ascii,         ///< text inline, shortest exact form
};

/// Options of the .vtp writers.
struct vtk_options {
  vtk_encoding encoding = vtk_encoding::appended_raw;  ///< array storage
};

namespace detail {

template <class T>
constexpr const char* vtk_type_name() {
  if constexpr (std::is_same_v<T, float>) return "Float32";
  else if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "UInt8";
  else if constexpr (std::is_same_v<T, std::uint32_t>) return "UInt32";
  else if constexpr (std::is_same_v<T, std::uint64_t>) return "UInt64";
  else static_assert(sizeof(T) == 0, "vtk: unsupported array element type");
}

/// One data array of a .vtp file: its bytes and how to print them.
struct vtk_array {
  std::string name;
  const char* type = "Float64";
  int components = 1;
  std::size_t values = 0;  // number of scalars (tuples x components)
  std::vector<unsigned char> bytes;
  void (*append_ascii)(std::string&, const unsigned char*, std::size_t) = nullptr;
};

template <class T>
void vtk_append_ascii(std::string& out, const unsigned char* data, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    T v;
    std::memcpy(&v, data + k * sizeof(T), sizeof(T));
    out.push_back(k % 12 == 0 ? '\n' : ' ');
    append_number(out, v);
  }
  out.push_back('\n');
}

template <class T>
vtk_array make_vtk_array(std::string name, int components, const std::vector<T>& values) {
  vtk_array a;
  a.name = std::move(name);
  a.type = vtk_type_name<T>();
  a.components = components;
  a.values = values.size();
  a.bytes.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  a.append_ascii = &vtk_append_ascii<T>;
  return a;
}

/// Cell kinds of PolyData.
enum class vtk_cells : std::uint8_t { verts, lines, polys };

/// Collects one PolyData piece and writes it.
class vtp_builder {
 public:
  void set_time(double t, std::uint64_t step) {
    m_field.clear();
    m_field.push_back(make_vtk_array("TimeValue", 1, std::vector<double>{t}));
    m_field.push_back(make_vtk_array("step", 1, std::vector<std::uint64_t>{step}));
  }
  template <class T>
  void set_points(const std::vector<T>& xyz) {
    m_points = make_vtk_array("Points", 3, xyz);
    m_npoints = xyz.size() / 3;
  }
  void set_cells(vtk_cells kind, const std::vector<std::int64_t>& connectivity,
                 const std::vector<std::int64_t>& offsets) {
    m_kind = kind;
    m_connectivity = make_vtk_array("connectivity", 1, connectivity);
    m_offsets = make_vtk_array("offsets", 1, offsets);
    m_ncells = offsets.size();
  }
  template <class T>
  void point_data(std::string name, int components, const std::vector<T>& v) {
    m_point_data.push_back(make_vtk_array(std::move(name), components, v));
  }
  template <class T>
  void cell_data(std::string name, int components, const std::vector<T>& v) {
    m_cell_data.push_back(make_vtk_array(std::move(name), components, v));
  }
  /// Names the arrays ParaView colours and glyphs by default.
  void set_active(std::string point_scalars, std::string point_vectors, std::string cell_scalars,
                  std::string cell_vectors) {
    m_active[0] = std::move(point_scalars);
    m_active[1] = std::move(point_vectors);
    m_active[2] = std::move(cell_scalars);
    m_active[3] = std::move(cell_vectors);
  }

  /// Writes the file (to <path>.tmp, then renamed, so that a reader never sees half a file).
  void write(const std::filesystem::path& path, vtk_encoding enc) const {
    const bool ascii = enc == vtk_encoding::ascii;
    std::string x;
    std::uint64_t offset = 0;
    std::vector<const vtk_array*> appended;
    auto array_xml = [&](const vtk_array& a, const char* indent, bool field) {
      x += indent;
      x += "<DataArray type=\"";
      x += a.type;
      x += "\" Name=\"";
      x += xml_escape(a.name);
      x += "\" NumberOfComponents=\"";
      append_number(x, a.components);
      x += '"';
      if (field) {
        x += " NumberOfTuples=\"";
        append_number(x, a.values / static_cast<std::size_t>(a.components));
        x += '"';
      }
      if (ascii) {
        x += " format=\"ascii\">";
        a.append_ascii(x, a.bytes.data(), a.values);
        x += indent;
        x += "</DataArray>\n";
      } else {
        x += " format=\"appended\" offset=\"";
        append_number(x, offset);
        x += "\"/>\n";
        offset += sizeof(std::uint64_t) + a.bytes.size();
        appended.push_back(&a);
      }
    };
    x += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"";
    x += std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    x += "\" header_type=\"UInt64\">\n  <PolyData>\n";
    if (!m_field.empty()) {
      x += "    <FieldData>\n";
      for (const auto& a : m_field) array_xml(a, "      ", true);
      x += "    </FieldData>\n";
    }
    x += "    <Piece NumberOfPoints=\"";
    append_number(x, m_npoints);
    for (auto [k, name] : {std::pair{vtk_cells::verts, "NumberOfVerts"},
                           std::pair{vtk_cells::lines, "NumberOfLines"}}) {
      x += "\" ";
      x += name;
      x += "=\"";
      append_number(x, k == m_kind ? m_ncells : std::size_t{0});
    }
    x += "\" NumberOfStrips=\"0\" NumberOfPolys=\"";
    append_number(x, m_kind == vtk_cells::polys ? m_ncells : std::size_t{0});
    x += "\">\n";
    auto data_section = [&](const char* tag, const std::vector<vtk_array>& arrays,
                            const std::string& scalars, const std::string& vectors) {
      x += "      <";
      x += tag;
      if (!scalars.empty()) x += " Scalars=\"" + xml_escape(scalars) + "\"";
      if (!vectors.empty()) x += " Vectors=\"" + xml_escape(vectors) + "\"";
      x += ">\n";
      for (const auto& a : arrays) array_xml(a, "        ", false);
      x += "      </";
      x += tag;
      x += ">\n";
    };
    data_section("PointData", m_point_data, m_active[0], m_active[1]);
    data_section("CellData", m_cell_data, m_active[2], m_active[3]);
    x += "      <Points>\n";
    array_xml(m_points, "        ", false);
    x += "      </Points>\n";
    const char* cell_tag = m_kind == vtk_cells::verts   ? "Verts"
                           : m_kind == vtk_cells::lines ? "Lines"
                                                        : "Polys";
    x += "      <";
    x += cell_tag;
    x += ">\n";
    array_xml(m_connectivity, "        ", false);
    array_xml(m_offsets, "        ", false);
    x += "      </";
    x += cell_tag;
    x += ">\n    </Piece>\n  </PolyData>\n";
    if (!ascii) x += "  <AppendedData encoding=\"raw\">\n   _";

    std::filesystem::path tmp = path;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out)
        throw io_error("lithodem: cannot open VTK file '" + tmp.string() +
                       "' for writing: " + vtk_errno());
      out.write(x.data(), static_cast<std::streamsize>(x.size()));
      if (!ascii) {
        for (const vtk_array* a : appended) {
          const std::uint64_t n = a->bytes.size();
          out.write(reinterpret_cast<const char*>(&n), sizeof(n));
          out.write(reinterpret_cast<const char*>(a->bytes.data()),
                    static_cast<std::streamsize>(n));
        }
        out << "\n  </AppendedData>\n";
      }
      out << "</VTKFile>\n";
      out.flush();
      if (!out) {
        out.close();
        std::error_code ignore;
        std::filesystem::remove(tmp, ignore);
        throw io_error("lithodem: writing VTK file '" + tmp.string() + "' failed: " + vtk_errno());
      }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec)
      throw io_error("lithodem: cannot move '" + tmp.string() + "' to '" + path.string() +
                     "': " + ec.message());
  }

 private:
  std::vector<vtk_array> m_field, m_point_data, m_cell_data;
  vtk_array m_points, m_connectivity, m_offsets;
  std::size_t m_npoints = 0, m_ncells = 0;
  vtk_cells m_kind = vtk_cells::verts;
  std::string m_active[4];
};

/// Appends a position or vector as three components (z = 0 in 2D).
template <class S, class V>
void push3(std::vector<S>& out, const V& v) {
  out.push_back(static_cast<S>(v[0]));
  out.push_back(static_cast<S>(v[1]));
  if constexpr (V::RowsAtCompileTime == 3) {
    out.push_back(static_cast<S>(v[2]));
  } else {
    out.push_back(S(0));
  }
}
/// Appends an angular quantity as three components ((0, 0, w) in 2D).
template <class S, class W>
void push_angular(std::vector<S>& out, const W& w) {
  if constexpr (std::is_arithmetic_v<W>) {
    out.push_back(S(0));
    out.push_back(S(0));
    out.push_back(static_cast<S>(w));
  } else {
    out.push_back(static_cast<S>(w[0]));
    out.push_back(static_cast<S>(w[1]));
    out.push_back(static_cast<S>(w[2]));
  }
}

/// Relative kinematics of pair (i, j) as the engine computes them (contact/pair.hpp).
template <class Sim>
contact::pair_kinematics<typename Sim::space_type> pair_kinematics_of(
    const Sim& sim, slot_index i, slot_index j,
    const contact::pair_geometry<typename Sim::space_type>& g) {
  using Space = typename Sim::space_type;
  using vec = typename Sim::vec;
  const auto& v = sim.particles().velocities();
  const auto& w = sim.particles().omegas();
  contact::pair_kinematics<Space> k;
  k.v_rel = (v[j] + geom::rotational_velocity<Space>(w[j], vec(-g.lever_j * g.normal))) -
            (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
  k.omega_rel = w[j] - w[i];
  return k;
}

/// The box walls are clipped to: the given one, else the domain, else the particles'
/// bounding box grown by the largest radius.
template <class Sim>
box<typename Sim::space_type> wall_clip_box(
    const Sim& sim, const std::optional<box<typename Sim::space_type>>& clip) {
  using Space = typename Sim::space_type;
  if (clip) {
    if (!clip->valid())
      throw invalid_parameter("write_walls_vtp.clip.extent_min",
                              static_cast<double>(clip->extent().minCoeff()),
                              "> 0 (hi must exceed lo along every axis)");
    return *clip;
  }
  if (sim.domain().valid()) return sim.domain();
  const auto& p = sim.particles();
  box<Space> b;
  if (p.size() > 0) {
    b.lo = b.hi = p.positions()[0];
    for (const auto& x : p.positions()) {
      b.lo = b.lo.cwiseMin(x);
      b.hi = b.hi.cwiseMax(x);
    }
    b.lo.array() -= p.max_radius();
    b.hi.array() += p.max_radius();
  }
  if (!b.valid())
    throw invalid_parameter("write_walls_vtp.clip", 0,
                            "a box of positive extent: set a domain, add a particle, or pass a "
                            "clip box");
  return b;
}

/// The outline of wall \p w in box \p b: 2 points (2D) or 3 to 6 points in order (3D).
template <class Space, class Wall>
std::vector<typename Space::vec> wall_outline(const Wall& w, const box<Space>& b) {
  using vec = typename Space::vec;
  using S = typename Space::scalar;
  std::vector<vec> pts;
  const vec& n = w.normal;
  const vec c = S(0.5) * (b.lo + b.hi);
  const S half = S(0.5) * (b.hi - b.lo).norm();
  const vec centre = c - (c - w.point).dot(n) * n;
  if constexpr (Space::dim == 2) {
    const vec d(-n[1], n[0]);
    S t0 = -std::numeric_limits<S>::infinity(), t1 = std::numeric_limits<S>::infinity();
    bool hit = true;
    for (int k = 0; k < 2 && hit; ++k) {
      if (std::abs(d[k]) < S(1e-12)) {
        if (w.point[k] < b.lo[k] || w.point[k] > b.hi[k]) hit = false;
        continue;
      }
      const S a = (b.lo[k] - w.point[k]) / d[k], e = (b.hi[k] - w.point[k]) / d[k];
      t0 = std::max(t0, std::min(a, e));
      t1 = std::min(t1, std::max(a, e));
    }
    if (hit && t0 < t1) {
      pts.push_back(w.point + t0 * d);
      pts.push_back(w.point + t1 * d);
    } else {
      pts.push_back(centre - half * d);
      pts.push_back(centre + half * d);
    }
  } else {
    const vec a = std::abs(n[0]) < S(0.9) ? vec::UnitX() : vec::UnitY();
    const vec u = n.cross(a).normalized();
    const vec v = n.cross(u);
    const S tol = S(1e-9) * (b.hi - b.lo).norm();
    // Intersections of the plane with the 12 box edges.
    for (int axis = 0; axis < 3; ++axis) {
      const int p = (axis + 1) % 3, q = (axis + 2) % 3;
      for (int cp = 0; cp < 2; ++cp) {
        for (int cq = 0; cq < 2; ++cq) {
          vec e0, e1;
          e0[axis] = b.lo[axis];
          e1[axis] = b.hi[axis];
          e0[p] = e1[p] = cp ? b.hi[p] : b.lo[p];
          e0[q] = e1[q] = cq ? b.hi[q] : b.lo[q];
          const S d0 = (e0 - w.point).dot(n), d1 = (e1 - w.point).dot(n);
          if ((d0 > 0 && d1 > 0) || (d0 < 0 && d1 < 0) || d0 == d1) continue;
          const vec x = e0 + (d0 / (d0 - d1)) * (e1 - e0);
          bool dup = false;
          for (const auto& y : pts) dup = dup || (x - y).norm() <= tol;
          if (!dup) pts.push_back(x);
        }
      }
    }
    if (pts.size() >= 3) {
      vec m = vec::Zero();
      for (const auto& y : pts) m += y;
      m /= static_cast<S>(pts.size());
      std::sort(pts.begin(), pts.end(), [&](const vec& p1, const vec& p2) {
        return std::atan2((p1 - m).dot(v), (p1 - m).dot(u)) <
               std::atan2((p2 - m).dot(v), (p2 - m).dot(u));
      });
    } else {
      pts.clear();
      pts.push_back(centre - half * u - half * v);
      pts.push_back(centre + half * u - half * v);
      pts.push_back(centre + half * u + half * v);
      pts.push_back(centre - half * u + half * v);
    }
  }
  return pts;
}

}  // namespace detail

/// Writes the particles of \p sim to a .vtp file (see the file comment for the arrays).
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_particles_vtp(const Sim& sim, const std::filesystem::path& path,
                         const vtk_options& options = {}) {
  using S = typename Sim::scalar;
  const auto& p = sim.particles();
  const std::size_t n = p.size();
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz, vel, angv, force, torque;
  xyz.reserve(3 * n);
  vel.reserve(3 * n);
  angv.reserve(3 * n);
  force.reserve(3 * n);
  torque.reserve(3 * n);
  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t s = 0; s < n; ++s) {
    detail::push3(xyz, p.positions()[s]);
    detail::push3(vel, p.velocities()[s]);
    detail::push_angular(angv, p.omegas()[s]);
    detail::push3(force, p.forces()[s]);
    detail::push_angular(torque, p.torques()[s]);
    conn[s] = static_cast<std::int64_t>(s);
    offs[s] = static_cast<std::int64_t>(s + 1);
  }
  b.set_points(xyz);
  b.set_cells(detail::vtk_cells::verts, conn, offs);
  b.point_data("id", 1, std::vector<std::uint32_t>(p.ids().begin(), p.ids().end()));
  b.point_data("radius", 1, p.radii());
  b.point_data("mass", 1, p.masses());
  b.point_data("velocity", 3, vel);
  b.point_data("angular_velocity", 3, angv);
  b.point_data("force", 3, force);
  b.point_data("torque", 3, torque);
  if constexpr (Sim::dim == 2) {
    b.point_data("rotation_angle", 1, p.rotations());
  } else {
    std::vector<S> q;
    q.reserve(4 * n);
    for (const auto& r : p.rotations()) {
      q.push_back(r.w());
      q.push_back(r.x());
      q.push_back(r.y());
      q.push_back(r.z());
    }
    b.point_data("orientation", 4, q);
  }
  b.point_data("fixity", 1, p.fixities());
  b.set_active("radius", "velocity", "", "");
  b.write(path, options.encoding);
}

/// Writes the touching contacts (and, for a bonded law, the intact bonds) of \p sim to a
/// .vtp file (see the file comment for the arrays). Contacts are those of the contact store,
/// i.e. of the last detection rebuild; between rebuilds the Verlet skin guarantees that they
/// include every touching pair.
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_contacts_vtp(const Sim& sim, const std::filesystem::path& path,
                        const vtk_options& options = {}) {
  using S = typename Sim::scalar;
  using vec = typename Sim::vec;
  using Space = typename Sim::space_type;
  const auto& p = sim.particles();
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz;
  xyz.reserve(3 * p.size());
  for (const auto& x : p.positions()) detail::push3(xyz, x);
  b.set_points(xyz);

  std::vector<std::int64_t> conn, offs;
  std::vector<std::uint32_t> id_i, id_j;
  std::vector<S> fn, fs, force, normal, overlap, moment;
  std::vector<std::uint8_t> bonded;
  auto record = [&](slot_index i, slot_index j, const contact::pair_geometry<Space>& g,
                    const contact::pair_force<Space>& f, bool is_bond) {
    conn.push_back(i);
    conn.push_back(j);
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    id_i.push_back(p.ids()[i]);
    id_j.push_back(p.ids()[j]);
    const S f_n = f.force.dot(g.normal);
    fn.push_back(f_n);
    fs.push_back(vec(f.force - f_n * g.normal).norm());
    detail::push3(force, f.force);
    detail::push3(normal, g.normal);
    overlap.push_back(g.overlap);
    detail::push_angular(moment, f.moment);
    bonded.push_back(is_bond ? 1 : 0);
  };
  const auto& cs = sim.contacts();
  for (std::size_t c = 0; c < cs.size(); ++c) {
    if constexpr (Sim::has_bonds) {
      if (sim.bonds().find(cs.keys()[c]) != npos32) continue;  // written with its bond
    }
    const slot_index i = cs.slots_i()[c], j = cs.slots_j()[c];
    const auto g = sim.geometry(i, j);
    if (!(g.overlap > 0)) continue;
    const auto k = detail::pair_kinematics_of(sim, i, j, g);
    record(i, j, g, sim.law().contact(g, k, S(0), cs.state(c)).f, false);
  }
  if constexpr (Sim::has_bonds) {
    const auto& bs = sim.bonds();
    for (std::size_t q = 0; q < bs.size(); ++q) {
      const slot_index i = bs.slots_i()[q], j = bs.slots_j()[q];
      const auto g = sim.geometry(i, j);
      const auto k = detail::pair_kinematics_of(sim, i, j, g);
      const std::uint32_t c = cs.find(bs.keys()[q]);
      const typename Sim::contact_state st =
          c != npos32 ? cs.state(c) : typename Sim::contact_state{};
      record(i, j, g, sim.law().bonded(g, k, S(0), st, bs.states()[q]).f, true);
    }
  }
  b.set_cells(detail::vtk_cells::lines, conn, offs);
  b.cell_data("id_i", 1, id_i);
  b.cell_data("id_j", 1, id_j);
  b.cell_data("normal_force", 1, fn);
  b.cell_data("shear_force", 1, fs);
  b.cell_data("force", 3, force);
  b.cell_data("normal", 3, normal);
  b.cell_data("overlap", 1, overlap);
  b.cell_data("moment", 3, moment);
  if constexpr (Sim::has_bonds) b.cell_data("bonded", 1, bonded);
  b.set_active("", "", "normal_force", "force");
  b.write(path, options.encoding);
}

/// Writes the walls of \p sim to a .vtp file, clipped to \p clip (default: the detection
/// domain, else the particles' bounding box). See the file comment for the arrays.
/// \throws invalid_parameter if no clip box of positive extent exists; io_error if the file
/// cannot be written.
template <class Sim>
requires(Sim::has_walls) void write_walls_vtp(
    const Sim& sim, const std::filesystem::path& path, const vtk_options& options = {},
    const std::optional<box<typename Sim::space_type>>& clip = std::nullopt) {
  using S = typename Sim::scalar;
  using Space = typename Sim::space_type;
  const auto& walls = sim.walls();
  const box<Space> bx = walls.empty() ? box<Space>{} : detail::wall_clip_box(sim, clip);
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz, normal, velocity, force, disp, stress, target;
  std::vector<std::uint32_t> index, contacts;
  std::vector<std::uint8_t> servo;
  std::vector<std::int64_t> conn, offs;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const auto& w = walls[k];
    for (const auto& x : detail::wall_outline<Space>(w, bx)) {
      conn.push_back(static_cast<std::int64_t>(xyz.size() / 3));
      detail::push3(xyz, x);
    }
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    index.push_back(static_cast<std::uint32_t>(k));
    detail::push3(normal, w.normal);
    detail::push3(velocity, w.velocity);
    detail::push3(force, w.force);
    detail::push3(disp, w.displacement);
    stress.push_back(w.stress());
    target.push_back(w.target_stress);
    contacts.push_back(w.contacts);
    servo.push_back(w.control == boundary::wall_control::servo ? 1 : 0);
  }
  b.set_points(xyz);
  b.set_cells(Sim::dim == 2 ? detail::vtk_cells::lines : detail::vtk_cells::polys, conn, offs);
  b.cell_data("wall", 1, index);
  b.cell_data("normal", 3, normal);
  b.cell_data("velocity", 3, velocity);
  b.cell_data("force", 3, force);
  b.cell_data("stress", 1, stress);
  b.cell_data("contacts", 1, contacts);
  b.cell_data("displacement", 3, disp);
  b.cell_data("servo", 1, servo);
  b.cell_data("target_stress", 1, target);
  b.set_active("", "", "stress", "force");
  b.write(path, options.encoding);
}

/// Writes the breaks of \p log with a step at most \p step (all of them by default) to a .vtp
/// file: one point and one vertex cell per break (see the file comment for the arrays), field
/// data `TimeValue` = \p time and `step` = \p step. A log without breaks gives a file of no
/// points, which ParaView opens as an empty data set.
/// \throws io_error if the file cannot be written.
template <class Space>
void write_cracks_vtp(const event_log<Space>& log, const std::filesystem::path& path, double time,
                      std::uint64_t step, const vtk_options& options = {}) {
  detail::vtp_builder b;
  b.set_time(time, step);
  std::vector<double> xyz, t, energy;
  std::vector<std::uint64_t> steps;
  std::vector<std::uint8_t> mode;
  std::vector<std::uint32_t> id_i, id_j;
  std::vector<std::int64_t> conn, offs;
  for (const auto& e : log.events()) {
    if (e.step > step) continue;
    conn.push_back(static_cast<std::int64_t>(steps.size()));
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    detail::push3(xyz, e.position);
    steps.push_back(e.step);
    t.push_back(e.time);
    mode.push_back(static_cast<std::uint8_t>(e.mode));
    id_i.push_back(e.id_i);
    id_j.push_back(e.id_j);
    energy.push_back(e.released_energy);
  }
  b.set_points(xyz);
  b.set_cells(detail::vtk_cells::verts, conn, offs);
  b.cell_data("step", 1, steps);
  b.cell_data("time", 1, t);
  b.cell_data("mode", 1, mode);
  b.cell_data("id_i", 1, id_i);
  b.cell_data("id_j", 1, id_j);
  b.cell_data("released_energy", 1, energy);
  b.set_active("", "", "mode", "");
  b.write(path, options.encoding);
}

/// What vtk_series writes.
struct vtk_series_options {
  vtk_options vtk{};      ///< encoding of the .vtp files
  bool particles = true;  ///< write particles_<step>.vtp and particles.pvd
  bool contacts = true;   ///< write contacts_<step>.vtp and contacts.pvd
  bool walls = true;      ///< write walls_<step>.vtp and walls.pvd (scenes with walls)
  bool cracks = true;     ///< write cracks_<step>.vtp and cracks.pvd (bonded laws)
  std::string prefix{};   ///< prefix of every file name (e.g. "settle_")
  bool resume = false;    ///< keep the data sets of existing collections (resumed run)
};

/// Snapshots of a scene in a folder: `<prefix>particles_<step>.vtp`, `<prefix>contacts_...`,
/// `<prefix>walls_...`, `<prefix>cracks_...` (bonded laws: the breaks so far; step zero-padded
/// to 10 digits) and one .pvd collection per kind.
class vtk_series {
 public:
  /// Writes into \p dir (created if missing).
  /// \throws io_error if the folder cannot be created.
  explicit vtk_series(std::filesystem::path dir, vtk_series_options options = {})
      : m_dir(std::move(dir)), m_options(std::move(options)),
        m_particles(m_dir / (m_options.prefix + "particles.pvd"), m_options.resume),
        m_contacts(m_dir / (m_options.prefix + "contacts.pvd"), m_options.resume),
        m_walls(m_dir / (m_options.prefix + "walls.pvd"), m_options.resume),
        m_cracks(m_dir / (m_options.prefix + "cracks.pvd"), m_options.resume) {
    std::error_code ec;
    std::filesystem::create_directories(m_dir, ec);
    if (ec)
      throw io_error("lithodem: cannot create output folder '" + m_dir.string() +
                     "': " + ec.message());
  }

  /// Writes one snapshot of \p sim and updates the collections.
  template <class Sim>
  void write(const Sim& sim) {
    const auto name = [&](const char* kind) { return file_name(kind, sim.step_count()); };
    if (m_options.particles) {
      const auto f = name("particles");
      write_particles_vtp(sim, f, m_options.vtk);
      m_particles.add(sim.time(), f);
    }
    if (m_options.contacts) {
      const auto f = name("contacts");
      write_contacts_vtp(sim, f, m_options.vtk);
      m_contacts.add(sim.time(), f);
    }
    if constexpr (Sim::has_walls) {
      if (m_options.walls) {
        const auto f = name("walls");
        write_walls_vtp(sim, f, m_options.vtk);
        m_walls.add(sim.time(), f);
      }
    }
    if constexpr (Sim::has_bonds) {
      if (m_options.cracks) {
        const auto f = name("cracks");
        write_cracks_vtp(sim.events(), f, static_cast<double>(sim.time()), sim.step_count(),
                         m_options.vtk);
        m_cracks.add(sim.time(), f);
      }
    }
    ++m_count;
  }

  /// Removes the snapshot of step \p step from every collection and deletes its files (a
  /// schedule that thins its snapshots as a run goes on).
  /// \throws io_error if a collection cannot be rewritten.
  void erase(std::uint64_t step) {
    for (auto [w, kind] : {std::pair{&m_particles, "particles"}, std::pair{&m_contacts, "contacts"},
                           std::pair{&m_walls, "walls"}, std::pair{&m_cracks, "cracks"}}) {
      std::error_code ec;
      const std::filesystem::path f = file_name(kind, step);
      std::filesystem::remove(f, ec);
      if (w->erase_file(f.filename().string()) > 0) w->write();
    }
  }

  /// The file of kind \p kind ("particles", "contacts", "walls", "cracks") at step \p step.
  std::filesystem::path file_name(const char* kind, std::uint64_t step) const {
    std::string s = std::to_string(step);
    if (s.size() < 10) s.insert(0, 10 - s.size(), '0');
    return m_dir / (m_options.prefix + kind + "_" + s + ".vtp");
  }

  /// Removes the snapshots later than \p time from the collections (resumed run).
  void drop_after(double time) {
    if (m_options.particles) m_particles.drop_after(time);
    if (m_options.contacts) m_contacts.drop_after(time);
    if (m_options.walls && std::filesystem::exists(m_walls.path())) m_walls.drop_after(time);
    if (m_options.cracks && std::filesystem::exists(m_cracks.path())) m_cracks.drop_after(time);
  }

  /// Number of snapshots written by this object.
  std::size_t snapshots() const noexcept { return m_count; }
  /// The output folder.
  const std::filesystem::path& directory() const noexcept { return m_dir; }
  /// The collections.
  const pvd_writer& particles_collection() const noexcept { return m_particles; }
  const pvd_writer& contacts_collection() const noexcept { return m_contacts; }
  const pvd_writer& walls_collection() const noexcept { return m_walls; }
  const pvd_writer& cracks_collection() const noexcept { return m_cracks; }

 private:
  std::filesystem::path m_dir;
  vtk_series_options m_options;
  pvd_writer m_particles, m_contacts, m_walls, m_cracks;
  std::size_t m_count = 0;
};

}  // namespace lithodem::io

#endif
// ---- end include/lithodem/io/vtk.hpp

// ---- begin include/lithodem/weathering/coefficient_file.hpp
/// \file coefficient_file.hpp
/// \brief Reading and writing a macro-micro coefficient set (Eqs. (5)-(10)) as a plain
/// key = value text file, so that a calibrated set drops into the weathering chain without a
/// JSON dependency in the library.
///
/// Format: one "key = value" per line; '#' starts a comment; blank lines are ignored. The keys
/// are the members of macro_micro_coefficients, all SI:
///   name, d50, modulus_c, modulus_q, modulus_p, poisson_a, poisson_b, poisson_c, tensile_c,
///   compressive_k0, compressive_k1, ratio_min, ratio_max;
/// and, optionally, strength_ratio_min and strength_ratio_max, the Rt/Rc range Eq. (9) was
/// fitted on (both or neither; a set without them loads with the range unknown).
/// Every required key appears exactly once, an optional one at most once; unknown keys are
/// errors (a misspelt key must not fall back on a default). write_coefficients() writes this format
/// with 17 significant digits, so that reading it back gives the same doubles.
#ifndef LITHODEM_WEATHERING_COEFFICIENT_FILE_HPP
#define LITHODEM_WEATHERING_COEFFICIENT_FILE_HPP

#include <array>
#include <charconv>
#include <fstream>
#include <istream>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

namespace lithodem::weathering {

/// The numeric members of macro_micro_coefficients with their file keys (the same names), for
/// readers and writers of other formats (the example program reads JSON with them).
inline auto coefficient_fields() {
  using C = macro_micro_coefficients;
  return std::array<std::pair<std::string_view, double C::*>, 12>{{
      {"d50", &C::d50},
      {"modulus_c", &C::modulus_c},
      {"modulus_q", &C::modulus_q},
      {"modulus_p", &C::modulus_p},
      {"poisson_a", &C::poisson_a},
      {"poisson_b", &C::poisson_b},
      {"poisson_c", &C::poisson_c},
      {"tensile_c", &C::tensile_c},
      {"compressive_k0", &C::compressive_k0},
      {"compressive_k1", &C::compressive_k1},
      {"ratio_min", &C::ratio_min},
      {"ratio_max", &C::ratio_max},
  }};
}

/// The optional numeric members with their file keys: the Rt/Rc range of Eq. (9), unknown (NaN)
/// when absent, so that sets written before it was recorded still load.
inline auto optional_coefficient_fields() {
  using C = macro_micro_coefficients;
  return std::array<std::pair<std::string_view, double C::*>, 2>{{
      {"strength_ratio_min", &C::strength_ratio_min},
      {"strength_ratio_max", &C::strength_ratio_max},
  }};
}

namespace detail {

inline std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace detail

/// Parses a coefficient set from a stream in the key = value format.
/// \param in     the text.
/// \param source where it came from (file name), for messages.
/// \throws io_error on a syntax error, an unknown, repeated or missing key;
///         invalid_parameter when a value is out of range.
inline macro_micro_coefficients read_coefficients(std::istream& in,
                                                  std::string_view source = "<stream>") {
  macro_micro_coefficients c;
  std::set<std::string, std::less<>> seen;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& what) {
    throw io_error("lithodem: coefficient file " + std::string(source) + ", line " +
                   std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view l = line;
    if (const auto h = l.find('#'); h != std::string_view::npos) l = l.substr(0, h);
    l = detail::trim(l);
    if (l.empty()) continue;
    const auto eq = l.find('=');
    if (eq == std::string_view::npos) fail("expected 'key = value', got '" + std::string(l) + "'");
    const std::string_view key = detail::trim(l.substr(0, eq));
    const std::string_view value = detail::trim(l.substr(eq + 1));
    if (key.empty() || value.empty()) fail("expected 'key = value', got '" + std::string(l) + "'");
    if (!seen.insert(std::string(key)).second) fail("key '" + std::string(key) + "' repeated");
    if (key == "name") {
      c.name = std::string(value);
      continue;
    }
    bool known = false;
    auto read_field = [&](std::string_view k, double macro_micro_coefficients::*member) {
      if (k != key) return;
      known = true;
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
      if (ec != std::errc() || ptr != value.data() + value.size())
        fail("value of '" + std::string(key) + "' is not a number: '" + std::string(value) + "'");
      c.*member = v;
    };
    for (const auto& [k, member] : coefficient_fields()) read_field(k, member);
    for (const auto& [k, member] : optional_coefficient_fields()) read_field(k, member);
    if (!known) fail("unknown key '" + std::string(key) + "'");
  }
  if (!seen.contains("name")) {
    line_no = 0;
    fail("missing key 'name'");
  }
  for (const auto& [k, member] : coefficient_fields()) {
    if (!seen.contains(k)) {
      line_no = 0;
      fail("missing key '" + std::string(k) + "'");
    }
  }
  c.validate();
  return c;
}

/// Parses a coefficient set from text (see read_coefficients).
inline macro_micro_coefficients parse_coefficients(std::string_view text,
                                                   std::string_view source = "<string>") {
  std::istringstream in{std::string(text)};
  return read_coefficients(in, source);
}

/// Loads a coefficient set from a file (see read_coefficients).
/// \throws io_error when the file cannot be opened or parsed.
inline macro_micro_coefficients load_coefficients(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw io_error("lithodem: cannot open coefficient file '" + path + "'");
  return read_coefficients(in, path);
}

/// Writes a coefficient set in the key = value format. Numbers are written in the shortest form
/// that reads back to the same double (std::to_chars), so write -> read is exact. The Rt/Rc
/// range is written when the set has one.
inline void write_coefficients(std::ostream& out, const macro_micro_coefficients& c) {
  std::string s =
      "# lithodem macro-micro coefficient set, Eqs. (5)-(10); SI, 2D per 1 m thickness\n";
  s += "name = " + c.name + "\n";
  for (const auto& [k, member] : coefficient_fields()) {
    std::array<char, 64> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), c.*member);
    s += std::string(k) + " = " + std::string(buf.data(), r.ptr) + "\n";
  }
  if (c.has_strength_ratio_range()) {
    for (const auto& [k, member] : optional_coefficient_fields()) {
      std::array<char, 64> buf{};
      const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), c.*member);
      s += std::string(k) + " = " + std::string(buf.data(), r.ptr) + "\n";
    }
  }
  out << s;
}

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/coefficient_file.hpp
// ---- begin include/lithodem/weathering/fitting.hpp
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
// ---- end include/lithodem/weathering/fitting.hpp
// ---- begin include/lithodem/weathering/printed_micro_laws.hpp
/// \file printed_micro_laws.hpp
/// \brief The micro laws (11)-(14) exactly as printed in the seed paper, kept only to compare
/// them with the laws lithodem derives (micro_laws.hpp) and to locate the printed constant that
/// does not follow from Eqs. (1)-(10).
///
/// Nothing in the chain uses these numbers. Printed forms (t in ka; units per the one consistent
/// reading, docs/weathering.md):
///   (11) Rt = 1716.6 d50^2 sigma_t0 e^{-0.0643 t}                    (sigma_t0 in Pa, Rt in N)
///   (12) ks/kn = (5.9 - 0.0583 t)/(8.376 + 0.2154 t)
///   (13) kn = d50 E0 e^{-0.066 t}(ks/kn - 0.259)/(5.993e-13 (ks/kn - 0.277))   (E0 in GPa)
///   (14) Rt/Rc = exp(6.826 - 1.499 sigma_c0 e^{-0.0404 t}/(sigma_t0 e^{-0.0643 t}))
#ifndef LITHODEM_WEATHERING_PRINTED_MICRO_LAWS_HPP
#define LITHODEM_WEATHERING_PRINTED_MICRO_LAWS_HPP

#include <cmath>
#include <string_view>
#include <vector>

namespace lithodem::weathering::printed {

/// The printed constants of (11)-(14) in the struct of the derived closed forms, converted to
/// SI (rates per s; kn_coefficient with E in Pa). rt_coefficient is 1716.6 d50^2 for d50 in m.
inline derived_micro_constants micro_law_constants(double d50 = 0.0013) {
  derived_micro_constants p;
  p.rt_coefficient = 1716.6 * d50 * d50;      // Eq. (11)
  p.tensile_rate = 0.0643 / units::ka;        // Eqs. (11), (14)
  p.ratio_a = 5.9;                            // Eq. (12)
  p.ratio_b = 0.0583 / units::ka;             // Eq. (12)
  p.ratio_c = 8.376;                          // Eq. (12)
  p.ratio_d = 0.2154 / units::ka;             // Eq. (12)
  p.kn_coefficient = 5.993e-13 * units::GPa;  // Eq. (13), E0 printed in GPa
  p.modulus_rate = 0.066 / units::ka;         // Eq. (13)
  p.kn_zero = 0.259;                          // Eq. (13)
  p.kn_pole = 0.277;                          // Eq. (13)
  p.strength_offset = 6.826;                  // Eq. (14)
  p.strength_factor = 1.499;                  // Eq. (14)
  p.compressive_rate = 0.0404 / units::ka;    // Eq. (14)
  return p;
}

/// One printed constant beside the value derived from Eqs. (1)-(10), both in the printed units.
struct constant_comparison {
  std::string_view equation;  ///< "(12)"
  std::string_view symbol;    ///< which constant, e.g. "denominator slope (1/ka)"
  double printed = 0.0;       ///< as printed
  double derived = 0.0;       ///< derived, in the printed units and normalisation
  double resolution = 0.0;    ///< half a unit in the last printed digit: the rounding allowance
  /// True when the derived value rounds to the printed one.
  bool agrees() const noexcept { return std::abs(derived - printed) <= resolution; }
};

/// Every printed constant of (11)-(14) against its derived counterpart. (12) is defined up to a
/// common factor of numerator and denominator; the derived one is scaled so that its numerator
/// constant equals the printed 5.9 (the paper multiplied both by 10).
inline std::vector<constant_comparison> compare_with_derived(const derived_micro_constants& d,
                                                             double d50) {
  const double s12 = 5.9 / d.ratio_a;
  const double ka = units::ka;
  return {
      {"(11)", "coefficient of d50^2", 1716.6, d.rt_coefficient / (d50 * d50), 0.05},
      {"(11)", "rate (1/ka)", 0.0643, d.tensile_rate * ka, 0.00005},
      {"(12)", "numerator constant", 5.9, s12 * d.ratio_a, 0.05},
      {"(12)", "numerator slope (1/ka)", 0.0583, s12 * d.ratio_b * ka, 0.00005},
      {"(12)", "denominator constant", 8.376, s12 * d.ratio_c, 0.0005},
      {"(12)", "denominator slope (1/ka)", 0.2154, s12 * d.ratio_d * ka, 0.00005},
      {"(13)", "coefficient (GPa m per N/m)", 5.993e-13, d.kn_coefficient / units::GPa, 0.0005e-13},
      {"(13)", "rate (1/ka)", 0.066, d.modulus_rate * ka, 0.0005},
      {"(13)", "zero of kn (ks/kn)", 0.259, d.kn_zero, 0.0005},
      {"(13)", "pole of kn (ks/kn)", 0.277, d.kn_pole, 0.0005},
      {"(14)", "offset", 6.826, d.strength_offset, 0.0005},
      {"(14)", "factor of sigma_c/sigma_t", 1.499, d.strength_factor, 0.0005},
      {"(14)", "compressive rate (1/ka)", 0.0404, d.compressive_rate * ka, 0.00005},
      {"(14)", "tensile rate (1/ka)", 0.0643, d.tensile_rate * ka, 0.00005},
  };
}

}  // namespace lithodem::weathering::printed

#endif
// ---- end include/lithodem/weathering/printed_micro_laws.hpp
// ---- begin include/lithodem/weathering/time_estimate.hpp
/// \file time_estimate.hpp
/// \brief Weathering time of a graded sample, estimated by inverting the strength laws (1) and
/// (2): how the paper dates Table 2's basalt grades ("Estimated weathering time").
///
/// Each strength gives its own time (t_c from sigma_c, t_t from sigma_t); the paper reports one
/// "adjusted" value that "fits both curves" without saying how. Two combinations are offered:
/// the mean of t_c and t_t, and the joint least-squares time minimising
/// (law_c(t) - sigma_c/sigma_c0)^2 + (law_t(t) - sigma_t/sigma_t0)^2. For decreasing laws the
/// latter always lies between t_c and t_t.
#ifndef LITHODEM_WEATHERING_TIME_ESTIMATE_HPP
#define LITHODEM_WEATHERING_TIME_ESTIMATE_HPP

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <limits>

namespace lithodem::weathering {

/// Weathering-time estimates of one sample (s).
struct weathering_time_estimate {
  double from_compressive = 0.0;  ///< t_c: Eq. (1) inverted at sigma_c/sigma_c0
  double from_tensile = 0.0;      ///< t_t: Eq. (2) inverted at sigma_t/sigma_t0
  double mean = 0.0;              ///< (t_c + t_t)/2
  double least_squares = 0.0;     ///< joint least-squares time (relative precision ~1e-8)
  /// True when an estimate lies outside the validity of a law, i.e. the laws were extrapolated
  /// (the paper dates BW3 and BW4 at 50 and 95 ka with laws fitted to data up to 40 ka).
  bool extrapolated = false;
};

/// Estimates the weathering time of a sample from its normalised strengths.
/// \param sigma_c_ratio sigma_c/sigma_c0, finite and > 0.
/// \param sigma_t_ratio sigma_t/sigma_t0, finite and > 0.
/// \param compressive   the compressive-strength law (Eq. (1) in the paper).
/// \param tensile       the tensile-strength law (Eq. (2) in the paper).
template <macro_law Compressive, macro_law Tensile>
weathering_time_estimate estimate_weathering_time(double sigma_c_ratio, double sigma_t_ratio,
                                                  const Compressive& compressive,
                                                  const Tensile& tensile) {
  check::positive("sigma_c/sigma_c0", sigma_c_ratio);
  check::positive("sigma_t/sigma_t0", sigma_t_ratio);
  weathering_time_estimate e;
  e.from_compressive = compressive.time_at(sigma_c_ratio);
  e.from_tensile = tensile.time_at(sigma_t_ratio);
  check::finite("weathering time from sigma_c (s)", e.from_compressive);
  check::finite("weathering time from sigma_t (s)", e.from_tensile);
  e.mean = 0.5 * (e.from_compressive + e.from_tensile);
  const double lo = std::min(e.from_compressive, e.from_tensile);
  const double hi = std::max(e.from_compressive, e.from_tensile);
  if (lo == hi) {
    e.least_squares = lo;
  } else {
    // Each term vanishes at its own inversion and both laws decrease, so the joint minimum is
    // bracketed by [lo, hi] (outside, both residuals push the same way).
    auto ss = [&](double t) {
      const double rc = compressive.extrapolate(t) - sigma_c_ratio;
      const double rt = tensile.extrapolate(t) - sigma_t_ratio;
      return rc * rc + rt * rt;
    };
    e.least_squares =
        boost::math::tools::brent_find_minima(ss, lo, hi, std::numeric_limits<double>::digits)
            .first;
  }
  for (double t : {e.from_compressive, e.from_tensile, e.mean, e.least_squares}) {
    if (!compressive.validity().contains(t) || !tensile.validity().contains(t))
      e.extrapolated = true;
  }
  return e;
}

/// The same with the paper's Eqs. (1) and (2).
inline weathering_time_estimate estimate_weathering_time(double sigma_c_ratio,
                                                         double sigma_t_ratio) {
  return estimate_weathering_time(sigma_c_ratio, sigma_t_ratio, paper::eq1_compressive_strength(),
                                  paper::eq2_tensile_strength());
}

}  // namespace lithodem::weathering

#endif
// ---- end include/lithodem/weathering/time_estimate.hpp

#endif
// ---- end include/lithodem/lithodem.hpp
