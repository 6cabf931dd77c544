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

#include <lithodem/core/error.hpp>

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
