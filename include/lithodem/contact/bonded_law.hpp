/// \file bonded_law.hpp
/// \brief What a bonded law built on a contact law shares: the bond acts in parallel with an
/// unbonded contact law that also carries the pair after breakage (contact::jiang_bond on
/// linear_rolling, contact::parallel_bond on linear).
///
/// bonded_law_base stores the bonded law's parameters and its contact law, forwards the
/// contact_law part of the contract (contact(), stiffness(), elastic_energy()) to it, and
/// gives bonded() its two common pieces: the contact part of the step and the result of a
/// bond that breaks within the step. The derived law keeps the bond itself: its state,
/// stiffness, strength and energy.
#ifndef LITHODEM_CONTACT_BONDED_LAW_HPP
#define LITHODEM_CONTACT_BONDED_LAW_HPP

#include <lithodem/contact/pair.hpp>

namespace lithodem::contact {

/// Parameters and contact law of a bonded law, and the contact_law members forwarded to it.
/// \tparam ContactLaw the unbonded law acting in parallel with the bond and surviving it
/// \tparam Params     the bonded law's parameters
template <class ContactLaw, class Params>
class bonded_law_base {
 public:
  using contact_law_type = ContactLaw;
  using space_type = typename ContactLaw::space_type;
  using scalar = typename space_type::scalar;
  using contact_state = typename ContactLaw::contact_state;
  using params_type = Params;

  /// The parameters as given.
  const params_type& params() const noexcept { return m_params; }
  /// The contact law that acts in parallel with the bond.
  const contact_law_type& contact_law() const noexcept { return m_contact; }

  /// Unbonded contact (after breakage, or a pair that was never bonded): the contact law's.
  contact_result<space_type, contact_state> contact(const pair_geometry<space_type>& g,
                                                    const pair_kinematics<space_type>& k, scalar dt,
                                                    const contact_state& prev) const noexcept {
    return m_contact.contact(g, k, dt, prev);
  }
  /// Stiffness of the contact part (critical time step).
  pair_stiffness<scalar> stiffness(const pair_geometry<space_type>& g) const noexcept {
    return m_contact.stiffness(g);
  }
  /// Elastic energy of the contact part (J).
  scalar elastic_energy(const pair_geometry<space_type>& g, const contact_state& s) const noexcept {
    return m_contact.elastic_energy(g, s);
  }

 protected:
  /// Stores \p params (validated by the derived law) and builds the contact law from
  /// \p contact.
  bonded_law_base(const params_type& params, const typename ContactLaw::params_type& contact)
      : m_params(params), m_contact(contact) {}

  /// The contact part of one bonded step: advances the contact state into \p r (next state,
  /// friction and dashpot work) and returns its result, whose force the bond adds to.
  template <class BondState>
  contact_result<space_type, contact_state> contact_part(
      bonded_result<space_type, contact_state, BondState>& r, const pair_geometry<space_type>& g,
      const pair_kinematics<space_type>& k, scalar dt, const contact_state& c) const noexcept {
    const auto cr = m_contact.contact(g, k, dt, c);
    r.next_contact = cr.next;
    r.friction_work = cr.friction_work;
    r.dashpot_work = cr.dashpot_work;
    return cr;
  }

  /// \p r for a bond that breaks in this step in \p mode, releasing \p energy: the bond is
  /// gone within the step, so only the contact part \p cr acts, and \p b is kept unchanged.
  template <class BondState>
  static bonded_result<space_type, contact_state, BondState> broken_bond(
      bonded_result<space_type, contact_state, BondState>& r,
      const contact_result<space_type, contact_state>& cr, const BondState& b, failure_mode mode,
      scalar energy) noexcept {
    r.broken = mode;
    r.released_energy = energy;
    r.next_bond = b;
    r.f = cr.f;
    return r;
  }

  params_type m_params;
  contact_law_type m_contact;
};

}  // namespace lithodem::contact

#endif
