// The bytes of a lab state (lab/state_archive.hpp) depend only on the state: padding inside a
// saved struct (test_setup has 7 bytes after its bool) is written as zeros, so two saves of
// the same state are equal byte for byte whatever the memory held before; a bool byte other
// than 0 or 1 is refused on load.
#include <doctest/doctest.h>

#include <lithodem/lithodem.hpp>

#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <new>
#include <string>
#include <vector>

using namespace lithodem;

namespace {

std::filesystem::path out(const std::string& name) {
  return std::filesystem::path(LITHODEM_TEST_OUTPUT_DIR) / ("lab_state_archive_" + name);
}

std::vector<unsigned char> bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The same compression state, built in memory that held \p garbage everywhere before (the
// members are assigned, the padding keeps what was there).
lab::compression_state* state_in(unsigned char* storage, unsigned char garbage) {
  std::memset(storage, garbage, sizeof(lab::compression_state));
  auto* st = new (storage) lab::compression_state;  // default-initialised: padding untouched
  st->params.strain_rate = 2.5;
  st->setup.width = 0.02;
  st->setup.length = 0.04;
  st->setup.strain_rate = 2.5;
  st->setup.at_rest = true;
  st->setup.rest_steps = 1234;
  st->setup.loading_steps = 99;
  st->time0 = 1e-3;
  st->next_record = 3e-5;
  st->records.resize(3);
  for (std::size_t k = 0; k < st->records.size(); ++k) {
    st->records[k].step = 10 * k;
    st->records[k].axial_strain = 1e-5 * static_cast<double>(k);
  }
  return st;
}

// Offset in \p file of the payload of the archive entry \p name.
std::size_t payload_of(const std::vector<unsigned char>& file, const std::string& name) {
  for (std::size_t k = 4; k + name.size() + 16 < file.size(); ++k) {
    std::uint32_t len = 0;
    std::memcpy(&len, file.data() + k - 4, 4);
    if (len == name.size() && std::memcmp(file.data() + k, name.data(), name.size()) == 0)
      return k + name.size() + 16;  // element size and count follow the name
  }
  return 0;
}

}  // namespace

TEST_CASE("two saves of the same lab state are equal byte for byte, whatever the memory held") {
  const std::filesystem::path a = out("a.lab"), b = out("b.lab");
  alignas(lab::compression_state) unsigned char m1[sizeof(lab::compression_state)];
  alignas(lab::compression_state) unsigned char m2[sizeof(lab::compression_state)];
  lab::compression_state* s1 = state_in(m1, 0xa5);
  lab::compression_state* s2 = state_in(m2, 0x5a);
  lab::save_state(*s1, "uniaxial_compression", a);
  lab::save_state(*s2, "uniaxial_compression", b);
  const auto ba = bytes_of(a), bb = bytes_of(b);
  REQUIRE(ba.size() > 100);
  CHECK(ba == bb);
  // The padding after setup.at_rest is written as zeros.
  const std::size_t setup = payload_of(ba, "setup");
  REQUIRE(setup > 0);
  const std::size_t pad = setup + offsetof(lab::test_setup, at_rest) + 1;
  for (std::size_t k = pad; k < setup + offsetof(lab::test_setup, rest_steps); ++k)
    CHECK(ba[k] == 0);
  // Every member listed comes back.
  lab::compression_state back;
  lab::load_state(back, "uniaxial_compression", a);
  CHECK(back.setup.width == s1->setup.width);
  CHECK(back.setup.length == s1->setup.length);
  CHECK(back.setup.strain_rate == s1->setup.strain_rate);
  CHECK(back.setup.at_rest == s1->setup.at_rest);
  CHECK(back.setup.rest_steps == s1->setup.rest_steps);
  CHECK(back.setup.loading_steps == s1->setup.loading_steps);
  CHECK(back.records.size() == 3);
  CHECK(back.records[2].step == 20);
  s1->~compression_state();
  s2->~compression_state();
}

TEST_CASE("a lab state whose bool byte is neither 0 nor 1 is refused, not read") {
  const std::filesystem::path a = out("bool.lab"), bad = out("bool_bad.lab");
  lab::compression_state st;
  st.setup.at_rest = true;
  lab::save_state(st, "uniaxial_compression", a);
  auto bytes = bytes_of(a);
  const std::size_t setup = payload_of(bytes, "setup");
  REQUIRE(setup > 0);
  REQUIRE(bytes[setup + offsetof(lab::test_setup, at_rest)] == 1);
  bytes[setup + offsetof(lab::test_setup, at_rest)] = 2;
  // Re-hashed, as someone who edits the file would: the content check behind the hash fires.
  const std::size_t body = bytes.size() - 16;
  const std::uint64_t h = lab::detail::fnv1a(bytes.data(), body);
  std::memcpy(bytes.data() + body + 8, &h, 8);
  std::ofstream(bad, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  lab::compression_state back;
  back.time0 = 7;
  CHECK_THROWS_WITH_AS(lab::load_state(back, "uniaxial_compression", bad),
                       doctest::Contains("entry 'setup' (element 0) holds a truth value other"),
                       io_error);
  CHECK(back.time0 == 7);
}
