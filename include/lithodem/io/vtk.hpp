/// \file vtk.hpp
/// \brief VTK output for ParaView: particles, contacts and walls as XML PolyData (.vtp), and
/// .pvd collections that make a time series of them.
///
/// Files are VTK XML PolyData (file version 0.1, which every VTK since 6.0 and ParaView since
/// 4.0 reads; header_type UInt64), in one of two encodings:
/// - vtk_encoding::appended_raw (default): the XML header lists the arrays, their bytes
///   follow unencoded in one `<AppendedData encoding="raw">` block (each array preceded by
///   its byte count as UInt64), in the machine's byte order, which the header states. Small
///   and fast to write and to load.
/// - vtk_encoding::ascii: every value inline as text, in its shortest exact form
///   (io/number_format.hpp): readable, diffable, and read back bit-identical.
///
/// What each file holds (2D scenes are written in the plane z = 0, their angular velocity,
/// torque and moment as (0, 0, w)):
/// - particles: one point and one vertex cell per particle; point data `id`, `radius`,
///   `mass`, `velocity`, `angular_velocity`, `force`, `torque` (resultants of the last force
///   evaluation), `rotation_angle` (2D, rad) or `orientation` (3D, quaternion w x y z),
///   `fixity` (bit mask, see core/particle_store.hpp). In ParaView, a Glyph filter with
///   "Sphere", scale array `radius` and scale factor 2 draws the particles true to size.
/// - contacts: the particle centres as points, one line cell per touching particle pair (and,
///   for a bonded law, per intact bond, touching or not); cell data `id_i`, `id_j`,
///   `normal_force` (N, compression positive), `shear_force` (N, magnitude), `force` (on j,
///   N), `normal` (from i to j), `overlap` (m), `moment` (pure moment on j, N m) and, for a
///   bonded law, `bonded` (1 for a bond, 0 for a plain contact). The force is the contact
///   law evaluated at the current state with the committed contact history and no history
///   increment; it equals the force of the last step except for dashpot terms, which see the
///   end-of-step velocity instead of the mid-step one.
/// - walls: one line segment (2D) or polygon (3D) per wall, the infinite wall clipped to a
///   box (the detection domain by default); a wall that misses the box is drawn as a segment
///   or square of the box's diagonal centred on the point of the wall nearest to the box
///   centre, so that cell k is always wall k. Cell data `wall`, `normal`, `velocity`,
///   `force` (by the particles on the wall, N), `stress` (Pa, compression positive),
///   `contacts`, `displacement` (m), `servo`, `target_stress` (Pa).
/// - cracks: the broken bonds of an event log, one point and one vertex cell per break at
///   the bond's contact point; cell data `step`, `time` (s), `mode` (contact::failure_mode:
///   1 tension, 2 compression, 3 shear, 4 rolling), `id_i`, `id_j`, `released_energy` (J, per
///   m thickness in 2D). A crack file of a series holds every break up to its time, so the
///   cracks grow frame by frame beside the particle snapshots.
/// Every file carries field data `TimeValue` (simulated time, s, which ParaView shows as the
/// time of a single file) and `step`.
///
/// A .pvd collection lists (time, file) pairs; pvd_writer (io/pvd.hpp) rewrites it after every
/// added snapshot, so the series opens in ParaView while the run is still going or after it was
/// killed. vtk_series writes particle, contact and wall snapshots and their three
/// collections in one call.
///
/// The writers read the scene's public accessors only; they allocate and format and are
/// meant to be called every few thousand steps, not every step.
#ifndef LITHODEM_IO_VTK_HPP
#define LITHODEM_IO_VTK_HPP

#include <lithodem/boundary/wall.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/box.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/io/number_format.hpp>
#include <lithodem/io/pvd.hpp>
#include <lithodem/scene/event_log.hpp>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace lithodem::io {

/// How the arrays of a .vtp file are stored.
enum class vtk_encoding : std::uint8_t {
  appended_raw,  ///< binary, unencoded, in one AppendedData block (default)
  ascii,         ///< text inline, shortest exact form
};

/// Options of the .vtp writers.
struct vtk_options {
  vtk_encoding encoding = vtk_encoding::appended_raw;  ///< array storage
};

