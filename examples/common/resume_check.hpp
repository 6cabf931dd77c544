// What a program that saves on an interrupt and continues with --resume needs besides
// program.hpp: the checkpoint and the program's own state saved as one unit (a checkpoint
// pair), the options of the saved run kept with it, and the check that a resume gives the
// same physics options (docs/reliability.md, "Interrupts, crashes and resumes").
//
// The pair is the scene's checkpoint CKPT (io/checkpoint.hpp) and CKPT.state, a lab state
// archive (lab/state_archive.hpp) of the program's state, which records the checkpoint's step,
// time and content hash and the options note. save_checkpoint_pair() writes the checkpoint to
// CKPT.new, then the state (through CKPT.state.tmp), then renames CKPT.new to CKPT, so a kill
// at any moment leaves the previous pair, or a pair that load_checkpoint_pair() refuses.
#ifndef LITHODEM_EXAMPLES_RESUME_CHECK_HPP
#define LITHODEM_EXAMPLES_RESUME_CHECK_HPP

#include "lithodem_include.hpp"
#include "program.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <system_error>
#include <vector>

namespace program {

/// The value of option \p name on the parsed command line: what was given (several values
/// joined by spaces), else the default ("" for an option without one, "false" for a flag).
inline std::string given_or_default(const CLI::App& app, const std::string& name) {
  const CLI::Option* opt = app.get_option_no_throw(name);
  if (!opt) return {};
  if (opt->count() == 0) {
    const std::string d = opt->get_default_str();
    return d.empty() && opt->get_expected_max() == 0 ? std::string("false") : d;
  }
  std::string v;
  for (const std::string& r : opt->results()) v += (v.empty() ? "" : " ") + r;
  return v;
}

/// Two option values that are the same: equal text, or numbers of equal value ("5", "5.0").
inline bool same_value(const std::string& a, const std::string& b) {
  if (a == b) return true;
  char* ea = nullptr;
  char* eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea);
  const double y = std::strtod(b.c_str(), &eb);
  return !a.empty() && !b.empty() && *ea == '\0' && *eb == '\0' && x == y;
}

/// Which options of a program define its result (a resume must repeat their values) and which
/// only change how it runs or what it writes (a resume may change them).
struct resume_rules {
  std::vector<std::string> defining;
  std::vector<std::string> running;
};

/// The command line as saved with a checkpoint: {"options": {name: {"value", "given"}}} for
/// every option of \p rules.
inline std::string options_note(const CLI::App& app, const resume_rules& rules) {
  nlohmann::json j = {{"options", nlohmann::json::object()}};
  for (const auto* group : {&rules.defining, &rules.running})
    for (const std::string& n : *group) {
      const CLI::Option* opt = app.get_option_no_throw(n);
      if (!opt) continue;
      j["options"][n] = {{"value", given_or_default(app, n)}, {"given", opt->count() > 0}};
    }
  return j.dump();
}

/// Checks this command line against the \p note saved with the checkpoint \p ckpt.
/// \throws resume_refused naming the first defining option whose value differs and both
/// values. Prints on stderr which running options this run takes that differ from the saved
/// run's, and returns that text ("" when none differ).
inline std::string check_resume_options(const CLI::App& app, const std::string& note,
                                        const std::filesystem::path& ckpt,
                                        const resume_rules& rules) {
  nlohmann::json saved;
  try {
    saved = nlohmann::json::parse(note);
  } catch (const nlohmann::json::exception&) {
    throw resume_refused("the state saved with '" + ckpt.string() +
                         "' holds no readable options of the saved run, so this resume cannot "
                         "be checked against them");
  }
  if (!saved.contains("options") || !saved["options"].is_object())
    throw resume_refused("the state saved with '" + ckpt.string() +
                         "' holds no options of the saved run (saved by another program?)");
  const nlohmann::json& so = saved["options"];
  auto shown = [](const std::string& v) { return v.empty() ? std::string("not given") : v; };
  auto was_of = [&](const std::string& n) {
    return so.contains(n) && so[n].is_object() && so[n].contains("value") &&
                   so[n]["value"].is_string()
               ? so[n]["value"].get<std::string>()
               : std::string{};
  };
  for (const std::string& n : rules.defining) {
    if (!app.get_option_no_throw(n)) continue;
    const std::string now = given_or_default(app, n), was = was_of(n);
    if (!same_value(now, was))
      throw resume_refused(n + " is " + shown(now) + " in this run but " + shown(was) +
                           " in the saved run '" + ckpt.string() +
                           "': a resume continues the saved physics (" +
                           (was.empty() ? "leave " + n + " out" : "give " + n + " " + was) +
                           ", or start a new run)");
  }
  std::string changed;
  for (const std::string& n : rules.running) {
    if (!app.get_option_no_throw(n)) continue;
    const std::string now = given_or_default(app, n), was = was_of(n);
    if (!same_value(now, was))
      changed +=
          (changed.empty() ? "" : ", ") + n + " " + shown(now) + " (saved run: " + shown(was) + ")";
  }
  if (!changed.empty()) std::cerr << "resume: this run takes " << changed << '\n';
  return changed;
}

