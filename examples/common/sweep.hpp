// What the sweep programs (weathering_series, calibrate) share to run many independent DEM runs
// so that nothing finished is lost: a manifest of the options that define the sweep, a
// registry of finished runs that grows one complete line per run, atomic writes of every
// file, interrupt checks between the steps of a run, and the spreading of the runs over
// threads and, when built with MPI, over MPI ranks (docs/sweeps.md).
//
// A sweep is a list of runs, each described by a JSON "spec"; a run function turns a spec into
// a JSON result and the files the run writes. Rank 0 (the one process without MPI) commits each
// finished run at once: its files are written (temporary name, then renamed), then one line
// {"index", "key", "result"} is appended to OUT/sweep_runs.jsonl and flushed. A restarted sweep
// (--resume) reads that registry and takes the saved result of every run whose spec is the
// same; only the others run. Results always pass through their JSON text, also in an
// uninterrupted run, so that a restored result and a fresh one are the same bits.
#ifndef LITHODEM_EXAMPLES_SWEEP_HPP
#define LITHODEM_EXAMPLES_SWEEP_HPP

#include "program.hpp"
#include "program_checks.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#ifndef LITHODEM_WITH_MPI
#define LITHODEM_WITH_MPI 0
#endif
#include <unistd.h>
#if LITHODEM_WITH_MPI
#include <mpi.h>
#endif

namespace sweep {

namespace fs = std::filesystem;
using json = nlohmann::json;

// ------------------------------------------------------------------ numbers and files

/// \p v as JSON: a number when finite, else "nan", "inf" or "-inf" (JSON has no NaN, and
/// nlohmann::json would write null). Finite numbers are written in the shortest form that reads
/// back to the same double.
inline json number(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

/// The double of a value written by number(). \throws lithodem::io_error for anything else.
inline double to_double(const json& j) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  throw lithodem::io_error("sweep: expected a number, got " + j.dump());
}

/// The whole content of \p path. \throws lithodem::io_error naming the file.
inline std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw lithodem::io_error("sweep: cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes \p content to \p path atomically: into "<path>.tmp", flushed, then renamed over
/// \p path, so that a kill leaves the old file or the new one, never half of one.
/// \throws lithodem::io_error naming the file and the system's reason.
inline void write_file_atomic(const fs::path& path, std::string_view content) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    if (!o) throw lithodem::io_error("sweep: cannot open '" + tmp.string() + "' for writing");
    o.write(content.data(), static_cast<std::streamsize>(content.size()));
    o.flush();
    if (!o) throw lithodem::io_error("sweep: writing '" + tmp.string() + "' failed");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw lithodem::io_error("sweep: cannot move '" + tmp.string() + "' to '" + path.string() +
                             "': " + ec.message());
}

// ------------------------------------------------------------------ manifest

/// The options that define a sweep's physics and its list of runs (not how it runs: --jobs,
/// ranks, --out), as text, in the order added. A restart must give the same values.
class options {
 public:
  void add(const std::string& name, const std::string& value) { m_items.emplace_back(name, value); }
  void add(const std::string& name, const char* value) { add(name, std::string(value)); }
  void add(const std::string& name, bool value) {
    add(name, std::string(value ? "true" : "false"));
  }
  void add(const std::string& name, double value) { add(name, text(value)); }
  void add(const std::string& name, std::uint64_t value) { add(name, std::to_string(value)); }
  void add(const std::string& name, const std::vector<double>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) s += ',';
      s += text(v[i]);
    }
    add(name, s);
  }
  void add(const std::string& name, const std::vector<std::string>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) s += ',';
      s += v[i];
    }
    add(name, s);
  }
  const std::vector<std::pair<std::string, std::string>>& items() const noexcept { return m_items; }

  /// Every bit of \p v ("%.17g").
  static std::string text(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
  }

 private:
  std::vector<std::pair<std::string, std::string>> m_items;
};

/// Name of the manifest in the output folder.
inline constexpr const char* manifest_name = "sweep.json";
/// Name of the registry of finished runs in the output folder.
inline constexpr const char* registry_name = "sweep_runs.jsonl";

