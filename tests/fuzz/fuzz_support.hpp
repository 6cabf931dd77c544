// Shared helpers of the reader fuzz harnesses (tests/fuzz/fuzz_<reader>.cpp): every harness
// hands the input bytes to one reader and accepts a lithodem::error (the documented failure)
// as a pass; a crash, another exception type, a sanitizer report, a hang or a non-finite value
// in a loaded object is a finding. The harnesses are linked either with libFuzzer
// (-fsanitize=fuzzer) or with tests/fuzz/mutation_driver.cpp.
#ifndef LITHODEM_TESTS_FUZZ_SUPPORT_HPP
#define LITHODEM_TESTS_FUZZ_SUPPORT_HPP

#include <lithodem/core/error.hpp>

#include <unistd.h>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace lithodem::fuzz {

/// Reports a finding that no sanitizer would see (a NaN accepted, a broken invariant) and
/// aborts, so that libFuzzer and the mutation driver both keep the input.
[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "lithodem fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// finding(what) unless \p ok.
inline void expect(bool ok, const std::string& what) {
  if (!ok) finding(what);
}

/// finding() unless every value is finite.
template <class T>
void expect_finite(const T* values, std::size_t n, const std::string& what) {
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(static_cast<double>(values[k]))) finding(what + " holds a non-finite value");
}

/// The scratch file of this process, named after \p name on the first call (one per harness):
/// readers that take a path read the input from it. Removed when the process exits.
inline const std::filesystem::path& scratch_file(std::string_view name) {
  struct scratch {
    std::filesystem::path path;
    ~scratch() {
      std::error_code ignore;
      std::filesystem::remove(path, ignore);
    }
  };
  static const scratch file{
      std::filesystem::temp_directory_path() /
      ("lithodem_fuzz_" + std::to_string(::getpid()) + "_" + std::string(name))};
  return file.path;
}

/// Writes the input to \p path (replacing it).
inline void write_input(const std::filesystem::path& path, const std::uint8_t* data,
                        std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.flush();
  if (!out) finding("cannot write the scratch file " + path.string());
}

/// The input as text.
inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// Runs \p f; a lithodem::error is the documented way to refuse input and passes.
template <class F>
int run_reader(F&& f) {
  try {
    f();
  } catch (const lithodem::error&) {
  }
  return 0;
}

}  // namespace lithodem::fuzz

#endif
