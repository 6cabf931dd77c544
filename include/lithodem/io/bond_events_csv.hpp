/// \file bond_events_csv.hpp
/// \brief Writes (and reads back) the bond breakage log as CSV.
///
/// One header line, then one line per event in log order (by step, within a step by bond
/// key):
///     step,time_s,id_i,id_j,x_m,y_m[,z_m],mode,released_energy_J
/// following the CSV rules of io/csv.hpp: the unit is the suffix of the column name (time in
/// s, position of the contact point in m, released strain energy in J, per unit thickness in
/// 2D), mode one of tension, compression, shear, rolling. Numbers are written in their
/// shortest exact form (io/number_format.hpp), independent of the stream's locale and
/// precision, so a read-back log is bit-identical.
#ifndef LITHODEM_IO_BOND_EVENTS_CSV_HPP
#define LITHODEM_IO_BOND_EVENTS_CSV_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/io/number_format.hpp>
#include <lithodem/scene/event_log.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace lithodem::io {

/// The CSV header of a bond-event log for a D-dimensional scene.
inline std::string bond_events_csv_header(int dim) {
  return dim == 2 ? "step,time_s,id_i,id_j,x_m,y_m,mode,released_energy_J"
                  : "step,time_s,id_i,id_j,x_m,y_m,z_m,mode,released_energy_J";
}

/// Writes one event as a line of the log (after bond_events_csv_header()): a log streamed
/// event by event and one written whole give the same bytes. The stream's precision, flags
/// and locale do not matter.
template <class Space>
void write_bond_event_row(std::ostream& os, const break_event<Space>& e) {
  std::string line;
  append_number(line, e.step);
  line += ',';
  append_number(line, static_cast<double>(e.time));
  line += ',';
  append_number(line, e.id_i);
  line += ',';
  append_number(line, e.id_j);
  for (int d = 0; d < Space::dim; ++d) {
    line += ',';
    append_number(line, static_cast<double>(e.position[d]));
  }
  line += ',';
  line += contact::to_string(e.mode);
  line += ',';
  append_number(line, static_cast<double>(e.released_energy));
  line += '\n';
  os.write(line.data(), static_cast<std::streamsize>(line.size()));
}

/// Writes the events to a stream.
template <class Space>
void write_bond_events_csv(std::ostream& os, const event_log<Space>& log) {
  os << bond_events_csv_header(Space::dim) << '\n';
  for (const auto& e : log.events()) write_bond_event_row(os, e);
}

/// Writes the events to a file.
/// \throws io_error if the file cannot be written.
template <class Space>
void write_bond_events_csv(const std::string& path, const event_log<Space>& log) {
  std::ofstream f(path);
  if (!f) throw io_error("lithodem: cannot open '" + path + "' for writing the bond-event log");
  write_bond_events_csv(f, log);
  f.flush();
  if (!f) throw io_error("lithodem: writing the bond-event log to '" + path + "' failed");
}

/// Failure mode from its name ("tension", ...).
/// \throws io_error for an unknown name.
inline contact::failure_mode failure_mode_from_string(const std::string& s) {
  using contact::failure_mode;
  for (failure_mode m : {failure_mode::none, failure_mode::tension, failure_mode::compression,
                         failure_mode::shear, failure_mode::rolling}) {
    if (s == contact::to_string(m)) return m;
  }
  throw io_error("lithodem: unknown bond failure mode '" + s +
                 "' (expected tension, compression, shear or rolling)");
}

/// Reads a log written by write_bond_events_csv.
/// \throws io_error for a wrong header or a malformed line: a field count other than the
/// header's, a number that is not finite (nan, inf, an exponent out of range), a step or id
/// that is not a non-negative integer or does not fit its type, an unknown failure mode (the
/// message names the line and the column).
template <class Space>
std::vector<break_event<Space>> read_bond_events_csv(std::istream& is) {
  std::vector<break_event<Space>> out;
  std::string line;
  if (!std::getline(is, line) || line != bond_events_csv_header(Space::dim))
    throw io_error("lithodem: bond-event CSV: expected the header '" +
                   bond_events_csv_header(Space::dim) + "'");
  std::size_t lineno = 1;
  while (std::getline(is, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    const std::size_t want = 6 + static_cast<std::size_t>(Space::dim);
    if (f.size() != want)
      throw io_error("lithodem: bond-event CSV line " + std::to_string(lineno) + ": " +
                     std::to_string(f.size()) + " fields, expected " + std::to_string(want));
    // Cells are named after their header column in messages.
    auto column = [&](std::size_t k) {
      static constexpr const char* names2[] = {"step", "time_s", "id_i", "id_j",
                                               "x_m",  "y_m",    "mode", "released_energy_J"};
      static constexpr const char* names3[] = {"step", "time_s", "id_i",
                                               "id_j", "x_m",    "y_m",
                                               "z_m",  "mode",   "released_energy_J"};
      return std::string(Space::dim == 2 ? names2[k] : names3[k]);
    };
    auto bad = [&](std::size_t k, const std::string& what) {
      throw io_error("lithodem: bond-event CSV line " + std::to_string(lineno) + ": " + column(k) +
                     " '" + f[k] + "' " + what);
    };
    // A finite double, parsed without the locale (std::from_chars); an exponent out of range
    // and "nan"/"inf" are refused as not finite.
    auto num = [&](std::size_t k) {
      const std::string& s = f[k];
      double v = 0;
      const char* first = s.c_str();
      const char* last = first + s.size();
      if (first != last && *first == '+') ++first;
      const auto res = std::from_chars(first, last, v, std::chars_format::general);
      if (res.ptr == first || res.ptr != last) bad(k, "is not a number");
      if (res.ec == std::errc::result_out_of_range || !std::isfinite(v))
        bad(k, "is not a finite number");
      return v;
    };
    // A non-negative integer up to max: digits only (no blanks, no sign), no overflow.
    auto integer = [&](std::size_t k, unsigned long long max) {
      const std::string& s = f[k];
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
        bad(k, "is not a non-negative integer");
      const auto v = parse_number<unsigned long long>(s);
      if (!v || *v > max) bad(k, "is out of range (at most " + std::to_string(max) + ")");
      return *v;
    };
    constexpr auto id_max =
        static_cast<unsigned long long>(std::numeric_limits<particle_id>::max());
    break_event<Space> e;
    e.step = static_cast<std::uint64_t>(integer(0, std::numeric_limits<std::uint64_t>::max()));
    e.time = num(1);
    e.id_i = static_cast<particle_id>(integer(2, id_max));
    e.id_j = static_cast<particle_id>(integer(3, id_max));
    for (int d = 0; d < Space::dim; ++d) {
      const double x = num(4 + static_cast<std::size_t>(d));
      e.position[d] = static_cast<typename Space::scalar>(x);
      if (!std::isfinite(e.position[d]))
        bad(4 + static_cast<std::size_t>(d), "does not fit the scene's scalar type");
    }
    const std::size_t mode = 4 + static_cast<std::size_t>(Space::dim);
    e.mode = failure_mode_from_string(f[mode]);
    if (e.mode == contact::failure_mode::none)
      bad(mode, "is not a failure mode (expected tension, compression, shear or rolling)");
    e.released_energy = num(5 + static_cast<std::size_t>(Space::dim));
    out.push_back(e);
  }
  return out;
}

}  // namespace lithodem::io

#endif
