// Inputs the reader fuzz harnesses (tests/fuzz) found, or that follow from what they found,
// each refused with an error that names what is wrong: checkpoint content behind a matching
// hash (a re-hashed file), non-finite and out-of-range fields of the bond-event log, .pvd
// attributes, and a JSON coefficient number beyond double.
#include <doctest/doctest.h>

#include "../fuzz/fuzz_scene.hpp"

#include <lithodem/io/bond_events_csv.hpp>
#include <lithodem/io/checkpoint.hpp>
#include <lithodem/io/vtk.hpp>

#if __has_include(<nlohmann/json.hpp>)
#include "../../examples/common/coefficient_json.hpp"
#define LITHODEM_TEST_HAVE_JSON 1
#endif

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

// CHECK that the text \p expr contains \p text, printing it otherwise.
#define CHECK_CONTAINS(expr, text)                             \
  do {                                                         \
    const std::string msg_ = (expr);                           \
    CHECK_MESSAGE(msg_.find(text) != std::string::npos, msg_); \
  } while (0)

namespace {

fs::path out_dir() {
  const fs::path d = fs::path(LITHODEM_TEST_OUTPUT_DIR) / "io_fuzz_findings";
  fs::create_directories(d);
  return d;
}

std::vector<unsigned char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<unsigned char>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// A bonded 4 x 3 block on a floor, a few steps in: particles, contacts, bonds, wall contacts.
fs::path bonded_checkpoint() {
  auto sim = fuzz::make_checkpoint_scene();
  const double r = 1.0e-3;
  for (int iy = 0; iy < 3; ++iy)
    for (int ix = 0; ix < 4; ++ix)
      sim.add_particle(dim2::vec((2 * ix + 1) * r, (2 * iy + 1) * r + 1e-5), r, 2600.0);
  sim.install_bonds(1e-9);
  sim.add_wall(boundary::wall<dim2>::plane({0, 0}, {0, 1}));
  sim.set_gravity({0, -9.81});
  sim.set_time_step_from_critical(0.4);
  sim.run(20);
  const fs::path p = out_dir() / "bonded.ckpt";
  io::save_checkpoint(sim, p);
  return p;
}

// Byte offset of the payload of entry `name` (walking the layout of io/checkpoint.hpp).
std::size_t payload_offset(const std::vector<unsigned char>& b, const std::string& name) {
  std::size_t pos = 84;  // header
  std::uint64_t entries = 0;
  std::memcpy(&entries, b.data() + 76, 8);
  for (std::uint64_t k = 0; k < entries; ++k) {
    std::uint32_t len = 0;
    std::memcpy(&len, b.data() + pos, 4);
    const std::string n(reinterpret_cast<const char*>(b.data() + pos + 4), len);
    pos += 4 + len + 1;
    std::uint64_t elem = 0, count = 0;
    std::memcpy(&elem, b.data() + pos, 8);
    std::memcpy(&count, b.data() + pos + 8, 8);
    pos += 16;
    if (n == name) return pos;
    pos += static_cast<std::size_t>(elem * count);
  }
  FAIL("no entry '" << name << "'");
  return 0;
}

// Recomputes the trailer hash, as an editor of the file would.
void rehash(std::vector<unsigned char>& b) {
  io::detail::checkpoint_hash h;
  h.update(b.data(), b.size() - 16);
  const std::uint64_t v = h.value();
  std::memcpy(b.data() + b.size() - 8, &v, 8);
}

// Writes the checkpoint with `value` at element `index` of entry `name`, re-hashed, and
// returns the message load_checkpoint() refuses it with (the scene must stay unchanged).
template <class T>
std::string refusal(const fs::path& good, const std::string& name, std::size_t index, T value) {
  auto b = read_bytes(good);
  std::memcpy(b.data() + payload_offset(b, name) + index * sizeof(T), &value, sizeof(T));
  rehash(b);
  const fs::path bad = out_dir() / ("bad_" + name + ".ckpt");
  write_bytes(bad, b);
  auto sim = fuzz::make_checkpoint_scene();
  sim.add_particle(dim2::vec(0.5, 0.5), 0.1, 1000.0);
  try {
    io::load_checkpoint(sim, bad);
  } catch (const io_error& e) {
    CHECK(sim.particles().size() == 1);
    CHECK(sim.particles().radii()[0] == doctest::Approx(0.1));
    return e.what();
  }
  FAIL("the edited checkpoint was accepted (" << name << "[" << index << "])");
  return {};
}

}  // namespace

