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
#include <lithodem/core/error.hpp>
#include <lithodem/core/units.hpp>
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