namespace detail {

// What CKPT.state holds: the pairing with the checkpoint, the options note, the state.
template <class State>
struct paired_state {
  std::uint64_t step = 0;
  double time = 0;
  std::uint64_t checkpoint_hash = 0;
  std::vector<char> note;
  State state;
  template <class V>
  void visit(V& v) {
    v.value("pair_step", step);
    v.value("pair_time", time);
    v.value("checkpoint_hash", checkpoint_hash);
    v.array("note", note);
    state.visit(v);
  }
};

// The hash in a checkpoint's trailer (its last 8 bytes; load_checkpoint() checks it).
inline std::uint64_t trailer_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint64_t h = 0;
  if (in) in.seekg(-static_cast<std::streamoff>(sizeof h), std::ios::end);
  if (!in || !in.read(reinterpret_cast<char*>(&h), sizeof h))
    throw lithodem::io_error("lithodem: cannot read the trailer of checkpoint '" + path.string() +
                             "'");
  return h;
}

}  // namespace detail

/// The program-state file that accompanies the checkpoint \p ckpt.
inline std::filesystem::path state_path(const std::filesystem::path& ckpt) {
  return std::filesystem::path(ckpt.string() + ".state");
}

/// Saves \p sim to \p ckpt and \p state (visit() as for lab::save_state) with \p note to
/// state_path(ckpt), under the label \p kind, as one unit (see the file comment).
/// \throws lithodem::io_error if a file cannot be written (a failed save leaves the previous
/// pair in place, except after the state's rename, when the new checkpoint is in CKPT.new).
template <class Sim, class State>
void save_checkpoint_pair(Sim& sim, const std::filesystem::path& ckpt, const State& state,
                          const std::string& kind, const std::string& note) {
  const std::filesystem::path fresh = ckpt.string() + ".new";
  lithodem::io::save_checkpoint(sim, fresh);
  detail::paired_state<State> s;
  s.step = sim.step_count();
  s.time = static_cast<double>(sim.time());
  s.checkpoint_hash = detail::trailer_hash(fresh);
  s.note.assign(note.begin(), note.end());
  s.state = state;
  lithodem::lab::save_state(s, kind, state_path(ckpt));
  std::error_code ec;
  std::filesystem::rename(fresh, ckpt, ec);
  if (ec)
    throw lithodem::io_error("lithodem: cannot move checkpoint '" + fresh.string() + "' to '" +
                             ckpt.string() + "': " + ec.message());
}

/// Loads the pair saved by save_checkpoint_pair(): the state of label \p kind into \p state,
/// then the checkpoint into \p sim. Returns the note.
/// \throws resume_refused naming the files when either is missing or damaged or the two are
/// not one pair (their steps, times or the checkpoint's hash differ).
template <class Sim, class State>
std::string load_checkpoint_pair(Sim& sim, const std::filesystem::path& ckpt, State& state,
                                 const std::string& kind) {
  const std::filesystem::path side = state_path(ckpt);
  detail::paired_state<State> s;
  try {
    lithodem::lab::load_state(s, kind, side);
    const lithodem::io::checkpoint_info info = lithodem::io::read_checkpoint_info(ckpt);
    if (info.step != s.step || info.time != s.time)
      throw resume_refused("the state '" + side.string() + "' (step " + std::to_string(s.step) +
                           ") and the checkpoint '" + ckpt.string() + "' (step " +
                           std::to_string(info.step) +
                           ") are not one pair: a save was interrupted between them or the files "
                           "come from different saves (a complete newer checkpoint may be in '" +
                           ckpt.string() + ".new')");
    if (detail::trailer_hash(ckpt) != s.checkpoint_hash)
      throw resume_refused("the state '" + side.string() + "' and the checkpoint '" +
                           ckpt.string() + "' (both at step " + std::to_string(s.step) +
                           ") are not one pair: the checkpoint is not the one saved with the "
                           "state");
    lithodem::io::load_checkpoint(sim, ckpt);
  } catch (const lithodem::error& e) {
    throw resume_refused(e.what());
  }
  state = s.state;
  return std::string(s.note.begin(), s.note.end());
}

/// The step at which the test hook LITHODEM_INTERRUPT_AT_STEP (environment) raises SIGINT, 0
/// when unset: the tests interrupt a run at a known step with it.
inline std::uint64_t interrupt_hook_step() {
  const char* v = std::getenv("LITHODEM_INTERRUPT_AT_STEP");
  if (!v || !*v) return 0;
  char* end = nullptr;
  const unsigned long long n = std::strtoull(v, &end, 10);
  return end && *end == '\0' ? static_cast<std::uint64_t>(n) : 0;
}

}  // namespace program

#endif
