// What every example program shares at its boundary with the shell: one table of exit
// statuses, one `main` wrapper that turns every exception into a message and a status, the
// `--version` flag, and the interrupt flag that SIGINT and SIGTERM raise (docs/reliability.md,
// "Exit statuses" and "Interrupts").
#ifndef LITHODEM_EXAMPLES_PROGRAM_HPP
#define LITHODEM_EXAMPLES_PROGRAM_HPP

#include "lithodem_include.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <csignal>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>

#ifndef LITHODEM_GIT_COMMIT
#define LITHODEM_GIT_COMMIT "unknown"
#endif

namespace program {

/// Exit statuses of every lithodem program (docs/reliability.md, "Exit statuses").
enum class exit_status : int {
  ok = 0,              ///< finished; results written
  runtime_error = 1,   ///< the run failed: a lithodem error, a file, memory, any exception
  usage_error = 2,     ///< the command line or a configuration file is wrong; nothing ran
  interrupted = 3,     ///< SIGINT/SIGTERM: stopped after a step, checkpoint and results saved
  resume_refused = 4,  ///< a checkpoint does not match the options or is damaged; nothing ran
};

/// The numeric status of \p s, for `return` from main.
constexpr int code(exit_status s) noexcept { return static_cast<int>(s); }

/// A bad option value or combination found after CLI11 parsed the command line.
class usage_error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A resume that the saved run does not allow (other physics, damaged companion files).
class resume_refused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown by a program once it has saved what an interrupt leaves (checkpoint, results so far).
class interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
// Written by the signal handler: lock-free atomics are async-signal-safe.
inline std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" inline void on_signal(int sig) {
  if (g_signal.exchange(sig) != 0) {
    // A second signal while the first is handled: the user wants out now.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}
}  // namespace detail

/// Routes SIGINT and SIGTERM to interrupt_requested(): the first asks the run to stop after
/// its current step and save; a second ends the process at once (default action). Idempotent.
inline void install_interrupt_handlers() {
  std::signal(SIGINT, detail::on_signal);
  std::signal(SIGTERM, detail::on_signal);
}

/// True once SIGINT or SIGTERM arrived.
inline bool interrupt_requested() noexcept { return detail::g_signal.load() != 0; }

/// The signal that arrived (0 when none).
inline int interrupt_signal() noexcept { return detail::g_signal.load(); }

/// "SIGINT"/"SIGTERM" for messages.
inline std::string signal_name(int sig) {
  if (sig == SIGINT) return "SIGINT";
  if (sig == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(sig);
}

/// The version line every program prints for --version.
inline std::string version_line(std::string_view name) {
  return std::string(name) + " (lithodem " + lithodem::version_string + ", commit " +
         LITHODEM_GIT_COMMIT + ")";
}

/// Adds --version to \p app.
inline void add_version(CLI::App& app, std::string_view name) {
  app.set_version_flag("--version", version_line(name), "print the version and exit");
}

/// Runs a program: parses \p app, calls \p body (which returns an exit_status or int), and maps
/// every exception to a message on stderr, prefixed with the program's name, and to the status
/// of the table. Never lets an exception escape main. It installs no signal handler: a program
/// that can save on an interrupt calls install_interrupt_handlers() where it starts to check
/// interrupt_requested(), so that Ctrl-C keeps ending every other program (or phase) at once.
template <class Body>
int run_main(std::string_view name, CLI::App& app, int argc, char** argv, Body&& body) {
  const std::string who(name);
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version
      app.exit(e);
      return code(exit_status::ok);
    } catch (const CLI::ParseError& e) {
      std::cerr << who << ": " << e.what() << "\n(run " << who << " --help for the options)\n";
      return code(exit_status::usage_error);
    }
    const auto r = body();
    if constexpr (std::is_same_v<std::decay_t<decltype(r)>, exit_status>) return code(r);
    else return static_cast<int>(r);
  } catch (const usage_error& e) {
    std::cerr << who << ": " << e.what() << "\n(run " << who << " --help for the options)\n";
    return code(exit_status::usage_error);
  } catch (const resume_refused& e) {
    std::cerr << who << ": resume refused: " << e.what() << '\n';
    return code(exit_status::resume_refused);
  } catch (const interrupted& e) {
    std::cerr << who << ": " << e.what() << '\n';
    return code(exit_status::interrupted);
  } catch (const lithodem::error& e) {
    std::cerr << who << ": " << e.what() << '\n';
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << who << ": file system: " << e.what() << '\n';
  } catch (const nlohmann::json::exception& e) {
    std::cerr << who << ": JSON: " << e.what() << '\n';
  } catch (const std::bad_alloc&) {
    std::cerr << who << ": out of memory\n";
  } catch (const std::exception& e) {
    std::cerr << who << ": " << e.what() << '\n';
  } catch (...) {
    std::cerr << who << ": unknown exception\n";
  }
  return code(exit_status::runtime_error);
}

/// A count option read as a signed integer (so that "-5" is an error, not 2^64 - 5), checked to
/// lie in [lo, hi]. \throws usage_error naming the option, its value and the range.
inline std::uint64_t checked_count(std::string_view option, long long value, long long lo,
                                   long long hi) {
  if (value < lo || value > hi)
    throw usage_error(std::string(option) + " = " + std::to_string(value) + ": valid range is [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<std::uint64_t>(value);
}

/// The most threads a program accepts: more than this is a typing error, not a machine.
inline constexpr int max_threads = 1024;

}  // namespace program

#endif
