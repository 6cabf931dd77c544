/// \file force_pass.hpp
/// \brief lithodem::force_pass: one evaluation of the scene's forces. Gravity and the external
/// loads, the contact loop over the contact store, the bond loop over the bond store, the wall
/// loop, damping; on one thread straight into the force and torque accumulators, in a thread
/// team by the plan of scene/thread_team.hpp. The loops hand a batch to the law's pair or bond
/// kernel where it has one (contact/kernel.hpp: the engine asks the concept, never the law)
/// and evaluate the law's contact() and bonded() on the scalar path otherwise. What the pass
/// leaves behind is committed by scene/commit.hpp.
#ifndef LITHODEM_SCENE_FORCE_PASS_HPP
#define LITHODEM_SCENE_FORCE_PASS_HPP

#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/pair.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/contact_store.hpp>
#include <lithodem/core/pair_key.hpp>
#include <lithodem/core/particle_store.hpp>
#include <lithodem/core/space.hpp>
#include <lithodem/scene/commit.hpp>
#include <lithodem/scene/detection_refresh.hpp>
#include <lithodem/scene/instability_guard.hpp>
#include <lithodem/scene/pair_action.hpp>
#include <lithodem/scene/particle_pass.hpp>
#include <lithodem/scene/thread_team.hpp>

#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace lithodem {

/// What one wall contact adds to its wall, kept per contact by a team's pass and summed in
/// store order after it (force_pass::sum_wall_records), as one thread sums them.
template <class Space>
struct wall_record {
  typename Space::vec force = Space::vec::Zero();  ///< force on the wall (N)
  typename Space::scalar stiffness = 0;            ///< normal stiffness (N/m)
  bool on = false;                                 ///< touching
};

