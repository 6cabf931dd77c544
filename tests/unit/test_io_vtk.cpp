// VTK output: the .vtp files parse as well-formed XML with an independent minimal parser,
// declare consistent counts, and their arrays (ASCII and appended binary) hold exactly the
// scene's values; walls are clipped correctly; crack files hold the breaks of an event log;
// .pvd collections list their snapshots.
#include <doctest/doctest.h>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/simulation.hpp>
#include <lithodem/detect/brute_force.hpp>
#include <lithodem/io/vtk.hpp>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

namespace {

fs::path out_dir() {
  const fs::path d = fs::path(LITHODEM_TEST_OUTPUT_DIR) / "io_vtk";
  fs::create_directories(d);
  return d;
}

// ------------------------------------------------------------ a minimal, strict XML parser

struct xml_node {
  std::string tag;
  std::map<std::string, std::string> attr;
  std::string text;
  std::vector<xml_node> kids;
  std::size_t raw_begin = 0, raw_end = 0;  // AppendedData payload (after '_')

  const xml_node& child(const std::string& t) const {
    for (const auto& k : kids)
      if (k.tag == t) return k;
    throw std::runtime_error("no <" + t + "> in <" + tag + ">");
  }
  bool has_child(const std::string& t) const {
    return std::any_of(kids.begin(), kids.end(), [&](const xml_node& k) { return k.tag == t; });
  }
  const std::string& at(const std::string& a) const {
    auto it = attr.find(a);
    if (it == attr.end()) throw std::runtime_error("<" + tag + "> has no attribute " + a);
    return it->second;
  }
};

class xml_parser {
 public:
  explicit xml_parser(const std::string& s) : m_s(s) {}
  xml_node document() {
    skip_ws();
    if (m_s.compare(m_pos, 5, "<?xml") == 0) {
      const auto e = m_s.find("?>", m_pos);
      if (e == std::string::npos) fail("unterminated prolog");
      m_pos = e + 2;
    }
    skip_ws();
    xml_node root = element();
    skip_ws();
    if (m_pos != m_s.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error("XML error at byte " + std::to_string(m_pos) + ": " + why);
  }
  void skip_ws() {
    while (m_pos < m_s.size() && std::isspace(static_cast<unsigned char>(m_s[m_pos]))) ++m_pos;
  }
  std::string name() {
    const std::size_t b = m_pos;
    while (m_pos < m_s.size() && (std::isalnum(static_cast<unsigned char>(m_s[m_pos])) ||
                                  m_s[m_pos] == '_' || m_s[m_pos] == ':' || m_s[m_pos] == '-'))
      ++m_pos;
    if (b == m_pos) fail("expected a name");
    return m_s.substr(b, m_pos - b);
  }
  static std::string unescape(const std::string& v) {
    std::string out;
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (v[k] != '&') {
        out.push_back(v[k]);
        continue;
      }
      const auto semi = v.find(';', k);
      if (semi == std::string::npos) throw std::runtime_error("raw '&' in attribute");
      const std::string e = v.substr(k + 1, semi - k - 1);
      if (e == "amp") out += '&';
      else if (e == "lt") out += '<';
      else if (e == "gt") out += '>';
      else if (e == "quot") out += '"';
      else if (e == "apos") out += '\'';
      else throw std::runtime_error("unknown entity &" + e + ";");
      k = semi;
    }
    return out;
  }
  xml_node element() {
    if (m_s[m_pos] != '<') fail("expected '<'");
    ++m_pos;
    xml_node n;
    n.tag = name();
    for (;;) {
      skip_ws();
      if (m_s.compare(m_pos, 2, "/>") == 0) {
        m_pos += 2;
        return n;
      }
      if (m_s[m_pos] == '>') {
        ++m_pos;
        break;
      }
      const std::string a = name();
      skip_ws();
      if (m_s[m_pos] != '=') fail("expected '=' after attribute " + a);
      ++m_pos;
      skip_ws();
      if (m_s[m_pos] != '"') fail("expected '\"'");
      const auto e = m_s.find('"', m_pos + 1);
      if (e == std::string::npos) fail("unterminated attribute");
      const std::string v = m_s.substr(m_pos + 1, e - m_pos - 1);
      if (v.find('<') != std::string::npos) fail("'<' in attribute value");
      if (!n.attr.emplace(a, unescape(v)).second) fail("duplicate attribute " + a);
      m_pos = e + 1;
    }
    if (n.tag == "AppendedData") {
      const auto u = m_s.find('_', m_pos);
      const auto e = m_s.rfind("</AppendedData>");
      if (u == std::string::npos || e == std::string::npos || e < u) fail("bad AppendedData");
      n.raw_begin = u + 1;
      n.raw_end = e;
      m_pos = e;
    }
    for (;;) {
      if (m_pos >= m_s.size()) fail("unterminated <" + n.tag + ">");
      if (m_s.compare(m_pos, 2, "</") == 0) {
        m_pos += 2;
        if (name() != n.tag) fail("mismatched closing tag for <" + n.tag + ">");
        skip_ws();
        if (m_s[m_pos] != '>') fail("expected '>'");
        ++m_pos;
        return n;
      }
      if (m_s[m_pos] == '<') {
        n.kids.push_back(element());
      } else {
        if (m_s[m_pos] == '&') fail("raw '&' in text");
        n.text.push_back(m_s[m_pos++]);
      }
    }
  }
  const std::string& m_s;
  std::size_t m_pos = 0;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  REQUIRE(in);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// ------------------------------------------------------------ a .vtp reader built on it

struct vtp {
  std::string bytes;
  xml_node root;
  const xml_node* piece = nullptr;
  std::size_t points = 0, cells = 0;
  std::string cell_kind;

