/// \file state_archive.hpp
/// \brief A small binary archive of named values and arrays: the state of a laboratory test
/// (its record, gauges, loading settings) saved next to the scene's checkpoint so that a test
/// resumed from both ends bit-identical to an uninterrupted one.
///
/// The scene itself is saved by io/checkpoint.hpp; a lab test's own state (what it measured
/// so far and how it measures) lives in the test object and is written here, in the same
/// spirit: every entry is named and sized, native byte order (recorded), and the file ends
/// with a hash of its content, so a wrong, truncated or corrupted file is refused with an
/// io_error before anything is changed.
///
///     file    char[8] "LITHOLAB", u32 version (1), u32 byte-order mark 0x01020304,
///             u32 kind length, kind (e.g. "uniaxial_compression"), entries, trailer
///     entry   u32 name length, name, u64 element size, u64 count, count x size bytes
///     trailer char[8] "LITHOEND", u64 FNV-1a hash of every byte before the trailer
///
/// A state object exposes `template <class V> void visit(V& v)` calling `v.value(name, x)` and
/// `v.array(name, std::vector<T>&)` for trivially copyable T (lithodem::bytewise_copyable),
/// in a fixed order.
///
/// A value is written as its bytes (sizeof(T) each). A struct with padding between or after
/// its members (a bool before a double) would carry whatever those bytes held in memory, so
/// that two saves of the same state could differ: such a struct lists its members with
/// `template <class F> void archive_fields(F& f) const { f(a); f(b); ... }`, and the writer
/// copies them into zeroed bytes (padding written as 0). The reader checks every bool member
/// listed that way to hold 0 or 1.
#ifndef LITHODEM_LAB_STATE_ARCHIVE_HPP
#define LITHODEM_LAB_STATE_ARCHIVE_HPP

#include <lithodem/core/bytewise.hpp>
#include <lithodem/core/error.hpp>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

