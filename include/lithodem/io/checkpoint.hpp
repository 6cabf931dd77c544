/// \file checkpoint.hpp
/// \brief Binary checkpoints of a scene: save the complete dynamic state, load it back, and
/// resume a run that ends bit-identical to an uninterrupted one.
///
///     lithodem::io::save_checkpoint(sim, "run.ckpt");
///     ...
///     scene resumed(params, damping);             // same type, same parameters
///     lithodem::io::load_checkpoint(resumed, "run.ckpt");
///     resumed.run(n);                             // same bits as the uninterrupted run
///
/// What is saved is what simulation::visit_state() visits: particles (positions, velocities,
/// orientations, forces of the last evaluation, masses, fixities, ids), the contact store with
/// its per-contact states, bonds and their states, walls and wall contacts, breakage events,
/// gravity, loads, time step, time, step count, Verlet-skin bookkeeping and the energy ledger.
/// Not saved, because they are part of how the scene is constructed: the type (dimension,
/// scalar, policies), the contact-law parameters, the damping parameters and the thread count.
/// Load into a scene built the same way; a different thread count gives a different rounding
/// of the parallel force sums (results then agree to rounding, not bit for bit).
///
/// File layout (native byte order, which the header records; every integer fixed-size):
///
///     header   char[8] "LITHOCKP", u32 format version (1), u32 byte-order mark 0x01020304,
///              u32 dimension, u32 sizeof(scalar), u32 sizeof(vec), u32 sizeof(angvel),
///              u32 sizeof(orientation), u32 sizeof(contact_state), u32 sizeof(bond_state)
///              (0 without bonds), u32 sizeof(wall) (0 without walls), u8 has_bonds,
///              u8 has_walls, u8[2] zero, u64 step, f64 time, u64 particles, u64 entries
///     entries  u32 name length, name, u8 kind (0 value, 1 array), u64 element size,
///              u64 element count (1 for a value), count x element size bytes
///     trailer  char[8] "LITHOEND", u64 hash of every byte before the trailer
///
/// Entries appear in visit order; each array of a standard-layout type is written bytewise.
/// Loading checks the header against the scene type (a mismatch names both values), reads
/// and hashes the whole file, checks every entry's name, kind and element size against the
/// scene before touching it, checks the content (one element per particle in every particle
/// array, finite values, radii, masses and inverse masses > 0, time step > 0, unique ids,
/// contact and bond slots and ids in range, header and entries in agreement), and only then
/// replaces the state: a wrong, truncated or corrupted file throws io_error and leaves the
/// scene unchanged. Saving writes `<path>.tmp` and renames it, so an interrupted save never
/// destroys the previous checkpoint.
#ifndef LITHODEM_IO_CHECKPOINT_HPP
#define LITHODEM_IO_CHECKPOINT_HPP

#include <lithodem/core/bytewise.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/io/number_format.hpp>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace lithodem::io {

/// Version of the checkpoint format written by this library.
inline constexpr std::uint32_t checkpoint_format_version = 1;

/// What the header of a checkpoint file says.
struct checkpoint_info {
  std::uint32_t format_version = 0;      ///< format version of the file
  std::uint32_t dimension = 0;           ///< 2 or 3
  std::uint32_t scalar_size = 0;         ///< sizeof(scalar): 4 (float) or 8 (double)
  std::uint32_t vec_size = 0;            ///< sizeof(vec)
  std::uint32_t angvel_size = 0;         ///< sizeof(angvel)
  std::uint32_t orientation_size = 0;    ///< sizeof(orientation)
  std::uint32_t contact_state_size = 0;  ///< sizeof(contact_state)
  std::uint32_t bond_state_size = 0;     ///< sizeof(bond_state), 0 without bonds
  std::uint32_t wall_size = 0;           ///< sizeof(wall), 0 without walls
  bool has_bonds = false;                ///< written by a bonded law
  bool has_walls = false;                ///< written by a scene with walls
  std::uint64_t step = 0;                ///< step count when saved
  double time = 0;                       ///< simulated time when saved (s)
  std::uint64_t particles = 0;           ///< number of particles
  std::uint64_t entries = 0;             ///< number of state entries
};

