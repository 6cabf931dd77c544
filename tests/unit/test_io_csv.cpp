// CSV time series: exact number formatting, write/read round trip, quoting, append after a
// crash, truncation after a checkpoint, and the error messages.
#include <doctest/doctest.h>
#include <lithodem/io/csv.hpp>
#include <lithodem/io/number_format.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace lithodem;
namespace fs = std::filesystem;

namespace {

fs::path out_dir() {
  const fs::path d = fs::path(LITHODEM_TEST_OUTPUT_DIR) / "io_csv";
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

}  // namespace

TEST_CASE("numbers are written in their shortest exact form and read back bit-identical") {
  CHECK(io::format_number(0.1) == "0.1");
  CHECK(io::format_number(1e-300) == "1e-300");
  CHECK(io::format_number(-2.5) == "-2.5");
  CHECK(io::format_number(std::uint64_t{18446744073709551615ull}) == "18446744073709551615");
  CHECK(io::format_number(std::int64_t{-42}) == "-42");
  CHECK(io::format_number(true) == "1");
  CHECK(io::format_number(std::numeric_limits<double>::infinity()) == "inf");
  CHECK(io::format_number(-std::numeric_limits<double>::infinity()) == "-inf");
  CHECK(io::format_number(0.1f) == "0.1");
  std::mt19937_64 rng(3);
  for (int k = 0; k < 20000; ++k) {
    // Random bit patterns cover subnormals, extremes and every exponent.
    std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof(v));
    if (!std::isfinite(v)) continue;
    const auto back = io::parse_number<double>(io::format_number(v));
    REQUIRE(back.has_value());
    REQUIRE(same_bits(*back, v));
  }
  CHECK(io::parse_number<double>("+1.5") == 1.5);
  CHECK(std::isnan(*io::parse_number<double>("nan")));
  CHECK(*io::parse_number<double>("-inf") == -std::numeric_limits<double>::infinity());
  CHECK_FALSE(io::parse_number<double>("1.5x").has_value());
  CHECK_FALSE(io::parse_number<double>("").has_value());
  CHECK_FALSE(io::parse_number<double>(" 1").has_value());
  CHECK_FALSE(io::parse_number<std::uint32_t>("-1").has_value());
  CHECK_FALSE(io::parse_number<std::uint32_t>("4294967296").has_value());
  CHECK(io::parse_number<std::uint32_t>("4294967295") == 4294967295u);
}

TEST_CASE("a time series written row by row reads back with the same columns and values") {
  const fs::path f = out_dir() / "series.csv";
  std::vector<double> t, e;
  {
    io::csv_writer w(f, {"time_s", "step", "wall0_stress_Pa", "kinetic_energy_J", "phase"});
    for (std::uint64_t k = 0; k < 500; ++k) {
      const double time = 1.7e-6 * static_cast<double>(k);
      const double energy = std::exp(-static_cast<double>(k) / 37.0) / 3.0;
      t.push_back(time);
      e.push_back(energy);
      w.row(
          {time, k, -1234.5 + static_cast<double>(k), energy, k < 250 ? "fill" : "settle, damped"});
    }
    CHECK(w.rows() == 500);
  }
  const auto table = io::read_csv(f);
  REQUIRE(table.columns() == std::vector<std::string>{"time_s", "step", "wall0_stress_Pa",
                                                      "kinetic_energy_J", "phase"});
  REQUIRE(table.rows() == 500);
  const auto time = table.column("time_s");
  const auto energy = table.column("kinetic_energy_J");
  for (std::size_t k = 0; k < 500; ++k) {
    REQUIRE(same_bits(time[k], t[k]));
    REQUIRE(same_bits(energy[k], e[k]));
  }
  CHECK(table.text(3, 1) == "3");  // integers written as integers
  CHECK(table.text(10, 4) == "fill");
  CHECK(table.text(300, 4) == "settle, damped");  // the comma was quoted
  CHECK(slurp(f).find("\"settle, damped\"") != std::string::npos);
  CHECK_THROWS_AS(table.column("missing_column"), io_error);
  CHECK_THROWS_WITH_AS(table.number(0, 4),
                       doctest::Contains("column 'phase': 'fill' is not a number"), io_error);
}

TEST_CASE("quoted cells with quotes, delimiters and line breaks survive the round trip") {
  const fs::path f = out_dir() / "quotes.csv";
  const std::string tricky = "say \"hi\";\nnew line, comma";
  {
    io::csv_writer w(f, {"label", "value_m"}, {.delimiter = ';'});
    w.row({tricky, 2.5});
    w.row({" padded ", 3});
  }
  const auto table = io::read_csv(f, ';');
  REQUIRE(table.rows() == 2);
  CHECK(table.text(0, 0) == tricky);
  CHECK(table.text(1, 0) == " padded ");
  CHECK(table.number(0, 1) == 2.5);
}