namespace detail {

template <class T>
constexpr const char* vtk_type_name() {
  if constexpr (std::is_same_v<T, float>) return "Float32";
  else if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "UInt8";
  else if constexpr (std::is_same_v<T, std::uint32_t>) return "UInt32";
  else if constexpr (std::is_same_v<T, std::uint64_t>) return "UInt64";
  else static_assert(sizeof(T) == 0, "vtk: unsupported array element type");
}

/// One data array of a .vtp file: its bytes and how to print them.
struct vtk_array {
  std::string name;
  const char* type = "Float64";
  int components = 1;
  std::size_t values = 0;  // number of scalars (tuples x components)
  std::vector<unsigned char> bytes;
  void (*append_ascii)(std::string&, const unsigned char*, std::size_t) = nullptr;
};

template <class T>
void vtk_append_ascii(std::string& out, const unsigned char* data, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) {
    T v;
    std::memcpy(&v, data + k * sizeof(T), sizeof(T));
    out.push_back(k % 12 == 0 ? '\n' : ' ');
    append_number(out, v);
  }
  out.push_back('\n');
}

template <class T>
vtk_array make_vtk_array(std::string name, int components, const std::vector<T>& values) {
  vtk_array a;
  a.name = std::move(name);
  a.type = vtk_type_name<T>();
  a.components = components;
  a.values = values.size();
  a.bytes.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  a.append_ascii = &vtk_append_ascii<T>;
  return a;
}

/// Cell kinds of PolyData.
enum class vtk_cells : std::uint8_t { verts, lines, polys };

/// Collects one PolyData piece and writes it.
class vtp_builder {
 public:
  void set_time(double t, std::uint64_t step) {
    m_field.clear();
    m_field.push_back(make_vtk_array("TimeValue", 1, std::vector<double>{t}));
    m_field.push_back(make_vtk_array("step", 1, std::vector<std::uint64_t>{step}));
  }
  template <class T>
  void set_points(const std::vector<T>& xyz) {
    m_points = make_vtk_array("Points", 3, xyz);
    m_npoints = xyz.size() / 3;
  }
  void set_cells(vtk_cells kind, const std::vector<std::int64_t>& connectivity,
                 const std::vector<std::int64_t>& offsets) {
    m_kind = kind;
    m_connectivity = make_vtk_array("connectivity", 1, connectivity);
    m_offsets = make_vtk_array("offsets", 1, offsets);
    m_ncells = offsets.size();
  }
  template <class T>
  void point_data(std::string name, int components, const std::vector<T>& v) {
    m_point_data.push_back(make_vtk_array(std::move(name), components, v));
  }
  template <class T>
  void cell_data(std::string name, int components, const std::vector<T>& v) {
    m_cell_data.push_back(make_vtk_array(std::move(name), components, v));
  }
  /// Names the arrays ParaView colours and glyphs by default.
  void set_active(std::string point_scalars, std::string point_vectors, std::string cell_scalars,
                  std::string cell_vectors) {
    m_active[0] = std::move(point_scalars);
    m_active[1] = std::move(point_vectors);
    m_active[2] = std::move(cell_scalars);
    m_active[3] = std::move(cell_vectors);
  }

