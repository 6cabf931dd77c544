// Progress line: printed at most once per interval of an injected clock, with the measured
// rate and remaining time; carriage returns on request, new lines otherwise.
#include <doctest/doctest.h>
#include <lithodem/io/progress.hpp>

#include <sstream>
#include <string>

using namespace lithodem;

namespace {

int count(const std::string& s, char c) {
  int n = 0;
  for (char x : s) n += x == c;
  return n;
}

}  // namespace

TEST_CASE("at most one line per interval, with rate and remaining time from the clock") {
  std::ostringstream os;
  double now = 100.0;
  io::progress_meter m(
      os, 10000, {.interval_s = 1.0, .style = io::progress_style::automatic, .label = "settle"}, 0,
      [&] { return now; });
  CHECK_FALSE(m.overwrites());  // a string stream is not a terminal
  now = 100.5;
  CHECK_FALSE(m.update(500, 0.5e-3));
  CHECK(os.str().empty());
  now = 101.0;
  CHECK(m.update(1000, 1e-3));
  CHECK(os.str() ==
        "settle: step 1000/10000 (10.0%)  t = 0.001 s  1000 steps/s  remaining 9.0 s\n");
  now = 101.2;
  CHECK_FALSE(m.update(1500, 1.5e-3));
  // Rate over the last interval only: 3000 steps in 1.5 s.
  now = 102.5;
  CHECK(m.update(4000, 4e-3));
  CHECK(m.last_line() ==
        "settle: step 4000/10000 (40.0%)  t = 0.004 s  2000 steps/s  remaining 3.0 s");
  now = 105.0;
  m.finish(10000, 1e-2);
  // Average over the run: 10000 steps in 5 s.
  CHECK(m.last_line() ==
        "settle: step 10000/10000 (100.0%)  t = 0.01 s  2000 steps/s  elapsed 5.0 s");
  CHECK(count(os.str(), '\n') == 3);
  CHECK(count(os.str(), '\r') == 0);
}

TEST_CASE("carriage-return style overwrites the line and pads a shorter one") {
  std::ostringstream os;
  double now = 0.0;
  io::progress_meter m(
      os, 0, {.interval_s = 0.5, .style = io::progress_style::carriage_return, .label = ""}, 0,
      [&] { return now; });
  CHECK(m.overwrites());
  now = 0.5;
  m.update(123456789, 12.5);
  const std::string first = m.last_line();
  CHECK(first == "step 123456789  t = 12.5 s  2.469e+08 steps/s");  // unknown total: no percentage,
                                                                    // no remaining
  now = 1.0;
  m.update(123456790, 12.6);
  const std::string second = m.last_line();
  REQUIRE(second.size() < first.size());
  const std::string out = os.str();
  CHECK(out == "\r" + first + "\r" + second + std::string(first.size() - second.size(), ' '));
  m.finish(123456790, 12.6);
  CHECK(os.str().back() == '\n');
}

TEST_CASE("a resumed run measures from its first step") {
  std::ostringstream os;
  double now = 0.0;
  io::progress_meter m(os, 8000,
                       {.interval_s = 2.0, .style = io::progress_style::new_lines, .label = ""},
                       5000, [&] { return now; });
  now = 2.0;
  m.update(6000, 0.6);
  CHECK(m.last_line() == "step 6000/8000 (75.0%)  t = 0.6 s  500 steps/s  remaining 4.0 s");
  now = 4.0;
  m.update(1000, 0.1);  // rewound (a checkpoint was reloaded): no negative rate
  CHECK(m.last_line().find("  0 steps/s") != std::string::npos);
}

TEST_CASE("durations are readable; a bad interval is refused") {
  CHECK(io::format_duration(42.04) == "42.0 s");
  CHECK(io::format_duration(185.0) == "3 min 05 s");
  CHECK(io::format_duration(7380.0) == "2 h 03 min");
  CHECK(io::format_duration(-1.0) == "?");
  std::ostringstream os;
  CHECK_FALSE(io::is_terminal(os));
  CHECK_THROWS_WITH_AS(io::progress_meter(os, 10, {.interval_s = 0.0}),
                       doctest::Contains("progress.interval_s"), invalid_parameter);
}
