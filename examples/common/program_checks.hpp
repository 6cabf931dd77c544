// What every example program checks before its first DEM step: counts read so that a negative
// value is refused instead of wrapping, thread counts with an upper bound, lists that may not
// be empty, input files that exist and can be read, output folders and files that can be
// written, and an output folder that already holds the results of an earlier run
// (docs/reliability.md, "Bad input"). Every failure is a program::usage_error naming the
// option, its value and what is valid (exit status 2).
#ifndef LITHODEM_EXAMPLES_PROGRAM_CHECKS_HPP
#define LITHODEM_EXAMPLES_PROGRAM_CHECKS_HPP

#include "program.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace program {

/// A CLI11 check for a count option: the text must be a whole number in [lo, hi]. The text is
/// read as a signed number, so "-5" is refused instead of wrapping to 2^64 - 5 in an unsigned
/// option. CLI11 puts the option's name before the message.
inline CLI::Validator count_in(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        long long v = 0;
        const char* first = text.data();
        const char* last = first + text.size();
        const auto [end, ec] = std::from_chars(first, last, v);
        if (text.empty() || ec != std::errc{} || end != last)
          return "value '" + text + "' is not a whole number; valid range is " + range;
        if (v < lo || v > hi) return "value " + text + " is outside the valid range " + range;
        return {};
      },
      "INT in " + range, "count_in");
}

/// A CLI11 check for a thread count: 1 to max_threads.
inline CLI::Validator thread_count() { return count_in(1, max_threads); }

/// A CLI11 check that refuses an empty value (`--times ""`), which CLI11 would otherwise
/// treat as "no value given" and leave the default in place.
inline CLI::Validator non_empty() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (text.empty()) return "an empty value: give at least one value";
        return {};
      },
      "", "non_empty");
}

namespace detail {
inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }
}  // namespace detail

/// Checks that the input file \p path of \p option exists, is a regular file and can be
/// opened for reading. \throws usage_error otherwise.
inline void check_input_file(std::string_view option, const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string what = std::string(option) + " = " + detail::quoted(path);
  if (!fs::exists(path, ec)) throw usage_error(what + ": no such file");
  if (!fs::is_regular_file(path, ec)) throw usage_error(what + ": not a regular file");
  if (!std::ifstream(path)) throw usage_error(what + ": cannot be opened for reading");
}

/// Checks that \p path, a JSON file that belongs to the input of \p option, parses.
/// \throws usage_error naming the file and the parser's message.
inline void check_json_file(std::string_view option, const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in)
    throw usage_error(detail::quoted(path) + " (beside " + std::string(option) +
                      "): cannot be opened for reading");
  try {
    const nlohmann::json parsed = nlohmann::json::parse(in);
    static_cast<void>(parsed);
  } catch (const nlohmann::json::exception& e) {
    throw usage_error(detail::quoted(path) + " (beside " + std::string(option) +
                      "): not valid JSON: " + e.what());
  }
}

/// Checks that the folder \p dir exists or can be created and that a file can be written into
/// it (a probe file is created and removed). \throws usage_error otherwise.
inline void check_writable_folder(std::string_view option, const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const std::string what = std::string(option) + " = " + detail::quoted(dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw usage_error(what + ": exists and is not a folder; give a folder");
  fs::create_directories(dir, ec);
  if (ec) throw usage_error(what + ": cannot create the folder: " + ec.message());
  const fs::path probe = dir / ".lithodem_write_probe";
  {
    std::ofstream out(probe);
    if (!out) throw usage_error(what + ": the folder is not writable");
  }
  fs::remove(probe, ec);
}

/// Checks that the output file \p path of \p option can be written: not a folder, its folder
/// exists or can be created and is writable. An existing file is left as it is.
inline void check_output_file(std::string_view option, const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw usage_error(std::string(option) + " = " + detail::quoted(path) +
                      ": is a folder; give a file name");
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  check_writable_folder(std::string(option) + " (its folder)", parent);
}

/// Prepares the output folder \p dir of \p option for a new run whose results are the entries
/// \p results (files or folders, relative to \p dir; "name*" stands for every entry whose name
/// starts with "name"). The folder must be writable
/// (check_writable_folder()). When it already holds one of the results, a new run is refused,
/// so that it neither overwrites them nor leaves stale files of the earlier run beside its own;
/// with \p overwrite those results are removed first (other files in the folder are kept).
/// A \p resuming run continues in its own folder and keeps what is there.
inline void prepare_output_folder(std::string_view option, const std::filesystem::path& dir,
                                  bool overwrite, bool resuming,
                                  std::initializer_list<std::string_view> results) {
  namespace fs = std::filesystem;
  check_writable_folder(option, dir);
  if (resuming) return;
  std::vector<fs::path> found;
  std::error_code ec;
  for (const std::string_view r : results) {
    if (!r.empty() && r.back() == '*') {  // a prefix: every entry whose name starts with it
      const std::string prefix(r.substr(0, r.size() - 1));
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().starts_with(prefix)) found.push_back(e.path());
    } else if (fs::exists(dir / r, ec)) {
      found.push_back(dir / r);
    }
  }
  if (found.empty()) return;
  if (!overwrite)
    throw usage_error(std::string(option) + " = " + detail::quoted(dir) +
                      " already holds the results of a run (" + found.front().string() +
                      "): give a new folder, or --overwrite to replace them");
  for (const fs::path& p : found) {
    fs::remove_all(p, ec);
    if (ec)
      throw usage_error("--overwrite: cannot remove " + detail::quoted(p) + ": " + ec.message());
  }
}

}  // namespace program

#endif
