/// \file packing_file.hpp
/// \brief The plain-text 2D packing format of the benchmark: read, write, and add a packing to
/// a scene.
///
/// Format: one disc per line, whitespace-separated fields, SI units:
///
///     # comment (a line whose first non-blank character is '#')
///     id x y r                 position (m) and radius (m)
///     id x y r vx vy omega     plus velocity (m/s) and angular velocity (rad/s, counter-clockwise)
///
/// `id` is a non-negative integer, unique in the file; blank lines are ignored; every line of
/// one file may have 4 or 7 fields independently. Numbers are written in their shortest exact
/// form, so a packing written and read back is bit-identical. A malformed line is reported
/// with the file name, the line number and what is wrong.
///
/// Masses: a 2D scene is per unit thickness, so by default add_packing() gives each disc the
/// mass rho pi r^2 (1 m) and inertia m r^2 / 2 (lithodem and PFC2D). Codes that run 2D
/// benchmarks with spheres confined to a plane (LAMMPS `atom_style sphere` with
/// `dimension 2`) use m = 4/3 pi r^3 rho and I = 2/5 m r^2; packing_mass::lammps_sphere
/// selects that convention so that lithodem integrates the same equations.
#ifndef LITHODEM_IO_PACKING_FILE_HPP
#define LITHODEM_IO_PACKING_FILE_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/io/number_format.hpp>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace lithodem::io {

/// One disc of a packing file.
struct packing_record {
  std::uint64_t id = 0;       ///< identifier in the file (not necessarily the scene's id)
  double x = 0;               ///< centre x (m)
  double y = 0;               ///< centre y (m)
  double radius = 0;          ///< radius (m)
  bool has_velocity = false;  ///< the line carried vx vy omega
  double vx = 0;              ///< velocity x (m/s)
  double vy = 0;              ///< velocity y (m/s)
  double omega = 0;           ///< angular velocity (rad/s, counter-clockwise positive)
};

/// Mass convention of add_packing().
enum class packing_mass : std::uint8_t {
  disc,           ///< m = rho pi r^2 (1 m), I = m r^2 / 2: a disc per unit thickness (default)
  lammps_sphere,  ///< m = 4/3 pi r^3 rho, I = 2/5 m r^2: LAMMPS 2D (spheres in a plane)
};

/// Options of write_packing().
struct packing_write_options {
  bool velocities = true;  ///< write vx vy omega (7 fields) or only id x y r (4 fields)
  std::string comment{};   ///< extra comment lines (each line gets a "# " prefix)
};

namespace detail {

inline std::string packing_errno() { return std::strerror(errno); }

[[noreturn]] inline void packing_fail(std::string_view source, std::size_t line,
                                      const std::string& what) {
  throw io_error("lithodem: " + std::string(source) + ":" + std::to_string(line) + ": " + what);
}

}  // namespace detail

/// Parses packing text; \p source names it in error messages.
/// \throws io_error naming the line for: a field count other than 4 or 7, an id that is not
/// a non-negative integer or repeats an earlier one, a field that is not a number, a
/// non-finite value, or a radius that is not > 0.
inline std::vector<packing_record> parse_packing(std::string_view text,
                                                 std::string_view source = "packing text") {
  std::vector<packing_record> out;
  std::unordered_map<std::uint64_t, std::size_t> seen;  // id -> line
  std::size_t line_no = 0;
  std::size_t pos = 0;
  std::string_view fields[8];
  static constexpr const char* names[7] = {"id", "x", "y", "r", "vx", "vy", "omega"};
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::size_t nf = 0;
    std::size_t k = 0;
    bool too_many = false;
    while (k < line.size()) {
      while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
      if (k >= line.size()) break;
      const std::size_t start = k;
      while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
      if (nf < 8) {
        fields[nf] = line.substr(start, k - start);
      } else {
        too_many = true;
      }
      ++nf;
    }
    if (nf == 0) continue;                   // blank line
    if (fields[0].front() == '#') continue;  // comment
    if ((nf != 4 && nf != 7) || too_many)
      detail::packing_fail(source, line_no,
                           "expected 4 fields (id x y r) or 7 (id x y r vx vy omega), found " +
                               std::to_string(nf));
    packing_record rec;
    const auto id = parse_number<std::uint64_t>(fields[0]);
    if (!id)
      detail::packing_fail(source, line_no,
                           "field 1 (id) '" + std::string(fields[0]) +
                               "' is not a non-negative integer");
    rec.id = *id;
    double v[7] = {};
    for (std::size_t f = 1; f < nf; ++f) {
      const auto x = parse_number<double>(fields[f]);
      if (!x)
        detail::packing_fail(source, line_no,
                             "field " + std::to_string(f + 1) + " (" + names[f] + ") '" +
                                 std::string(fields[f]) + "' is not a number");
      if (!std::isfinite(*x))
        detail::packing_fail(source, line_no,
                             "field " + std::to_string(f + 1) + " (" + names[f] + ") is " +
                                 std::string(fields[f]) + ", it must be finite");
      v[f] = *x;
    }
    rec.x = v[1];
    rec.y = v[2];
    rec.radius = v[3];
    if (!(rec.radius > 0))
      detail::packing_fail(source, line_no,
                           "field 4 (r) is " + std::string(fields[3]) +
                               ": the radius must be > 0 (m)");
    if (nf == 7) {
      rec.has_velocity = true;
      rec.vx = v[4];
      rec.vy = v[5];
      rec.omega = v[6];
    }
    const auto [it, fresh] = seen.emplace(rec.id, line_no);
    if (!fresh)
      detail::packing_fail(source, line_no,
                           "id " + std::to_string(rec.id) + " was already used on line " +
                               std::to_string(it->second));
    out.push_back(rec);
  }
  return out;
}

