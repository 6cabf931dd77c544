/// \file damping.hpp
/// \brief Damping policies: none, and local non-viscous damping (Cundall; PFC).
///
/// Local damping adds to each degree of freedom k of each particle the force
/// F_k^d = -alpha |F_k| sign(v_k) (PFC "local damping", Itasca documentation; Potyondy &
/// Cundall 2004 use alpha = 0.7). It vanishes at equilibrium, does not depend on the mass
/// (so it is insensitive to density scaling) and damps the free flight as well: use it for
/// quasi-static phases and report alpha. Viscous damping lives in the contact laws (dashpots).
/// Components with a prescribed velocity (particle_store fixities) are not damped: their
/// velocity does not respond to the force, and their force must stay the constraint's reaction
/// (the grip force of a direct tension test is read from it) and its work the fixity work.
#ifndef LITHODEM_INTEGRATE_DAMPING_HPP
#define LITHODEM_INTEGRATE_DAMPING_HPP

#include <lithodem/core/config.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/core/particle_store.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace lithodem::integrate {

/// No damping.
struct no_damping {
  /// Adds nothing; returns 0.
  template <class Space>
  typename Space::scalar apply(particle_store<Space>&) const noexcept {
    return 0;
  }
  /// Nothing to validate.
  void validate() const noexcept {}
};

/// Local non-viscous damping with coefficient alpha in [0, 1).
struct local_damping {
  double alpha = 0.7;  ///< damping coefficient (-), [0, 1)

  /// Throws invalid_parameter if alpha is outside [0, 1).
  void validate() const { check::in_half_open("local_damping.alpha", alpha, 0.0, 1.0); }
  /// False for alpha = 0: the engine then skips the pass (on several threads it would still
  /// fork a team for nothing).
  bool active() const noexcept { return alpha != 0; }

  /// Adds -alpha |F_k| sign(v_k) to the free force and torque components (fixed ones are
  /// left as the constraint reaction); returns the damping power (W, <= 0).
  template <class Space>
  typename Space::scalar apply(particle_store<Space>& p) const noexcept {
    return apply(p, 0, p.size());
  }

  /// The same on the particle slots [begin, end) (the engine splits the particles over its
  /// threads; each slot is damped independently of the others).
  template <class Space>
  typename Space::scalar apply(particle_store<Space>& p, std::size_t begin,
                               std::size_t end) const noexcept {
    using S = typename Space::scalar;
    const S a = static_cast<S>(alpha);
    if (a == S(0)) return S(0);
    auto* const f = p.forces().data();
    auto* const t = p.torques().data();
    const auto* const v = p.velocities().data();
    const auto* const w = p.omegas().data();
    const std::uint8_t* const fx = p.fixities().data();
    // One power accumulator per component: independent addition chains (the sum over
    // particles is otherwise one long chain of dependent additions).
    S power[Space::dim + (Space::dim == 2 ? 1 : 3)] = {};
#if defined(__SSE2__)
    if constexpr (std::is_same_v<S, double> && Space::dim == 2) {
      // The force of a 2D double particle is two adjacent doubles: one SSE2 register. The
      // same operations as damping_force, lane by lane (|f| by clearing the sign bit, the
      // sign of -v by flipping and keeping v's, zero where v == 0 by the compare mask), and
      // the x and y power sums as the two lanes of one accumulator: the same bits as the
      // scalar loop below, 19 fewer instructions per particle (docs/performance.md).
      const __m128d sign_bit = _mm_set1_pd(-0.0);
      const __m128d av = _mm_set1_pd(a);
      const __m128d zero = _mm_setzero_pd();
      __m128d pf = zero;
      for (std::size_t s = begin; s < end; ++s) {
        if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
          alignas(16) double lanes[2];
          _mm_store_pd(lanes, pf);
          apply_partial(f[s], t[s], v[s], w[s], fx[s], a, lanes[0]);
          pf = _mm_load_pd(lanes);
          continue;
        }
        const __m128d vv = _mm_loadu_pd(v[s].data());
        const __m128d ff = _mm_loadu_pd(f[s].data());
        __m128d fd = _mm_or_pd(_mm_mul_pd(av, _mm_andnot_pd(sign_bit, ff)),
                               _mm_and_pd(sign_bit, _mm_xor_pd(vv, sign_bit)));
        fd = _mm_and_pd(fd, _mm_cmpneq_pd(vv, zero));
        _mm_storeu_pd(f[s].data(), _mm_add_pd(ff, fd));
        pf = _mm_add_pd(pf, _mm_mul_pd(fd, vv));
        const S td = damping_force(a, t[s], w[s]);
        t[s] += td;
        power[2] += td * w[s];
      }
      alignas(16) double lanes[2];
      _mm_store_pd(lanes, pf);
      power[0] = lanes[0];
      power[1] = lanes[1];
      S total = 0;
      for (const S q : power) total += q;
      return total;
    }
#endif
    for (std::size_t s = begin; s < end; ++s) {
      if (LITHODEM_UNLIKELY(fx[s] != fix_none)) {
        apply_partial(f[s], t[s], v[s], w[s], fx[s], a, power[0]);
        continue;
      }
      for (int d = 0; d < Space::dim; ++d) {
        const S fd = damping_force(a, f[s][d], v[s][d]);
        f[s][d] += fd;
        power[d] += fd * v[s][d];
      }
      if constexpr (Space::dim == 2) {
        const S td = damping_force(a, t[s], w[s]);
        t[s] += td;
        power[2] += td * w[s];
      } else {
        for (int d = 0; d < 3; ++d) {
          const S td = damping_force(a, t[s][d], w[s][d]);
          t[s][d] += td;
          power[3 + d] += td * w[s][d];
        }
      }
    }
    S total = 0;
    for (const S q : power) total += q;
    return total;
  }

 private:
  // Damps only the free components of a particle with some fixity bits set.
  template <class V, class W, class S>
  static void apply_partial(V& f, W& t, const V& v, const W& w, std::uint8_t fx, S a,
                            S& power) noexcept {
    for (int d = 0; d < static_cast<int>(V::RowsAtCompileTime); ++d) {
      if (fx & (1u << d)) continue;
      const S fd = -a * std::abs(f[d]) * sign(v[d]);
      f[d] += fd;
      power += fd * v[d];
    }
    if (fx & fix_rotation) return;
    if constexpr (std::is_arithmetic_v<W>) {
      const S td = -a * std::abs(t) * sign(w);
      t += td;
      power += td * w;
    } else {
      for (int d = 0; d < 3; ++d) {
        const S td = -a * std::abs(t[d]) * sign(w[d]);
        t[d] += td;
        power += td * w[d];
      }
    }
  }
  template <class S>
  static S sign(S v) noexcept {
    return static_cast<S>((v > S(0)) - (v < S(0)));
  }
  // -alpha |f| sign(v): the magnitude with the sign of -v, zero for v == 0 (bit operations
  // instead of the integer conversions of sign()).
  template <class S>
  LITHODEM_ALWAYS_INLINE static S damping_force(S a, S f, S v) noexcept {
    return v != S(0) ? std::copysign(a * std::abs(f), -v) : S(0);
  }
};

}  // namespace lithodem::integrate

namespace lithodem::damping {
/// Alias: no damping.
using none = integrate::no_damping;
/// Alias: local non-viscous damping.
using local = integrate::local_damping;
}  // namespace lithodem::damping

#endif
