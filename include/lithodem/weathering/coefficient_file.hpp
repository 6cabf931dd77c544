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
#include <lithodem/core/error.hpp>
#include <lithodem/weathering/macro_micro_relations.hpp>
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
