/// \file pvd.hpp
/// \brief ParaView .pvd collections (a time series of VTK files): reading one, and pvd_writer,
/// which rewrites the collection atomically after every added data set, so that a series opens
/// while its run is still going or after it was killed. The .vtp files themselves come from
/// io/vtk.hpp.
#ifndef LITHODEM_IO_PVD_HPP
#define LITHODEM_IO_PVD_HPP

#include <lithodem/core/error.hpp>
#include <lithodem/io/number_format.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace lithodem::io {

namespace detail {

inline std::string vtk_errno() { return std::strerror(errno); }

/// Escapes text for an XML attribute value.
inline std::string xml_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

/// Reverses xml_escape (and the numeric references &#NN; of ASCII characters).
inline std::string xml_unescape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s[k] != '&') {
      out.push_back(s[k]);
      continue;
    }
    const std::size_t semi = s.find(';', k);
    if (semi == std::string_view::npos) {
      out.push_back('&');
      continue;
    }
    const std::string_view ent = s.substr(k + 1, semi - k - 1);
    if (ent == "amp") out.push_back('&');
    else if (ent == "lt") out.push_back('<');
    else if (ent == "gt") out.push_back('>');
    else if (ent == "quot") out.push_back('"');
    else if (ent == "apos") out.push_back('\'');
    else if (ent.size() > 1 && ent[0] == '#') {
      const auto code = parse_number<unsigned>(ent.substr(1));
      if (code && *code < 128) out.push_back(static_cast<char>(*code));
    } else {
      out.append(s.substr(k, semi - k + 1));
    }
    k = semi;
  }
  return out;
}

}  // namespace detail

/// One data set of a .pvd collection.
struct pvd_entry {
  double time = 0;   ///< simulated time (s)
  std::string file;  ///< file name, relative to the .pvd file's folder (forward slashes)
  int part = 0;      ///< part number (data sets of one time with different parts form a multiblock)
};

/// Reads the data sets of a .pvd collection. \throws io_error if the file cannot be read, a
/// DataSet element lacks its timestep or file attribute, its timestep is not a finite number
/// or its part is not an integer.
inline std::vector<pvd_entry> read_pvd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io_error("lithodem: cannot open '" + path.string() +
                   "' for reading: " + detail::vtk_errno());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.find("type=\"Collection\"") == std::string::npos)
    throw io_error("lithodem: '" + path.string() + "' is not a VTK collection (.pvd) file");
  std::vector<pvd_entry> out;
  std::size_t pos = 0;
  while ((pos = text.find("<DataSet", pos)) != std::string::npos) {
    const std::size_t end = text.find("/>", pos);
    if (end == std::string::npos)
      throw io_error("lithodem: '" + path.string() + "': unterminated DataSet element");
    const std::string_view el(text.data() + pos, end - pos);
    auto attr = [&](std::string_view name) -> std::optional<std::string> {
      // Appended piecewise: GCC 12 warns about "..." + std::string (a false
      // -Wstringop-overflow in the inlined operator+).
      std::string key(1, ' ');
      key.append(name).append("=\"");
      const std::size_t a = el.find(key);
      if (a == std::string_view::npos) return std::nullopt;
      const std::size_t b = el.find('"', a + key.size());
      if (b == std::string_view::npos) return std::nullopt;
      return detail::xml_unescape(el.substr(a + key.size(), b - a - key.size()));
    };
    pvd_entry e;
    const auto t = attr("timestep");
    const auto f = attr("file");
    if (!t || !f || !parse_number<double>(*t))
      throw io_error("lithodem: '" + path.string() +
                     "': a DataSet element lacks a numeric timestep or a file");
    e.time = *parse_number<double>(*t);
    if (!std::isfinite(e.time))
      throw io_error("lithodem: '" + path.string() + "': DataSet '" + *f + "' has timestep '" + *t +
                     "', it must be a finite number (s)");
    e.file = *f;
    if (const auto part = attr("part")) {
      const auto p = parse_number<int>(*part);
      if (!p)
        throw io_error("lithodem: '" + path.string() + "': DataSet '" + *f + "' has part '" +
                       *part + "', it must be an integer");
      e.part = *p;
    }
    out.push_back(std::move(e));
    pos = end;
  }
  return out;
}

/// Writes a .pvd collection: a time series of VTK files for ParaView.
class pvd_writer {
 public:
  /// A collection at \p path. With \p resume, the data sets already listed in an existing
  /// file are kept (a resumed run; see drop_after()); otherwise the collection starts empty.
  explicit pvd_writer(std::filesystem::path path, bool resume = false) : m_path(std::move(path)) {
    if (resume && std::filesystem::exists(m_path)) m_entries = read_pvd(m_path);
  }

  /// Adds data set \p dataset (a path as this program sees it) at simulated time \p time and
  /// rewrites the collection. The file is listed relative to the collection's folder.
  /// \throws io_error if the collection cannot be written.
  void add(double time, const std::filesystem::path& dataset, int part = 0) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::absolute(m_path).parent_path().lexically_normal();
    const fs::path file = fs::absolute(dataset).lexically_normal();
    fs::path rel = file.lexically_relative(dir);
    if (rel.empty()) rel = file;
    m_entries.push_back({time, rel.generic_string(), part});
    write();
  }
  /// Removes the data sets later than \p time (a run resumed from a checkpoint taken then)
  /// and rewrites the collection. Returns the number removed.
  std::size_t drop_after(double time) {
    const auto n = m_entries.size();
    std::erase_if(m_entries, [&](const pvd_entry& e) { return e.time > time; });
    write();
    return n - m_entries.size();
  }
  /// Removes the data sets whose file name (the last part of their path) is \p name, without
  /// rewriting the collection (write() does). Returns the number removed.
  std::size_t erase_file(const std::string& name) {
    return std::erase_if(m_entries, [&](const pvd_entry& e) {
      return std::filesystem::path(e.file).filename().string() == name;
    });
  }
  /// Writes the collection now (to <path>.tmp, then renamed).
  void write() const {
    std::string x =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
    x += std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
    x += "\">\n  <Collection>\n";
    for (const auto& e : m_entries) {
      x += "    <DataSet timestep=\"";
      append_number(x, e.time);
      x += "\" group=\"\" part=\"";
      append_number(x, e.part);
      x += "\" file=\"";
      x += detail::xml_escape(e.file);
      x += "\"/>\n";
    }
    x += "  </Collection>\n</VTKFile>\n";
    std::filesystem::path tmp = m_path;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out)
        throw io_error("lithodem: cannot open '" + tmp.string() +
                       "' for writing: " + detail::vtk_errno());
      out.write(x.data(), static_cast<std::streamsize>(x.size()));
      out.flush();
      if (!out)
        throw io_error("lithodem: writing '" + tmp.string() + "' failed: " + detail::vtk_errno());
    }
    std::error_code ec;
    std::filesystem::rename(tmp, m_path, ec);
    if (ec)
      throw io_error("lithodem: cannot move '" + tmp.string() + "' to '" + m_path.string() +
                     "': " + ec.message());
  }
  /// The data sets listed so far.
  const std::vector<pvd_entry>& entries() const noexcept { return m_entries; }
  /// The collection file.
  const std::filesystem::path& path() const noexcept { return m_path; }

 private:
  std::filesystem::path m_path;
  std::vector<pvd_entry> m_entries;
};

}  // namespace lithodem::io

#endif
