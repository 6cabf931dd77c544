/// \file kernel.hpp
/// \brief The kernel customization point: how a law hands the engine a fast path for its pair
/// loop or its bond loop, without the engine naming the law.
///
/// A law opts in with a member type, `using pair_kernel = my_kernel;` (unbonded contacts) or
/// `using bond_kernel = my_kernel;` (bonds), or declines with `kernel::none`. The engine asks
/// the concepts below and, where a kernel serves the law, hands it a batch view of the arrays
/// of one range of pairs (or bonds) instead of running its scalar loop over them:
///
///     struct my_kernel {
///       // Whether the kernel serves the law as configured (e.g. not with dashpots).
///       static bool applies(const my_law& law) noexcept;
///       // Evaluates pairs [begin, end) and returns how many touch; scalar_pair(c) runs the
///       // engine's scalar path on pair c (returns 1 when it touches) for the pairs the kernel
///       // leaves alone. Mixed: honour batch.shared and batch.rec (a thread team's pass).
///       template <bool Mixed, class ScalarPair>
///       static std::size_t evaluate(const my_law& law,
///                                   const kernel::pair_batch<space_type, contact_state>& batch,
///                                   std::size_t begin, std::size_t end, ScalarPair&& scalar_pair);
///     };
///
/// A kernel owes the engine what its scalar loop does: the same next states, the same forces
/// added in pair order (F_j += f, F_i -= f, then the torques), and, in the mixed variant, the
/// pair record (pair_record) of every pair with a shared end instead of adding into that end.
/// The engine runs a kernel only while vectorised() is on and the energy ledger is off (the
/// ledger needs the per-pair work terms only the scalar path reports). A pair kernel serves
/// unbonded laws only (a bonded law's contacts are evaluated with their bonds).
///
/// This header depends on core types only, so a law's kernel header can include it without
/// pulling in the engine.
#ifndef LITHODEM_CONTACT_KERNEL_HPP
#define LITHODEM_CONTACT_KERNEL_HPP

#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace lithodem::contact::kernel {

/// The layout of one pair record, the action of one pair on its ends as a thread team's pass
/// writes it for the particles it gathers afterwards: the force on j (dim scalars), then the
/// term added to T_i, then the term added to T_j (one scalar each in 2D, three in 3D). A
/// subtraction T_i -= a is recorded as +(-a): IEEE gives x - a and x + (-a) the same bits, so
/// the gather only adds. A pair that acts on nothing records zeros.
template <class Space>
struct pair_record {
  /// Components of one angular quantity (torque, moment).
  static constexpr std::size_t ang_dim = Space::dim == 2 ? 1 : 3;
  static constexpr std::size_t force = 0;                        ///< offset of the force on j
  static constexpr std::size_t torque_i = Space::dim;            ///< offset of i's torque term
  static constexpr std::size_t torque_j = Space::dim + ang_dim;  ///< offset of j's torque term
  /// Scalars per record: record k starts at rec + stride * k.
  static constexpr std::size_t stride = Space::dim + 2 * ang_dim;
};

/// The arrays a pair kernel reads and writes for one range of the contact store, indexed by
/// particle slot (x, v, w, r, inv_mass, F, T, shared) and by pair (si, sj, states, records).
/// Units SI; the pair's normal points from slot si[c] (lower id) to sj[c].
template <class Space, class ContactState>
struct pair_batch {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  /// Scalars per pair record (pair_record<Space>::stride).
  static constexpr std::size_t record_stride = pair_record<Space>::stride;

  const vec* x = nullptr;            ///< positions (m)
  const vec* v = nullptr;            ///< velocities (m/s)
  const angvel* w = nullptr;         ///< angular velocities (rad/s)
  const scalar* r = nullptr;         ///< radii (m)
  const scalar* inv_mass = nullptr;  ///< inverse inertial masses (1/kg; 0: fixed)
  const slot_index* si = nullptr;    ///< slot of each pair's lower id
  const slot_index* sj = nullptr;    ///< slot of each pair's higher id
  ContactState* states = nullptr;    ///< previous states in, next states out
  vec* F = nullptr;                  ///< force accumulators (N)
  angvel* T = nullptr;               ///< torque accumulators (N m)
  /// Mixed variant only: per slot, 1 where the engine gathers the forces from the records.
  const std::uint8_t* shared = nullptr;
  scalar* rec = nullptr;  ///< mixed variant only: record_stride scalars per pair
  scalar dt = 0;          ///< time step (s)
  /// Overlap guard: a pair with overlap / min(r_i, r_j) above it goes to the scalar path,
  /// which reports it.
  scalar guard = 0;
};

/// The arrays a bond kernel reads and writes for one range of the bond store: as pair_batch,
/// indexed by bond, plus each bond's entry in the contact store (the bond's unbonded contact
/// part) and the bond states.
template <class Space, class ContactState, class BondState>
struct bond_batch {
  using scalar = typename Space::scalar;
  using vec = typename Space::vec;
  using angvel = typename Space::angvel;
  /// Scalars per pair record (pair_record<Space>::stride).
  static constexpr std::size_t record_stride = pair_record<Space>::stride;

