/// \file failure_pictures.hpp
/// \brief SVG pictures of a 2D bonded sample like the weathering paper's Fig. 16: the
/// post-failure sample, the bond network and the failed bonds coloured by mode; and a picture
/// of a specimen with its grips (Fig. 8b).
///
/// SVG 1.1, one file each, openable in any browser or image viewer. The sample is drawn to
/// scale with y up; each panel is panel_width pixels wide.
/// - Post-failure sample: every particle as a disc, coloured by its damage, the fraction of
///   the bonds it had when loading began that broke during loading: grey for none, then from
///   orange to dark red.
/// - Bond network: every intact bond as a line between the particle centres (cracks show as
///   gaps).
/// - Failed bonds: particle outlines and each bond broken during loading as a line between
///   the centres of its particles (at its contact point if one of them was removed), red for
///   tension, blue for shear, cyan for rolling, black for compression, with a legend and the
///   counts.
/// The bonds broken "during loading" are the breakage events from index first_event of
/// sim.events() on (lab tests report it as first_loading_event()).
#ifndef LITHODEM_LAB_FAILURE_PICTURES_HPP
#define LITHODEM_LAB_FAILURE_PICTURES_HPP

#include <lithodem/contact/pair.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace lithodem::lab {

/// Layout of the pictures.
struct picture_options {
  double panel_width = 320;  ///< width of one panel (px), > 0
  double margin = 14;        ///< margin around a panel (px), >= 0
  double title_height = 22;  ///< room for a panel title (px), >= 0

  /// \throws invalid_parameter naming the bad field.
  void validate() const {
    check::positive("picture_options.panel_width", panel_width);
    check::non_negative("picture_options.margin", margin);
    check::non_negative("picture_options.title_height", title_height);
  }
};

namespace detail {

// Fixed-point text for SVG coordinates (a tenth of a pixel is plenty, and keeps a picture of
// 10,000 particles small) and for line widths (hundredths: hairlines are thinner than 0.1).
inline std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
inline std::string width(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// Maps the sample's plane onto one panel.
struct panel_frame {
  double x_min = 0, y_max = 0, scale = 1, left = 0, top = 0, width = 0, height = 0;
  double x(double v) const { return left + (v - x_min) * scale; }
  double y(double v) const { return top + (y_max - v) * scale; }
};

template <class Sim>
panel_frame frame_of(const Sim& sim, const picture_options& o, double left) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  if (x.empty()) throw invalid_parameter("failure pictures: particles", 0, ">= 1");
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (std::size_t s = 0; s < x.size(); ++s) {
    x0 = std::min(x0, static_cast<double>(x[s][0] - r[s]));
    x1 = std::max(x1, static_cast<double>(x[s][0] + r[s]));
    y0 = std::min(y0, static_cast<double>(x[s][1] - r[s]));
    y1 = std::max(y1, static_cast<double>(x[s][1] + r[s]));
  }
  panel_frame f;
  f.x_min = x0;
  f.y_max = y1;
  f.scale = o.panel_width / std::max(x1 - x0, 1e-300);
  f.left = left + o.margin;
  f.top = o.margin + o.title_height;
  f.width = o.panel_width;
  f.height = (y1 - y0) * f.scale;
  return f;
}

inline const char* mode_colour(contact::failure_mode m) noexcept {
  switch (m) {
    case contact::failure_mode::tension: return "#d62728";
    case contact::failure_mode::shear: return "#1f4fb4";
    case contact::failure_mode::rolling: return "#17a2b8";
    case contact::failure_mode::compression: return "#000000";
    case contact::failure_mode::none: break;
  }
  return "#888888";
}

// Damage colour: grey for 0, orange (#fdae61) to dark red (#a50026) over (0, 1].
inline std::string damage_colour(double f) {
  if (!(f > 0)) return "#d4d4d4";
  f = std::min(f, 1.0);
  const int r = static_cast<int>(std::lround(0xfd + (0xa5 - 0xfd) * f));
  const int g = static_cast<int>(std::lround(0xae + (0x00 - 0xae) * f));
  const int b = static_cast<int>(std::lround(0x61 + (0x26 - 0x61) * f));
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", r, g, b);
  return buf;
}

class svg_document {
 public:
  void begin(double w, double h) {
    m_text = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg "
             "xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
             px(w) + "\" height=\"" + px(h) + "\" viewBox=\"0 0 " + px(w) + " " + px(h) + "\">\n" +
             "<rect x=\"0\" y=\"0\" width=\"" + px(w) + "\" height=\"" + px(h) +
             "\" fill=\"#ffffff\"/>\n";
  }
  void raw(const std::string& s) { m_text += s; }
  void circle(double cx, double cy, double r, const std::string& fill, const std::string& stroke,
              double sw) {
    m_text += "<circle cx=\"" + px(cx) + "\" cy=\"" + px(cy) + "\" r=\"" + width(r) + "\" fill=\"" +
              fill + "\"";
    if (!stroke.empty()) m_text += " stroke=\"" + stroke + "\" stroke-width=\"" + width(sw) + "\"";
    m_text += "/>\n";
  }
  void line(double x0, double y0, double x1, double y1, const std::string& stroke, double sw) {
    m_text += "<line x1=\"" + px(x0) + "\" y1=\"" + px(y0) + "\" x2=\"" + px(x1) + "\" y2=\"" +
              px(y1) + "\" stroke=\"" + stroke + "\" stroke-width=\"" + width(sw) +
              "\" stroke-linecap=\"round\"/>\n";
  }
  void text(double x, double y, const std::string& s, double size,
            const std::string& fill = "#000000") {
    m_text += "<text x=\"" + px(x) + "\" y=\"" + px(y) +
              "\" font-family=\"sans-serif\" font-size=\"" + px(size) + "\" fill=\"" + fill +
              "\">" + s + "</text>\n";
  }
  void write(const std::filesystem::path& path) {
    m_text += "</svg>\n";
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw io_error("lithodem: cannot write picture '" + path.string() + "'");
    out << m_text;
    out.flush();
    if (!out) throw io_error("lithodem: writing picture '" + path.string() + "' failed");
  }