/// Adds --resume and the --stop-after-runs test hook, the same in every sweep program;
/// \p what names the sweep in the help ("sweep", "study").
inline void add_resume_options(CLI::App& app, bool& resume, long long& stop_after_runs,
                               const std::string& what) {
  app.add_flag("--resume", resume,
               "continue the interrupted " + what +
                   " in --out (the same options): finished runs are kept, the others run");
  app.add_option("--stop-after-runs", stop_after_runs,
                 "test hook: stop as an interrupt does once this many runs are finished")
      ->check(program::count_in(0, std::numeric_limits<long long>::max()))
      ->group("Test hooks");
}

/// Refuses --resume together with --overwrite. \throws program::usage_error.
inline void refuse_resume_and_overwrite(bool resume, bool overwrite, const std::string& what) {
  if (resume && overwrite)
    throw program::usage_error("--resume and --overwrite: give one (--resume continues the " +
                               what + " in --out, --overwrite replaces it)");
}

/// Refuses an --out that holds a sweep (its manifest) when neither --resume nor --overwrite
/// says what to do with it. \throws program::usage_error.
inline void refuse_unclaimed_sweep(const std::string& out, bool resume, bool overwrite) {
  if (!resume && !overwrite && fs::exists(fs::path(out) / manifest_name))
    throw program::usage_error("--out = '" + out + "' already holds the results of a run (" +
                               (fs::path(out) / manifest_name).string() +
                               "): --resume continues it, --overwrite replaces it, or give a "
                               "new folder");
}

/// Writes the manifest of \p program with \p opts into \p out (atomically).
inline void write_manifest(const fs::path& out, std::string_view program, const options& opts) {
  nlohmann::ordered_json j;
  j["program"] = program;
  j["lithodem"] = lithodem::version_string;
  j["options"] = nlohmann::ordered_json::object();
  for (const auto& [k, v] : opts.items()) j["options"][k] = v;
  write_file_atomic(out / manifest_name, j.dump(2) + "\n");
}

/// Checks that the sweep in \p out was started by \p program with the options \p opts.
/// \throws program::resume_refused naming the first option that differs and both values, or the
/// manifest if it cannot be read.
inline void check_manifest(const fs::path& out, std::string_view program, const options& opts) {
  const fs::path file = out / manifest_name;
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const std::exception& e) {
    throw program::resume_refused("the manifest '" + file.string() +
                                  "' cannot be read: " + e.what());
  }
  const std::string saved_program = j.value("program", std::string());
  if (saved_program != program)
    throw program::resume_refused("'" + file.string() + "' is a sweep of '" + saved_program +
                                  "', not of '" + std::string(program) + "'");
  const json saved = j.value("options", json::object());
  for (const auto& [k, v] : opts.items()) {
    if (!saved.contains(k))
      throw program::resume_refused(k + ": this run gives '" + v + "', the sweep in '" +
                                    out.string() + "' has no value for it");
    const std::string s = saved.at(k).get<std::string>();
    if (s != v)
      throw program::resume_refused(k + ": this run gives '" + v + "', the sweep in '" +
                                    out.string() + "' was started with '" + s + "'");
  }
  for (const auto& [k, v] : saved.items()) {
    bool known = false;
    for (const auto& item : opts.items()) known = known || item.first == k;
    if (!known)
      throw program::resume_refused(k + ": the sweep in '" + out.string() + "' was started with '" +
                                    v.get<std::string>() + "', this run has no such option");
  }
}

// ------------------------------------------------------------------ registry of finished runs

/// The finished runs of a sweep: OUT/sweep_runs.jsonl, one JSON object per line
/// {"index": i, "key": the run's spec, "result": ...}, appended and flushed as each run is
/// committed. A line cut by a kill can only be the last one; it is dropped when the registry is
/// read again.
class registry {
 public:
  struct entry {
    std::string key;
    json result;
  };

