/// \file concepts.hpp
/// \brief The contact-law policy slot: concepts and the diagnose function that explains, in
/// one plain-English line per unmet requirement, what a user-written law lacks.
///
/// A contact-law *policy* is a tag type with a member alias template
/// `template <class Space> using bind = my_law<Space>;` so that a scene names the law once
/// (`simulation<dim2, ..., contact::linear, ...>`) and the space is supplied by the scene.
/// The bound law keeps its parameters (`params()`) apart from the per-contact state: it is a
/// pure function from (geometry, kinematics, dt, previous state) to (force, next state).
#ifndef LITHODEM_CONTACT_CONCEPTS_HPP
#define LITHODEM_CONTACT_CONCEPTS_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/bytewise.hpp>

#include <concepts>
#include <type_traits>

namespace lithodem::contact {

/// The policy names a law for a space through `bind<Space>`.
template <class P, class Space>
concept law_policy_binds = requires {
  typename P::template bind<Space>;
};

/// The law declares space_type, params_type and contact_state.
template <class L>
concept law_has_types = requires {
  typename L::space_type;
  typename L::params_type;
  typename L::contact_state;
};

/// The per-contact state is a regular value type that can be copied bytewise to checkpoints
/// (lithodem::bytewise_copyable, the rule every bytewise copier of the library applies).
template <class L>
concept law_state_storable = law_has_types<L> && std::semiregular<typename L::contact_state> &&
    bytewise_copyable<typename L::contact_state>;

/// The law is constructible from its parameters (which it validates).
template <class L>
concept law_constructible = law_has_types<L> && std::constructible_from<L, typename L::params_type>;

/// The law exposes its parameters.
template <class L>
concept law_has_params = law_has_types<L> && requires(const L& law) {
  { law.params() } -> std::same_as<const typename L::params_type&>;
};

/// contact() with the law's signature can be called on a law reached as \p Self (`const L&`
/// for the requirement, `L&` to tell a missing `const` from a missing function).
template <class L, class Self>
concept law_contact_callable_as = law_has_types<L> &&
    requires(Self law, const pair_geometry<typename L::space_type>& g,
             const pair_kinematics<typename L::space_type>& k, typename L::space_type::scalar dt,
             const typename L::contact_state& prev) {
  {
    law.contact(g, k, dt, prev)
    } -> std::same_as<contact_result<typename L::space_type, typename L::contact_state>>;
};

/// The law computes an unbonded contact.
template <class L>
concept law_computes_contact = law_contact_callable_as<L, const L&>;

/// contact() exists but is not a const member function (the one diagnosis: "add const").
template <class L>
concept law_contact_not_const = !law_computes_contact<L> && law_contact_callable_as<L, L&>;

/// Optional promise of a law: its results never carry a pure moment (`pair_force::moment` is
/// always zero), declared as `static constexpr bool moment_free = true;`. The engine then
/// skips adding the moment to the torques. A law without the declaration is treated as one
/// that may apply moments.
template <class L>
concept moment_free = requires {
  requires L::moment_free;
};

/// The law reports its stiffness for the critical time-step estimate.
template <class L>
concept law_reports_stiffness = law_has_types<L> &&
    requires(const L& law, const pair_geometry<typename L::space_type>& g) {
  { law.stiffness(g) } -> std::same_as<pair_stiffness<typename L::space_type::scalar>>;
};

/// The law reports the elastic energy stored in a contact state.
template <class L>
concept law_reports_energy = law_has_types<L> &&
    requires(const L& law, const pair_geometry<typename L::space_type>& g,
             const typename L::contact_state& s) {
  { law.elastic_energy(g, s) } -> std::convertible_to<typename L::space_type::scalar>;
};

/// A contact law: every requirement above.
template <class L>
concept contact_law =
    law_has_types<L> && law_state_storable<L> && law_constructible<L> && law_has_params<L> &&
    law_computes_contact<L> && law_reports_stiffness<L> && law_reports_energy<L>;

namespace detail {
struct bonded_probe {
  int bonded;
};
// Name lookup of `bonded` in this class is ambiguous exactly when L has a member of that name
// (a function, an overload set or a template alike), which `&L::bonded` cannot tell.
template <class L>
struct bonded_lookup : L, bonded_probe {};
template <class L>
consteval bool names_bonded() {
  if constexpr (!std::is_class_v<L>) {
    return false;
  } else if constexpr (std::is_final_v<L>) {
    return requires { &L::bonded; };
  } else {
    return !requires { &bonded_lookup<L>::bonded; };
  }
}
}  // namespace detail

/// The law means to carry bonds: it declares `bond_state` or `bond_params`, or has a member
/// named `bonded`. Such a law is held to every bonded_law requirement (a slip in one of them
/// must not quietly give a scene without bonds).
template <class L>
concept meant_to_be_bonded = requires {
  typename L::bond_state;
}
|| requires { typename L::bond_params; }
|| detail::names_bonded<L>();

/// The per-bond state is a regular value type that can be copied bytewise to checkpoints.
template <class L>
concept law_bond_state_storable = requires {
  typename L::bond_state;
}
&&std::semiregular<typename L::bond_state>&& bytewise_copyable<typename L::bond_state>;

/// The law installs a bond on a pair from its geometry.
template <class L>
concept law_installs_bond = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g) {
  { law.install(g) } -> std::same_as<typename L::bond_state>;
};