// The bodies differ with OpenMP: the scene's inline namespace (core/config.hpp).
inline namespace LITHODEM_ABI_NAMESPACE {

/// The force pass of Scene (a lithodem::simulation, whose friend this is).
template <class Scene>
struct force_pass {
  using Space = typename Scene::space_type;
  using scalar = typename Scene::scalar;
  using vec = typename Scene::vec;
  using angvel = typename Scene::angvel;
  using law_type = typename Scene::law_type;
  using contact_state = typename Scene::contact_state;
  using bond_state = typename Scene::bond_state;
  using damping_type = typename Scene::damping_type;
  using pass_acc = force_acc<Space>;
  using wall_record = lithodem::wall_record<Space>;
  using action = pair_action<Space, law_type>;
  using scatter_sink = typename action::scatter_sink;
  using team_sink = typename action::team_sink;
  template <class Sink>
  static constexpr bool mixed = action::template mixed<Sink>;
  static constexpr std::size_t record_stride = action::record_stride;
  static constexpr bool has_bonds = Scene::has_bonds;
  static constexpr bool has_walls = Scene::has_walls;
  static constexpr bool has_pair_kernel = Scene::has_pair_kernel;
  static constexpr bool has_bond_kernel = Scene::has_bond_kernel;

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN static void contact_range(Scene& self, std::size_t begin, std::size_t end,
                                             Sink sink, pass_acc& acc, scalar dt) {
    // Everything the loop reads is held in locals: Eigen stores F and T through SSE vector
    // types, which may alias anything, so members would be reloaded for every pair (every
    // array pointer, every law parameter). A small trivially copyable law is copied for the
    // same reason.
    using law_ref =
        std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                           const law_type, const law_type&>;
    law_ref law = self.m_law;
    const vec* const x = self.m_particles.positions().data();
    const vec* const v = self.m_particles.velocities().data();
    const angvel* const w = self.m_particles.omegas().data();
    const scalar* const r = self.m_particles.radii().data();
    const scalar* const im = self.m_particles.inverse_inertial_masses().data();
    const slot_index* const si = self.m_contacts.slots_i().data();
    const slot_index* const sj = self.m_contacts.slots_j().data();
    constexpr bool stateful = contact_store<contact_state>::stores_state;
    contact_state* const states = self.m_contacts.states().data();  // null for a stateless law
    auto state_of = [states](std::size_t c) {
      if constexpr (stateful) {
        return states[c];
      } else {
        (void)states, (void)c;
        return contact_state{};
      }
    };
    const scalar guard = self.m_guard_overlap;
    // One pair on the scalar path; 1 when it touches.
    auto one = [&](std::size_t c) -> int {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) return 0;  // evaluated with its bond
      }
      const slot_index i = si[c], j = sj[c];
      const vec dx = x[j] - x[i];
      const scalar d2 = dx.squaredNorm();
      const scalar rs = r[i] + r[j];
      if (d2 >= rs * rs) {
        if constexpr (Commit && stateful) {
          // Open (or opening) pair: the law resets the history and reports, as friction work,
          // the energy its springs held; the ledger books it (only computed while tracking).
          if constexpr (Track) {
            const auto g = pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j],
                                                                          dx, std::sqrt(d2));
            acc.friction += static_cast<double>(
                law.contact(g,
                            pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j],
                                                                             g),
                            dt, state_of(c))
                    .friction_work);
          }
          states[c] = contact_state{};
        }
        sink.none(c, i, j);
        return 0;
      }
      const scalar d = std::sqrt(d2);
      const auto g =
          pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
      const auto k = pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
      if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min)) note_overlap(acc, c, g);
      const auto res = law.contact(g, k, dt, state_of(c));
      if constexpr (Commit && stateful) states[c] = res.next;
      sink.pair(c, i, j, g, res.f);
      if constexpr (Track) {
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
      return 1;
    };
    std::size_t touching = 0;
    if constexpr (Commit && !Track && has_pair_kernel) {
      // The law's pair kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
      using kernel_type = typename law_type::pair_kernel;
      if (self.m_vectorised && kernel_type::applies(law)) {
        contact::kernel::pair_batch<Space, contact_state> b;
        b.x = x;
        b.v = v;
        b.w = w;
        b.r = r;
        b.inv_mass = im;
        b.si = si;
        b.sj = sj;
        b.states = states;
        b.F = sink.F;
        b.T = sink.T;
        if constexpr (mixed<Sink>) {
          b.rec = sink.rec;
          b.shared = sink.shared;
        }
        b.dt = dt;
        b.guard = guard;
        acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
        return;
      }
    }
    for (std::size_t c = begin; c < end; ++c) touching += static_cast<std::size_t>(one(c));
    acc.touching += touching;
  }

  // The contact loop without the energy bookkeeping unless the ledger is on: the law's
  // friction and dashpot work are then dead code, which the inlined law drops.
  template <bool Commit, class Sink>
  static void contacts_of(Scene& self, std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                          scalar dt) {
    if (self.m_track) {
      contact_range<Commit, true>(self, begin, end, sink, acc, dt);
    } else {
      contact_range<Commit, false>(self, begin, end, sink, acc, dt);
    }
  }

  template <bool Commit, bool Track, class Sink>
  LITHODEM_FLATTEN static void bond_loop(Scene& self, std::size_t begin, std::size_t end, Sink sink,
                                         pass_acc& acc, scalar dt) {
    if constexpr (has_bonds) {
      using law_ref =
          std::conditional_t<std::is_trivially_copyable_v<law_type> && sizeof(law_type) <= 256,
                             const law_type, const law_type&>;
      law_ref law = self.m_law;
      const vec* const x = self.m_particles.positions().data();
      const vec* const v = self.m_particles.velocities().data();
      const angvel* const w = self.m_particles.omegas().data();
      const scalar* const r = self.m_particles.radii().data();
      const scalar* const im = self.m_particles.inverse_inertial_masses().data();
      const slot_index* const si = self.m_bonds.slots_i().data();
      const slot_index* const sj = self.m_bonds.slots_j().data();
      const std::uint32_t* const bc = self.m_bond_contact.data();
      bond_state* const bstates = self.m_bonds.states().data();
      contact_state* const cstates = self.m_contacts.states().data();
      const scalar guard = self.m_guard_overlap;
      // One bond on the scalar path; 1 when it counts as touching.
      auto one = [&](std::size_t b) -> int {
        const slot_index i = si[b], j = sj[b];
        const vec dx = x[j] - x[i];
        const scalar d = dx.norm();
        const auto g =
            pair_action<Space, law_type>::pair_geometry_of(r[i], r[j], im[i], im[j], dx, d);
        const auto k = pair_action<Space, law_type>::pair_kinematics_of(v[i], v[j], w[i], w[j], g);
        const std::uint32_t c = bc[b];
        constexpr bool stateful = contact_store<contact_state>::stores_state;
        contact_state prev_c{};
        if constexpr (stateful) {
          if (c != npos32) prev_c = cstates[c];
        }
        if (LITHODEM_UNLIKELY(g.overlap > guard * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(b) | 0x80000000u, g);
        const auto res = law.bonded(g, k, dt, prev_c, bstates[b]);
        if constexpr (Commit) {
          if constexpr (stateful) {
            if (c != npos32) cstates[c] = res.next_contact;
          }
          if (res.broken == contact::failure_mode::none) {
            bstates[b] = res.next_bond;
          } else {
            acc.breaks.push_back({static_cast<std::uint32_t>(b), res.broken,
                                  static_cast<double>(res.released_energy),
                                  vec(x[i] + g.lever_i * g.normal)});
            acc.breakage += static_cast<double>(res.released_energy);
          }
        }
        sink.pair(b, i, j, g, res.f);
        if constexpr (Track) {
          acc.friction += static_cast<double>(res.friction_work);
          acc.dashpot += static_cast<double>(res.dashpot_work);
        }
        return g.overlap > 0 || res.broken == contact::failure_mode::none ? 1 : 0;
      };
      if constexpr (Commit && !Track && has_bond_kernel) {
        // The law's bond kernel (contact/kernel.hpp): the scalar path's arithmetic on a batch.
        using kernel_type = typename law_type::bond_kernel;
        if (self.m_vectorised && kernel_type::applies(law)) {
          contact::kernel::bond_batch<Space, contact_state, bond_state> b;
          b.x = x;
          b.v = v;
          b.w = w;
          b.r = r;
          b.inv_mass = im;
          b.si = si;
          b.sj = sj;
          b.contact = bc;
          b.contacts = cstates;
          b.bonds = bstates;
          b.F = sink.F;
          b.T = sink.T;
          if constexpr (mixed<Sink>) {
            b.rec = sink.rec;
            b.shared = sink.shared;
          }
          b.dt = dt;
          b.guard = guard;
          b.no_contact = npos32;
          acc.touching += kernel_type::template evaluate<mixed<Sink>>(law, b, begin, end, one);
          return;
        }
      }
      std::size_t touching = 0;
      for (std::size_t b = begin; b < end; ++b) touching += static_cast<std::size_t>(one(b));
      acc.touching += touching;
    } else {
      (void)begin, (void)end, (void)sink, (void)acc, (void)dt;
    }
  }

  template <bool Commit, class Sink>
  static void bond_range(Scene& self, std::size_t begin, std::size_t end, Sink sink, pass_acc& acc,
                         scalar dt) {
    if (self.m_track) {
      bond_loop<Commit, true>(self, begin, end, sink, acc, dt);
    } else {
      bond_loop<Commit, false>(self, begin, end, sink, acc, dt);
    }
  }

  template <bool Commit>
  static void wall_pass(Scene& self, vec* F, angvel* T, pass_acc& acc, scalar dt, scalar offset,
                        double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums(self);
      wall_range<Commit>(self, 0, self.m_particles.size(), F, T, acc, dt, offset, wall_power,
                         nullptr);
    } else {
      (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power;
    }
  }

  static void reset_wall_sums(Scene& self) {
    if constexpr (has_walls) {
      for (auto& wl : self.m_walls) {
        wl.force = vec::Zero();
        wl.stiffness = 0;
        wl.contacts = 0;
      }
    }
  }

  // The wall contacts whose particle slot lies in [lo, hi), in store order: their forces on
  // the particles, and the walls' force, stiffness, contact count and power added to the
  // walls and wall_power, or written to rec[contact] when rec is not null.
  template <bool Commit>
  static void wall_range(Scene& self, std::size_t lo, std::size_t hi, vec* F, angvel* T,
                         pass_acc& acc, scalar dt, scalar offset, double& wall_power,
                         wall_record* rec) {
    if constexpr (has_walls) {
      const auto& v = self.m_particles.velocities();
      const auto& w = self.m_particles.omegas();
      const auto& keys = self.m_wall_contacts.keys();
      const slot_index* si = self.m_wall_contacts.slots_i().data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        const slot_index i = si[c];
        if (i < lo || i >= hi) continue;
        const auto& wl = self.m_walls[keys[c].lo];
        const auto g = action::wall_geometry(self.m_particles, wl, i, offset);
        if (!(g.overlap > 0)) {
          if constexpr (Commit && contact_store<contact_state>::stores_state) {
            // Open wall contact: book the energy of the reset history (see contact_range).
            if (self.m_track) {
              contact::pair_kinematics<Space> k0;
              k0.v_rel = wl.velocity -
                         (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
              k0.omega_rel = -w[i];
              acc.friction += static_cast<double>(
                  self.m_law.contact(g, k0, dt, self.m_wall_contacts.state(c)).friction_work);
            }
            self.m_wall_contacts.states()[c] = contact_state{};
          }
          if (rec) rec[c].on = false;
          continue;
        }
        contact::pair_kinematics<Space> k;
        k.v_rel = wl.velocity -
                  (v[i] + geom::rotational_velocity<Space>(w[i], vec(g.lever_i * g.normal)));
        k.omega_rel = -w[i];
        if (LITHODEM_UNLIKELY(g.overlap > self.m_guard_overlap * g.radius_min))
          note_overlap(acc, static_cast<std::uint32_t>(c) | 0x40000000u, g);
        const auto res = self.m_law.contact(g, k, dt, self.m_wall_contacts.state(c));
        if constexpr (Commit) self.m_wall_contacts.set_state(c, res.next);
        F[i] -= res.f.force;
        T[i] -= g.lever_i * geom::cross<Space>(g.normal, res.f.force) + res.f.moment;
        if (rec) {
          rec[c].force = res.f.force;
          rec[c].stiffness = self.m_law.stiffness(g).normal;
          rec[c].on = true;
        } else {
          add_to_wall(self.m_walls[keys[c].lo], res.f.force, self.m_law.stiffness(g).normal,
                      wall_power);
        }
        acc.friction += static_cast<double>(res.friction_work);
        acc.dashpot += static_cast<double>(res.dashpot_work);
      }
    } else {
      (void)lo, (void)hi, (void)F, (void)T, (void)acc, (void)dt, (void)offset, (void)wall_power,
          (void)rec;
    }
  }

  // One touching wall contact's share of its wall's sums and of the walls' power.
  template <class Wall>
  LITHODEM_ALWAYS_INLINE static void add_to_wall(Wall& wl, const vec& f, scalar stiffness,
                                                 double& wall_power) {
    wl.force += f;
    wl.stiffness += stiffness;
    ++wl.contacts;
    wall_power -= static_cast<double>(f.dot(wl.velocity));
  }

  // The walls' sums from a team's wall records, in store order (the one-thread order).
  static void sum_wall_records(Scene& self, double& wall_power) {
    if constexpr (has_walls) {
      reset_wall_sums(self);
      const auto& keys = self.m_wall_contacts.keys();
      const wall_record* const rec = self.m_wall_rec.data();
      for (std::size_t c = 0; c < keys.size(); ++c) {
        if (rec[c].on)
          add_to_wall(self.m_walls[keys[c].lo], rec[c].force, rec[c].stiffness, wall_power);
      }
    } else {
      (void)wall_power;
    }
  }

  static void note_overlap(pass_acc& acc, std::uint32_t index,
                           const contact::pair_geometry<Space>& g) {
    const scalar ratio = g.overlap / g.radius_min;
    if (ratio > acc.bad_ratio) {
      acc.bad_ratio = ratio;
      acc.bad_overlap = index;
    }
  }

  template <class F>
  static void each_team_pair(const Scene& self, F&& f) {
    const std::size_t nc = self.m_contacts.size();
    const slot_index* const csi = self.m_contacts.slots_i().data();
    const slot_index* const csj = self.m_contacts.slots_j().data();
    for (std::size_t c = 0; c < nc; ++c) {
      if constexpr (has_bonds) {
        if (self.m_contact_bond[c] != npos32) continue;
      }
      f(c, csi[c], csj[c]);
    }
    if constexpr (has_bonds) {
      const slot_index* const bsi = self.m_bonds.slots_i().data();
      const slot_index* const bsj = self.m_bonds.slots_j().data();
      for (std::size_t b = 0; b < self.m_bonds.size(); ++b) f(nc + b, bsi[b], bsj[b]);
    }
  }
  static void plan_team(Scene& self, int team) {
    self.m_team.plan(team, self.m_track, self.m_particles.size(), self.m_contacts.size(),
                     self.bond_count(), self.m_topology,
                     [&self](auto&& f) { each_team_pair(self, f); });
  }

  static void ensure_thread_buffers(Scene& self, int nt) {
    if (static_cast<int>(self.m_acc_t.size()) < nt)
      self.m_acc_t.resize(static_cast<std::size_t>(nt));
    self.m_team.reserve_threads(nt);
  }

  /// Forces and torques of the current state. dt: time over which incremental springs
  // advance (0 for a re-evaluation without motion); offset: wall position offset (trial).
  // kick_h > 0: a team also kicks its blocks by kick_h after their damping where it can
  // (returns true then; the caller kicks otherwise).
  template <bool Commit>
  static bool run(Scene& self, scalar dt, scalar offset, scalar kick_h = scalar(0)) {
    if (self.m_needs_rebuild) detection_refresh<Scene>::rebuild(self);
    auto& F = self.m_particles.forces();
    auto& T = self.m_particles.torques();
    vec* const f0 = F.data();
    angvel* const t0 = T.data();
    const scalar* const m0 = self.m_particles.masses().data();
    const vec g0 = self.m_gravity;
    auto apply_loads = [&] {
      for (const auto& l : self.m_loads) {
        const slot_index s = self.m_particles.slot_of(l.id);
        if (s == npos32) continue;  // particle removed
        F[s] += l.force;
        T[s] += l.torque;
      }
    };
    const int nt = self.m_threads;
    // A team sets gravity on its own particle blocks inside the force region (one parallel
    // region fewer per evaluation); one thread does it here.
    if (!(LITHODEM_HAS_OPENMP && nt > 1)) {
      particle_pass<Scene>::init_force_block(f0, t0, m0, g0, 0, self.m_particles.size());
      apply_loads();
    }
    ensure_thread_buffers(self, nt);
    for (int t = 0; t < nt; ++t) self.m_acc_t[t].reset();
    const std::size_t nc = self.m_contacts.size();
    const std::size_t nb = self.bond_count();
    double wall_power = 0;
    bool walls_done = false;  // the team's pass took the wall contacts
    // The fused kick needs the damping on the threads' blocks first: a policy that damps a
    // range of slots, or none this time.
    constexpr bool ranged_damping = particle_pass<Scene>::ranged_damping;
    bool damping_on = true;
    if constexpr (requires(const damping_type& d) {
                    { d.active() } -> std::convertible_to<bool>;
                  }) {
      damping_on = self.m_damping.active();
    }
    const bool fuse_kick = Commit && kick_h > 0 && nt > 1 && (ranged_damping || !damping_on);
    if (fuse_kick)
      particle_pass<Scene>::motion_partials(self);  // one partial per thread (the damping powers)
    bool kicked = false;
    scalar damping_power = 0;
    self.m_team_pass = nt > 1;
    if (nt == 1) {
      const scatter_sink direct{F.data(), T.data()};
      contacts_of<Commit>(self, 0, nc, direct, self.m_acc_t[0], dt);
      bond_range<Commit>(self, 0, nb, direct, self.m_acc_t[0], dt);
    } else {
#if LITHODEM_HAS_OPENMP
      if constexpr (has_walls) self.m_wall_rec.resize(self.m_wall_contacts.size());
      // The team may be smaller than requested (nested inside a user's parallel region,
      // OMP_THREAD_LIMIT, OMP_DYNAMIC): split the work by the team actually running.
      int team = nt;
#pragma omp parallel num_threads(nt)
      {
        // The single's closing barrier publishes the plan to the team.
#pragma omp single
        {
          team = omp_get_num_threads();
          plan_team(self, team);
        }
        const int t = omp_get_thread_num();
        const std::size_t ut = static_cast<std::size_t>(t);
        const typename thread_team<Space>::range rg = self.m_team.range_of(ut);
        const double w0 = omp_get_wtime();
        // Gravity on this thread's block, then (after every block is set) the loads.
        particle_pass<Scene>::init_force_block(f0, t0, m0, g0, rg.p0, rg.p1);
#pragma omp barrier
        if (!self.m_loads.empty()) {
#pragma omp single
          apply_loads();
        }
        const team_sink cs{F.data(), T.data(), self.m_team.records(), self.m_team.shared()};
        contacts_of<Commit>(self, rg.c0, rg.c1, cs, self.m_acc_t[t], dt);
        const team_sink bs{F.data(), T.data(), self.m_team.records() + record_stride * nc,
                           self.m_team.shared()};
        bond_range<Commit>(self, rg.b0, rg.b1, bs, self.m_acc_t[t], dt);
        const double w1 = omp_get_wtime();
#pragma omp barrier
        const double w2 = omp_get_wtime();
        self.m_team.gather(ut, F.data(), T.data());
        if constexpr (has_walls) {
          double unused = 0;  // the walls' power is summed from the records
          wall_range<Commit>(self, rg.p0, rg.p1, F.data(), T.data(), self.m_acc_t[t], dt, offset,
                             unused, self.m_wall_rec.data());
        }
        if (fuse_kick) {
          if constexpr (ranged_damping) {
            if (damping_on)
              self.m_motion_part[ut].sum =
                  static_cast<scalar>(self.m_damping.apply(self.m_particles, rg.p0, rg.p1));
          }
          particle_pass<Scene>::kick_block(self.m_particles.velocities().data(),
                                           self.m_particles.omegas().data(), F.data(), T.data(),
                                           self.m_particles.inverse_inertial_masses().data(),
                                           self.m_particles.inverse_inertial_inertias().data(),
                                           self.m_particles.fixities().data(), kick_h, rg.p0,
                                           rg.p1);
        }
        self.m_team.busy(ut) = (w1 - w0) + (omp_get_wtime() - w2);
      }
      for (int t = team; t < nt; ++t) self.m_acc_t[t].reset();
      walls_done = true;
      if (fuse_kick) {
        kicked = true;
        if (damping_on) {
          for (int t = 0; t < team; ++t)
            damping_power += self.m_motion_part[static_cast<std::size_t>(t)].sum;
        }
      }
      sum_wall_records(self, wall_power);
      self.m_team.update_shares(team, self.m_track);
#endif
    }
    pass_acc& acc = commit_pass<Scene>::merge_threads(self, nt);
    if (!walls_done) wall_pass<Commit>(self, F.data(), T.data(), acc, dt, offset, wall_power);
    if (!kicked) damping_power = particle_pass<Scene>::apply_damping(self);
    if (acc.bad_overlap != npos32)
      instability_guard<Scene>::report_overlap(self, acc.bad_overlap, acc.bad_ratio, dt > 0);
    if constexpr (Commit) commit_pass<Scene>::commit(self, acc, dt, damping_power, wall_power);
    return kicked;
  }
};

}  // namespace LITHODEM_ABI_NAMESPACE

}  // namespace lithodem

#endif