  /// Opens the registry of \p out: a new, empty one, or (\p resume) the saved one, which is then
  /// rewritten without a cut last line before lines are appended.
  /// \throws program::resume_refused for a damaged line that is not the last one.
  void open(const fs::path& out, bool resume) {
    m_path = out / registry_name;
    m_done.clear();
    if (resume && fs::exists(m_path)) {
      const std::string text = read_file(m_path);
      std::vector<std::string> lines;
      std::size_t pos = 0;
      while (pos < text.size()) {
        const std::size_t nl = text.find('\n', pos);
        if (nl == std::string::npos) break;  // a last line without its newline: cut by a kill
        lines.push_back(text.substr(pos, nl - pos));
        pos = nl + 1;
      }
      std::string kept;
      for (std::size_t n = 0; n < lines.size(); ++n) {
        try {
          const json j = json::parse(lines[n]);
          m_done[j.at("index").get<std::size_t>()] = {j.at("key").get<std::string>(),
                                                      j.at("result")};
          kept += lines[n] + '\n';
        } catch (const json::exception& e) {
          if (n + 1 == lines.size()) break;
          throw program::resume_refused("'" + m_path.string() + "', line " + std::to_string(n + 1) +
                                        ": not a finished run (" + e.what() + ")");
        }
      }
      write_file_atomic(m_path, kept);
    } else {
      write_file_atomic(m_path, "");
    }
    m_out.open(m_path, std::ios::binary | std::ios::app);
    if (!m_out) throw lithodem::io_error("sweep: cannot open '" + m_path.string() + "'");
  }

  /// The saved run \p index, or nullptr.
  const entry* find(std::size_t index) const {
    const auto it = m_done.find(index);
    return it == m_done.end() ? nullptr : &it->second;
  }

  /// Appends the finished run \p index (one complete line, flushed).
  /// \throws lithodem::io_error if the line cannot be written.
  void append(std::size_t index, const std::string& key, const json& result) {
    json j;
    j["index"] = index;
    j["key"] = key;
    j["result"] = result;
    m_out << j.dump() << '\n';
    m_out.flush();
    if (!m_out) throw lithodem::io_error("sweep: writing '" + m_path.string() + "' failed");
    m_done[index] = {key, result};
  }

  std::size_t size() const noexcept { return m_done.size(); }

 private:
  fs::path m_path;
  std::map<std::size_t, entry> m_done;
  std::ofstream m_out;
};

// ------------------------------------------------------------------ interrupts

namespace detail {
inline std::atomic<bool> g_stop{false};
}  // namespace detail

/// True once the runs should stop: SIGINT or SIGTERM arrived, rank 0 asked this rank to stop,
/// a run failed, or the --stop-after-runs test hook was reached.
inline bool stop_requested() noexcept {
  return program::interrupt_requested() || detail::g_stop.load();
}

/// Thrown inside a run function at a stop request: the run is abandoned (not committed; a
/// restart runs it again).
struct abandoned {};

/// Throws abandoned once stop_requested(): call it between the steps of a run.
inline void check_stop() {
  if (stop_requested()) throw abandoned{};
}

/// What a run gives: its result (JSON, what the program's tables need) and the files it
/// writes, relative to the output folder, with their content.
struct run_output {
  json result;
  std::vector<std::pair<std::string, std::string>> files;
};

/// A run: its spec, the sample file to load, and a scratch folder of its own (removed after
/// the run) where it may write files before it reads them into run_output::files.
using run_function =
    std::function<run_output(const json& spec, const fs::path& sample, const fs::path& scratch)>;

// ------------------------------------------------------------------ the sweep

/// One sweep: its output folder, manifest and registry (rank 0), MPI (when built with it and
/// launched by an MPI launcher), and the execution of lists of runs ("phases").
class context {
 public:
  /// Starts MPI when the program was built with it and the process was started by an MPI
  /// launcher (mpirun, srun); otherwise the sweep is one process.
  context(int& argc, char**& argv) {
#if LITHODEM_WITH_MPI
    if (launched_by_mpi()) {
      int provided = 0;
      MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
      m_mpi = true;
      MPI_Comm_rank(MPI_COMM_WORLD, &m_rank);
      MPI_Comm_size(MPI_COMM_WORLD, &m_size);
    }
#else
    (void)argc;
    (void)argv;
#endif
  }
  context(const context&) = delete;
  context& operator=(const context&) = delete;
  ~context() {
#if LITHODEM_WITH_MPI
    if (m_mpi) MPI_Finalize();
#endif
    std::error_code ec;
    if (!m_worker_sample.empty()) fs::remove_all(m_worker_sample.parent_path(), ec);
  }