  explicit vtp(const fs::path& p) : bytes(slurp(p)), root(xml_parser(bytes).document()) {
    REQUIRE(root.tag == "VTKFile");
    CHECK(root.at("type") == "PolyData");
    CHECK(root.at("version") == "0.1");
    CHECK(root.at("header_type") == "UInt64");
    CHECK(root.at("byte_order") ==
          (std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian"));
    piece = &root.child("PolyData").child("Piece");
    points = std::stoull(piece->at("NumberOfPoints"));
    std::size_t kinds = 0;
    for (const char* k : {"Verts", "Lines", "Polys", "Strips"}) {
      const std::size_t n = std::stoull(piece->at(std::string("NumberOf") + k));
      if (piece->has_child(k)) {
        cell_kind = k;
        cells = n;
        ++kinds;
      } else {
        CHECK(n == 0);
      }
    }
    CHECK(kinds == 1);
    if (root.has_child("AppendedData")) check_appended_tiling();
  }

  // Every appended block lies back to back, and the last one ends the payload.
  void check_appended_tiling() const {
    const auto& ad = root.child("AppendedData");
    CHECK(ad.at("encoding") == "raw");
    std::vector<std::size_t> offsets;
    collect_offsets(root, offsets);
    std::sort(offsets.begin(), offsets.end());
    std::size_t expect = 0;
    for (std::size_t off : offsets) {
      CHECK(off == expect);
      std::uint64_t n = 0;
      REQUIRE(ad.raw_begin + off + 8 <= ad.raw_end);
      std::memcpy(&n, bytes.data() + ad.raw_begin + off, 8);
      expect = off + 8 + n;
    }
    REQUIRE(ad.raw_begin + expect <= ad.raw_end);
    for (std::size_t k = ad.raw_begin + expect; k < ad.raw_end; ++k)
      CHECK(std::isspace(static_cast<unsigned char>(bytes[k])));
  }
  static void collect_offsets(const xml_node& n, std::vector<std::size_t>& out) {
    if (n.tag == "DataArray" && n.attr.count("offset")) out.push_back(std::stoull(n.at("offset")));
    for (const auto& k : n.kids) collect_offsets(k, out);
  }

  const xml_node& find_array(const xml_node& section, const std::string& name) const {
    for (const auto& k : section.kids)
      if (k.tag == "DataArray" && k.attr.count("Name") && k.at("Name") == name) return k;
    throw std::runtime_error("no DataArray " + name + " in <" + section.tag + ">");
  }

  // Decodes a DataArray to doubles (exact for every type the writers use).
  std::vector<double> decode(const xml_node& da) const {
    const std::string& type = da.at("type");
    std::vector<double> out;
    if (da.at("format") == "ascii") {
      const char* p = da.text.data();
      const char* end = p + da.text.size();
      while (p < end) {
        while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
        if (p == end) break;
        double v = 0;
        const auto r = std::from_chars(p, end, v);
        if (r.ec != std::errc{}) throw std::runtime_error("bad number in " + da.at("Name"));
        out.push_back(v);
        p = r.ptr;
      }
      return out;
    }
    REQUIRE(da.at("format") == "appended");
    const auto& ad = root.child("AppendedData");
    const std::size_t off = ad.raw_begin + std::stoull(da.at("offset"));
    std::uint64_t n = 0;
    std::memcpy(&n, bytes.data() + off, 8);
    const char* d = bytes.data() + off + 8;
    auto take = [&](auto tag) {
      using T = decltype(tag);
      REQUIRE(n % sizeof(T) == 0);
      for (std::size_t k = 0; k < n / sizeof(T); ++k) {
        T v;
        std::memcpy(&v, d + k * sizeof(T), sizeof(T));
        out.push_back(static_cast<double>(v));
      }
    };
    if (type == "Float64") take(double{});
    else if (type == "Float32") take(float{});
    else if (type == "Int64") take(std::int64_t{});
    else if (type == "UInt64") take(std::uint64_t{});
    else if (type == "UInt32") take(std::uint32_t{});
    else if (type == "UInt8") take(std::uint8_t{});
    else throw std::runtime_error("unexpected type " + type);
    return out;
  }

  // An array of a section with its declared number of components checked against the count.
  std::vector<double> get(const std::string& section, const std::string& name, int comps) const {
    const xml_node& sec =
        section == "FieldData" ? root.child("PolyData").child("FieldData") : piece->child(section);
    const xml_node& da = find_array(sec, name);
    CHECK(std::stoi(da.at("NumberOfComponents")) == comps);
    auto v = decode(da);
    std::size_t tuples = 0;
    if (section == "PointData" || section == "Points") tuples = points;
    else if (section == "CellData") tuples = cells;
    else tuples = std::stoull(da.at("NumberOfTuples"));
    CHECK(v.size() == tuples * static_cast<std::size_t>(comps));
    return v;
  }
  std::vector<double> connectivity() const {
    return decode(find_array(piece->child(cell_kind), "connectivity"));
  }
  std::vector<double> offsets() const {
    auto o = decode(find_array(piece->child(cell_kind), "offsets"));
    CHECK(o.size() == cells);
    return o;
  }
};

using scene2 = simulation<dim2, detect::brute_force, contact::linear_rolling>;

contact::linear_rolling_params law2() {
  contact::linear_rolling_params p;
  p.kn = 1.0e6;
  p.ks = 5.0e5;
  p.friction = 0.5;
  p.rolling_coefficient = 0.5;
  return p;
}

// Two fixed discs that overlap and slide past each other (building tangential and rolling
// history), a free one apart, a floor under the first two.
void build_pair_scene(scene2& sim) {
  const double r = 1e-3;
  sim.add_particle({0, 0}, r, 2500.0);
  sim.add_particle({1.9e-3, 0}, r, 2500.0, {0, 0.02}, 3.0);
  sim.add_particle({5e-3, 1e-3}, 0.8e-3, 2500.0, {0.1, -0.2}, -7.0);
  sim.particles().fixities()[0] = fix_all;
  sim.particles().fixities()[1] = fix_all;
  sim.add_wall(boundary::wall<dim2>::plane({0, -0.95e-3}, {0, 1}));
  sim.add_wall(boundary::wall<dim2>::plane({0, 1.0}, {0, -1}));  // far outside the domain
  sim.set_domain(box<dim2>{dim2::vec(-5e-3, -5e-3), dim2::vec(10e-3, 5e-3)});
  sim.set_gravity({0, -9.81});
  sim.set_time_step(1e-6);
}

}  // namespace

TEST_CASE("particles: every array holds the scene's values exactly, in both encodings") {
  scene2 sim(law2());
  build_pair_scene(sim);
  sim.run(50);
  for (auto enc : {io::vtk_encoding::appended_raw, io::vtk_encoding::ascii}) {
    CAPTURE(static_cast<int>(enc));
    const fs::path f =
        out_dir() / (enc == io::vtk_encoding::ascii ? "particles_ascii.vtp" : "particles_raw.vtp");
    io::write_particles_vtp(sim, f, {enc});
    const vtp v(f);
    const auto& p = sim.particles();
    REQUIRE(v.points == p.size());
    CHECK(v.cell_kind == "Verts");
    CHECK(v.piece->child("PointData").at("Scalars") == "radius");
    CHECK(v.cells == p.size());
    CHECK(v.get("FieldData", "TimeValue", 1) == std::vector<double>{sim.time()});
    CHECK(v.get("FieldData", "step", 1) == std::vector<double>{50.0});
    const auto xyz = v.get("Points", "Points", 3);
    const auto vel = v.get("PointData", "velocity", 3);
    const auto w = v.get("PointData", "angular_velocity", 3);
    const auto f3 = v.get("PointData", "force", 3);
    const auto t3 = v.get("PointData", "torque", 3);
    const auto id = v.get("PointData", "id", 1);
    const auto rad = v.get("PointData", "radius", 1);
    const auto mass = v.get("PointData", "mass", 1);
    const auto ang = v.get("PointData", "rotation_angle", 1);
    const auto fix = v.get("PointData", "fixity", 1);
    for (std::size_t s = 0; s < p.size(); ++s) {
      CHECK(xyz[3 * s] == p.positions()[s][0]);
      CHECK(xyz[3 * s + 1] == p.positions()[s][1]);
      CHECK(xyz[3 * s + 2] == 0.0);
      CHECK(vel[3 * s] == p.velocities()[s][0]);
      CHECK(vel[3 * s + 1] == p.velocities()[s][1]);
      CHECK(w[3 * s] == 0.0);
      CHECK(w[3 * s + 2] == p.omegas()[s]);
      CHECK(f3[3 * s] == p.forces()[s][0]);
      CHECK(f3[3 * s + 1] == p.forces()[s][1]);
      CHECK(t3[3 * s + 2] == p.torques()[s]);
      CHECK(id[s] == p.ids()[s]);
      CHECK(rad[s] == p.radii()[s]);
      CHECK(mass[s] == p.masses()[s]);
      CHECK(ang[s] == p.rotations()[s]);
      CHECK(fix[s] == p.fixities()[s]);
    }
    CHECK(ang[2] != 0.0);  // the free disc has turned: the angle is not trivially zero
    const auto conn = v.connectivity();
    const auto offs = v.offsets();
    for (std::size_t s = 0; s < p.size(); ++s) {
      CHECK(conn[s] == static_cast<double>(s));
      CHECK(offs[s] == static_cast<double>(s + 1));
    }
  }
}

TEST_CASE("contacts: one line per touching pair with the law's normal and shear force") {
  scene2 sim(law2());
  build_pair_scene(sim);
  sim.run(200);
  for (auto enc : {io::vtk_encoding::appended_raw, io::vtk_encoding::ascii}) {
    const fs::path f =
        out_dir() / (enc == io::vtk_encoding::ascii ? "contacts_ascii.vtp" : "contacts_raw.vtp");
    io::write_contacts_vtp(sim, f, {enc});
    const vtp v(f);
    CHECK(v.points == sim.particles().size());
    CHECK(v.cell_kind == "Lines");
    REQUIRE(v.cells == 1);  // discs 0 and 1 touch; disc 2 is apart
    const auto conn = v.connectivity();
    CHECK(conn == std::vector<double>{0, 1});
    CHECK(v.offsets() == std::vector<double>{2});
    CHECK(v.get("CellData", "id_i", 1) == std::vector<double>{0});
    CHECK(v.get("CellData", "id_j", 1) == std::vector<double>{1});
    const auto g = sim.geometry(0, 1);
    REQUIRE(g.overlap > 0);
    // No dashpots: F_n = k_n * overlap exactly; the shear force is the committed spring.
    const double fn = v.get("CellData", "normal_force", 1)[0];
    CHECK(fn == doctest::Approx(law2().kn * g.overlap).epsilon(1e-12));
    const auto& cs = sim.contacts();
    const std::uint32_t c = cs.find(pair_key::of(0, 1));
    REQUIRE(c != npos32);
    const double shear = std::abs(cs.state(c).shear);
    REQUIRE(shear > 0);
    CHECK(v.get("CellData", "shear_force", 1)[0] == doctest::Approx(shear).epsilon(1e-12));
    const auto force = v.get("CellData", "force", 3);
    const auto normal = v.get("CellData", "normal", 3);
    CHECK(normal[0] == doctest::Approx(g.normal[0]).epsilon(1e-14));
    CHECK(normal[1] == doctest::Approx(g.normal[1]).epsilon(1e-14));
    CHECK(std::hypot(force[0], force[1]) == doctest::Approx(std::hypot(fn, shear)).epsilon(1e-12));
    CHECK(v.get("CellData", "overlap", 1)[0] == g.overlap);
    const auto moment = v.get("CellData", "moment", 3);
    CHECK(moment[2] == doctest::Approx(cs.state(c).rolling).epsilon(1e-12));
    CHECK(std::abs(moment[2]) > 0);
    CHECK_THROWS(v.get("CellData", "bonded", 1));  // no bonded flag for an unbonded law
  }
}

TEST_CASE("walls: clipped to the domain, measured force and stress, far walls still drawn") {
  scene2 sim(law2());
  build_pair_scene(sim);
  sim.run(10);
  const fs::path f = out_dir() / "walls.vtp";
  io::write_walls_vtp(sim, f, {io::vtk_encoding::ascii});
  const vtp v(f);
  CHECK(v.cell_kind == "Lines");
  REQUIRE(v.cells == 2);
  REQUIRE(v.points == 4);
  const auto xyz = v.get("Points", "Points", 3);
  // Floor: the line y = -0.95 mm across the domain x in [-5, 10] mm.
  const double xa = std::min(xyz[0], xyz[3]), xb = std::max(xyz[0], xyz[3]);
  CHECK(xa == doctest::Approx(-5e-3));
  CHECK(xb == doctest::Approx(10e-3));
  CHECK(xyz[1] == doctest::Approx(-0.95e-3));
  CHECK(xyz[4] == doctest::Approx(-0.95e-3));
  // The far wall (y = 1 m) misses the domain: a segment of the domain's diagonal on it.
  const double len = std::hypot(xyz[9] - xyz[6], xyz[10] - xyz[7]);
  CHECK(len == doctest::Approx(std::hypot(15e-3, 10e-3)));
  CHECK(xyz[7] == doctest::Approx(1.0));
  const auto stress = v.get("CellData", "stress", 1);
  const auto force = v.get("CellData", "force", 3);
  const auto contacts = v.get("CellData", "contacts", 1);
  CHECK(stress[0] == sim.wall(0).stress());
  CHECK(stress[0] > 0);
  CHECK(force[1] == sim.wall(0).force[1]);
  CHECK(contacts == std::vector<double>{2, 0});
  CHECK(v.get("CellData", "wall", 1) == std::vector<double>{0, 1});
  CHECK(v.get("CellData", "normal", 3) == std::vector<double>{0, 1, 0, 0, -1, 0});
  // An explicit clip box.
  io::write_walls_vtp(sim, f, {}, box<dim2>{dim2::vec(-1e-3, -2e-3), dim2::vec(1e-3, 2e-3)});
  const vtp c(f);
  const auto p2 = c.get("Points", "Points", 3);
  CHECK(std::abs(p2[3] - p2[0]) == doctest::Approx(2e-3));
  CHECK_THROWS_AS(io::write_walls_vtp(sim, f, {}, box<dim2>{dim2::vec(0, 0), dim2::vec(0, 1)}),
                  invalid_parameter);
}

TEST_CASE("3D: quaternions, and planes clipped to a cube are the right polygons") {
  using scene3 = simulation<dim3, detect::brute_force, contact::linear_rolling>;
  scene3 sim(law2());
  // Both particles on the particle side of every wall.
  sim.add_particle({0.7, 0.7, 0.7}, 0.01, 2500.0, dim3::vec::Zero(), dim3::vec(1.0, -2.0, 0.5));
  sim.add_particle({0.8, 0.6, 0.7}, 0.01, 2500.0);
  sim.add_wall(boundary::wall<dim3>::plane({0, 0, 0.2}, {0, 0, 1}));
  sim.add_wall(boundary::wall<dim3>::plane({0.5, 0.5, 0.5}, {1, 1, 1}));  // normalised by plane()
  sim.add_wall(boundary::wall<dim3>::plane({1, 1, 1}, {-1, 0, 0}));       // lies in the face x = 1
  sim.set_domain(box<dim3>{dim3::vec(0, 0, 0), dim3::vec(1, 1, 1)});
  sim.set_time_step(1e-5);
  sim.run(100);
  const fs::path fp = out_dir() / "particles3.vtp";
  io::write_particles_vtp(sim, fp);
  const vtp vp(fp);
  const auto q = vp.get("PointData", "orientation", 4);
  const auto& rot = sim.particles().rotations()[0];
  CHECK(q[0] == rot.w());
  CHECK(q[1] == rot.x());
  CHECK(q[2] == rot.y());
  CHECK(q[3] == rot.z());
  CHECK(std::abs(q[0]) < 1.0);  // it has turned
  const auto w = vp.get("PointData", "angular_velocity", 3);
  CHECK(w[0] == 1.0);
  CHECK(w[1] == -2.0);
  CHECK(w[2] == 0.5);
  const auto xyz = vp.get("Points", "Points", 3);
  CHECK(xyz[5] == sim.particles().positions()[1][2]);

  const fs::path fw = out_dir() / "walls3.vtp";
  io::write_walls_vtp(sim, fw);
  const vtp vw(fw);
  CHECK(vw.cell_kind == "Polys");
  REQUIRE(vw.cells == 3);
  const auto pts = vw.get("Points", "Points", 3);
  const auto conn = vw.connectivity();
  const auto offs = vw.offsets();
  // Polygon area from the vertex order: correct only if the vertices go around the polygon.
  auto area = [&](std::size_t cell) {
    const std::size_t b = cell == 0 ? 0 : static_cast<std::size_t>(offs[cell - 1]);
    const std::size_t e = static_cast<std::size_t>(offs[cell]);
    double ax = 0, ay = 0, az = 0;
    for (std::size_t k = b; k < e; ++k) {
      const std::size_t i = static_cast<std::size_t>(conn[k]);
      const std::size_t j = static_cast<std::size_t>(conn[k + 1 < e ? k + 1 : b]);
      const double* u = &pts[3 * i];
      const double* v = &pts[3 * j];
      ax += u[1] * v[2] - u[2] * v[1];
      ay += u[2] * v[0] - u[0] * v[2];
      az += u[0] * v[1] - u[1] * v[0];
    }
    return 0.5 * std::sqrt(ax * ax + ay * ay + az * az);
  };
  CHECK(offs[0] == 4);  // z = 0.2 cuts the cube in a square
  CHECK(area(0) == doctest::Approx(1.0));
  CHECK(offs[1] - offs[0] == 6);  // x + y + z = 1.5: a regular hexagon
  CHECK(area(1) == doctest::Approx(3.0 * std::sqrt(3.0) / 4.0));
  CHECK(offs[2] - offs[1] == 4);  // the face x = 1 itself
  CHECK(area(2) == doctest::Approx(1.0));
}

TEST_CASE("bonded laws: bonds are written with bonded = 1, also when stretched apart") {
  using scene_b = simulation<dim2, detect::brute_force, contact::parallel_bond,
                             integrate::velocity_verlet, damping::none, boundary::no_walls>;
  scene_b sim;
  const double r = 1e-3;
  sim.add_particle({0, 0}, r, 2500.0);
  sim.add_particle({2 * r, 0}, r, 2500.0);
  REQUIRE(sim.install_bonds(1e-9) == 1);
  sim.add_particle({4 * r - 1e-5, 0}, r, 2500.0);  // touches 1, not bonded
  sim.particles().positions()[0][0] -= 2e-5;       // stretch the bond open: a gap of 20 um
  sim.invalidate();
  sim.update_contacts();
  const fs::path f = out_dir() / "bonded.vtp";
  io::write_contacts_vtp(sim, f, {io::vtk_encoding::ascii});
  const vtp v(f);
  REQUIRE(v.cells == 2);
  const auto bonded = v.get("CellData", "bonded", 1);
  const auto ii = v.get("CellData", "id_i", 1);
  const auto jj = v.get("CellData", "id_j", 1);
  const auto fn = v.get("CellData", "normal_force", 1);
  const auto ov = v.get("CellData", "overlap", 1);
  for (std::size_t k = 0; k < 2; ++k) {
    if (bonded[k] == 1) {
      CHECK(ii[k] == 0);
      CHECK(jj[k] == 1);
      CHECK(ov[k] == doctest::Approx(-2e-5));
      CHECK(fn[k] < 0);  // the stretched bond pulls: tension is negative
    } else {
      CHECK(bonded[k] == 0);
      CHECK(ii[k] == 1);
      CHECK(jj[k] == 2);
      CHECK(fn[k] == doctest::Approx(contact::parallel_bond_params{}.kn * 1e-5).epsilon(1e-9));
    }
  }
  CHECK(bonded[0] + bonded[1] == 1);
}

TEST_CASE("a float scene writes Float32 arrays") {
  simulation<dim2f, detect::brute_force, contact::linear> sim;
  sim.add_particle({0.1f, 0.2f}, 0.01f, 2500.0f);
  sim.add_wall(boundary::wall<dim2f>::plane({0, 0}, {0, 1}));
  sim.set_domain(box<dim2f>{dim2f::vec(-1.0f, -1.0f), dim2f::vec(1.0f, 1.0f)});
  const fs::path f = out_dir() / "float.vtp";
  io::write_particles_vtp(sim, f);
  const vtp v(f);
  CHECK(v.find_array(v.piece->child("Points"), "Points").at("type") == "Float32");
  CHECK(v.get("Points", "Points", 3)[1] == 0.2f);
  io::write_walls_vtp(sim, f);
  CHECK(vtp(f).cells == 1);
}

TEST_CASE("vtk_series and pvd collections list every snapshot with its time") {
  const fs::path dir = out_dir() / "series";
  fs::remove_all(dir);
  scene2 sim(law2());
  build_pair_scene(sim);
  {
    io::vtk_series series(dir, {.vtk = {}, .prefix = "run_"});
    for (int k = 0; k < 3; ++k) {
      sim.run(20);
      series.write(sim);
    }
    CHECK(series.snapshots() == 3);
  }
  for (const char* kind : {"particles", "contacts", "walls"}) {
    const fs::path pvd = dir / (std::string("run_") + kind + ".pvd");
    const std::string text = slurp(pvd);
    const xml_node root = xml_parser(text).document();
    CHECK(root.at("type") == "Collection");
    CHECK(root.child("Collection").kids.size() == 3);
    const auto entries = io::read_pvd(pvd);
    REQUIRE(entries.size() == 3);
    for (std::size_t k = 0; k < 3; ++k) {
      CHECK(entries[k].time == doctest::Approx(20e-6 * static_cast<double>(k + 1)).epsilon(1e-9));
      CHECK(entries[k].file.find('/') == std::string::npos);  // relative to the .pvd folder
      CHECK(fs::exists(dir / entries[k].file));
    }
    CHECK(entries[2].file == std::string("run_") + kind + "_0000000060.vtp");
  }
  // A resumed run keeps the existing data sets and drops those after its checkpoint.
  io::vtk_series resumed(dir, {.vtk = {}, .prefix = "run_", .resume = true});
  CHECK(resumed.particles_collection().entries().size() == 3);
  resumed.drop_after(41e-6);
  CHECK(io::read_pvd(dir / "run_particles.pvd").size() == 2);
  CHECK(io::read_pvd(dir / "run_walls.pvd").size() == 2);
  sim.run(5);
  resumed.write(sim);
  CHECK(io::read_pvd(dir / "run_contacts.pvd").size() == 3);
  CHECK_FALSE(fs::exists(dir / "run_particles.pvd.tmp"));
}

TEST_CASE("cracks: one vertex per break up to the file's step, with step, time and mode") {
  event_log<dim2> log;
  auto brk = [&](std::uint64_t step, double x, contact::failure_mode m) {
    break_event<dim2> e;
    e.step = step;
    e.time = 1e-7 * static_cast<double>(step);
    e.id_i = static_cast<particle_id>(step);
    e.id_j = static_cast<particle_id>(step + 1);
    e.position = dim2::vec(x, -2 * x);
    e.mode = m;
    e.released_energy = 0.25 * x;
    log.push(e);
  };
  brk(10, 1e-3, contact::failure_mode::tension);
  brk(10, 2e-3, contact::failure_mode::shear);
  brk(25, 3e-3, contact::failure_mode::rolling);
  brk(40, 4e-3, contact::failure_mode::compression);
  for (const auto enc : {io::vtk_encoding::ascii, io::vtk_encoding::appended_raw}) {
    const fs::path f = out_dir() / "cracks.vtp";
    // Up to step 25: the three breaks of steps 10 and 25, not the later one.
    io::write_cracks_vtp(log, f, 2.5e-6, 25, {enc});
    const vtp v(f);
    CHECK(v.cell_kind == "Verts");
    REQUIRE(v.cells == 3);
    REQUIRE(v.points == 3);
    CHECK(v.connectivity() == std::vector<double>{0, 1, 2});
    CHECK(v.offsets() == std::vector<double>{1, 2, 3});
    CHECK(v.get("FieldData", "TimeValue", 1) == std::vector<double>{2.5e-6});
    CHECK(v.get("FieldData", "step", 1) == std::vector<double>{25});
    CHECK(v.get("CellData", "step", 1) == std::vector<double>{10, 10, 25});
    CHECK(v.get("CellData", "time", 1) ==
          std::vector<double>{log.events()[0].time, log.events()[1].time, log.events()[2].time});
    CHECK(v.get("CellData", "mode", 1) == std::vector<double>{1, 3, 4});
    CHECK(v.get("CellData", "id_i", 1) == std::vector<double>{10, 10, 25});
    CHECK(v.get("CellData", "released_energy", 1) ==
          std::vector<double>{0.25 * 1e-3, 0.25 * 2e-3, 0.25 * 3e-3});
    CHECK(v.get("Points", "Points", 3) ==
          std::vector<double>{1e-3, -2e-3, 0, 2e-3, -4e-3, 0, 3e-3, -6e-3, 0});
    // No breaks yet: an empty, well-formed data set.
    io::write_cracks_vtp(log, f, 0.0, 5, {enc});
    const vtp e(f);
    CHECK(e.cells == 0);
    CHECK(e.points == 0);
    // Every break.
    io::write_cracks_vtp(log, f, 4e-6, 40, {enc});
    CHECK(vtp(f).cells == 4);
  }
}

TEST_CASE("vtk_series of a bonded scene writes a crack series; erase() removes a snapshot") {
  using scene_b = simulation<dim2, detect::brute_force, contact::parallel_bond,
                             integrate::velocity_verlet, damping::none, boundary::no_walls>;
  const fs::path dir = out_dir() / "series_bonded";
  fs::remove_all(dir);
  scene_b sim;
  const double r = 1e-3;
  sim.add_particle({0, 0}, r, 2500.0);
  sim.add_particle({2 * r, 0}, r, 2500.0);
  REQUIRE(sim.install_bonds(1e-9) == 1);
  sim.set_time_step(1e-7);
  io::vtk_series series(dir);
  for (int k = 0; k < 3; ++k) {
    sim.run(10);
    series.write(sim);
  }
  REQUIRE(io::read_pvd(dir / "cracks.pvd").size() == 3);
  CHECK(vtp(dir / "cracks_0000000010.vtp").cells == sim.events().size());
  series.erase(20);
  for (const char* kind : {"particles", "contacts", "cracks"}) {
    const auto e = io::read_pvd(dir / (std::string(kind) + ".pvd"));
    REQUIRE(e.size() == 2);
    CHECK(e[0].file == std::string(kind) + "_0000000010.vtp");
    CHECK(e[1].file == std::string(kind) + "_0000000030.vtp");
    CHECK_FALSE(fs::exists(dir / (std::string(kind) + "_0000000020.vtp")));
    CHECK(fs::exists(dir / (std::string(kind) + "_0000000030.vtp")));
  }
  CHECK_FALSE(fs::exists(dir / "walls.pvd"));
}

TEST_CASE("pvd_writer escapes file names and stores them relative to its folder") {
  const fs::path dir = out_dir() / "pvd";
  fs::create_directories(dir / "sub");
  io::pvd_writer w(dir / "a.pvd");
  w.add(0.5, dir / "sub" / "x&y <1>.vtp", 2);
  w.add(1.5, dir / "plain.vtp");
  const std::string text = slurp(dir / "a.pvd");
  CHECK(text.find("x&amp;y &lt;1&gt;.vtp") != std::string::npos);
  const xml_node root = xml_parser(text).document();
  CHECK(root.child("Collection").kids[0].at("file") == "sub/x&y <1>.vtp");
  const auto e = io::read_pvd(dir / "a.pvd");
  REQUIRE(e.size() == 2);
  CHECK(e[0].file == "sub/x&y <1>.vtp");
  CHECK(e[0].part == 2);
  CHECK(e[0].time == 0.5);
  CHECK(e[1].file == "plain.vtp");
  CHECK_THROWS_AS(io::read_pvd(dir / "missing.pvd"), io_error);
}

TEST_CASE("an unwritable path throws io_error") {
  scene2 sim(law2());
  build_pair_scene(sim);
  CHECK_THROWS_AS(io::write_particles_vtp(sim, out_dir() / "no_such_dir" / "p.vtp"), io_error);
}
