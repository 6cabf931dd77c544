// Fuzz harness of io/checkpoint.hpp: load_checkpoint() into a bonded 2D scene with walls.
// The trailer hash is recomputed over the mutated bytes (when the input is long enough to
// have a trailer), so that mutations reach the content checks behind the hash check; a loaded
// scene must hold finite values and survive a few steps (or refuse them with an error).
#include "fuzz_scene.hpp"
#include "fuzz_support.hpp"

#include <lithodem/io/checkpoint.hpp>

#include <cstring>
#include <vector>

namespace {

template <class T>
void expect_finite_elements(const std::vector<T>& v, const char* what) {
  lithodem::fuzz::expect_finite(reinterpret_cast<const double*>(v.data()),
                                v.size() * (sizeof(T) / sizeof(double)), what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fz = lithodem::fuzz;
  std::vector<std::uint8_t> bytes(data, data + size);
  if (bytes.size() >= 16) {
    lithodem::io::detail::checkpoint_hash h;
    h.update(bytes.data(), bytes.size() - 16);
    const std::uint64_t v = h.value();
    std::memcpy(bytes.data() + bytes.size() - 8, &v, sizeof(v));
  }
  const auto& path = fz::scratch_file("checkpoint.ckpt");
  fz::write_input(path, bytes.data(), bytes.size());
  return fz::run_reader([&] {
    auto sim = fz::make_checkpoint_scene();
    lithodem::io::load_checkpoint(sim, path);
    const auto& p = sim.particles();
    expect_finite_elements(p.positions(), "a loaded position");
    expect_finite_elements(p.velocities(), "a loaded velocity");
    fz::expect_finite(p.radii().data(), p.size(), "a loaded radius");
    fz::expect_finite(p.inverse_inertial_masses().data(), p.size(), "a loaded inverse mass");
    for (std::size_t s = 0; s < p.size(); ++s) {
      fz::expect(p.radii()[s] > 0, "a loaded radius is not > 0");
      fz::expect(p.inverse_inertial_masses()[s] > 0, "a loaded inverse mass is not > 0");
    }
    fz::expect(std::isfinite(sim.time_step()) && sim.time_step() > 0, "the loaded time step");
    sim.run(3);
  });
}
