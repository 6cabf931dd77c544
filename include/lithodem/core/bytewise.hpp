/// \file bytewise.hpp
/// \brief The one rule for every value the library copies as raw bytes (checkpoints, lab-test
/// archives, the contact and bond states of a law).
#ifndef LITHODEM_CORE_BYTEWISE_HPP
#define LITHODEM_CORE_BYTEWISE_HPP

#include <concepts>
#include <type_traits>

namespace lithodem {

/// A value whose bytes are the whole value: writing them to a file and reading them back (or
/// `std::memcpy`) yields an equal, independent object. This is "trivially copyable", widened
/// by one case: Eigen 3.4's fixed-size matrices and quaternions declare their copy
/// constructors, so `std::is_trivially_copyable` is false for them and for every struct that
/// holds one, although their coefficients are all they own. The widening admits a copyable,
/// standard-layout type with a trivial destructor: a type that owns memory or a handle
/// (`std::vector`, `std::string`, smart pointers) needs a destructor and is refused, as is a
/// bare pointer (its bytes name an address of this process only).
template <class T>
concept bytewise_copyable =
    !std::is_pointer_v<T> && !std::is_reference_v<T> &&
    (std::is_trivially_copyable_v<T> ||
     (std::copyable<T> && std::is_standard_layout_v<T> && std::is_trivially_destructible_v<T>));

}  // namespace lithodem

#endif