  /// Writes the file (to <path>.tmp, then renamed, so that a reader never sees half a file).
  void write(const std::filesystem::path& path, vtk_encoding enc) const {
    const bool ascii = enc == vtk_encoding::ascii;
    std::string x;
    std::uint64_t offset = 0;
    std::vector<const vtk_array*> appended;
    auto array_xml = [&](const vtk_array& a, const char* indent, bool field) {
      x += indent;
      x += "<DataArray type=\"";
      x += a.type;
      x += "\" Name=\"";
      x += xml_escape(a.name);
      x += "\" NumberOfComponents=\"";
      append_number(x, a.components);
      x += '"';
      if (field) {
        x += " NumberOfTuples=\"";
        append_number(x, a.values / static_cast<std::size_t>(a.components));
        x += '"';
      }
      if (ascii) {
        x += " format=\"ascii\">";
        a.append_ascii(x, a.bytes.data(), a.values);
        x += indent;
        x += "</DataArray>\n";
      } else {
        x += " format=\"appended\" offset=\"";
        append_number(x, offset);
        x += "\"/>\n";
        offset += sizeof(std::uint64_t) + a.bytes.size();
        appended.push_back(&a);
      }
    };
    x += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"";
    x += std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    x += "\" header_type=\"UInt64\">\n  <PolyData>\n";
    if (!m_field.empty()) {
      x += "    <FieldData>\n";
      for (const auto& a : m_field) array_xml(a, "      ", true);
      x += "    </FieldData>\n";
    }
    x += "    <Piece NumberOfPoints=\"";
    append_number(x, m_npoints);
    for (auto [k, name] : {std::pair{vtk_cells::verts, "NumberOfVerts"},
                           std::pair{vtk_cells::lines, "NumberOfLines"}}) {
      x += "\" ";
      x += name;
      x += "=\"";
      append_number(x, k == m_kind ? m_ncells : std::size_t{0});
    }
    x += "\" NumberOfStrips=\"0\" NumberOfPolys=\"";
    append_number(x, m_kind == vtk_cells::polys ? m_ncells : std::size_t{0});
    x += "\">\n";
    auto data_section = [&](const char* tag, const std::vector<vtk_array>& arrays,
                            const std::string& scalars, const std::string& vectors) {
      x += "      <";
      x += tag;
      if (!scalars.empty()) x += " Scalars=\"" + xml_escape(scalars) + "\"";
      if (!vectors.empty()) x += " Vectors=\"" + xml_escape(vectors) + "\"";
      x += ">\n";
      for (const auto& a : arrays) array_xml(a, "        ", false);
      x += "      </";
      x += tag;
      x += ">\n";
    };
    data_section("PointData", m_point_data, m_active[0], m_active[1]);
    data_section("CellData", m_cell_data, m_active[2], m_active[3]);
    x += "      <Points>\n";
    array_xml(m_points, "        ", false);
    x += "      </Points>\n";
    const char* cell_tag = m_kind == vtk_cells::verts   ? "Verts"
                           : m_kind == vtk_cells::lines ? "Lines"
                                                        : "Polys";
    x += "      <";
    x += cell_tag;
    x += ">\n";
    array_xml(m_connectivity, "        ", false);
    array_xml(m_offsets, "        ", false);
    x += "      </";
    x += cell_tag;
    x += ">\n    </Piece>\n  </PolyData>\n";
    if (!ascii) x += "  <AppendedData encoding=\"raw\">\n   _";

    std::filesystem::path tmp = path;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out)
        throw io_error("lithodem: cannot open VTK file '" + tmp.string() +
                       "' for writing: " + vtk_errno());
      out.write(x.data(), static_cast<std::streamsize>(x.size()));
      if (!ascii) {
        for (const vtk_array* a : appended) {
          const std::uint64_t n = a->bytes.size();
          out.write(reinterpret_cast<const char*>(&n), sizeof(n));
          out.write(reinterpret_cast<const char*>(a->bytes.data()),
                    static_cast<std::streamsize>(n));
        }
        out << "\n  </AppendedData>\n";
      }
      out << "</VTKFile>\n";
      out.flush();
      if (!out) {
        out.close();
        std::error_code ignore;
        std::filesystem::remove(tmp, ignore);
        throw io_error("lithodem: writing VTK file '" + tmp.string() + "' failed: " + vtk_errno());
      }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec)
      throw io_error("lithodem: cannot move '" + tmp.string() + "' to '" + path.string() +
                     "': " + ec.message());
  }

 private:
  std::vector<vtk_array> m_field, m_point_data, m_cell_data;
  vtk_array m_points, m_connectivity, m_offsets;
  std::size_t m_npoints = 0, m_ncells = 0;
  vtk_cells m_kind = vtk_cells::verts;
  std::string m_active[4];
};

