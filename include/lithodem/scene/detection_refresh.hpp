/// \file detection_refresh.hpp
/// \brief lithodem::detection_refresh: when and how the scene brings its pair stores up to
/// date with the positions. The detection domain (fixed, or the particles' bounding box
/// padded by the largest radius and the skin), the precision check, the detector's candidate
/// pairs merged into the contact and wall-contact stores in key order (states kept), the bonds'
/// slots and their links to the contacts, and the rebuild schedule (skin/2 of accumulated
/// displacement).
#ifndef LITHODEM_SCENE_DETECTION_REFRESH_HPP
#define LITHODEM_SCENE_DETECTION_REFRESH_HPP

#include <lithodem/core/contact_store.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/space.hpp>

#include <cstddef>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

namespace lithodem {

/// The detection refresh of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct detection_refresh {
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  static constexpr int dim = Scene::dim;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;

  // Accumulated displacement d (m) of the fastest particle; a rebuild is due when it, or it
  // and the walls' together, may have closed half the skin.
  static void note_displacement(Scene& self, scalar d) {
    self.m_disp_accum += d;
    if (scalar(2) * self.m_disp_accum >= self.m_skin ||
        self.m_disp_accum + self.m_wall_disp_accum >= self.m_skin)
      self.m_needs_rebuild = true;
  }