  int rank() const noexcept { return m_rank; }
  int size() const noexcept { return m_size; }
  /// True on ranks other than 0: they only run what rank 0 sends them (serve()).
  bool worker() const noexcept { return m_rank != 0; }

  /// Call first in the program's body, on every rank. Refuses to run as several independent copies:
  /// a program built without MPI and started by mpirun with several processes would run the whole
  /// sweep in each, into the same folder. \throws program::usage_error.
  void check_launch() {
    const long n = launcher_size();
    if (n > 1 && m_size == 1)
      throw program::usage_error(
          std::string("started as one of ") + std::to_string(n) + " processes, but " +
          (LITHODEM_WITH_MPI ? "MPI sees this one alone"
                             : "this build has no MPI (configure with LITHODEM_WITH_MPI=ON)") +
          ": each process would run the whole sweep into the same --out");
    m_started = true;  // every rank passed the same check: the others now serve()
  }

  /// Rank 0: checks (\p resume) or writes the manifest of \p program with \p opts in \p out and
  /// opens the registry. \throws program::resume_refused (resume with other options, a damaged
  /// manifest or registry), program::usage_error (resume without a sweep in \p out).
  void open(const fs::path& out, std::string_view program, const options& opts, bool resume) {
    m_out = out;
    if (resume) {
      if (!fs::exists(out / manifest_name))
        throw program::usage_error("--resume: --out = '" + out.string() + "' holds no sweep (no " +
                                   manifest_name + "): start it without --resume");
      check_manifest(out, program, opts);
    } else {
      write_manifest(out, program, opts);
    }
    m_registry.open(out, resume);
    if (resume)
      std::cout << "resuming the sweep in " << out.string() << ": " << m_registry.size()
                << " runs finished before\n"
                << std::flush;
  }

  /// Test hook: stop (as an interrupt does) once \p n runs have been committed by this
  /// process (0: never).
  void stop_after(std::size_t n) noexcept { m_stop_after = n; }

  /// Rank 0: the sample every run loads; sent to the other ranks, which keep a copy in a
  /// temporary folder of their own (they may run on machines without --out). Installs the
  /// interrupt handlers: from here on SIGINT/SIGTERM stop the sweep and keep what is finished.
  void share_sample(const fs::path& sample) {
    m_sample = sample;
    program::install_interrupt_handlers();
#if LITHODEM_WITH_MPI
    if (m_mpi && m_size > 1 && !sample.empty()) {
      const std::string bytes = tagged('S', read_file(sample));
      for (int r = 1; r < m_size; ++r) send(r, tag_down, bytes);
    }
#endif
  }