/// Appends a position or vector as three components (z = 0 in 2D).
template <class S, class V>
void push3(std::vector<S>& out, const V& v) {
  out.push_back(static_cast<S>(v[0]));
  out.push_back(static_cast<S>(v[1]));
  if constexpr (V::RowsAtCompileTime == 3) {
    out.push_back(static_cast<S>(v[2]));
  } else {
    out.push_back(S(0));
  }
}
/// Appends an angular quantity as three components ((0, 0, w) in 2D).
template <class S, class W>
void push_angular(std::vector<S>& out, const W& w) {
  if constexpr (std::is_arithmetic_v<W>) {
    out.push_back(S(0));
    out.push_back(S(0));
    out.push_back(static_cast<S>(w));
  } else {
    out.push_back(static_cast<S>(w[0]));
    out.push_back(static_cast<S>(w[1]));
    out.push_back(static_cast<S>(w[2]));
  }
}

/// Relative kinematics of pair (i, j) as the engine computes them (contact/pair.hpp).
template <class Sim>
contact::pair_kinematics<typename Sim::space_type> pair_kinematics_of(
    const Sim& sim, slot_index i, slot_index j,
    const contact::pair_geometry<typename Sim::space_type>& g) {
  using Space = typename Sim::space_type;
  using vec = typename Sim::vec;
  const auto& v = sim.particles().velocities();
  const auto& w = sim.particles().omegas();
  contact::pair_kinematics<Space> k;
  k.v_rel = (v[j] + geom::rotational_velocity<Space>(w[j], vec(-g.lever_j * g.normal))) -
            (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
  k.omega_rel = w[j] - w[i];
  return k;
}

/// The box walls are clipped to: the given one, else the domain, else the particles'
/// bounding box grown by the largest radius.
template <class Sim>
box<typename Sim::space_type> wall_clip_box(
    const Sim& sim, const std::optional<box<typename Sim::space_type>>& clip) {
  using Space = typename Sim::space_type;
  if (clip) {
    if (!clip->valid())
      throw invalid_parameter("write_walls_vtp.clip.extent_min",
                              static_cast<double>(clip->extent().minCoeff()),
                              "> 0 (hi must exceed lo along every axis)");
    return *clip;
  }
  if (sim.domain().valid()) return sim.domain();
  const auto& p = sim.particles();
  box<Space> b;
  if (p.size() > 0) {
    b.lo = b.hi = p.positions()[0];
    for (const auto& x : p.positions()) {
      b.lo = b.lo.cwiseMin(x);
      b.hi = b.hi.cwiseMax(x);
    }
    b.lo.array() -= p.max_radius();
    b.hi.array() += p.max_radius();
  }
  if (!b.valid())
    throw invalid_parameter("write_walls_vtp.clip", 0,
                            "a box of positive extent: set a domain, add a particle, or pass a "
                            "clip box");
  return b;
}

/// The outline of wall \p w in box \p b: 2 points (2D) or 3 to 6 points in order (3D).
template <class Space, class Wall>
std::vector<typename Space::vec> wall_outline(const Wall& w, const box<Space>& b) {
  using vec = typename Space::vec;
  using S = typename Space::scalar;
  std::vector<vec> pts;
  const vec& n = w.normal;
  const vec c = S(0.5) * (b.lo + b.hi);
  const S half = S(0.5) * (b.hi - b.lo).norm();
  const vec centre = c - (c - w.point).dot(n) * n;
  if constexpr (Space::dim == 2) {
    const vec d(-n[1], n[0]);
    S t0 = -std::numeric_limits<S>::infinity(), t1 = std::numeric_limits<S>::infinity();
    bool hit = true;
    for (int k = 0; k < 2 && hit; ++k) {
      if (std::abs(d[k]) < S(1e-12)) {
        if (w.point[k] < b.lo[k] || w.point[k] > b.hi[k]) hit = false;
        continue;
      }
      const S a = (b.lo[k] - w.point[k]) / d[k], e = (b.hi[k] - w.point[k]) / d[k];
      t0 = std::max(t0, std::min(a, e));
      t1 = std::min(t1, std::max(a, e));
    }
    if (hit && t0 < t1) {
      pts.push_back(w.point + t0 * d);
      pts.push_back(w.point + t1 * d);
    } else {
      pts.push_back(centre - half * d);
      pts.push_back(centre + half * d);
    }
  } else {
    const vec a = std::abs(n[0]) < S(0.9) ? vec::UnitX() : vec::UnitY();
    const vec u = n.cross(a).normalized();
    const vec v = n.cross(u);
    const S tol = S(1e-9) * (b.hi - b.lo).norm();
    // Intersections of the plane with the 12 box edges.
    for (int axis = 0; axis < 3; ++axis) {
      const int p = (axis + 1) % 3, q = (axis + 2) % 3;
      for (int cp = 0; cp < 2; ++cp) {
        for (int cq = 0; cq < 2; ++cq) {
          vec e0, e1;
          e0[axis] = b.lo[axis];
          e1[axis] = b.hi[axis];
          e0[p] = e1[p] = cp ? b.hi[p] : b.lo[p];
          e0[q] = e1[q] = cq ? b.hi[q] : b.lo[q];
          const S d0 = (e0 - w.point).dot(n), d1 = (e1 - w.point).dot(n);
          if ((d0 > 0 && d1 > 0) || (d0 < 0 && d1 < 0) || d0 == d1) continue;
          const vec x = e0 + (d0 / (d0 - d1)) * (e1 - e0);
          bool dup = false;
          for (const auto& y : pts) dup = dup || (x - y).norm() <= tol;
          if (!dup) pts.push_back(x);
        }
      }
    }
    if (pts.size() >= 3) {
      vec m = vec::Zero();
      for (const auto& y : pts) m += y;
      m /= static_cast<S>(pts.size());
      std::sort(pts.begin(), pts.end(), [&](const vec& p1, const vec& p2) {
        return std::atan2((p1 - m).dot(v), (p1 - m).dot(u)) <
               std::atan2((p2 - m).dot(v), (p2 - m).dot(u));
      });
    } else {
      pts.clear();
      pts.push_back(centre - half * u - half * v);
      pts.push_back(centre + half * u - half * v);
      pts.push_back(centre + half * u + half * v);
      pts.push_back(centre - half * u + half * v);
    }
  }
  return pts;
}

}  // namespace detail

