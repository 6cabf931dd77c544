// A bonded law whose bonded() takes the previous bond state by non-const reference: it must be
// rejected where the scene is declared, naming the expected signature, not compile into a
// scene without bonds.
// expect: bonded law: needs 'bonded_result<space_type, contact_state, bond_state> bonded(const pair_geometry<space_type>&, const pair_kinematics<space_type>&, scalar dt, const contact_state& contact, const bond_state& bond) const'
#include "spring_law.hpp"

using namespace spring_case;

#ifdef LITHODEM_COMPILE_FAIL
#define SPRING_CASE_BOND_CONST
#else
#define SPRING_CASE_BOND_CONST const
#endif

// A normal bond spring in parallel with the contact spring; it never breaks.
template <class Space>
class bonded_spring_law : public spring_law<Space> {
 public:
  using scalar = typename Space::scalar;
  using spring_law<Space>::spring_law;
  using contact_state = spring_state;
  struct bond_state {
    double length = 0;  // m, centre distance at installation
  };
  bond_state install(const ld::contact::pair_geometry<Space>& g) const {
    return bond_state{g.distance};
  }
  ld::contact::bonded_result<Space, contact_state, bond_state> bonded(
      const ld::contact::pair_geometry<Space>& g, const ld::contact::pair_kinematics<Space>& k,
      scalar dt, const contact_state& c, SPRING_CASE_BOND_CONST bond_state& b) const {
    ld::contact::bonded_result<Space, contact_state, bond_state> r;
    const auto part = this->contact(g, k, dt, c);
    r.f.force = part.f.force + scalar(this->params().kn) * (b.length - g.distance) * g.normal;
    r.next_contact = part.next;
    r.next_bond = b;
    return r;
  }
  ld::contact::pair_stiffness<scalar> bond_stiffness(const ld::contact::pair_geometry<Space>&,
                                                     const bond_state&) const {
    ld::contact::pair_stiffness<scalar> s;
    s.normal = scalar(this->params().kn);
    return s;
  }
  scalar bond_energy(const ld::contact::pair_geometry<Space>& g, const bond_state& b) const {
    const scalar stretch = g.distance - b.length;
    return scalar(0.5 * this->params().kn) * stretch * stretch;
  }
};

int main() {
  ld::simulation<ld::dim2, ld::detect::brute_force, policy<bonded_spring_law>> sim;
  sim.add_particle({0.0, 0.0}, 1e-3, 2700);
  sim.add_particle({2.0e-3, 0.0}, 1e-3, 2700, {-1.0, 0.0});
  sim.install_bonds();
  sim.set_time_step_from_critical(0.2);
  sim.run(10);
}