 private:
  std::string m_text;
};

template <class Sim>
double mean_radius(const Sim& sim) {
  double s = 0;
  for (auto r : sim.particles().radii()) s += static_cast<double>(r);
  return s / static_cast<double>(std::max<std::size_t>(1, sim.particles().size()));
}

// Damage of every slot: broken (since first_event) / (broken + intact) bonds.
template <class Sim>
std::vector<double> damage_of(const Sim& sim, std::size_t first_event) {
  const std::size_t n = sim.particles().size();
  std::vector<double> broken(n, 0), intact(n, 0), d(n, 0);
  const auto& ev = sim.events().events();
  for (std::size_t k = first_event; k < ev.size(); ++k) {
    for (particle_id id : {ev[k].id_i, ev[k].id_j}) {
      const slot_index s = sim.particles().slot_of(id);
      if (s != npos32) broken[s] += 1;
    }
  }
  if constexpr (Sim::has_bonds) {
    for (const auto& key : sim.bonds().keys()) {
      for (particle_id id : {key.lo, key.hi}) {
        const slot_index s = sim.particles().slot_of(id);
        if (s != npos32) intact[s] += 1;
      }
    }
  }
  for (std::size_t s = 0; s < n; ++s)
    d[s] = broken[s] + intact[s] > 0 ? broken[s] / (broken[s] + intact[s]) : 0.0;
  return d;
}

template <class Sim>
void draw_sample(svg_document& doc, const Sim& sim, const panel_frame& f, std::size_t first_event) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  const std::vector<double> dmg = damage_of(sim, first_event);
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, damage_colour(dmg[s]), "#555555", 0.15);
}

template <class Sim>
void draw_bonds(svg_document& doc, const Sim& sim, const panel_frame& f) {
  if constexpr (Sim::has_bonds) {
    const auto& x = sim.particles().positions();
    const double sw = std::max(0.3, 0.22 * mean_radius(sim) * f.scale);
    for (const auto& key : sim.bonds().keys()) {
      const slot_index a = sim.particles().slot_of(key.lo), b = sim.particles().slot_of(key.hi);
      if (a == npos32 || b == npos32) continue;
      doc.line(f.x(static_cast<double>(x[a][0])), f.y(static_cast<double>(x[a][1])),
               f.x(static_cast<double>(x[b][0])), f.y(static_cast<double>(x[b][1])), "#202020", sw);
    }
  } else {
    (void)doc, (void)sim, (void)f;
  }
}