/// Writes the particles of \p sim to a .vtp file (see the file comment for the arrays).
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_particles_vtp(const Sim& sim, const std::filesystem::path& path,
                         const vtk_options& options = {}) {
  using S = typename Sim::scalar;
  const auto& p = sim.particles();
  const std::size_t n = p.size();
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz, vel, angv, force, torque;
  xyz.reserve(3 * n);
  vel.reserve(3 * n);
  angv.reserve(3 * n);
  force.reserve(3 * n);
  torque.reserve(3 * n);
  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t s = 0; s < n; ++s) {
    detail::push3(xyz, p.positions()[s]);
    detail::push3(vel, p.velocities()[s]);
    detail::push_angular(angv, p.omegas()[s]);
    detail::push3(force, p.forces()[s]);
    detail::push_angular(torque, p.torques()[s]);
    conn[s] = static_cast<std::int64_t>(s);
    offs[s] = static_cast<std::int64_t>(s + 1);
  }
  b.set_points(xyz);
  b.set_cells(detail::vtk_cells::verts, conn, offs);
  b.point_data("id", 1, std::vector<std::uint32_t>(p.ids().begin(), p.ids().end()));
  b.point_data("radius", 1, p.radii());
  b.point_data("mass", 1, p.masses());
  b.point_data("velocity", 3, vel);
  b.point_data("angular_velocity", 3, angv);
  b.point_data("force", 3, force);
  b.point_data("torque", 3, torque);
  if constexpr (Sim::dim == 2) {
    b.point_data("rotation_angle", 1, p.rotations());
  } else {
    std::vector<S> q;
    q.reserve(4 * n);
    for (const auto& r : p.rotations()) {
      q.push_back(r.w());
      q.push_back(r.x());
      q.push_back(r.y());
      q.push_back(r.z());
    }
    b.point_data("orientation", 4, q);
  }
  b.point_data("fixity", 1, p.fixities());
  b.set_active("radius", "velocity", "", "");
  b.write(path, options.encoding);
}

