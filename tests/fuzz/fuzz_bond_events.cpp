// Fuzz harness of io/bond_events_csv.hpp: read_bond_events_csv() of the input, as a 2D and as
// a 3D log. Every accepted event must be finite and name a failure mode.
#include "fuzz_support.hpp"

#include <lithodem/io/bond_events_csv.hpp>

#include <sstream>
#include <string>

namespace {

template <class Space>
void read_as(const std::string& text) {
  namespace fz = lithodem::fuzz;
  fz::run_reader([&] {
    std::istringstream in(text);
    for (const auto& e : lithodem::io::read_bond_events_csv<Space>(in)) {
      fz::expect_finite(&e.time, 1, "a bond event's time");
      fz::expect_finite(&e.released_energy, 1, "a bond event's released energy");
      fz::expect_finite(e.position.data(), Space::dim, "a bond event's position");
      fz::expect(e.mode != lithodem::contact::failure_mode::none, "a bond event without a mode");
    }
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(lithodem::fuzz::as_text(data, size));
  read_as<lithodem::dim2>(text);
  read_as<lithodem::dim3>(text);
  return 0;
}
