// Fuzz harness of the .pvd reader of io/vtk.hpp: read_pvd() of the input as a file, and a
// pvd_writer resuming from it. Every accepted entry must have a finite time.
#include "fuzz_support.hpp"

#include <lithodem/io/vtk.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  namespace io = lithodem::io;
  const auto& path = fz::scratch_file("series.pvd");
  fz::write_input(path, data, size);
  return fz::run_reader([&] {
    const auto entries = io::read_pvd(path);
    for (const auto& e : entries) fz::expect_finite(&e.time, 1, "a .pvd entry's time");
    io::pvd_writer w(path, true);
    w.drop_after(0.5);
  });
}