namespace detail {

inline constexpr char checkpoint_magic[8] = {'L', 'I', 'T', 'H', 'O', 'C', 'K', 'P'};
inline constexpr char checkpoint_end[8] = {'L', 'I', 'T', 'H', 'O', 'E', 'N', 'D'};
inline constexpr std::uint32_t checkpoint_byte_order_mark = 0x01020304u;
// Names longer than this are corruption, not a state entry.
inline constexpr std::uint32_t checkpoint_max_name = 4096;

// Every state entry is written bytewise: it must be lithodem::bytewise_copyable (scalars,
// Eigen fixed-size vectors and quaternions, plain structs of those).
template <class T>
inline constexpr bool checkpoint_bytewise = bytewise_copyable<T>;

// FNV-1a over 64-bit little words (8x faster than bytewise FNV on large arrays), fed in
// chunks of any size: the result depends only on the byte sequence.
class checkpoint_hash {
 public:
  void update(const void* data, std::size_t n) noexcept {
    const auto* p = static_cast<const unsigned char*>(data);
    if (m_fill > 0) {
      const std::size_t take = n < 8 - m_fill ? n : 8 - m_fill;
      std::memcpy(m_buf + m_fill, p, take);
      m_fill += static_cast<unsigned>(take);
      p += take;
      n -= take;
      if (m_fill < 8) return;
      mix(m_buf);
      m_fill = 0;
    }
    for (; n >= 8; p += 8, n -= 8) mix(p);
    std::memcpy(m_buf, p, n);  // n < 8, m_fill == 0
    m_fill = static_cast<unsigned>(n);
  }
  std::uint64_t value() const noexcept {
    std::uint64_t h = m_h;
    for (unsigned k = 0; k < m_fill; ++k) h = (h ^ m_buf[k]) * prime;
    return (h ^ m_fill) * prime;
  }

 private:
  static constexpr std::uint64_t prime = 0x100000001b3ull;
  void mix(const unsigned char* p) noexcept {
    std::uint64_t w = 0;
    for (int k = 7; k >= 0; --k) w = (w << 8) | p[k];  // byte order independent
    m_h = (m_h ^ w) * prime;
  }
  std::uint64_t m_h = 0xcbf29ce484222325ull;
  unsigned char m_buf[8] = {};
  unsigned m_fill = 0;
};

inline std::string checkpoint_errno() { return std::strerror(errno); }

// Sequential writer that hashes what it writes.
class checkpoint_sink {
 public:
  checkpoint_sink(std::ofstream& out, const std::filesystem::path& path)
      : m_out(out), m_path(path) {}
  void bytes(const void* p, std::size_t n) {
    m_hash.update(p, n);
    m_out.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    if (!m_out)
      throw io_error("lithodem: writing checkpoint '" + m_path.string() +
                     "' failed: " + checkpoint_errno());
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof(T));
  }
  std::uint64_t hash() const noexcept { return m_hash.value(); }

 private:
  std::ofstream& m_out;
  const std::filesystem::path& m_path;
  checkpoint_hash m_hash;
};

// Counts the entries a scene visits.
struct checkpoint_counter {
  std::uint64_t n = 0;
  template <class T>
  void array(const char*, std::vector<T>&) {
    ++n;
  }
  template <class T>
  void value(const char*, T&) {
    ++n;
  }
};

// Writes each visited entry.
struct checkpoint_writer {
  checkpoint_sink& sink;
  template <class T>
  void array(const char* name, std::vector<T>& v) {
    static_assert(checkpoint_bytewise<T>,
                  "checkpoint: every state array must hold a trivially copyable type");
    entry(name, 1, sizeof(T), v.size(), v.data());
  }
  template <class T>
  void value(const char* name, T& v) {
    static_assert(checkpoint_bytewise<T>,
                  "checkpoint: every state value must be a trivially copyable type");
    entry(name, 0, sizeof(T), 1, &v);
  }
  void entry(const char* name, std::uint8_t kind, std::uint64_t elem, std::uint64_t count,
             const void* data) {
    const auto len = static_cast<std::uint32_t>(std::strlen(name));
    sink.pod(len);
    sink.bytes(name, len);
    sink.pod(kind);
    sink.pod(elem);
    sink.pod(count);
    if (count > 0) sink.bytes(data, static_cast<std::size_t>(elem * count));
  }
};

// One entry of a checkpoint file, located but not yet read.
struct checkpoint_entry {
  std::string name;
  std::uint8_t kind = 0;
  std::uint64_t element_size = 0;
  std::uint64_t count = 0;
  std::uint64_t offset = 0;  // of the payload, from the start of the file
};