/// bonded() with the law's signature can be called on a law reached as \p Self (as
/// law_contact_callable_as).
template <class L, class Self>
concept law_bonded_callable_as = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(Self law, const pair_geometry<typename L::space_type>& g,
              const pair_kinematics<typename L::space_type>& k, typename L::space_type::scalar dt,
              const typename L::contact_state& c, const typename L::bond_state& b) {
  {
    law.bonded(g, k, dt, c, b)
    } -> std::same_as<
        bonded_result<typename L::space_type, typename L::contact_state, typename L::bond_state>>;
};

/// The law computes one step of a bonded pair.
template <class L>
concept law_computes_bonded = law_bonded_callable_as<L, const L&>;

/// bonded() exists with the right parameters but is not a const member function.
template <class L>
concept law_bonded_not_const = !law_computes_bonded<L> && law_bonded_callable_as<L, L&>;

/// The law reports the stiffness and the strain energy of a bond.
template <class L>
concept law_reports_bond_stiffness = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g,
              const typename L::bond_state& b) {
  { law.bond_stiffness(g, b) } -> std::same_as<pair_stiffness<typename L::space_type::scalar>>;
};
template <class L>
concept law_reports_bond_energy = law_has_types<L> && requires {
  typename L::bond_state;
} && requires(const L& law, const pair_geometry<typename L::space_type>& g,
              const typename L::bond_state& b) {
  { law.bond_energy(g, b) } -> std::convertible_to<typename L::space_type::scalar>;
};

/// A bonded law: a contact law that also carries bonds (bond_state, install, bonded,
/// bond_stiffness, bond_energy).
template <class L>
concept bonded_law = contact_law<L> && law_bond_state_storable<L> && law_installs_bond<L> &&
    law_computes_bonded<L> && law_reports_bond_stiffness<L> && law_reports_bond_energy<L>;

/// A contact-law policy for a space.
template <class P, class Space>
concept contact_law_policy =
    law_policy_binds<P, Space> && contact_law<typename P::template bind<Space>>;