TEST_CASE("span rows, flush, and rows are visible before the writer closes") {
  const fs::path f = out_dir() / "flush.csv";
  io::csv_writer w(f, {"a", "b"}, {.delimiter = ',', .append = false, .flush_every = 2});
  const double r1[] = {1.0, 2.0};
  w.row(std::span<const double>(r1));
  w.row({3.0, 4.0});
  // flush_every = 2: both rows are in the file now.
  CHECK(io::read_csv(f).rows() == 2);
  w.row({5.0, 6.0});
  w.flush();
  CHECK(io::read_csv(f).column("b") == std::vector<double>{2, 4, 6});
}

TEST_CASE("appending continues a file with the same header and drops a partial last row") {
  const fs::path f = out_dir() / "append.csv";
  {
    io::csv_writer w(f, {"time_s", "x_m"});
    w.row({0.0, 1.0});
    w.row({1.0, 2.0});
  }
  {
    std::ofstream(f, std::ios::binary | std::ios::app) << "2.0,3.";  // a run killed mid-write
  }
  {
    io::csv_writer w(f, {"time_s", "x_m"}, {.append = true});
    CHECK(w.rows() == 2);
    w.row({2.0, 3.5});
  }
  const auto table = io::read_csv(f);
  CHECK(table.column("x_m") == std::vector<double>{1.0, 2.0, 3.5});
  CHECK_THROWS_WITH_AS(io::csv_writer(f, {"time_s", "y_m"}, {.append = true}),
                       doctest::Contains("its header is 'time_s,x_m'"), io_error);
  // Append to a file that does not exist yet: the header is written.
  const fs::path g = out_dir() / "append_new.csv";
  fs::remove(g);
  {
    io::csv_writer w(g, {"t_s"}, {.append = true});
    w.row({7.0});
  }
  CHECK(io::read_csv(g).column("t_s") == std::vector<double>{7.0});
}

TEST_CASE("truncate_csv_after removes the rows written after a checkpoint time") {
  const fs::path f = out_dir() / "truncate.csv";
  {
    io::csv_writer w(f, {"time_s", "step", "energy_J"});
    for (int k = 0; k < 10; ++k) w.row({0.1 * k, k, 1.0 / (k + 1)});
  }
  std::ofstream(f, std::ios::binary | std::ios::app) << "1.0,10,0.0";  // partial last line
  CHECK(io::truncate_csv_after(f, "step", 6) == 3);
  const auto t = io::read_csv(f);
  CHECK(t.rows() == 7);
  CHECK(t.column("step").back() == 6);
  {
    io::csv_writer w(f, {"time_s", "step", "energy_J"}, {.append = true});
    w.row({0.7, 7, 0.125});
  }
  CHECK(io::read_csv(f).column("step") == std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7});
  CHECK_THROWS_AS(io::truncate_csv_after(f, "nope", 1.0), io_error);
}

TEST_CASE("bad columns, bad rows and bad files are refused with clear messages") {
  const fs::path f = out_dir() / "bad.csv";
  CHECK_THROWS_AS(io::csv_writer(f, {}), invalid_parameter);
  CHECK_THROWS_WITH_AS(io::csv_writer(f, {"a", ""}), doctest::Contains("csv.columns[1]"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(io::csv_writer(f, {"a", "b,c"}), doctest::Contains("'b,c'"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(io::csv_writer(f, {"a", "b", "a"}), doctest::Contains("duplicates column"),
                       invalid_parameter);
  io::csv_writer w(f, {"a", "b"});
  CHECK_THROWS_WITH_AS(w.row({1.0}), doctest::Contains("== the number of columns (2)"),
                       invalid_parameter);
  CHECK_THROWS_AS(io::csv_writer(out_dir() / "missing_dir" / "x.csv", {"a"}), io_error);
  CHECK_THROWS_AS(io::read_csv(out_dir() / "missing.csv"), io_error);
  CHECK_THROWS_WITH_AS(io::parse_csv("a,b\n1,2\n3\n", ',', "t.csv"),
                       doctest::Contains("t.csv:3: 1 cells, the header has 2"), io_error);
  CHECK_THROWS_WITH_AS(io::parse_csv("a\n\"open\n", ',', "q.csv"),
                       doctest::Contains("q.csv:2: unterminated"), io_error);
  CHECK_THROWS_AS(io::parse_csv("", ','), io_error);
  const auto crlf = io::parse_csv("a,b\r\n1,2\r\n\r\n3,4\r\n");
  CHECK(crlf.rows() == 2);
  CHECK(crlf.column("b") == std::vector<double>{2, 4});
}