/// Writes the touching contacts (and, for a bonded law, the intact bonds) of \p sim to a
/// .vtp file (see the file comment for the arrays). Contacts are those of the contact store,
/// i.e. of the last detection rebuild; between rebuilds the Verlet skin guarantees that they
/// include every touching pair.
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_contacts_vtp(const Sim& sim, const std::filesystem::path& path,
                        const vtk_options& options = {}) {
  using S = typename Sim::scalar;
  using vec = typename Sim::vec;
  using Space = typename Sim::space_type;
  const auto& p = sim.particles();
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz;
  xyz.reserve(3 * p.size());
  for (const auto& x : p.positions()) detail::push3(xyz, x);
  b.set_points(xyz);

  std::vector<std::int64_t> conn, offs;
  std::vector<std::uint32_t> id_i, id_j;
  std::vector<S> fn, fs, force, normal, overlap, moment;
  std::vector<std::uint8_t> bonded;
  auto record = [&](slot_index i, slot_index j, const contact::pair_geometry<Space>& g,
                    const contact::pair_force<Space>& f, bool is_bond) {
    conn.push_back(i);
    conn.push_back(j);
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    id_i.push_back(p.ids()[i]);
    id_j.push_back(p.ids()[j]);
    const S f_n = f.force.dot(g.normal);
    fn.push_back(f_n);
    fs.push_back(vec(f.force - f_n * g.normal).norm());
    detail::push3(force, f.force);
    detail::push3(normal, g.normal);
    overlap.push_back(g.overlap);
    detail::push_angular(moment, f.moment);
    bonded.push_back(is_bond ? 1 : 0);
  };
  const auto& cs = sim.contacts();
  for (std::size_t c = 0; c < cs.size(); ++c) {
    if constexpr (Sim::has_bonds) {
      if (sim.bonds().find(cs.keys()[c]) != npos32) continue;  // written with its bond
    }
    const slot_index i = cs.slots_i()[c], j = cs.slots_j()[c];
    const auto g = sim.geometry(i, j);
    if (!(g.overlap > 0)) continue;
    const auto k = detail::pair_kinematics_of(sim, i, j, g);
    record(i, j, g, sim.law().contact(g, k, S(0), cs.state(c)).f, false);
  }
  if constexpr (Sim::has_bonds) {
    const auto& bs = sim.bonds();
    for (std::size_t q = 0; q < bs.size(); ++q) {
      const slot_index i = bs.slots_i()[q], j = bs.slots_j()[q];
      const auto g = sim.geometry(i, j);
      const auto k = detail::pair_kinematics_of(sim, i, j, g);
      const std::uint32_t c = cs.find(bs.keys()[q]);
      const typename Sim::contact_state st =
          c != npos32 ? cs.state(c) : typename Sim::contact_state{};
      record(i, j, g, sim.law().bonded(g, k, S(0), st, bs.states()[q]).f, true);
    }
  }
  b.set_cells(detail::vtk_cells::lines, conn, offs);
  b.cell_data("id_i", 1, id_i);
  b.cell_data("id_j", 1, id_j);
  b.cell_data("normal_force", 1, fn);
  b.cell_data("shear_force", 1, fs);
  b.cell_data("force", 3, force);
  b.cell_data("normal", 3, normal);
  b.cell_data("overlap", 1, overlap);
  b.cell_data("moment", 3, moment);
  if constexpr (Sim::has_bonds) b.cell_data("bonded", 1, bonded);
  b.set_active("", "", "normal_force", "force");
  b.write(path, options.encoding);
}