  static void prepare_domain(Scene& self) {
    const auto& x = self.m_particles.positions();
    const std::size_t n = self.m_particles.size();
    if (self.m_skin_auto) self.m_skin = scalar(0.3) * self.m_particles.min_radius();
    if (!(self.m_skin > 0)) self.m_skin = scalar(1e-6);
    if (self.m_domain_fixed) {
      for (std::size_t s = 0; s < n; ++s) {
        if (!self.m_domain.contains(x[s])) {
          std::ostringstream os;
          os.precision(6);
          os << "lithodem: particle " << self.m_particles.ids()[s] << " at (";
          for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[s][d]);
          os << ") is outside the detection domain [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(self.m_domain.lo[d]);
          os << "] - [";
          for (int d = 0; d < dim; ++d)
            os << (d ? ", " : "") << static_cast<double>(self.m_domain.hi[d]);
          os << "]: enlarge the domain with set_domain() or remove the particle";
          throw domain_error(os.str());
        }
      }
    } else if (n > 0) {
      vec lo = x[0], hi = x[0];
      for (std::size_t s = 1; s < n; ++s) {
        lo = lo.cwiseMin(x[s]);
        hi = hi.cwiseMax(x[s]);
      }
      for (std::size_t s = 0; s < n; ++s) {
        if (!geom::all_finite(x[s]))
          throw domain_error("lithodem: particle " + std::to_string(self.m_particles.ids()[s]) +
                             " has a non-finite position");
      }
      const scalar pad = self.m_particles.max_radius() + self.m_skin;
      self.m_domain.lo = lo - vec::Constant(pad);
      self.m_domain.hi = hi + vec::Constant(pad);
    }
    check_precision(self);
  }

  // Positions are resolved no better than epsilon x |x|: far from the origin the contact
  // overlaps (1e-3 to 1e-2 of a radius) drown in round-off and the forces become noise without
  // any other symptom (float at 1 km with millimetre discs: overlaps wrong by 100 %, particles
  // at "rest" jittering at cm/s). Checked at every rebuild, off the force loop.
  static void check_precision(const Scene& self) {
    const std::size_t n = self.m_particles.size();
    if (n == 0 || !(self.m_precision_limit < std::numeric_limits<scalar>::infinity())) return;
    const auto& x = self.m_particles.positions();
    scalar far = 0;
    std::size_t worst = 0;
    for (std::size_t s = 0; s < n; ++s) {
      const scalar a = x[s].cwiseAbs().maxCoeff();
      if (a > far) {
        far = a;
        worst = s;
      }
    }
    const scalar r_min = self.m_particles.min_radius();
    const double resolution =
        static_cast<double>(std::numeric_limits<scalar>::epsilon()) * static_cast<double>(far);
    if (!(resolution > static_cast<double>(self.m_precision_limit) * static_cast<double>(r_min)))
      return;
    std::ostringstream os;
    os.precision(4);
    os << "lithodem: particle " << self.m_particles.ids()[worst] << " at (";
    for (int d = 0; d < dim; ++d) os << (d ? ", " : "") << static_cast<double>(x[worst][d]);
    os << ") is too far from the origin for "
       << (std::is_same_v<scalar, float> ? "float" : "double")
       << " positions: they are resolved to " << resolution << " m there, "
       << resolution / static_cast<double>(r_min) << " x the smallest radius (precision limit "
       << static_cast<double>(self.m_precision_limit)
       << "), so a contact overlap of 1 % of a radius "
       << "carries a round-off of " << 100.0 * resolution / (0.01 * static_cast<double>(r_min))
       << " %. Move the scene towards the origin, use a double space (dim2, dim3), or relax the "
          "limit with set_precision_limit()";
    throw domain_error(os.str());
  }

  static void rebuild(Scene& self) {
    prepare_domain(self);
    const auto& ids = self.m_particles.ids();
    self.m_pairs.clear();
    self.m_detector.find_pairs(self.m_particles, self.m_domain, self.m_skin, self.m_pairs);
    self.m_candidates.resize(self.m_pairs.size());
    for (std::size_t k = 0; k < self.m_pairs.size(); ++k)
      self.m_candidates[k] = self.candidate_of(self.m_pairs[k].a, self.m_pairs[k].b, ids);
    self.m_sort(self.m_candidates);
    self.m_contacts.merge(self.m_candidates);
    if constexpr (has_walls) {
      self.m_candidates.clear();
      const auto& x = self.m_particles.positions();
      const auto& r = self.m_particles.radii();
      for (std::size_t wk = 0; wk < self.m_walls.size(); ++wk) {
        const auto& wl = self.m_walls[wk];
        // Slots are in id order (ids grow with slots; removal keeps order).
        for (std::size_t s = 0; s < self.m_particles.size(); ++s) {
          if (wl.distance(x[s]) < r[s] + self.m_skin) {
            self.m_candidates.push_back({pair_key{static_cast<particle_id>(wk), ids[s]},
                                         static_cast<slot_index>(s), static_cast<slot_index>(s)});
          }
        }
      }
      self.m_wall_contacts.merge(self.m_candidates);
    }
    if constexpr (has_bonds) {
      self.m_bonds.refresh_slots([&](particle_id id) { return self.m_particles.slot_of(id); });
      relink_bonds(self);
    }
    self.m_r_min = self.m_particles.min_radius();
    self.m_disp_accum = 0;
    self.m_wall_disp_accum = 0;
    self.m_needs_rebuild = false;
    ++self.m_rebuilds;
    ++self.m_topology;
  }

  static void relink_bonds(Scene& self) {
    ++self.m_topology;
    if constexpr (has_bonds) {
      self.m_bond_contact.assign(self.m_bonds.size(), npos32);
      self.m_contact_bond.assign(self.m_contacts.size(), npos32);
      const auto& bk = self.m_bonds.keys();
      const auto& ck = self.m_contacts.keys();
      std::size_t c = 0;
      for (std::size_t b = 0; b < bk.size(); ++b) {
        while (c < ck.size() && ck[c] < bk[b]) ++c;
        if (c < ck.size() && ck[c] == bk[b]) {
          self.m_bond_contact[b] = static_cast<std::uint32_t>(c);
          self.m_contact_bond[c] = static_cast<std::uint32_t>(b);
        }
      }
    }
  }

  // The critical-step estimate over the current pairs, bonds and wall contacts
};

}  // namespace lithodem

#endif