template <class Sim>
void draw_failed(svg_document& doc, const Sim& sim, const panel_frame& f, std::size_t first_event) {
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, "none", "#c8c8c8", 0.3);
  const auto& ev = sim.events().events();
  const double rm = mean_radius(sim) * f.scale;
  const double sw = std::max(0.6, 0.45 * rm);
  std::size_t counts[5] = {0, 0, 0, 0, 0};
  for (std::size_t k = first_event; k < ev.size(); ++k) {
    const auto& e = ev[k];
    ++counts[static_cast<int>(e.mode)];
    const slot_index a = sim.particles().slot_of(e.id_i), b = sim.particles().slot_of(e.id_j);
    if (a != npos32 && b != npos32) {
      doc.line(f.x(static_cast<double>(x[a][0])), f.y(static_cast<double>(x[a][1])),
               f.x(static_cast<double>(x[b][0])), f.y(static_cast<double>(x[b][1])),
               mode_colour(e.mode), sw);
    } else {
      doc.circle(f.x(static_cast<double>(e.position[0])), f.y(static_cast<double>(e.position[1])),
                 0.5 * rm, mode_colour(e.mode), "", 0);
    }
  }
  // Legend with counts, below the panel.
  double ly = f.top + f.height + 14;
  const contact::failure_mode modes[4] = {contact::failure_mode::tension,
                                          contact::failure_mode::shear,
                                          contact::failure_mode::rolling,
                                          contact::failure_mode::compression};
  double lx = f.left;
  for (auto m : modes) {
    doc.line(lx, ly - 4, lx + 14, ly - 4, mode_colour(m), 3);
    const std::string label =
        std::string(contact::to_string(m)) + " " + std::to_string(counts[static_cast<int>(m)]);
    doc.text(lx + 18, ly, label, 10);
    lx += 18 + 7.0 * static_cast<double>(label.size()) + 8;
    if (lx > f.left + f.width - 40) {
      lx = f.left;
      ly += 14;
    }
  }
}

constexpr double legend_room = 36;

}  // namespace detail

/// The post-failure sample: particles coloured by damage (see the file comment).
/// \throws io_error if the file cannot be written.
template <class Sim>
void write_sample_svg(const Sim& sim, const std::filesystem::path& path, std::size_t first_event,
                      const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12, "post-failure sample (colour: broken bond fraction)", 12);
  detail::draw_sample(doc, sim, f, first_event);
  doc.write(path);
}

/// The network of intact bonds.
template <class Sim>
void write_bond_network_svg(const Sim& sim, const std::filesystem::path& path,
                            const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12,
           "bond network (" + std::to_string(sim.bond_count()) + " intact bonds)", 12);
  detail::draw_bonds(doc, sim, f);
  doc.write(path);
}

/// The bonds broken during loading, coloured by mode, with a legend.
template <class Sim>
void write_failed_bonds_svg(const Sim& sim, const std::filesystem::path& path,
                            std::size_t first_event, const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin + detail::legend_room);
  doc.text(f.left, o.margin + 12, "failed bonds by mode", 12);
  detail::draw_failed(doc, sim, f, first_event);
  doc.write(path);
}

/// The three panels side by side, like Fig. 16 of the weathering paper: post-failure
/// sample, bond network, failed bonds by mode.
template <class Sim>
void write_failure_figure_svg(const Sim& sim, const std::filesystem::path& path,
                              std::size_t first_event, const picture_options& o = {}) {
  o.validate();
  const double step = o.panel_width + 2 * o.margin;
  const detail::panel_frame f0 = detail::frame_of(sim, o, 0), f1 = detail::frame_of(sim, o, step),
                            f2 = detail::frame_of(sim, o, 2 * step);
  detail::svg_document doc;
  doc.begin(3 * step, f0.top + f0.height + o.margin + detail::legend_room);
  doc.text(f0.left, o.margin + 12, "post-failure sample", 12);
  doc.text(f1.left, o.margin + 12, "bond network", 12);
  doc.text(f2.left, o.margin + 12, "failed bonds by mode", 12);
  detail::draw_sample(doc, sim, f0, first_event);
  detail::draw_bonds(doc, sim, f1);
  detail::draw_failed(doc, sim, f2, first_event);
  doc.write(path);
}

/// A specimen before loading: particles in grey, the particles of \p highlighted (e.g. the
/// grips of a tension specimen) in blue.
template <class Sim>
void write_specimen_svg(const Sim& sim, const std::filesystem::path& path,
                        const std::vector<particle_id>& highlighted, const std::string& title,
                        const picture_options& o = {}) {
  o.validate();
  const detail::panel_frame f = detail::frame_of(sim, o, 0);
  std::vector<char> mark(sim.particles().size(), 0);
  for (particle_id id : highlighted) {
    const slot_index s = sim.particles().slot_of(id);
    if (s != npos32) mark[s] = 1;
  }
  detail::svg_document doc;
  doc.begin(f.width + 2 * o.margin, f.top + f.height + o.margin);
  doc.text(f.left, o.margin + 12, title, 12);
  const auto& x = sim.particles().positions();
  const auto& r = sim.particles().radii();
  for (std::size_t s = 0; s < x.size(); ++s)
    doc.circle(f.x(static_cast<double>(x[s][0])), f.y(static_cast<double>(x[s][1])),
               static_cast<double>(r[s]) * f.scale, mark[s] ? "#6f8fbf" : "#d4d4d4", "#555555",
               0.15);
  doc.write(path);
}

}  // namespace lithodem::lab

#endif