// Sequential reader with bounds and hash.
class checkpoint_source {
 public:
  checkpoint_source(std::ifstream& in, const std::filesystem::path& path, std::uint64_t size)
      : m_in(in), m_path(path), m_size(size) {}
  void bytes(void* p, std::size_t n, const char* what) {
    if (m_pos + n > m_size)
      throw io_error("lithodem: checkpoint '" + m_path.string() +
                     "' is truncated: " + std::to_string(m_size) + " bytes, but reading " + what +
                     " needs bytes up to " + std::to_string(m_pos + n));
    m_in.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (!m_in)
      throw io_error("lithodem: reading checkpoint '" + m_path.string() + "' failed at byte " +
                     std::to_string(m_pos) + ": " + checkpoint_errno());
    m_hash.update(p, n);
    m_pos += n;
  }
  template <class T>
  T pod(const char* what) {
    T v;
    bytes(&v, sizeof(T), what);
    return v;
  }
  // Hashes n bytes without keeping them.
  void skip(std::uint64_t n, const std::string& what) {
    if (n > m_size - m_pos)
      throw io_error("lithodem: checkpoint '" + m_path.string() + "' is truncated: " + what +
                     " needs " + std::to_string(n) + " bytes from byte " + std::to_string(m_pos) +
                     ", the file has " + std::to_string(m_size - m_pos) + " left");
    char buf[1 << 16];
    while (n > 0) {
      const std::size_t k = n < sizeof(buf) ? static_cast<std::size_t>(n) : sizeof(buf);
      bytes(buf, k, what.c_str());
      n -= k;
    }
  }
  std::uint64_t position() const noexcept { return m_pos; }
  std::uint64_t remaining() const noexcept { return m_size - m_pos; }
  std::uint64_t hash() const noexcept { return m_hash.value(); }

 private:
  std::ifstream& m_in;
  const std::filesystem::path& m_path;
  std::uint64_t m_size;
  std::uint64_t m_pos = 0;
  checkpoint_hash m_hash;
};

template <class Sim>
checkpoint_info checkpoint_info_of(const Sim& sim) {
  checkpoint_info h;
  h.format_version = checkpoint_format_version;
  h.dimension = static_cast<std::uint32_t>(Sim::dim);
  h.scalar_size = sizeof(typename Sim::scalar);
  h.vec_size = sizeof(typename Sim::vec);
  h.angvel_size = sizeof(typename Sim::angvel);
  h.orientation_size = sizeof(typename Sim::orientation);
  h.contact_state_size = sizeof(typename Sim::contact_state);
  h.bond_state_size =
      Sim::has_bonds ? static_cast<std::uint32_t>(sizeof(typename Sim::bond_state)) : 0u;
  h.wall_size = Sim::has_walls ? static_cast<std::uint32_t>(sizeof(typename Sim::wall_type)) : 0u;
  h.has_bonds = Sim::has_bonds;
  h.has_walls = Sim::has_walls;
  h.step = sim.step_count();
  h.time = sim.time();
  h.particles = sim.particles().size();
  return h;
}

inline checkpoint_info read_checkpoint_header(checkpoint_source& src,
                                              const std::filesystem::path& path) {
  char magic[8];
  src.bytes(magic, 8, "the header");
  if (std::memcmp(magic, checkpoint_magic, 8) != 0)
    throw io_error("lithodem: '" + path.string() +
                   "' is not a lithodem checkpoint (bad magic number)");
  checkpoint_info h;
  h.format_version = src.pod<std::uint32_t>("the header");
  const auto bom = src.pod<std::uint32_t>("the header");
  if (bom != checkpoint_byte_order_mark)
    throw io_error(
        "lithodem: checkpoint '" + path.string() +
        "' was written on a machine of the other byte order; lithodem cannot read it here");
  if (h.format_version != checkpoint_format_version)
    throw io_error("lithodem: checkpoint '" + path.string() + "' has format version " +
                   std::to_string(h.format_version) + ", this lithodem reads version " +
                   std::to_string(checkpoint_format_version));
  h.dimension = src.pod<std::uint32_t>("the header");
  h.scalar_size = src.pod<std::uint32_t>("the header");
  h.vec_size = src.pod<std::uint32_t>("the header");
  h.angvel_size = src.pod<std::uint32_t>("the header");
  h.orientation_size = src.pod<std::uint32_t>("the header");
  h.contact_state_size = src.pod<std::uint32_t>("the header");
  h.bond_state_size = src.pod<std::uint32_t>("the header");
  h.wall_size = src.pod<std::uint32_t>("the header");
  h.has_bonds = src.pod<std::uint8_t>("the header") != 0;
  h.has_walls = src.pod<std::uint8_t>("the header") != 0;
  (void)src.pod<std::uint16_t>("the header");
  h.step = src.pod<std::uint64_t>("the header");
  h.time = src.pod<double>("the header");
  h.particles = src.pod<std::uint64_t>("the header");
  h.entries = src.pod<std::uint64_t>("the header");
  return h;
}

