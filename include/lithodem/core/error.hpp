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