/// Writes the walls of \p sim to a .vtp file, clipped to \p clip (default: the detection
/// domain, else the particles' bounding box). See the file comment for the arrays.
/// \throws invalid_parameter if no clip box of positive extent exists; io_error if the file
/// cannot be written.
template <class Sim>
requires(Sim::has_walls) void write_walls_vtp(
    const Sim& sim, const std::filesystem::path& path, const vtk_options& options = {},
    const std::optional<box<typename Sim::space_type>>& clip = std::nullopt) {
  using S = typename Sim::scalar;
  using Space = typename Sim::space_type;
  const auto& walls = sim.walls();
  const box<Space> bx = walls.empty() ? box<Space>{} : detail::wall_clip_box(sim, clip);
  detail::vtp_builder b;
  b.set_time(sim.time(), sim.step_count());
  std::vector<S> xyz, normal, velocity, force, disp, stress, target;
  std::vector<std::uint32_t> index, contacts;
  std::vector<std::uint8_t> servo;
  std::vector<std::int64_t> conn, offs;
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const auto& w = walls[k];
    for (const auto& x : detail::wall_outline<Space>(w, bx)) {
      conn.push_back(static_cast<std::int64_t>(xyz.size() / 3));
      detail::push3(xyz, x);
    }
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    index.push_back(static_cast<std::uint32_t>(k));
    detail::push3(normal, w.normal);
    detail::push3(velocity, w.velocity);
    detail::push3(force, w.force);
    detail::push3(disp, w.displacement);
    stress.push_back(w.stress());
    target.push_back(w.target_stress);
    contacts.push_back(w.contacts);
    servo.push_back(w.control == boundary::wall_control::servo ? 1 : 0);
  }
  b.set_points(xyz);
  b.set_cells(Sim::dim == 2 ? detail::vtk_cells::lines : detail::vtk_cells::polys, conn, offs);
  b.cell_data("wall", 1, index);
  b.cell_data("normal", 3, normal);
  b.cell_data("velocity", 3, velocity);
  b.cell_data("force", 3, force);
  b.cell_data("stress", 1, stress);
  b.cell_data("contacts", 1, contacts);
  b.cell_data("displacement", 3, disp);
  b.cell_data("servo", 1, servo);
  b.cell_data("target_stress", 1, target);
  b.set_active("", "", "stress", "force");
  b.write(path, options.encoding);
}

/// Writes the breaks of \p log with a step at most \p step (all of them by default) to a .vtp
/// file: one point and one vertex cell per break (see the file comment for the arrays), field
/// data `TimeValue` = \p time and `step` = \p step. A log without breaks gives a file of no
/// points, which ParaView opens as an empty data set.
/// \throws io_error if the file cannot be written.
template <class Space>
void write_cracks_vtp(const event_log<Space>& log, const std::filesystem::path& path, double time,
                      std::uint64_t step, const vtk_options& options = {}) {
  detail::vtp_builder b;
  b.set_time(time, step);
  std::vector<double> xyz, t, energy;
  std::vector<std::uint64_t> steps;
  std::vector<std::uint8_t> mode;
  std::vector<std::uint32_t> id_i, id_j;
  std::vector<std::int64_t> conn, offs;
  for (const auto& e : log.events()) {
    if (e.step > step) continue;
    conn.push_back(static_cast<std::int64_t>(steps.size()));
    offs.push_back(static_cast<std::int64_t>(conn.size()));
    detail::push3(xyz, e.position);
    steps.push_back(e.step);
    t.push_back(e.time);
    mode.push_back(static_cast<std::uint8_t>(e.mode));
    id_i.push_back(e.id_i);
    id_j.push_back(e.id_j);
    energy.push_back(e.released_energy);
  }
  b.set_points(xyz);
  b.set_cells(detail::vtk_cells::verts, conn, offs);
  b.cell_data("step", 1, steps);
  b.cell_data("time", 1, t);
  b.cell_data("mode", 1, mode);
  b.cell_data("id_i", 1, id_i);
  b.cell_data("id_j", 1, id_j);
  b.cell_data("released_energy", 1, energy);
  b.set_active("", "", "mode", "");
  b.write(path, options.encoding);
}

/// What vtk_series writes.
struct vtk_series_options {
  vtk_options vtk{};      ///< encoding of the .vtp files
  bool particles = true;  ///< write particles_<step>.vtp and particles.pvd
  bool contacts = true;   ///< write contacts_<step>.vtp and contacts.pvd
  bool walls = true;      ///< write walls_<step>.vtp and walls.pvd (scenes with walls)
  bool cracks = true;     ///< write cracks_<step>.vtp and cracks.pvd (bonded laws)
  std::string prefix{};   ///< prefix of every file name (e.g. "settle_")
  bool resume = false;    ///< keep the data sets of existing collections (resumed run)
};