inline std::string scalar_name(std::uint32_t size) {
  return size == 4 ? "float" : size == 8 ? "double" : std::to_string(size) + "-byte scalar";
}

// Throws io_error naming the first header field that differs from the scene's.
inline void check_compatible(const checkpoint_info& file, const checkpoint_info& scene,
                             const std::filesystem::path& path) {
  const std::string pre = "lithodem: checkpoint '" + path.string() + "' does not fit this scene: ";
  auto field = [&](const char* what, std::uint64_t f, std::uint64_t s, const char* hint) {
    if (f != s)
      throw io_error(pre + what + " is " + std::to_string(f) + " in the file and " +
                     std::to_string(s) + " in this scene (" + hint + ")");
  };
  field("the dimension", file.dimension, scene.dimension, "a 2D and a 3D scene do not mix");
  if (file.scalar_size != scene.scalar_size)
    throw io_error(pre + "the file holds " + scalar_name(file.scalar_size) +
                   " scalars, this scene uses " + scalar_name(scene.scalar_size) +
                   " (dim2/dim3 are double, dim2f/dim3f float)");
  if (file.has_bonds != scene.has_bonds)
    throw io_error(pre + (file.has_bonds
                              ? "the file has bonds, this scene's contact law has none"
                              : "this scene's contact law has bonds, the file has none"));
  if (file.has_walls != scene.has_walls)
    throw io_error(pre + (file.has_walls
                              ? "the file has walls, this scene has boundary::no_walls"
                              : "this scene has walls, the file was written without walls"));
  field("sizeof(vec)", file.vec_size, scene.vec_size, "different vector type");
  field("sizeof(angvel)", file.angvel_size, scene.angvel_size, "different angular-velocity type");
  field("sizeof(orientation)", file.orientation_size, scene.orientation_size,
        "different orientation type");
  field("sizeof(contact_state)", file.contact_state_size, scene.contact_state_size,
        "the contact law differs");
  field("sizeof(bond_state)", file.bond_state_size, scene.bond_state_size,
        "the bonded law differs");
  field("sizeof(wall)", file.wall_size, scene.wall_size, "the wall type differs");
}

// Compares the scene's visit sequence with the file's entries without modifying anything.
struct checkpoint_checker {
  const std::vector<checkpoint_entry>& entries;
  const std::filesystem::path& path;
  std::size_t next = 0;

  template <class T>
  void array(const char* name, std::vector<T>&) {
    check(name, 1, sizeof(T));
  }
  template <class T>
  void value(const char* name, T&) {
    check(name, 0, sizeof(T));
  }
  void check(const char* name, std::uint8_t kind, std::uint64_t elem) {
    const std::string pre =
        "lithodem: checkpoint '" + path.string() + "' does not fit this scene: ";
    if (next >= entries.size())
      throw io_error(pre + "the file ends after " + std::to_string(entries.size()) +
                     " entries, this scene also has '" + name + "'");
    const auto& e = entries[next++];
    if (e.name != name)
      throw io_error(pre + "entry " + std::to_string(next - 1) + " is '" + e.name +
                     "' in the file, '" + name + "' in this scene");
    if (e.kind != kind)
      throw io_error(pre + "'" + e.name + "' is " + (e.kind ? "an array" : "a value") +
                     " in the file and " + (kind ? "an array" : "a value") + " in this scene");
    if (e.element_size != elem)
      throw io_error(pre + "the elements of '" + e.name + "' have " +
                     std::to_string(e.element_size) + " bytes in the file and " +
                     std::to_string(elem) + " in this scene");
    if (kind == 0 && e.count != 1)
      throw io_error(pre + "value '" + e.name + "' has " + std::to_string(e.count) + " elements");
  }
};

// Reads each entry's payload into the scene (after checkpoint_checker accepted the file).
struct checkpoint_reader {
  const std::vector<checkpoint_entry>& entries;
  std::ifstream& in;
  const std::filesystem::path& path;
  std::size_t next = 0;

