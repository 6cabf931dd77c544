// What every example program shares at its boundary with the shell: one table of exit
// statuses, one `main` wrapper that turns every exception into a message and a status, the
// `--version` flag, the `--config FILE` option and the config.toml a run leaves in its output
// folder, and the interrupt flag that SIGINT and SIGTERM raise (docs/reliability.md, "Exit
// statuses" and "Interrupts"; README.md, "Configuration files").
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
#include <fstream>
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

/// Adds --config FILE to \p app (CLI11's TOML reader; INI works too): the options in FILE are
/// read as if given on the command line, and options on the command line win over them. Idempotent.
inline void add_config(CLI::App& app) {
  if (app.get_config_ptr() != nullptr) return;
  app.set_config("--config", "",
                 "read the options from this TOML file (e.g. the config.toml of an earlier run; "
                 "options given on the command line win)");
  // A misspelt or foreign key in the file is an error, not silently ignored (CLI11's default).
  app.allow_config_extras(CLI::config_extras_mode::error);
}

namespace detail {
// config_to_str(default_also) writes an option that has no default and was not given as
// name="" (with its comment lines before it); read back, "" is a value: an empty file name
// or a number that does not parse. Drops those blocks, and the run-control options (resume,
// overwrite, the stop-after test hooks); blocks are separated by blank lines.
inline std::string without_unset_options(const CLI::App& app, const std::string& text) {
  std::string out, block;
  auto flush = [&] {
    const auto nl = block.find_last_of('\n', block.size() >= 2 ? block.size() - 2 : 0);
    const std::string last = block.substr(nl == std::string::npos ? 0 : nl + 1);
    bool drop = false;
    // Run-control options say how this folder was produced, not what the run is: a replay into
    // a new folder must not resume, overwrite or stop early because this one did.
    if (const auto eq = last.find('='); eq != std::string::npos) {
      const std::string key = last.substr(0, eq);
      drop = key == "resume" || key == "overwrite" || key == "stop-after-runs" ||
             key == "stop-after-steps";
    }
    if (const auto eq = last.find("=\"\"\n");
        !drop && eq != std::string::npos && eq + 4 == last.size()) {
      const CLI::Option* opt = app.get_option_no_throw("--" + last.substr(0, eq));
      drop = opt != nullptr && opt->count() == 0;
    }
    if (!drop) out += block;
    block.clear();
  };
  std::size_t at = 0;
  while (at < text.size()) {
    const auto nl = text.find('\n', at);
    const std::string line = text.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    at = nl == std::string::npos ? text.size() : nl + 1;
    if (line.empty()) {
      if (!block.empty()) flush();
      out += '\n';
    } else {
      block += line + '\n';
    }
  }
  if (!block.empty()) flush();
  return out;
}
}  // namespace detail

/// The file name of the configuration a program writes into its output folder.
inline constexpr std::string_view config_file_name = "config.toml";

/// Writes \p dir/config.toml: the effective options of the run, defaults included, as TOML that
/// --config reads back (CLI11's config_to_str), after comment lines with the program, the
/// lithodem version and the commit it was built from. `PROGRAM --config DIR/config.toml --out
/// NEW` repeats the run into NEW. Call it once the output folder is prepared, before the run.
/// \throws lithodem::io_error if the file cannot be written.
inline void write_config(const CLI::App& app, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const std::string name = fs::path(app.get_name()).filename().string();
  const fs::path path = dir / config_file_name;
  std::ofstream f(path, std::ios::trunc);
  if (!f) throw lithodem::io_error("lithodem: cannot open '" + path.string() + "' for writing");
  f << "# " << version_line(name) << "\n"
    << "# lithodem_version = \"" << lithodem::version_string << "\"\n"
    << "# git_commit = \"" << LITHODEM_GIT_COMMIT << "\"\n"
    << "# The effective options of this run. Repeat it with\n"
    << "#   " << name << " --config " << path.string() << " --out NEW_FOLDER\n\n"
    << detail::without_unset_options(app, app.config_to_str(true, true));
  f.flush();
  if (!f) throw lithodem::io_error("lithodem: writing '" + path.string() + "' failed");
}

/// The Python a program's plot hint names: Debian's /usr/bin/python3 when python3-matplotlib
/// is installed for it (what tools/install-deps installs), since the python3 first on PATH (a
/// pyenv or venv one) often lacks matplotlib; otherwise plain python3.
inline std::string plot_python() {
  std::error_code ec;
  if (std::filesystem::exists("/usr/bin/python3", ec) &&
      std::filesystem::exists("/usr/lib/python3/dist-packages/matplotlib/__init__.py", ec))
    return "/usr/bin/python3";
  return "python3";
}

/// Runs a program: parses \p app, calls \p body (which returns an exit_status or int), and maps
/// every exception to a message on stderr, prefixed with the program's name, and to the status
/// of the table. Never lets an exception escape main. Every program gets --config FILE here
/// (add_config()); an unreadable FILE or one with an unknown option is a usage error (status 2)
/// naming it. It installs no signal handler: a program
/// that can save on an interrupt calls install_interrupt_handlers() where it starts to check
/// interrupt_requested(), so that Ctrl-C keeps ending every other program (or phase) at once.
template <class Body>
int run_main(std::string_view name, CLI::App& app, int argc, char** argv, Body&& body) {
  const std::string who(name);
  try {
    add_config(app);
    try {
      app.parse(argc, argv);
    } catch (const CLI::Success& e) {  // --help, --version
      app.exit(e);
      return code(exit_status::ok);
    } catch (const CLI::FileError& e) {  // --config FILE missing or unreadable
      std::cerr << who << ": --config: " << e.what() << '\n';
      return code(exit_status::usage_error);
    } catch (const CLI::ConfigError& e) {  // --config FILE with an unknown option or bad syntax
      std::cerr << who << ": --config: " << e.what() << "\n(run " << who
                << " --help for the options)\n";
      return code(exit_status::usage_error);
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