TEST_CASE("a re-hashed checkpoint with impossible particle values is refused, naming them") {
  const fs::path good = bonded_checkpoint();
  {
    auto sim = fuzz::make_checkpoint_scene();
    REQUIRE_NOTHROW(io::load_checkpoint(sim, good));  // the unedited file loads
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // The fuzzer's first finding: a zero radius ran silently.
  CHECK_CONTAINS(refusal(good, "radius", 3, 0.0), "'radius' of particle slot 3 is 0");
  CHECK_CONTAINS(refusal(good, "radius", 0, -1e-3), "must be finite and > 0");
  CHECK_CONTAINS(refusal(good, "inv_mass", 5, 0.0), "'inv_mass' of particle slot 5 is 0");
  CHECK_CONTAINS(refusal(good, "mass", 1, nan), "'mass' of particle slot 1");
  CHECK_CONTAINS(refusal(good, "position", 2 * 4 + 1, nan),
                 "'position' of particle slot 4 is not finite");
  CHECK_CONTAINS(refusal(good, "dt", 0, 0.0), "'dt' is 0");
  CHECK_CONTAINS(refusal(good, "dt", 0, nan), "'dt' is");
  CHECK_CONTAINS(refusal(good, "mass_scale", 0, -2.0), "'mass_scale' is -2");
  // A bool byte other than 0 or 1 is undefined behaviour once loaded (UBSan).
  CHECK_CONTAINS(refusal(good, "forces_valid", 0, std::uint8_t{2}),
                 "'forces_valid' is the byte 2, a bool must be 0 or 1");
  // Wall 0's normal (the second vec of boundary::wall) no longer a unit vector.
  CHECK_CONTAINS(refusal(good, "walls", 2, 5.0), "wall 0: ");
  CHECK_CONTAINS(refusal(good, "walls", 2, 5.0), "wall.normal.norm");
}

TEST_CASE("a re-hashed checkpoint with indices or ids out of range is refused, naming them") {
  const fs::path good = bonded_checkpoint();
  // An id at or above next_id overflowed the id -> slot map (heap overflow under ASan).
  CHECK_CONTAINS(refusal(good, "id", 2, std::uint32_t{1000}),
                 "'id' of particle slot 2 is 1000, not below 'next_id' 12");
  CHECK_CONTAINS(refusal(good, "id", 2, std::uint32_t{0}), "particle id 0 appears twice");
  CHECK_CONTAINS(refusal(good, "next_id", 0, std::uint32_t{0xffffffffu}),
                 "'next_id' is 4294967295");
  // A slot index out of range segfaulted in the force loop.
  CHECK_CONTAINS(refusal(good, "contacts.slot_i", 0, std::uint32_t{9999}),
                 "'contacts' entry 0 names particle slots 9999");
  CHECK_CONTAINS(refusal(good, "bonds.slot_j", 1, std::uint32_t{12}),
                 "'bonds' entry 1 names particle slots");
  CHECK_CONTAINS(refusal(good, "wall_contacts.keys", 0, pair_key{7, 0}),
                 "'wall_contacts' entry 0 has key (7, 0)");
  CHECK_CONTAINS(refusal(good, "bond_contact", 0, std::uint32_t{5000}),
                 "'bond_contact' entry 0 is 5000");
  CHECK_CONTAINS(refusal(good, "contacts.keys", 1, pair_key{0, 0}), "out of order");
}

TEST_CASE("a re-hashed checkpoint whose header and entries disagree is refused") {
  const fs::path good = bonded_checkpoint();
  auto b = read_bytes(good);
  std::uint64_t particles = 11;
  std::memcpy(b.data() + 68, &particles, 8);  // header: particle count
  rehash(b);
  const fs::path bad = out_dir() / "bad_header.ckpt";
  write_bytes(bad, b);
  auto sim = fuzz::make_checkpoint_scene();
  CHECK_THROWS_WITH_AS(io::load_checkpoint(sim, bad),
                       doctest::Contains("its header announces 11 particles, 'position' holds 12"),
                       io_error);
  CHECK_CONTAINS(refusal(good, "step", 0, std::uint64_t{7}),
                 "its header says step 20, its 'step' entry 7");
}

TEST_CASE("bond-event log: non-finite numbers and out-of-range integers are refused by column") {
  const std::string h = io::bond_events_csv_header(2) + "\n";
  auto read = [](const std::string& text) {
    std::istringstream in(text);
    return io::read_bond_events_csv<dim2>(in);
  };
  auto message = [&](const std::string& line) {
    try {
      read(h + line + "\n");
    } catch (const io_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  REQUIRE(read(h + "455,0.002,2,3,0.006,0.001,tension,0.008\n").size() == 1);
  // The fuzzer's finding: an exponent out of range read as inf.
  CHECK_CONTAINS(message("455,0.002,2,3,0.006,0.001,tension,0.0080e301521740829135"),
                 "line 2: released_energy_J '0.0080e301521740829135' is not a finite number");
  CHECK_CONTAINS(message("1,nan,2,3,0,0,tension,1"), "time_s 'nan' is not a finite number");
  CHECK_CONTAINS(message("1,0.5,2,3,inf,0,shear,1"), "x_m 'inf' is not a finite number");
  CHECK_CONTAINS(message("1,0.5,4294967296,3,0,0,shear,1"), "id_i '4294967296' is out of range");
  CHECK_CONTAINS(message("18446744073709551616,0.5,2,3,0,0,shear,1"),
                 "step '18446744073709551616' is out of range");
  CHECK_CONTAINS(message("1,0.5, -5,3,0,0,shear,1"), "id_i ' -5' is not a non-negative integer");
  CHECK_CONTAINS(message("1,0.5,2,3,0,0,none,1"), "mode 'none' is not a failure mode");
}

TEST_CASE("pvd reader: a non-finite timestep or a non-integer part is refused") {
  const fs::path p = out_dir() / "bad.pvd";
  auto pvd = [&](const std::string& attrs) {
    std::ofstream(p) << "<VTKFile type=\"Collection\"><Collection>\n<DataSet " << attrs
                     << "/>\n</Collection></VTKFile>\n";
  };
  pvd("timestep=\"0.5\" part=\"1\" file=\"a.vtp\"");
  REQUIRE(io::read_pvd(p).size() == 1);
  pvd("timestep=\"nan\" part=\"0\" file=\"a.vtp\"");
  CHECK_THROWS_WITH_AS(io::read_pvd(p), doctest::Contains("DataSet 'a.vtp' has timestep 'nan'"),
                       io_error);
  pvd("timestep=\"1e999\" part=\"0\" file=\"a.vtp\"");
  CHECK_THROWS_AS(io::read_pvd(p), io_error);
  pvd("timestep=\"0.5\" part=\"x1\" file=\"a.vtp\"");
  CHECK_THROWS_WITH_AS(io::read_pvd(p), doctest::Contains("has part 'x1', it must be an integer"),
                       io_error);
}

#ifdef LITHODEM_TEST_HAVE_JSON
TEST_CASE("JSON coefficients: a number beyond double is an io_error naming the file") {
  // nlohmann::json throws out_of_range (not parse_error) for it: weathering_params aborted.
  const std::string overflow = "{\"name\": \"x\", \"d50\": 1e999}";
  CHECK_THROWS_WITH_AS(examples::coefficients_from_json(overflow, "c.json"),
                       doctest::Contains("coefficient file c.json: "
                                         "[json.exception.out_of_range.406] number overflow"),
                       io_error);
  CHECK_THROWS_WITH_AS(examples::coefficients_from_json("{\"name\": ", "c.json"),
                       doctest::Contains("coefficient file c.json: [json.exception.parse_error"),
                       io_error);
}
#endif