  template <class T>
  void array(const char*, std::vector<T>& v) {
    const auto& e = entries[next++];
    v.resize(static_cast<std::size_t>(e.count));
    read(e, v.data());
  }
  template <class T>
  void value(const char*, T& v) {
    read(entries[next++], &v);
  }
  void read(const checkpoint_entry& e, void* dst) {
    if (e.count == 0) return;
    in.seekg(static_cast<std::streamoff>(e.offset));
    in.read(static_cast<char*>(dst), static_cast<std::streamsize>(e.element_size * e.count));
    if (!in)
      throw io_error("lithodem: reading '" + e.name + "' from checkpoint '" + path.string() +
                     "' failed (was the file changed while loading?): " + checkpoint_errno());
  }
};

// Checks what a matching hash cannot: that the content is a state the engine can run (a
// file re-hashed after an edit, or written by a broken program, passes the hash). Runs after
// checkpoint_checker accepted the layout and before anything is read into the scene; reads
// the payloads it needs from the file. Throws io_error naming the entry, the element and the
// value.
template <class Sim>
void check_checkpoint_content(const std::vector<checkpoint_entry>& entries, std::ifstream& in,
                              const std::filesystem::path& path, const checkpoint_info& h) {
  using scalar = typename Sim::scalar;
  const std::string pre = "lithodem: checkpoint '" + path.string() + "' is corrupted: ";
  auto find = [&](std::string_view name) -> const checkpoint_entry* {
    for (const auto& e : entries)
      if (e.name == name) return &e;
    return nullptr;
  };
  // The payload of entry `name` as elements of T (empty if the scene has no such entry).
  auto load = [&]<class T>(std::string_view name, std::vector<T>& v) {
    v.clear();
    const checkpoint_entry* e = find(name);
    if (!e || e->count == 0) return;
    if (e->element_size % sizeof(T) != 0)
      throw io_error(pre + "entry '" + e->name + "' has elements of " +
                     std::to_string(e->element_size) + " bytes");
    v.resize(static_cast<std::size_t>(e->count * (e->element_size / sizeof(T))));
    in.seekg(static_cast<std::streamoff>(e->offset));
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
    if (!in)
      throw io_error("lithodem: reading '" + e->name + "' from checkpoint '" + path.string() +
                     "' failed (was the file changed while loading?): " + checkpoint_errno());
  };
  auto count = [&](std::string_view name) -> std::uint64_t {
    const checkpoint_entry* e = find(name);
    return e ? e->count : 0;
  };
  auto value_text = [](auto x) { return format_number(x); };

  // One element per particle in every particle array, as many as the header announces.
  const std::uint64_t n = count("position");
  if (n != h.particles)
    throw io_error(pre + "its header announces " + std::to_string(h.particles) +
                   " particles, 'position' holds " + std::to_string(n));
  for (const char* name : {"velocity", "force", "rotation", "omega", "torque", "radius", "mass",
                           "inertia", "inv_mass", "inv_inertia", "fixity", "id"}) {
    if (count(name) != n)
      throw io_error(pre + "'" + name + "' holds " + std::to_string(count(name)) +
                     " elements, 'position' " + std::to_string(n) + " (one per particle)");
  }
  std::vector<scalar> xs;
  for (const char* name : {"position", "velocity", "force", "rotation", "omega", "torque"}) {
    load(name, xs);
    const std::size_t per = xs.size() / (n ? n : 1);
    for (std::size_t k = 0; k < xs.size(); ++k)
      if (!std::isfinite(xs[k]))
        throw io_error(pre + "'" + name + "' of particle slot " + std::to_string(k / per) +
                       " is not finite (" + value_text(xs[k]) + ")");
  }
  for (const char* name : {"radius", "mass", "inertia", "inv_mass", "inv_inertia"}) {
    load(name, xs);
    for (std::size_t k = 0; k < xs.size(); ++k)
      if (!(std::isfinite(xs[k]) && xs[k] > 0))
        throw io_error(pre + "'" + name + "' of particle slot " + std::to_string(k) + " is " +
                       value_text(xs[k]) + ", it must be finite and > 0");
  }
  auto scalar_value = [&](const char* name, bool positive) {
    load(name, xs);
    for (const scalar x : xs)
      if (!std::isfinite(x) || (positive && !(x > 0)) || (!positive && x < 0))
        throw io_error(pre + "'" + name + "' is " + value_text(x) + ", it must be finite and " +
                       (positive ? "> 0" : ">= 0"));
  };
  scalar_value("mass_scale", true);
  scalar_value("dt", true);
  scalar_value("safety", true);
  scalar_value("skin", false);
  for (const char* name : {"gravity", "domain"}) {
    load(name, xs);
    for (const scalar x : xs)
      if (!std::isfinite(x)) throw io_error(pre + "'" + name + "' is not finite");
  }
  // A bool is one byte, 0 or 1; another value is undefined behaviour once loaded.
  std::vector<std::uint8_t> flag;
  for (const char* name : {"domain_fixed", "skin_auto", "needs_rebuild", "forces_valid", "track"}) {
    load(name, flag);
    for (const std::uint8_t b : flag)
      if (b > 1)
        throw io_error(pre + "'" + name + "' is the byte " + std::to_string(b) +
                       ", a bool must be 0 or 1");
  }
  load("needs_rebuild", flag);
  const bool needs_rebuild = !flag.empty() && flag[0] == 1;
  if constexpr (Sim::has_walls) {
    std::vector<typename Sim::wall_type> walls;
    load("walls", walls);
    for (std::size_t k = 0; k < walls.size(); ++k) {
      const auto control = static_cast<unsigned>(walls[k].control);
      if (control > 1)
        throw io_error(pre + "wall " + std::to_string(k) + " has control " +
                       std::to_string(control) + " (0 velocity, 1 servo)");
      try {
        walls[k].validate();
      } catch (const invalid_parameter& e) {
        throw io_error(pre + "wall " + std::to_string(k) + ": " + e.what());
      }
    }
  }
  std::vector<double> time;
  load("time", time);
  std::vector<std::uint64_t> step;
  load("step", step);
  if (time.size() != 1 || std::memcmp(&time[0], &h.time, sizeof(double)) != 0 ||
      !std::isfinite(time[0]))
    throw io_error(pre + "its header says time " + value_text(h.time) + ", its 'time' entry " +
                   (time.empty() ? std::string("is missing") : value_text(time[0])));
  if (step.size() != 1 || step[0] != h.step)
    throw io_error(pre + "its header says step " + std::to_string(h.step) + ", its 'step' entry " +
                   (step.empty() ? std::string("is missing") : std::to_string(step[0])));

  // Ids: unique and below next_id (which sizes the id -> slot map).
  std::vector<particle_id> ids, next;
  load("id", ids);
  load("next_id", next);
  const std::uint64_t next_id = next.empty() ? 0 : next[0];
  if (next_id > 1024 * (n + 1))
    throw io_error(pre + "'next_id' is " + std::to_string(next_id) + " for " + std::to_string(n) +
                   " particles (at most 1024 x (particles + 1))");
  std::vector<std::uint32_t> slot_of(static_cast<std::size_t>(next_id), npos32);
  for (std::size_t s = 0; s < ids.size(); ++s) {
    if (ids[s] >= next_id)
      throw io_error(pre + "'id' of particle slot " + std::to_string(s) + " is " +
                     std::to_string(ids[s]) + ", not below 'next_id' " + std::to_string(next_id));
    if (slot_of[ids[s]] != npos32)
      throw io_error(pre + "particle id " + std::to_string(ids[s]) + " appears twice (slots " +
                     std::to_string(slot_of[ids[s]]) + " and " + std::to_string(s) + ")");
    slot_of[ids[s]] = static_cast<std::uint32_t>(s);
  }

  // Pair stores: parallel arrays, keys strictly increasing, slots and ids in range.
  std::vector<pair_key> keys;
  std::vector<slot_index> si, sj;
  auto pairs = [&](const std::string& store, std::uint64_t lo_bound, const char* lo_what) {
    load(store + ".keys", keys);
    load(store + ".slot_i", si);
    load(store + ".slot_j", sj);
    const std::uint64_t m = keys.size();
    for (const char* part : {".slot_i", ".slot_j", ".states"}) {
      const checkpoint_entry* e = find(store + part);
      if (e && e->count != m)
        throw io_error(pre + "'" + store + part + "' holds " + std::to_string(e->count) +
                       " elements, '" + store + ".keys' " + std::to_string(m));
    }
    for (std::size_t c = 0; c < m; ++c) {
      const std::string at = "'" + store + "' entry " + std::to_string(c);
      if (si[c] >= n || sj[c] >= n)
        throw io_error(pre + at + " names particle slots " + std::to_string(si[c]) + " and " +
                       std::to_string(sj[c]) + ", the file has " + std::to_string(n) +
                       " particles");
      if (keys[c].lo >= lo_bound || keys[c].hi >= next_id)
        throw io_error(pre + at + " has key (" + std::to_string(keys[c].lo) + ", " +
                       std::to_string(keys[c].hi) + "), " + lo_what + " below " +
                       std::to_string(lo_bound) + " and a particle id below " +
                       std::to_string(next_id) + " expected");
      if (c > 0 && !(keys[c - 1] < keys[c]))
        throw io_error(pre + at + " is out of order (keys must be strictly increasing)");
    }
    return m;
  };
  const std::uint64_t contacts = pairs("contacts", next_id, "a particle id");
  if constexpr (Sim::has_bonds) {
    const std::uint64_t bonds = pairs("bonds", next_id, "a particle id");
    auto links = [&](const char* name, std::uint64_t size, std::uint64_t bound, const char* of) {
      std::vector<std::uint32_t> v;
      load(name, v);
      // Out of step with the stores (empty after install_bonds) only while a rebuild, which
      // relinks them, is pending.
      if (v.size() != size && !needs_rebuild)
        throw io_error(pre + "'" + name + "' holds " + std::to_string(v.size()) +
                       " elements, expected " + std::to_string(size) + " (or a pending rebuild)");
      if (v.size() != size) return;
      for (std::size_t k = 0; k < v.size(); ++k)
        if (v[k] != npos32 && v[k] >= bound)
          throw io_error(pre + "'" + name + "' entry " + std::to_string(k) + " is " +
                         std::to_string(v[k]) + ", the file has " + std::to_string(bound) + " " +
                         of);
    };
    links("bond_contact", bonds, contacts, "contacts");
    links("contact_bond", contacts, bonds, "bonds");
  }
  if constexpr (Sim::has_walls) pairs("wall_contacts", count("walls"), "a wall index");
  if (count("event_counts") != 5)
    throw io_error(pre + "'event_counts' holds " + std::to_string(count("event_counts")) +
                   " elements, expected 5 (one per failure mode)");
}

