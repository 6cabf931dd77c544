// Unit tests of the keyed contact and bond stores.
#include <doctest/doctest.h>
#include <lithodem/core/bond_store.hpp>
#include <lithodem/core/contact_store.hpp>

#include <algorithm>
#include <random>
#include <set>
#include <vector>

using namespace lithodem;

namespace {
struct spring_state {
  double shear = 0;
};
pair_candidate cand(particle_id a, particle_id b) { return {pair_key::of(a, b), a, b}; }
}  // namespace

TEST_CASE("contact_store merge keeps the state of surviving pairs and resets new ones") {
  contact_store<spring_state> store;
  store.merge({cand(0, 1), cand(0, 2), cand(3, 4)});
  REQUIRE(store.size() == 3);
  store.set_state(0, {1.5});
  store.set_state(2, {-2.0});
  // (0,2) vanishes, (1,5) appears; (0,1) and (3,4) survive.
  store.merge({cand(0, 1), cand(1, 5), cand(3, 4)});
  REQUIRE(store.size() == 3);
  CHECK(store.state(store.find(pair_key::of(0, 1))).shear == 1.5);
  CHECK(store.state(store.find(pair_key::of(1, 5))).shear == 0.0);
  CHECK(store.state(store.find(pair_key::of(3, 4))).shear == -2.0);
  CHECK(store.find(pair_key::of(0, 2)) == npos32);
}

TEST_CASE("a history-free law stores no state at all") {
  struct empty {};
  contact_store<empty> store;
  store.merge({cand(0, 1), cand(2, 3)});
  CHECK(store.size() == 2);
  CHECK(store.states().capacity() == 0);
  CHECK_FALSE(contact_store<empty>::stores_state);
}

TEST_CASE("bond_store insert keeps keys sorted and refuses duplicates") {
  bond_store<spring_state> bonds;
  CHECK(bonds.insert({cand(5, 6), cand(1, 2)}, {{1}, {2}}) == 2);
  CHECK(bonds.insert({cand(2, 1), cand(3, 4)}, {{9}, {3}}) == 1);
  REQUIRE(bonds.size() == 3);
  CHECK(bonds.keys()[0] == pair_key::of(1, 2));
  CHECK(bonds.states()[0].shear == 2);  // the duplicate did not overwrite
  CHECK(bonds.keys()[1] == pair_key::of(3, 4));
  bonds.erase_flagged({0, 1, 0});
  REQUIRE(bonds.size() == 2);
  CHECK(bonds.keys()[1] == pair_key::of(5, 6));
}

TEST_CASE("candidate_sorter orders candidates as std::sort by key, dense ids or not") {
  // top: the largest id drawn. 5000 ids for 20000 pairs takes the counting sort; ids up to
  // 1e9 the comparison sort; 40 pairs (below 64) too.
  for (const auto& [pairs, top] :
       {std::pair<std::size_t, particle_id>{20000, 5000}, {20000, 1000000000u}, {40, 100}}) {
    std::mt19937 gen(static_cast<unsigned>(pairs + top));
    std::uniform_int_distribution<particle_id> id(0, top);
    std::set<pair_key> seen;
    std::vector<pair_candidate> c;
    while (c.size() < pairs) {
      const particle_id a = id(gen), b = id(gen);
      if (a == b || !seen.insert(pair_key::of(a, b)).second) continue;
      c.push_back({pair_key::of(a, b), a % 977, b % 977});
    }
    auto expected = c;
    std::sort(expected.begin(), expected.end(),
              [](const pair_candidate& x, const pair_candidate& y) { return x.key < y.key; });
    candidate_sorter sort;
    sort(c);
    REQUIRE(c.size() == expected.size());
    bool same = true;
    for (std::size_t k = 0; k < c.size(); ++k)
      same = same && c[k].key == expected[k].key && c[k].slot_i == expected[k].slot_i &&
             c[k].slot_j == expected[k].slot_j;
    CHECK(same);
    // Sorting again (reused scratch, already sorted input) changes nothing.
    sort(c);
    CHECK(std::equal(c.begin(), c.end(), expected.begin(),
                     [](const pair_candidate& x, const pair_candidate& y) {
      return x.key == y.key;
    }));
  }
}