/// Snapshots of a scene in a folder: `<prefix>particles_<step>.vtp`, `<prefix>contacts_...`,
/// `<prefix>walls_...`, `<prefix>cracks_...` (bonded laws: the breaks so far; step zero-padded
/// to 10 digits) and one .pvd collection per kind.
class vtk_series {
 public:
  /// Writes into \p dir (created if missing).
  /// \throws io_error if the folder cannot be created.
  explicit vtk_series(std::filesystem::path dir, vtk_series_options options = {})
      : m_dir(std::move(dir)), m_options(std::move(options)),
        m_particles(m_dir / (m_options.prefix + "particles.pvd"), m_options.resume),
        m_contacts(m_dir / (m_options.prefix + "contacts.pvd"), m_options.resume),
        m_walls(m_dir / (m_options.prefix + "walls.pvd"), m_options.resume),
        m_cracks(m_dir / (m_options.prefix + "cracks.pvd"), m_options.resume) {
    std::error_code ec;
    std::filesystem::create_directories(m_dir, ec);
    if (ec)
      throw io_error("lithodem: cannot create output folder '" + m_dir.string() +
                     "': " + ec.message());
  }

  /// Writes one snapshot of \p sim and updates the collections.
  template <class Sim>
  void write(const Sim& sim) {
    const auto name = [&](const char* kind) { return file_name(kind, sim.step_count()); };
    if (m_options.particles) {
      const auto f = name("particles");
      write_particles_vtp(sim, f, m_options.vtk);
      m_particles.add(sim.time(), f);
    }
    if (m_options.contacts) {
      const auto f = name("contacts");
      write_contacts_vtp(sim, f, m_options.vtk);
      m_contacts.add(sim.time(), f);
    }
    if constexpr (Sim::has_walls) {
      if (m_options.walls) {
        const auto f = name("walls");
        write_walls_vtp(sim, f, m_options.vtk);
        m_walls.add(sim.time(), f);
      }
    }
    if constexpr (Sim::has_bonds) {
      if (m_options.cracks) {
        const auto f = name("cracks");
        write_cracks_vtp(sim.events(), f, static_cast<double>(sim.time()), sim.step_count(),
                         m_options.vtk);
        m_cracks.add(sim.time(), f);
      }
    }
    ++m_count;
  }

  /// Removes the snapshot of step \p step from every collection and deletes its files (a
  /// schedule that thins its snapshots as a run goes on).
  /// \throws io_error if a collection cannot be rewritten.
  void erase(std::uint64_t step) {
    for (auto [w, kind] : {std::pair{&m_particles, "particles"}, std::pair{&m_contacts, "contacts"},
                           std::pair{&m_walls, "walls"}, std::pair{&m_cracks, "cracks"}}) {
      std::error_code ec;
      const std::filesystem::path f = file_name(kind, step);
      std::filesystem::remove(f, ec);
      if (w->erase_file(f.filename().string()) > 0) w->write();
    }
  }

  /// The file of kind \p kind ("particles", "contacts", "walls", "cracks") at step \p step.
  std::filesystem::path file_name(const char* kind, std::uint64_t step) const {
    std::string s = std::to_string(step);
    if (s.size() < 10) s.insert(0, 10 - s.size(), '0');
    return m_dir / (m_options.prefix + kind + "_" + s + ".vtp");
  }

  /// Removes the snapshots later than \p time from the collections (resumed run).
  void drop_after(double time) {
    if (m_options.particles) m_particles.drop_after(time);
    if (m_options.contacts) m_contacts.drop_after(time);
    if (m_options.walls && std::filesystem::exists(m_walls.path())) m_walls.drop_after(time);
    if (m_options.cracks && std::filesystem::exists(m_cracks.path())) m_cracks.drop_after(time);
  }

  /// Number of snapshots written by this object.
  std::size_t snapshots() const noexcept { return m_count; }
  /// The output folder.
  const std::filesystem::path& directory() const noexcept { return m_dir; }
  /// The collections.
  const pvd_writer& particles_collection() const noexcept { return m_particles; }
  const pvd_writer& contacts_collection() const noexcept { return m_contacts; }
  const pvd_writer& walls_collection() const noexcept { return m_walls; }
  const pvd_writer& cracks_collection() const noexcept { return m_cracks; }

 private:
  std::filesystem::path m_dir;
  vtk_series_options m_options;
  pvd_writer m_particles, m_contacts, m_walls, m_cracks;
  std::size_t m_count = 0;
};

}  // namespace lithodem::io

#endif