inline std::ifstream open_checkpoint(const std::filesystem::path& path, std::uint64_t& size) {
  std::error_code ec;
  size = std::filesystem::file_size(path, ec);
  if (ec)
    throw io_error("lithodem: cannot open checkpoint '" + path.string() + "': " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open checkpoint '" + path.string() +
                   "' for reading: " + checkpoint_errno());
  return in;
}

}  // namespace detail

/// Reads the header of a checkpoint file (cheap: the entries are not read).
/// \throws io_error for a missing file, a file that is not a checkpoint, another format
/// version or byte order, or a truncated header.
inline checkpoint_info read_checkpoint_info(const std::filesystem::path& path) {
  std::uint64_t size = 0;
  std::ifstream in = detail::open_checkpoint(path, size);
  detail::checkpoint_source src(in, path, size);
  return detail::read_checkpoint_header(src, path);
}

/// Saves the complete dynamic state of \p sim to \p path (see the file comment for what is
/// saved). The scene is not changed (visit_state needs a mutable reference).
/// \throws io_error if the file cannot be written.
template <class Sim>
void save_checkpoint(Sim& sim, const std::filesystem::path& path) {
  const checkpoint_info h = [&] {
    checkpoint_info i = detail::checkpoint_info_of(sim);
    detail::checkpoint_counter counter;
    sim.visit_state(counter);
    i.entries = counter.n;
    return i;
  }();
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw io_error("lithodem: cannot open checkpoint '" + tmp.string() +
                     "' for writing: " + detail::checkpoint_errno());
    try {
      detail::checkpoint_sink sink(out, tmp);
      sink.bytes(detail::checkpoint_magic, 8);
      sink.pod(h.format_version);
      sink.pod(detail::checkpoint_byte_order_mark);
      sink.pod(h.dimension);
      sink.pod(h.scalar_size);
      sink.pod(h.vec_size);
      sink.pod(h.angvel_size);
      sink.pod(h.orientation_size);
      sink.pod(h.contact_state_size);
      sink.pod(h.bond_state_size);
      sink.pod(h.wall_size);
      sink.pod(static_cast<std::uint8_t>(h.has_bonds));
      sink.pod(static_cast<std::uint8_t>(h.has_walls));
      sink.pod(std::uint16_t{0});
      sink.pod(h.step);
      sink.pod(h.time);
      sink.pod(h.particles);
      sink.pod(h.entries);
      detail::checkpoint_writer writer{sink};
      sim.visit_state(writer);
      const std::uint64_t hash = sink.hash();
      out.write(detail::checkpoint_end, 8);
      out.write(reinterpret_cast<const char*>(&hash), sizeof(hash));
      out.flush();
      if (!out)
        throw io_error("lithodem: writing checkpoint '" + tmp.string() +
                       "' failed: " + detail::checkpoint_errno());
    } catch (...) {
      out.close();
      std::error_code ignore;
      std::filesystem::remove(tmp, ignore);
      throw;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignore;
    std::filesystem::remove(tmp, ignore);
    throw io_error("lithodem: cannot move checkpoint '" + tmp.string() + "' to '" + path.string() +
                   "': " + ec.message());
  }
}

