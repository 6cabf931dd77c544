// What a law starts from: a default pair_force (contact/pair.hpp) is zero, force and moment,
// so a law that sets only the force applies no moment; and the one rule for what the library
// copies bytewise (core/bytewise.hpp) admits the states of its own laws and refuses a type
// that owns memory.
#include <doctest/doctest.h>

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/contact/linear.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/contact/parallel_bond.hpp>
#include <lithodem/core/bytewise.hpp>

#include <cstring>
#include <new>
#include <string>
#include <vector>

using namespace lithodem;

namespace {

// Constructs T by default-initialisation in memory filled with 0xFF bytes (a NaN for every
// floating-point member), so a member without an initialiser would keep that pattern.
template <class T, class Check>
void in_dirty_memory(Check check) {
  alignas(T) unsigned char buffer[sizeof(T)];
  std::memset(buffer, 0xFF, sizeof(T));
  T* t = ::new (static_cast<void*>(buffer)) T;
  check(*t);
  t->~T();
}

template <class Space>
void check_zero(const contact::pair_force<Space>& f) {
  for (int d = 0; d < Space::dim; ++d) CHECK(f.force[d] == 0);
  if constexpr (Space::dim == 2) {
    CHECK(f.moment == 0);
  } else {
    for (int d = 0; d < 3; ++d) CHECK(f.moment[d] == 0);
  }
}

struct owns_memory {
  std::vector<double> history;
};
struct names_a_string {
  std::string name;
};
struct plain_history {
  double overlaps[4];
  dim3::vec spring;
};

}  // namespace

TEST_CASE_TEMPLATE("a default pair_force is zero, force and moment", Space, dim2, dim3, dim2f,
                   dim3f) {
  in_dirty_memory<contact::pair_force<Space>>([](const auto& f) { check_zero<Space>(f); });
  in_dirty_memory<contact::contact_result<Space, int>>(
      [](const auto& r) { check_zero<Space>(r.f); });
}

TEST_CASE("bytewise_copyable: the laws' states pass, owners of memory do not") {
  using linear2 = contact::linear_rolling::bind<dim2>;
  using linear3 = contact::linear_rolling::bind<dim3>;
  using jiang = contact::jiang_bond<>::bind<dim2>;
  using parallel3 = contact::parallel_bond::bind<dim3>;
  CHECK(bytewise_copyable<linear2::contact_state>);
  CHECK(bytewise_copyable<linear3::contact_state>);
  CHECK(bytewise_copyable<jiang::contact_state>);
  CHECK(bytewise_copyable<jiang::bond_state>);
  CHECK(bytewise_copyable<parallel3::contact_state>);
  CHECK(bytewise_copyable<parallel3::bond_state>);
  CHECK(bytewise_copyable<plain_history>);
  CHECK(bytewise_copyable<dim3::orientation>);
  CHECK_FALSE(bytewise_copyable<owns_memory>);
  CHECK_FALSE(bytewise_copyable<names_a_string>);
  CHECK_FALSE(bytewise_copyable<std::vector<double>>);
  CHECK_FALSE(bytewise_copyable<double*>);
}