/// Reads a packing file. \throws io_error if it cannot be read or is malformed (see
/// parse_packing()).
inline std::vector<packing_record> read_packing(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open packing file '" + path.string() +
                   "' for reading: " + detail::packing_errno());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_packing(text, "packing file '" + path.string() + "'");
}

/// Writes records to a packing file (a header comment, then one line per record).
/// \throws io_error if the file cannot be written.
inline void write_packing(const std::filesystem::path& path,
                          const std::vector<packing_record>& records,
                          const packing_write_options& options = {}) {
  std::string s = options.velocities ? "# lithodem packing: id x y r vx vy omega (m, m/s, rad/s)\n"
                                     : "# lithodem packing: id x y r (m)\n";
  std::size_t start = 0;
  while (start < options.comment.size()) {
    std::size_t eol = options.comment.find('\n', start);
    if (eol == std::string::npos) eol = options.comment.size();
    s += "# ";
    s.append(options.comment, start, eol - start);
    s += '\n';
    start = eol + 1;
  }
  s += "# particles ";
  append_number(s, records.size());
  s += '\n';
  for (const auto& r : records) {
    append_number(s, r.id);
    for (double v : {r.x, r.y, r.radius}) {
      s += ' ';
      append_number(s, v);
    }
    if (options.velocities) {
      for (double v : {r.vx, r.vy, r.omega}) {
        s += ' ';
        append_number(s, v);
      }
    }
    s += '\n';
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out)
    throw io_error("lithodem: cannot open packing file '" + path.string() +
                   "' for writing: " + detail::packing_errno());
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
  out.flush();
  if (!out)
    throw io_error("lithodem: writing packing file '" + path.string() +
                   "' failed: " + detail::packing_errno());
}

/// The particles of a 2D scene as records (id = the scene's stable id, in slot order).
template <class Sim>
std::vector<packing_record> packing_of(const Sim& sim) {
  static_assert(Sim::dim == 2, "packing files hold 2D packings (id x y r [vx vy omega])");
  const auto& p = sim.particles();
  std::vector<packing_record> out(p.size());
  for (std::size_t s = 0; s < p.size(); ++s) {
    auto& r = out[s];
    r.id = p.ids()[s];
    r.x = static_cast<double>(p.positions()[s][0]);
    r.y = static_cast<double>(p.positions()[s][1]);
    r.radius = static_cast<double>(p.radii()[s]);
    r.has_velocity = true;
    r.vx = static_cast<double>(p.velocities()[s][0]);
    r.vy = static_cast<double>(p.velocities()[s][1]);
    r.omega = static_cast<double>(p.omegas()[s]);
  }
  return out;
}

/// Writes the particles of a 2D scene to a packing file.
template <class Sim>
void write_packing(const Sim& sim, const std::filesystem::path& path,
                   const packing_write_options& options = {}) {
  write_packing(path, packing_of(sim), options);
}

/// Adds the records to a 2D scene with density \p density (kg/m^3) and the mass convention
/// \p mass; records without a velocity start at rest. Returns the scene id of each record,
/// in record order.
/// \throws invalid_parameter if density is not > 0 (before anything is added).
template <class Sim>
std::vector<particle_id> add_packing(Sim& sim, const std::vector<packing_record>& records,
                                     double density, packing_mass mass = packing_mass::disc) {
  static_assert(Sim::dim == 2, "packing files hold 2D packings (id x y r [vx vy omega])");
  using scalar = typename Sim::scalar;
  using vec = typename Sim::vec;
  check::positive("add_packing.density", density);
  std::vector<particle_id> ids;
  ids.reserve(records.size());
  for (const auto& r : records) {
    const vec x(static_cast<scalar>(r.x), static_cast<scalar>(r.y));
    const vec v(static_cast<scalar>(r.vx), static_cast<scalar>(r.vy));
    const auto w = static_cast<scalar>(r.omega);
    const auto rad = static_cast<scalar>(r.radius);
    if (mass == packing_mass::disc) {
      ids.push_back(sim.add_particle(x, rad, static_cast<scalar>(density), v, w));
    } else {
      const double m = 4.0 / 3.0 * std::numbers::pi * r.radius * r.radius * r.radius * density;
      const double inertia = 0.4 * m * r.radius * r.radius;
      ids.push_back(sim.add_particle_with_mass(x, rad, static_cast<scalar>(m),
                                               static_cast<scalar>(inertia), v, w));
    }
  }
  return ids;
}

}  // namespace lithodem::io

#endif