/// Replaces the dynamic state of \p sim by the one saved in \p path. \p sim must have the
/// same type and should be constructed with the same law, damping and thread settings as
/// the saved scene; its particles, contacts, walls and counters are all replaced.
/// \throws io_error, leaving \p sim unchanged, if the file is missing, is not a checkpoint,
/// has another format version or byte order, was written by a scene of another dimension,
/// scalar, law state or wall setting, is truncated or corrupted, or holds a state the engine
/// cannot run (an index, id or count out of range, a non-finite value, a radius, mass or time
/// step not > 0; the message names the entry and the element).
template <class Sim>
void load_checkpoint(Sim& sim, const std::filesystem::path& path) {
  std::uint64_t size = 0;
  std::ifstream in = detail::open_checkpoint(path, size);
  detail::checkpoint_source src(in, path, size);
  const checkpoint_info h = detail::read_checkpoint_header(src, path);
  detail::check_compatible(h, detail::checkpoint_info_of(sim), path);

  // Pass 1: locate every entry and hash the whole file.
  std::vector<detail::checkpoint_entry> entries;
  if (h.entries > src.remaining() / 21)  // each entry takes at least 21 bytes
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is truncated or corrupted: it announces " + std::to_string(h.entries) +
                   " entries in " + std::to_string(src.remaining()) + " bytes");
  entries.reserve(static_cast<std::size_t>(h.entries));
  for (std::uint64_t k = 0; k < h.entries; ++k) {
    detail::checkpoint_entry e;
    const std::string what = "entry " + std::to_string(k);
    const auto len = src.pod<std::uint32_t>(what.c_str());
    if (len == 0 || len > detail::checkpoint_max_name)
      throw io_error("lithodem: checkpoint '" + path.string() + "' is corrupted: " + what +
                     " has a name of " + std::to_string(len) + " bytes");
    e.name.resize(len);
    src.bytes(e.name.data(), len, what.c_str());
    e.kind = src.pod<std::uint8_t>(what.c_str());
    e.element_size = src.pod<std::uint64_t>(what.c_str());
    e.count = src.pod<std::uint64_t>(what.c_str());
    if (e.kind > 1 || e.element_size == 0 ||
        (e.count > 0 && e.element_size > ~std::uint64_t{0} / e.count))
      throw io_error("lithodem: checkpoint '" + path.string() + "' is corrupted: entry '" + e.name +
                     "' has kind " + std::to_string(e.kind) + ", element size " +
                     std::to_string(e.element_size) + " and count " + std::to_string(e.count));
    e.offset = src.position();
    src.skip(e.element_size * e.count, "entry '" + e.name + "'");
    entries.push_back(std::move(e));
  }
  const std::uint64_t hash = src.hash();
  char end[8];
  src.bytes(end, 8, "the trailer");
  const auto stored = src.pod<std::uint64_t>("the trailer");
  if (std::memcmp(end, detail::checkpoint_end, 8) != 0)
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is corrupted: no end marker after the last entry");
  if (stored != hash)
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' is corrupted: its content does not match the hash in its trailer");
  if (src.remaining() != 0)
    throw io_error("lithodem: checkpoint '" + path.string() + "' has " +
                   std::to_string(src.remaining()) + " unexpected bytes after its trailer");

  // Pass 2: the scene must visit exactly these entries (names, kinds, element sizes).
  detail::checkpoint_checker checker{entries, path};
  sim.visit_state(checker);
  if (checker.next != entries.size())
    throw io_error("lithodem: checkpoint '" + path.string() +
                   "' does not fit this scene: the file has " + std::to_string(entries.size()) +
                   " entries, this scene " + std::to_string(checker.next) +
                   " (first extra entry: '" + entries[checker.next].name + "')");

  // Pass 3: the content must be a state the engine can run.
  in.clear();
  detail::check_checkpoint_content<Sim>(entries, in, path, h);

  // Pass 4: read.
  in.clear();
  detail::checkpoint_reader reader{entries, in, path};
  sim.visit_state(reader);
}

}  // namespace lithodem::io

#endif
