// The bond-event CSV log (io/bond_events_csv.hpp): format, exact round trip, errors.
#include <doctest/doctest.h>

#include <lithodem/io/bond_events_csv.hpp>

#include <fstream>
#include <locale>
#include <sstream>
#include <string>

using namespace lithodem;

namespace {
template <class Space>
event_log<Space> sample_log() {
  event_log<Space> log;
  break_event<Space> e;
  e.step = 12;
  e.time = 1.2345678901234567e-5;
  e.id_i = 3;
  e.id_j = 17;
  e.position = Space::vec::Constant(0.1) / 3.0;
  e.mode = contact::failure_mode::tension;
  e.released_energy = 2.0 / 3.0 * 1e-7;
  log.push(e);
  e.step = 12;
  e.id_i = 4;
  e.id_j = 5;
  e.mode = contact::failure_mode::rolling;
  e.position[0] = -1e-3;
  log.push(e);
  e.step = 4000000000ull;
  e.id_i = 4000000000u;
  e.id_j = 4000000001u;
  e.mode = contact::failure_mode::compression;
  log.push(e);
  e.mode = contact::failure_mode::shear;
  log.push(e);
  return log;
}

template <class Space>
void check_round_trip() {
  const auto log = sample_log<Space>();
  std::stringstream ss;
  io::write_bond_events_csv(ss, log);
  std::string header;
  std::getline(ss, header);
  CHECK(header == io::bond_events_csv_header(Space::dim));
  ss.seekg(0);
  const auto back = io::read_bond_events_csv<Space>(ss);
  REQUIRE(back.size() == log.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    const auto &a = log.events()[k], &b = back[k];
    CHECK(a.step == b.step);
    CHECK(a.time == b.time);  // bit-identical with 17 digits
    CHECK(a.id_i == b.id_i);
    CHECK(a.id_j == b.id_j);
    CHECK(a.position == b.position);
    CHECK(a.mode == b.mode);
    CHECK(a.released_energy == b.released_energy);
  }
}
}  // namespace

TEST_CASE("bond events CSV: header and one line per event") {
  const auto log = sample_log<dim2>();
  std::ostringstream os;
  io::write_bond_events_csv(os, log);
  const std::string s = os.str();
  CHECK(s.rfind("step,time_s,id_i,id_j,x_m,y_m,mode,released_energy_J\n12,", 0) == 0);
  CHECK(s.find(",tension,") != std::string::npos);
  CHECK(s.find(",rolling,") != std::string::npos);
  CHECK(s.find(",compression,") != std::string::npos);
  CHECK(s.find(",shear,") != std::string::npos);
  std::size_t lines = 0;
  for (char c : s) lines += c == '\n';
  CHECK(lines == 1 + log.size());
  CHECK(io::bond_events_csv_header(3) ==
        "step,time_s,id_i,id_j,x_m,y_m,z_m,mode,released_energy_J");
}

namespace {
// A numeric punctuation like that of German or French locales: decimal comma, thousands
// grouped by '.'. Built in, so the test does not depend on which locales the system has.
struct comma_decimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};
}  // namespace

TEST_CASE("bond events CSV: the stream's locale and precision do not change the bytes") {
  const auto log = sample_log<dim2>();
  std::ostringstream plain;
  io::write_bond_events_csv(plain, log);
  std::ostringstream odd;
  odd.imbue(std::locale(std::locale::classic(), new comma_decimal));
  odd.precision(3);
  odd.setf(std::ios::fixed);
  io::write_bond_events_csv(odd, log);
  CHECK(odd.str() == plain.str());
  // Shortest exact form: the first row holds the time as io::format_number writes it (all its
  // digits) and the ids ungrouped.
  CHECK(plain.str().find("\n12," + io::format_number(1.2345678901234567e-5) + ",3,17,") !=
        std::string::npos);
  CHECK(plain.str().find(",4000000000,4000000001,") != std::string::npos);
  std::istringstream back(odd.str());
  CHECK(io::read_bond_events_csv<dim2>(back).size() == log.size());
}

TEST_CASE("bond events CSV: exact round trip in 2D and 3D") {
  check_round_trip<dim2>();
  check_round_trip<dim3>();
}

TEST_CASE("bond events CSV: files and errors") {
  const std::string path = std::string(LITHODEM_TEST_OUTPUT_DIR) + "/bond_events.csv";
  io::write_bond_events_csv(path, sample_log<dim2>());
  std::ifstream f(path);
  REQUIRE(f.good());
  CHECK(io::read_bond_events_csv<dim2>(f).size() == 4);
  CHECK_THROWS_AS(io::write_bond_events_csv("/nonexistent-dir/x/events.csv", sample_log<dim2>()),
                  io_error);
  auto read = [](const std::string& text) {
    std::istringstream is(text);
    return io::read_bond_events_csv<dim2>(is);
  };
  const std::string h = io::bond_events_csv_header(2) + "\n";
  CHECK(read(h).empty());
  CHECK_THROWS_AS(read("step,time\n"), io_error);                         // wrong header
  CHECK_THROWS_AS(read(io::bond_events_csv_header(3) + "\n"), io_error);  // 3D log read as 2D
  CHECK_THROWS_AS(read(h + "1,0.5,0,1,0,0,tension\n"), io_error);         // missing field
  CHECK_THROWS_AS(read(h + "1,0.5,0,1,0,0,melting,1\n"), io_error);       // unknown mode
  CHECK_THROWS_AS(read(h + "1,abc,0,1,0,0,shear,1\n"), io_error);         // not a number
  CHECK_THROWS_AS(read(h + "-1,0.5,0,1,0,0,shear,1\n"), io_error);        // negative step
  try {
    read(h + h + "1,0.5,0,1,0,0,shear,1\n");
  } catch (const io_error& e) {
    CHECK(std::string(e.what()).find("line 2") != std::string::npos);
  }
}