  /// Rank 0: runs the list \p specs (the next phase of the sweep; runs are numbered across
  /// phases) on every rank, run i of the sweep on rank i % size, each rank with \p jobs
  /// threads. Saved runs (--resume) are taken from the registry. \p on_commit is called on
  /// rank 0 after each new run is committed (its files written and its line appended), with
  /// the results so far in list order. Returns the results in list order; after a stop
  /// (interrupted()) the unfinished ones are empty.
  /// \throws program::resume_refused when a saved run has another spec than this sweep's run of
  /// the same index; rethrows the first failure of a run (after every rank stopped).
  std::vector<std::optional<json>> execute(
      const std::vector<json>& specs, int jobs, const run_function& run,
      const std::function<void(std::size_t, const std::vector<std::optional<json>>&)>& on_commit =
          {}) {
    const std::size_t base = m_next_index;
    m_next_index += specs.size();
    std::vector<std::optional<json>> results(specs.size());
    std::vector<std::string> keys(specs.size());
    std::vector<bool> saved(specs.size(), false);
    for (std::size_t i = 0; i < specs.size(); ++i) {
      keys[i] = specs[i].dump();
      if (const registry::entry* e = m_registry.find(base + i)) {
        if (e->key != keys[i])
          throw program::resume_refused("run " + std::to_string(base + i) + " of the sweep in '" +
                                        m_out.string() + "' was " + e->key +
                                        ", this sweep asks for " + keys[i]);
        results[i] = e->result;
        saved[i] = true;
      }
    }
    if (stop_requested()) {
      m_incomplete = true;
      return results;
    }

    auto commit = [&](std::size_t i, const std::string& message) {
      // Every result passes through its text: the same bits as a restored one.
      const json j = json::parse(message);
      for (const auto& f : j.at("files"))
        write_file_atomic(m_out / f.at(0).get<std::string>(), f.at(1).get<std::string>());
      const json& result = j.at("result");
      m_registry.append(base + i, keys[i], result);
      results[i] = result;
      ++m_committed;
      if (on_commit) on_commit(i, results);
      if (m_stop_after > 0 && m_committed >= m_stop_after) {
        m_hook_stopped = true;
        detail::g_stop = true;
      }
    };

    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < specs.size(); ++i)
      if (!saved[i] && (base + i) % static_cast<std::size_t>(m_size) == 0) mine.push_back(i);
#if LITHODEM_WITH_MPI
    int workers_busy = 0;
    if (m_mpi && m_size > 1) {
      json phase;
      phase["base"] = base;
      phase["specs"] = specs;
      phase["saved"] = saved;
      phase["jobs"] = jobs;
      const std::string msg = tagged('P', phase.dump());
      for (int r = 1; r < m_size; ++r) send(r, tag_down, msg);
      workers_busy = m_size - 1;
    }
#endif
    pool p(specs, mine, jobs, run, m_sample);
    std::string remote_error;
#if LITHODEM_WITH_MPI
    bool stop_sent = false;
#endif
    for (;;) {
      for (auto& [i, msg] : p.take()) commit(i, msg);
#if LITHODEM_WITH_MPI
      if (m_mpi && m_size > 1) {
        std::string msg;
        int from = 0;
        while (workers_busy > 0 && poll(MPI_ANY_SOURCE, tag_up, msg, from)) {
          if (msg[0] == 'R') {
            const json j = json::parse(msg.substr(1));
            commit(j.at("i").get<std::size_t>(), j.at("run").dump());
          } else if (msg[0] == 'D') {
            --workers_busy;
            const json j = json::parse(msg.substr(1));
            if (j.contains("error") && remote_error.empty()) {
              remote_error =
                  "rank " + std::to_string(from) + ": " + j.at("error").get<std::string>();
              detail::g_stop = true;
            }
            if (j.value("stopped", false) && m_stop_what.empty())
              m_stop_what = "rank " + std::to_string(from) + " was stopped (SIGINT or SIGTERM)";
          }
        }
        if (stop_requested() && !stop_sent) {
          for (int r = 1; r < m_size; ++r) send(r, tag_down, "X");
          stop_sent = true;
        }
        if (p.finished() && workers_busy == 0) {
          for (auto& [i, m] : p.take()) commit(i, m);
          break;
        }
      } else
#endif
          if (p.finished()) {
        for (auto& [i, m] : p.take()) commit(i, m);
        break;
      }
      p.wait(std::chrono::milliseconds(20));
    }
    p.join();
    if (p.error()) std::rethrow_exception(p.error());
    if (!remote_error.empty()) throw std::runtime_error(remote_error);
    for (const auto& r : results)
      if (!r) m_incomplete = true;
    return results;
  }

  /// True when the last execute() stopped before its list was done (a signal, a stop request
  /// from rank 0, the --stop-after-runs hook).
  bool interrupted() const noexcept { return m_incomplete; }

  /// Why the sweep stopped and what is kept, for the message of exit status 3.
  std::string stop_message() const {
    const std::string what =
        m_hook_stopped
            ? "stopped after " + std::to_string(m_committed) + " new runs (--stop-after-runs)"
        : program::interrupt_requested()
            ? "interrupted by " + program::signal_name(program::interrupt_signal())
            : m_stop_what;
    return what + ": " + std::to_string(m_registry.size()) + " runs are finished and saved in '" +
           m_out.string() + "'; the same command with --resume continues the sweep";
  }

  /// Runs committed in the registry (saved before and new).
  std::size_t finished_runs() const noexcept { return m_registry.size(); }

  /// Ranks other than 0: run what rank 0 sends (phases of runs) until it says the sweep is
  /// over; returns rank 0's exit status. Without MPI, or on rank 0, returns 0 at once.
  int serve(const run_function& run) {
#if LITHODEM_WITH_MPI
    if (!m_mpi || m_rank == 0) return 0;
    program::install_interrupt_handlers();
    std::string msg;
    int from = 0;
    for (;;) {
      while (!poll(0, tag_down, msg, from))
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (msg[0] == 'S') {
        const fs::path dir =
            fs::temp_directory_path() /
            ("lithodem-sweep-" + std::to_string(::getpid()) + "-rank" + std::to_string(m_rank));
        fs::create_directories(dir);
        m_worker_sample = dir / "sample.ckpt";
        write_file_atomic(m_worker_sample, std::string_view(msg).substr(1));
        m_sample = m_worker_sample;
      } else if (msg[0] == 'X') {
        detail::g_stop = true;
      } else if (msg[0] == 'F') {
        return json::parse(msg.substr(1)).at("status").get<int>();
      } else if (msg[0] == 'P') {
        const json phase = json::parse(msg.substr(1));
        const std::size_t base = phase.at("base").get<std::size_t>();
        const std::vector<json> specs = phase.at("specs").get<std::vector<json>>();
        const std::vector<bool> saved = phase.at("saved").get<std::vector<bool>>();
        std::vector<std::size_t> mine;
        for (std::size_t i = 0; i < specs.size(); ++i)
          if (!saved[i] &&
              (base + i) % static_cast<std::size_t>(m_size) == static_cast<std::size_t>(m_rank))
            mine.push_back(i);
        pool p(specs, mine, phase.at("jobs").get<int>(), run, m_sample);
        for (;;) {
          for (auto& [i, m] : p.take()) {
            json j;
            j["i"] = i;
            j["run"] = json::parse(m);
            send(0, tag_up, tagged('R', j.dump()));
          }
          std::string down;
          while (poll(0, tag_down, down, from))
            if (down[0] == 'X') detail::g_stop = true;
          if (p.finished() && p.empty()) break;
          p.wait(std::chrono::milliseconds(20));
        }
        p.join();
        json done = json::object();
        done["stopped"] = stop_requested();
        if (p.error()) {
          try {
            std::rethrow_exception(p.error());
          } catch (const std::exception& e) {
            done["error"] = e.what();
          } catch (...) {
            done["error"] = "unknown exception";
          }
        }
        send(0, tag_up, tagged('D', done.dump()));
      }
    }
#else
    (void)run;
    return 0;
#endif
  }

  /// Rank 0: tells the other ranks that the sweep is over and with which exit status
  /// (they return it from serve()). Call it once, after the program's body, with its status.
  void finish(int status) {
#if LITHODEM_WITH_MPI
    if (m_mpi && m_rank == 0 && m_size > 1 && m_started) {
      json j;
      j["status"] = status;
      for (int r = 1; r < m_size; ++r) send(r, tag_down, tagged('F', j.dump()));
    }
#else
    (void)status;
#endif
  }

 private:
  // The runs of one rank, on `jobs` threads; finished runs wait in a queue (as the text of
  // {"result", "files"}) until the calling thread, the only one that talks MPI, commits or
  // sends them.
  class pool {
   public:
    pool(const std::vector<json>& specs, std::vector<std::size_t> mine, int jobs,
         const run_function& run, const fs::path& sample)
        : m_specs(specs), m_mine(std::move(mine)), m_run(run), m_sample(sample) {
      const std::size_t nt =
          std::min<std::size_t>(static_cast<std::size_t>(std::max(1, jobs)), m_mine.size());
      m_running = nt;
      for (std::size_t k = 0; k < nt; ++k) m_threads.emplace_back([this] { work(); });
    }
    pool(const pool&) = delete;
    pool& operator=(const pool&) = delete;
    ~pool() { join(); }

    std::vector<std::pair<std::size_t, std::string>> take() {
      std::lock_guard<std::mutex> lock(m_mutex);
      std::vector<std::pair<std::size_t, std::string>> v(m_queue.begin(), m_queue.end());
      m_queue.clear();
      return v;
    }
    bool finished() {
      std::lock_guard<std::mutex> lock(m_mutex);
      return m_running == 0;
    }
    bool empty() {
      std::lock_guard<std::mutex> lock(m_mutex);
      return m_queue.empty();
    }
    void wait(std::chrono::milliseconds d) {
      std::unique_lock<std::mutex> lock(m_mutex);
      // Not woken by the end of the runs: once they are over, the caller polls MPI at this pace
      // instead of spinning.
      m_cv.wait_for(lock, d, [this] { return !m_queue.empty(); });
    }
    void join() {
      for (auto& t : m_threads)
        if (t.joinable()) t.join();
    }
    std::exception_ptr error() {
      std::lock_guard<std::mutex> lock(m_mutex);
      return m_error;
    }

   private:
    void work() {
      for (;;) {
        if (stop_requested()) break;
        const std::size_t k = m_next.fetch_add(1);
        if (k >= m_mine.size()) break;
        const std::size_t i = m_mine[k];
        const fs::path scratch =
            fs::temp_directory_path() /
            ("lithodem-sweep-" + std::to_string(::getpid()) + "-" + std::to_string(scratch_id()) +
             "-run" + std::to_string(i) + "-" + std::to_string(k));
        std::error_code ec;
        try {
          fs::create_directories(scratch);
          run_output o = m_run(m_specs[i], m_sample, scratch);
          json j;
          j["result"] = std::move(o.result);
          j["files"] = json::array();
          for (auto& [name, content] : o.files) j["files"].push_back({name, content});
          std::string text = j.dump();
          fs::remove_all(scratch, ec);
          std::lock_guard<std::mutex> lock(m_mutex);
          m_queue.emplace_back(i, std::move(text));
          m_cv.notify_all();
        } catch (const abandoned&) {
          fs::remove_all(scratch, ec);
          break;
        } catch (...) {
          fs::remove_all(scratch, ec);
          std::lock_guard<std::mutex> lock(m_mutex);
          if (!m_error) m_error = std::current_exception();
          detail::g_stop = true;
          break;
        }
      }
      std::lock_guard<std::mutex> lock(m_mutex);
      --m_running;
      m_cv.notify_all();
    }
    static unsigned long long scratch_id() {
      static const unsigned long long id = static_cast<unsigned long long>(
          std::chrono::steady_clock::now().time_since_epoch().count());
      return id;
    }

    const std::vector<json>& m_specs;
    std::vector<std::size_t> m_mine;
    const run_function& m_run;
    fs::path m_sample;
    std::atomic<std::size_t> m_next{0};
    std::mutex m_mutex;
    std::condition_variable m_cv;
    std::deque<std::pair<std::size_t, std::string>> m_queue;
    std::size_t m_running = 0;
    std::exception_ptr m_error;
    std::vector<std::thread> m_threads;
  };

  /// Processes of the launch as the launcher's environment tells (1 when none).
  static long launcher_size() {
    // Not SLURM_NTASKS: it is set in a batch job's own shell too, where one process is right.
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
      if (const char* s = std::getenv(v)) {
        const long n = std::strtol(s, nullptr, 10);
        if (n > 0) return n;
      }
    return 1;
  }

