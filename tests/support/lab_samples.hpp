// Small bonded rock samples for the laboratory-test suites (tests/physics/test_lab_*.cpp):
// the paper's sample scaled to a few hundred particles, prepared by the library's own path
// (multilayer under-compaction, consolidation under 529 kPa, bonding; lab/rock_sample.hpp)
// with the paper's basalt micro-parameters, and two variants derived from it.
#ifndef LITHODEM_TESTS_SUPPORT_LAB_SAMPLES_HPP
#define LITHODEM_TESTS_SUPPORT_LAB_SAMPLES_HPP

#include <lithodem/lithodem.hpp>

#include <cstddef>
#include <cstdint>

namespace lab_samples {

using namespace lithodem;

/// The bonded scene of the lab tests.
using bonded_scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                                integrate::velocity_verlet, damping::local>;
/// The same particles without bonds: the Jiang bond's particle part alone.
using unbonded_scene = simulation<dim2, detect::cell_grid, contact::linear_rolling,
                                  integrate::velocity_verlet, damping::local>;

/// The paper's basalt at t = 0 (Eqs. 11-14, Table 3) mapped onto the Jiang bond.
inline contact::jiang_bond_params basalt() {
  return lab::jiang_bond_params_from(lab::paper_basalt_micro(0.0));
}

/// Bonds that cannot break at the stresses of the tests (R_t = 1e12 N, R_c = 1e14 N).
inline contact::jiang_bond_params unbreakable(contact::jiang_bond_params p) {
  p.tensile_strength = 1e12;
  p.compressive_strength = 1e14;
  return p;
}

/// Prepares a bonded sample of n particles in the empty scene \p sim.
inline sample::consolidation_result prepare(bonded_scene& sim, std::size_t n,
                                            std::uint64_t seed = 1) {
  lab::rock_sample_params rp;
  rp.generation = lab::paper_sample(n, seed);
  return lab::prepare_rock_sample(sim, rp);
}

/// Makes a bonded sample linear elastic: every radius shrinks by the fraction \p gap, so that
/// the bonded pairs open a gap of about 2 gap r and the particle part of the Jiang contact
/// (which carries no tension, and so makes a sample stiffer in compression than in tension)
/// never acts at the strains of the tests; the bonds, installed stress-free at the
/// consolidated centres, carry the load alone and are the same springs in tension and
/// compression. The walls still meet the particles through the particle part, with the full
/// stiffness k_n, so the platens stay stiff.
template <class Sim>
void make_linear_elastic(Sim& sim, double gap = 0.01) {
  auto& p = sim.particles();
  for (std::size_t s = 0; s < p.size(); ++s)
    p.set_radius(static_cast<slot_index>(s), p.radii()[s] * (1.0 - gap));
  sim.invalidate();
}

/// Copies the particles (centres, radii, masses) and walls of \p from into the empty scene
/// \p to: the same packing under another law. With \p copy_domain false \p to keeps the
/// empty detection domain of a fresh scene.
template <class From, class To>
void copy_packing(const From& from, To& to, bool copy_domain = true) {
  const auto& p = from.particles();
  for (std::size_t s = 0; s < p.size(); ++s)
    to.add_particle_with_mass(p.positions()[s], p.radii()[s], p.masses()[s], p.inertias()[s]);
  for (const auto& w : from.walls()) {
    auto c = w;
    c.force.setZero();
    c.stiffness = 0;
    c.contacts = 0;
    to.add_wall(c);
  }
  if (copy_domain) to.set_domain(from.domain());
}

}  // namespace lab_samples

#endif
