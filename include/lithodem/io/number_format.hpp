/// \file number_format.hpp
/// \brief Exact text formatting and parsing of numbers for lithodem's text formats (CSV,
/// VTK ASCII, packing files).
///
/// Floating-point values are written in the shortest form that reads back to the same bits
/// (std::to_chars without a precision), so a value written by lithodem and read back with
/// parse_number() is bit-identical; integers are written exactly. Non-finite values are
/// written as "nan", "inf" and "-inf", which numpy, pandas and parse_number() all accept.
/// Formatting is locale-independent (std::to_chars never uses the locale).
#ifndef LITHODEM_IO_NUMBER_FORMAT_HPP
#define LITHODEM_IO_NUMBER_FORMAT_HPP

#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace lithodem::io {

/// Appends \p v to \p out in its shortest round-trip form (floating point) or exactly
/// (integers, bool as 0/1).
template <class T>
requires std::is_arithmetic_v<T>
void append_number(std::string& out, T v) {
  if constexpr (std::is_same_v<T, bool>) {
    out.push_back(v ? '1' : '0');
  } else {
    // 32 characters hold any double ("-1.2345678901234567e-308" is 24) and any 64-bit integer.
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof(buf), v);
    // to_chars cannot fail with this buffer size; keep the output sane if it ever did.
    if (res.ec != std::errc{}) {
      out += "nan";
      return;
    }
    out.append(buf, res.ptr);
  }
}

/// \p v as a string (see append_number()).
template <class T>
requires std::is_arithmetic_v<T> std::string format_number(T v) {
  std::string s;
  append_number(s, v);
  return s;
}

/// Parses the whole of \p text as a number of type T. Accepts an optional leading '+', and
/// "nan", "inf", "infinity" (any case) for floating-point types. Returns nullopt if \p text is
/// empty, has trailing characters, or does not fit T.
template <class T>
requires std::is_arithmetic_v<T> &&
    (!std::is_same_v<T, bool>)std::optional<T> parse_number(std::string_view text) noexcept {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  T v{};
  const char* first = text.data();
  const char* last = text.data() + text.size();
  std::from_chars_result res;
  if constexpr (std::is_floating_point_v<T>) {
    res = std::from_chars(first, last, v, std::chars_format::general);
  } else {
    res = std::from_chars(first, last, v);
  }
  if (res.ec != std::errc{} || res.ptr != last) return std::nullopt;
  return v;
}

}  // namespace lithodem::io

#endif