#if LITHODEM_WITH_MPI
  static bool launched_by_mpi() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
      if (std::getenv(v)) return true;
    return false;
  }
  static std::string tagged(char type, const std::string& payload) {
    std::string m(1, type);
    m += payload;
    return m;
  }
  static constexpr int tag_down = 1;  // rank 0 -> others
  static constexpr int tag_up = 2;    // others -> rank 0: results and "done", in order
  static void send(int to, int tag, const std::string& m) {
    MPI_Send(m.data(), static_cast<int>(m.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
  }
  // A message from `source` with `tag`, if one is waiting (probed, not waited for: a blocking
  // receive spins in OpenMPI and would take a core from the runs).
  static bool poll(int source, int tag, std::string& m, int& from) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return false;
    int n = 0;
    MPI_Get_count(&st, MPI_CHAR, &n);
    m.assign(static_cast<std::size_t>(n), '\0');
    MPI_Recv(m.data(), n, MPI_CHAR, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    from = st.MPI_SOURCE;
    return !m.empty();
  }
  bool m_mpi = false;
#endif
  int m_rank = 0;
  int m_size = 1;
  fs::path m_out;
  fs::path m_sample;
  fs::path m_worker_sample;
  registry m_registry;
  std::size_t m_next_index = 0;
  bool m_incomplete = false;
  bool m_started = false;
  std::string m_stop_what;
  std::size_t m_committed = 0;
  std::size_t m_stop_after = 0;
  bool m_hook_stopped = false;
};

}  // namespace sweep

#endif