/// Checks the bond part of a law that is meant to be bonded (true for any other law), one
/// static_assert line per unmet requirement.
template <class L>
consteval bool diagnose_bonded_law() {
  if constexpr (!meant_to_be_bonded<L>) {
    return true;
  } else if constexpr (!requires { typename L::bond_state; }) {
    static_assert(
        requires { typename L::bond_state; },
        "bonded law: needs 'using bond_state = ...;' (per-bond state), or no member "
        "named 'bonded' or 'bond_params' for a law without bonds");
    return false;
  } else {
    static_assert(law_bond_state_storable<L>,
                  "bonded law: 'bond_state' must be default-constructible and trivially "
                  "copyable, as it is copied bytewise (plain scalars and Eigen "
                  "fixed-size vectors; no std::vector, std::string or pointer)");
    static_assert(law_installs_bond<L>,
                  "bonded law: needs 'bond_state install(const pair_geometry<space_type>&) "
                  "const' (the bond of a pair installed at its current geometry)");
    if constexpr (law_bonded_not_const<L>) {
      static_assert(law_computes_bonded<L>,
                    "bonded law: 'bonded()' must be a const member function: add 'const' after "
                    "its parameter list (a law is pure; its states are the arguments)");
    } else {
      static_assert(law_computes_bonded<L>,
                    "bonded law: needs 'bonded_result<space_type, contact_state, bond_state> "
                    "bonded(const pair_geometry<space_type>&, const pair_kinematics<space_type>&, "
                    "scalar dt, const contact_state& contact, const bond_state& bond) const'");
    }
    static_assert(law_reports_bond_stiffness<L>,
                  "bonded law: needs 'pair_stiffness<scalar> bond_stiffness(const "
                  "pair_geometry<space_type>&, const bond_state&) const' (for the critical time "
                  "step)");
    static_assert(law_reports_bond_energy<L>,
                  "bonded law: needs 'scalar bond_energy(const pair_geometry<space_type>&, const "
                  "bond_state&) const' (for the energy ledger)");
    return bonded_law<L>;
  }
}

/// Checks a contact-law policy and prints one static_assert line per unmet requirement.
/// Returns true when the policy is valid. Called first thing by lithodem::simulation.
template <class P, class Space>
consteval bool diagnose_contact_law() {
  if constexpr (!law_policy_binds<P, Space>) {
    static_assert(law_policy_binds<P, Space>,
                  "contact law policy: needs a member 'template <class Space> using bind = "
                  "your_law<Space>;' naming the law for a space");
    return false;
  } else {
    using L = typename P::template bind<Space>;
    if constexpr (!law_has_types<L>) {
      static_assert(
          requires { typename L::space_type; }, "contact law: needs 'using space_type = Space;'");
      static_assert(
          requires { typename L::params_type; },
          "contact law: needs 'using params_type = ...;' (the parameter aggregate)");
      static_assert(
          requires { typename L::contact_state; },
          "contact law: needs 'using contact_state = ...;' (per-contact state; an "
          "empty struct for a history-free law)");
      return false;
    } else {
      static_assert(std::is_same_v<typename L::space_type, Space>,
                    "contact law: 'space_type' must be the scene's space");
      static_assert(law_state_storable<L>,
                    "contact law: 'contact_state' must be default-constructible and trivially "
                    "copyable, as it is copied bytewise (plain scalars and Eigen "
                    "fixed-size vectors; no std::vector, std::string or pointer)");
      static_assert(law_constructible<L>,
                    "contact law: needs a constructor 'explicit your_law(const params_type&)' "
                    "that validates the parameters");
      static_assert(law_has_params<L>, "contact law: needs 'const params_type& params() const'");
      if constexpr (law_contact_not_const<L>) {
        static_assert(law_computes_contact<L>,
                      "contact law: 'contact()' must be a const member function: add 'const' "
                      "after its parameter list (a law is pure; its state is the argument)");
      } else {
        static_assert(law_computes_contact<L>,
                      "contact law: needs 'contact_result<space_type, contact_state> "
                      "contact(const pair_geometry<space_type>&, const "
                      "pair_kinematics<space_type>&, scalar dt, const contact_state& previous) "
                      "const'");
      }
      static_assert(law_reports_stiffness<L>,
                    "contact law: needs 'pair_stiffness<scalar> stiffness(const "
                    "pair_geometry<space_type>&) const' (for the critical time step)");
      static_assert(law_reports_energy<L>,
                    "contact law: needs 'scalar elastic_energy(const pair_geometry<space_type>&, "
                    "const contact_state&) const' (for the energy ledger)");
      if constexpr (contact_law<L>) {
        return diagnose_bonded_law<L>();
      } else {
        return false;
      }
    }
  }
}

}  // namespace lithodem::contact

#endif