  const vec* x = nullptr;                  ///< positions (m)
  const vec* v = nullptr;                  ///< velocities (m/s)
  const angvel* w = nullptr;               ///< angular velocities (rad/s)
  const scalar* r = nullptr;               ///< radii (m)
  const scalar* inv_mass = nullptr;        ///< inverse inertial masses (1/kg; 0: fixed)
  const slot_index* si = nullptr;          ///< slot of each bond's lower id
  const slot_index* sj = nullptr;          ///< slot of each bond's higher id
  const std::uint32_t* contact = nullptr;  ///< each bond's contact-store index, or no_contact
  ContactState* contacts = nullptr;        ///< contact states, indexed by contact (in and out)
  BondState* bonds = nullptr;              ///< bond states, indexed by bond (in and out)
  vec* F = nullptr;                        ///< force accumulators (N)
  angvel* T = nullptr;                     ///< torque accumulators (N m)
  const std::uint8_t* shared = nullptr;    ///< mixed variant only: as pair_batch::shared
  scalar* rec = nullptr;                   ///< mixed variant only: record_stride per bond
  scalar dt = 0;                           ///< time step (s)
  scalar guard = 0;                        ///< overlap guard, as pair_batch::guard
  /// The marker of a bond without a contact entry (its contact part starts from the default
  /// state and is not stored).
  std::uint32_t no_contact = 0xffffffffu;
};

/// The member type of a law that declines a kernel: `using pair_kernel = kernel::none;`.
struct none {};

/// Stands for the engine's scalar path in the concepts: called with a pair (bond) index, it
/// returns 1 when the pair touches (the bond counts as touching), 0 otherwise.
struct scalar_path {
  int operator()(std::size_t) const;
};

/// The law declares a pair kernel (kernel::none included).
template <class Law>
concept declares_pair_kernel = requires {
  typename Law::pair_kernel;
};
/// The law declares a bond kernel (kernel::none included).
template <class Law>
concept declares_bond_kernel = requires {
  typename Law::bond_kernel;
};

/// K says whether it serves the law as configured.
template <class K, class Law>
concept kernel_applies = requires(const Law& law) {
  { K::applies(law) } -> std::convertible_to<bool>;
};

/// K evaluates a range of pairs of Law, in both variants.
template <class K, class Law>
concept pair_kernel_evaluates = requires(
    const Law& law, const pair_batch<typename Law::space_type, typename Law::contact_state>& batch,
    std::size_t n, scalar_path one) {
  { K::template evaluate<false>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
  { K::template evaluate<true>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
};

/// K evaluates a range of bonds of Law, in both variants.
template <class K, class Law>
concept bond_kernel_evaluates =
    requires(const Law& law,
             const bond_batch<typename Law::space_type, typename Law::contact_state,
                              typename Law::bond_state>& batch,
             std::size_t n, scalar_path one) {
  { K::template evaluate<false>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
  { K::template evaluate<true>(law, batch, n, n, one) } -> std::same_as<std::size_t>;
};

/// K is a pair kernel for Law.
template <class K, class Law>
concept pair_kernel_for = kernel_applies<K, Law> && pair_kernel_evaluates<K, Law>;
/// K is a bond kernel for Law.
template <class K, class Law>
concept bond_kernel_for = kernel_applies<K, Law> && bond_kernel_evaluates<K, Law>;

/// The law has a pair kernel the engine can use (declared, not none, complete).
template <class Law>
concept has_pair_kernel =
    declares_pair_kernel<Law> && !std::is_same_v<typename Law::pair_kernel, none> &&
    pair_kernel_for<typename Law::pair_kernel, Law>;
/// The law has a bond kernel the engine can use (declared, not none, complete).
template <class Law>
concept has_bond_kernel =
    declares_bond_kernel<Law> && !std::is_same_v<typename Law::bond_kernel, none> &&
    bond_kernel_for<typename Law::bond_kernel, Law>;

/// Checks the kernels a law declares and prints one static_assert line per unmet requirement.
/// Returns true when every declared kernel is complete (a law that declares none is fine).
template <class Law>
consteval bool diagnose_kernels() {
  bool ok = true;
  if constexpr (declares_pair_kernel<Law>) {
    using K = typename Law::pair_kernel;
    if constexpr (!std::is_same_v<K, none>) {
      static_assert(kernel_applies<K, Law>,
                    "pair kernel: needs 'static bool applies(const law&)' (whether the kernel "
                    "serves the law as configured)");
      static_assert(pair_kernel_evaluates<K, Law>,
                    "pair kernel: needs 'template <bool Mixed, class ScalarPair> static "
                    "std::size_t evaluate(const law&, const kernel::pair_batch<space_type, "
                    "contact_state>&, std::size_t begin, std::size_t end, ScalarPair&&)'");
      ok = ok && pair_kernel_for<K, Law>;
    }
  }
  if constexpr (declares_bond_kernel<Law>) {
    using K = typename Law::bond_kernel;
    if constexpr (!std::is_same_v<K, none>) {
      static_assert(kernel_applies<K, Law>,
                    "bond kernel: needs 'static bool applies(const law&)' (whether the kernel "
                    "serves the law as configured)");
      static_assert(bond_kernel_evaluates<K, Law>,
                    "bond kernel: needs 'template <bool Mixed, class ScalarBond> static "
                    "std::size_t evaluate(const law&, const kernel::bond_batch<space_type, "
                    "contact_state, bond_state>&, std::size_t begin, std::size_t end, "
                    "ScalarBond&&)'");
      ok = ok && bond_kernel_for<K, Law>;
    }
  }
  return ok;
}

}  // namespace lithodem::contact::kernel

#endif