namespace lithodem::lab {

namespace detail {

inline constexpr char archive_magic[8] = {'L', 'I', 'T', 'H', 'O', 'L', 'A', 'B'};
inline constexpr char archive_end[8] = {'L', 'I', 'T', 'H', 'O', 'E', 'N', 'D'};
inline constexpr std::uint32_t archive_version = 1;
inline constexpr std::uint32_t archive_bom = 0x01020304u;

// FNV-1a, 64 bit (Fowler, Noll, Vo), over bytes.
inline std::uint64_t fnv1a(const unsigned char* p, std::size_t n) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (std::size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 0x100000001b3ull;
  return h;
}

// A visitor of archive_fields() that does nothing: what the concept below tries.
struct any_field {
  template <class M>
  void operator()(const M&) noexcept {}
};

// A struct that lists its members for the archive (see the file comment).
template <class T>
concept has_archive_fields = requires(const T& t, any_field& f) {
  t.archive_fields(f);
};

// Copies the members listed by archive_fields() of the object at `from` into the bytes at
// `to` (same layout), leaving the padding as it was there (zero).
struct field_copier {
  const unsigned char* from;
  unsigned char* to;
  template <class M>
  void operator()(const M& m) {
    const auto offset = reinterpret_cast<const unsigned char*>(&m) - from;
    if constexpr (has_archive_fields<M>) {
      field_copier inner{reinterpret_cast<const unsigned char*>(&m), to + offset};
      m.archive_fields(inner);
    } else {
      std::memcpy(to + offset, &m, sizeof(M));
    }
  }
};

// Checks that every bool member listed by archive_fields() holds 0 or 1 in the bytes at
// `bytes` (laid out as the object at `base`); a 2 would be undefined behaviour once read.
struct bool_checker {
  const unsigned char* base;
  const unsigned char* bytes;
  bool ok = true;
  template <class M>
  void operator()(const M& m) {
    const auto offset = reinterpret_cast<const unsigned char*>(&m) - base;
    if constexpr (has_archive_fields<M>) {
      bool_checker inner{reinterpret_cast<const unsigned char*>(&m), bytes + offset};
      m.archive_fields(inner);
      ok = ok && inner.ok;
    } else if constexpr (std::is_same_v<M, bool>) {
      ok = ok && bytes[offset] <= 1;
    }
  }
};

// Collects the bytes of an archive in memory.
struct archive_writer {
  std::vector<unsigned char> bytes;
  void raw(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), c, c + n);
  }
  template <class T>
  void pod(const T& v) {
    raw(&v, sizeof(T));
  }
  void text(const std::string& s) {
    pod(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  // The bytes of one element: as in memory, or with zeroed padding (has_archive_fields).
  template <class T>
  void element(const T& v) {
    if constexpr (has_archive_fields<T>) {
      unsigned char b[sizeof(T)] = {};
      field_copier c{reinterpret_cast<const unsigned char*>(&v), b};
      v.archive_fields(c);
      raw(b, sizeof(T));
    } else {
      raw(&v, sizeof(T));
    }
  }
  template <class T>
  void value(const std::string& name, const T& v) {
    static_assert(bytewise_copyable<T>, "state_archive: values must be trivially copyable");
    text(name);
    pod(static_cast<std::uint64_t>(sizeof(T)));
    pod(std::uint64_t{1});
    element(v);
  }
  template <class T>
  void array(const std::string& name, const std::vector<T>& v) {
    static_assert(bytewise_copyable<T>, "state_archive: arrays must hold trivially copyable types");
    text(name);
    pod(static_cast<std::uint64_t>(sizeof(T)));
    pod(static_cast<std::uint64_t>(v.size()));
    if constexpr (has_archive_fields<T>) {
      for (const T& e : v) element(e);
    } else if (!v.empty()) {
      raw(v.data(), v.size() * sizeof(T));
    }
  }
};

// Reads an archive from memory, checking every entry against what the visitor expects.
struct archive_reader {
  const std::vector<unsigned char>& bytes;
  std::size_t pos;
  std::size_t end;
  const std::string& source;
  void need(std::size_t n) const {
    if (n > end - pos) throw io_error("lithodem: lab state '" + source + "' is truncated");
  }
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  std::string text() {
    const auto n = pod<std::uint32_t>();
    if (n > 4096)
      throw io_error("lithodem: lab state '" + source + "' is corrupted (name length " +
                     std::to_string(n) + ")");
    need(n);
    std::string s(reinterpret_cast<const char*>(bytes.data() + pos), n);
    pos += n;
    return s;
  }
  void header(const std::string& name, std::uint64_t elem, bool is_array, std::uint64_t& count) {
    const std::string got = text();
    if (got != name)
      throw io_error("lithodem: lab state '" + source + "': entry '" + got + "' where '" + name +
                     "' was expected (a state of another version or test)");
    const auto size = pod<std::uint64_t>();
    if (size != elem)
      throw io_error("lithodem: lab state '" + source + "': entry '" + name + "' has elements of " +
                     std::to_string(size) + " bytes, this program's have " + std::to_string(elem));
    count = pod<std::uint64_t>();
    if (!is_array && count != 1)
      throw io_error("lithodem: lab state '" + source + "': value '" + name + "' has " +
                     std::to_string(count) + " elements");
    if (elem > 0 && count > (end - pos) / elem)
      throw io_error("lithodem: lab state '" + source + "' is truncated in entry '" + name + "'");
  }
  // Refuses a bool member of a listed struct that holds neither 0 nor 1.
  template <class T>
  void check_bools(const std::string& name, std::uint64_t count) const {
    if constexpr (has_archive_fields<T>) {
      const T probe{};
      for (std::uint64_t k = 0; k < count; ++k) {
        bool_checker c{reinterpret_cast<const unsigned char*>(&probe),
                       bytes.data() + pos + static_cast<std::size_t>(k) * sizeof(T)};
        probe.archive_fields(c);
        if (!c.ok)
          throw io_error("lithodem: lab state '" + source + "' is corrupted: entry '" + name +
                         "' (element " + std::to_string(k) +
                         ") holds a truth value other than 0 or 1");
      }
    }
  }
  template <class T>
  void value(const std::string& name, T& v) {
    std::uint64_t count = 0;
    header(name, sizeof(T), false, count);
    check_bools<T>(name, 1);
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
  }
  template <class T>
  void array(const std::string& name, std::vector<T>& v) {
    std::uint64_t count = 0;
    header(name, sizeof(T), true, count);
    check_bools<T>(name, count);
    v.resize(static_cast<std::size_t>(count));
    if (count > 0)
      std::memcpy(v.data(), bytes.data() + pos, static_cast<std::size_t>(count) * sizeof(T));
    pos += static_cast<std::size_t>(count) * sizeof(T);
  }
};

}  // namespace detail

/// Writes the state visited by \p state.visit() to \p path under the label \p kind (written
/// to <path>.tmp, then renamed). \throws io_error if the file cannot be written.
template <class State>
void save_state(State& state, const std::string& kind, const std::filesystem::path& path) {
  detail::archive_writer w;
  w.raw(detail::archive_magic, 8);
  w.pod(detail::archive_version);
  w.pod(detail::archive_bom);
  w.text(kind);
  state.visit(w);
  const std::uint64_t h = detail::fnv1a(w.bytes.data(), w.bytes.size());
  w.raw(detail::archive_end, 8);
  w.pod(h);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw io_error("lithodem: cannot write lab state '" + tmp.string() + "'");
    out.write(reinterpret_cast<const char*>(w.bytes.data()),
              static_cast<std::streamsize>(w.bytes.size()));
    out.flush();
    if (!out) throw io_error("lithodem: writing lab state '" + tmp.string() + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw io_error("lithodem: cannot rename '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
}

/// Reads a state written by save_state() into \p state (through its visit()). The whole
/// file is checked (magic, version, byte order, kind, hash, every entry's name and size)
/// before \p state is assigned: on io_error \p state is unchanged.
template <class State>
void load_state(State& state, const std::string& kind, const std::filesystem::path& path) {
  const std::string src = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw io_error("lithodem: cannot open lab state '" + src + "'");
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  if (bytes.size() < 8 + 4 + 4 + 4 + 16 || std::memcmp(bytes.data(), detail::archive_magic, 8) != 0)
    throw io_error("lithodem: '" + src + "' is not a lithodem lab state");
  const std::size_t body = bytes.size() - 16;
  if (std::memcmp(bytes.data() + body, detail::archive_end, 8) != 0)
    throw io_error("lithodem: lab state '" + src + "' is truncated (no end marker)");
  std::uint64_t h = 0;
  std::memcpy(&h, bytes.data() + body + 8, 8);
  if (h != detail::fnv1a(bytes.data(), body))
    throw io_error("lithodem: lab state '" + src + "' is corrupted (hash mismatch)");
  detail::archive_reader r{bytes, 8, body, src};
  const auto version = r.pod<std::uint32_t>();
  if (version != detail::archive_version)
    throw io_error("lithodem: lab state '" + src + "' has format version " +
                   std::to_string(version) + ", this program reads " +
                   std::to_string(detail::archive_version));
  if (r.pod<std::uint32_t>() != detail::archive_bom)
    throw io_error("lithodem: lab state '" + src + "' was written with another byte order");
  const std::string k = r.text();
  if (k != kind)
    throw io_error("lithodem: lab state '" + src + "' is of a '" + k + "' test, not '" + kind +
                   "'");
  State copy = state;
  copy.visit(r);
  if (r.pos != body) throw io_error("lithodem: lab state '" + src + "' has trailing entries");
  state = std::move(copy);
}

}  // namespace lithodem::lab

#endif
