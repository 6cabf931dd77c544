/// \file linear_simd.hpp
/// \brief The 2D linear law without dashpots on two pairs at a time (SSE2): the pair kernel
/// (contact/kernel.hpp) that contact::linear declares for 2D, double.
///
/// The same arithmetic as basic_linear_law<space<2, double>, false>::contact() followed by the
/// engine's pair geometry, kinematics and force accumulation (scene/simulation.hpp), done in the
/// two lanes of an SSE2 register, one pair per lane. Every lane operation is the IEEE operation
/// of the scalar path, in the same order, so the results are the same bits wherever the
/// compiler does not contract a x b + c into a fused multiply-add (generic x86-64 builds; with
/// -march=native and FMA both paths still agree to rounding). The forces are added pair by pair
/// in list order, as in the scalar loop: pairs that share a particle see the same sums.
///
/// Only the common case is vectorised: a group of two pairs that holds a touching pair at zero
/// distance, with no overlap left after the square root, or with an overlap above the guard
/// is handed back to the scalar path (which reports the guard), as is the last pair of an odd
/// range. Sign conventions are the law's: the normal n points from i to j, the force is the
/// force on j, the tangential spring is a scalar along t = (-n_y, n_x).
#ifndef LITHODEM_CONTACT_LINEAR_SIMD_HPP
#define LITHODEM_CONTACT_LINEAR_SIMD_HPP

#include <lithodem/contact/kernel.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/space.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <type_traits>

#if defined(__SSE2__) || defined(_M_X64) || (defined(_M_IX86_FP) && _M_IX86_FP >= 2)
#include <emmintrin.h>
#define LITHODEM_HAS_SSE2 1
#else
#define LITHODEM_HAS_SSE2 0
#endif

namespace lithodem::contact::simd {

/// True where the two-pair kernel is compiled (x86-64 and any target with SSE2).
inline constexpr bool has_linear_pairs_2d = LITHODEM_HAS_SSE2 != 0;

/// The law's parameters for one step.
struct linear_pairs_2d_params {
  double kn = 0;     ///< normal stiffness (N/m)
  double ks_dt = 0;  ///< tangential stiffness x time step, k_s dt (N s/m), as the law forms it
  double mu = 0;     ///< friction coefficient (-)
};

#if LITHODEM_HAS_SSE2

namespace detail {

// The pieces both two-pair kernels (this file and jiang_bond_simd.hpp) share. Lane k holds
// pair k of the group: (i0, j0) and (i1, j1).

/// The pair record layout (kernel::pair_record) both kernels write.
using record_2d = kernel::pair_record<space<2, double>>;
// store_pair_records writes (f_x, f_y) and (t_i, t_j) with one packed store each, and
// fills the whole record (an open pair's record is zeros): the record must be exactly
// f_x, f_y, t_i, t_j.
static_assert(record_2d::force == 0 && record_2d::torque_i == 2 && record_2d::torque_j == 3 &&
                  record_2d::stride == 4,
              "simd::detail::store_pair_records: the pair record layout changed");

/// X, Y: the components of a[j] - a[i] for both pairs (positions: x_j - x_i).
LITHODEM_ALWAYS_INLINE void lane_differences(const Eigen::Vector2d* a, std::uint32_t i0,
                                             std::uint32_t i1, std::uint32_t j0, std::uint32_t j1,
                                             __m128d& X, __m128d& Y) {
  const __m128d d0 = _mm_sub_pd(_mm_loadu_pd(a[j0].data()), _mm_loadu_pd(a[i0].data()));
  const __m128d d1 = _mm_sub_pd(_mm_loadu_pd(a[j1].data()), _mm_loadu_pd(a[i1].data()));
  X = _mm_unpacklo_pd(d0, d1);
  Y = _mm_unpackhi_pd(d0, d1);
}

/// s[k0] in lane 0, s[k1] in lane 1.
LITHODEM_ALWAYS_INLINE __m128d lanes(const double* s, std::uint32_t k0, std::uint32_t k1) {
  return _mm_set_pd(s[k1], s[k0]);
}

/// Tangential relative velocity of the contact points, v_rel . t with t = (-n_y, n_x), where
/// v_rel = (v_j - v_i) + (w_i l_i + w_j l_j) (n_y, -n_x), as the engine's pair kinematics form
/// it; v_x (-n_y) + v_y n_x is written as a difference (the same IEEE result).
LITHODEM_ALWAYS_INLINE __m128d tangential_velocity(const Eigen::Vector2d* v, std::uint32_t i0,
                                                   std::uint32_t i1, std::uint32_t j0,
                                                   std::uint32_t j1, __m128d WI, __m128d WJ,
                                                   __m128d LI, __m128d LJ, __m128d NX, __m128d NY) {
  __m128d DVX, DVY;
  lane_differences(v, i0, i1, j0, j1, DVX, DVY);
  const __m128d SPIN = _mm_add_pd(_mm_mul_pd(WI, LI), _mm_mul_pd(WJ, LJ));
  const __m128d VX = _mm_add_pd(DVX, _mm_mul_pd(SPIN, NY));
  const __m128d VY = _mm_sub_pd(DVY, _mm_mul_pd(SPIN, NX));
  return _mm_sub_pd(_mm_mul_pd(VY, NX), _mm_mul_pd(VX, NY));
}

/// F_j += f, F_i -= f (f packed as (f_x, f_y)).
LITHODEM_ALWAYS_INLINE void add_pair_force(Eigen::Vector2d* F, std::uint32_t i, std::uint32_t j,
                                           __m128d f) {
  _mm_storeu_pd(F[j].data(), _mm_add_pd(_mm_loadu_pd(F[j].data()), f));
  _mm_storeu_pd(F[i].data(), _mm_sub_pd(_mm_loadu_pd(F[i].data()), f));
}

/// The records of pairs k and k + 1 (kernel::pair_record: f_x, f_y, t_i, t_j) from the lanes.
LITHODEM_ALWAYS_INLINE void store_pair_records(double* rec, std::size_t k, __m128d FX, __m128d FY,
                                               __m128d TI, __m128d TJ) {
  double* const q = rec + record_2d::stride * k;
  _mm_storeu_pd(q + record_2d::force, _mm_unpacklo_pd(FX, FY));
  _mm_storeu_pd(q + record_2d::torque_i, _mm_unpacklo_pd(TI, TJ));
  _mm_storeu_pd(q + record_2d::stride + record_2d::force, _mm_unpackhi_pd(FX, FY));
  _mm_storeu_pd(q + record_2d::stride + record_2d::torque_i, _mm_unpackhi_pd(TI, TJ));
}

}  // namespace detail

/// Evaluates the candidate pairs [begin, end) and returns how many touch. \p scalar_pair(c)
/// evaluates pair c on the scalar path and returns 1 when it touches, 0 otherwise; it is
/// called, in pair order, for both pairs of a group the kernel leaves alone and for the last
/// pair of an odd range. \p a is the engine's batch (its dt is not read: the law's k_s dt is
/// in \p p). \tparam Mixed honour a.shared and a.rec (\p scalar_pair must do the same).
template <bool Mixed = false, class State, class ScalarPair>
inline std::size_t linear_pairs_2d(const kernel::pair_batch<space<2, double>, State>& a,
                                   const linear_pairs_2d_params& p, std::size_t begin,
                                   std::size_t end, ScalarPair&& scalar_pair) {
  // The kernel reads and writes the state as one double, the tangential spring.
  static_assert(sizeof(State) == sizeof(double) && std::is_standard_layout_v<State>,
                "linear_pairs_2d: the contact state must be one double (the spring)");
  const __m128d zero = _mm_setzero_pd();
  const __m128d half = _mm_set1_pd(0.5);
  const __m128d kn = _mm_set1_pd(p.kn);
  const __m128d ks_dt = _mm_set1_pd(p.ks_dt);
  const __m128d mu = _mm_set1_pd(p.mu);
  const __m128d guard = _mm_set1_pd(a.guard);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const Eigen::Vector2d* const x = a.x;
  const Eigen::Vector2d* const v = a.v;
  const double* const w = a.w;
  const double* const r = a.r;
  double* const shear = reinterpret_cast<double*>(a.states);
  Eigen::Vector2d* const F = a.F;
  double* const T = a.T;
  std::size_t touching = 0;
  std::size_t c = begin;
  for (; c + 2 <= end; c += 2) {
    const std::uint32_t i0 = a.si[c], i1 = a.si[c + 1];
    const std::uint32_t j0 = a.sj[c], j1 = a.sj[c + 1];
    // Lane k holds pair c + k; DX, DY: the components of x_j - x_i.
    __m128d DX, DY;
    detail::lane_differences(x, i0, i1, j0, j1, DX, DY);
    const __m128d D2 = _mm_add_pd(_mm_mul_pd(DX, DX), _mm_mul_pd(DY, DY));
    const __m128d RI = detail::lanes(r, i0, i1);
    const __m128d RJ = detail::lanes(r, j0, j1);
    const __m128d RS = _mm_add_pd(RI, RJ);
    // Touching as the scalar loop decides it: not (d^2 >= (r_i + r_j)^2), true for a NaN.
    const __m128d touch = _mm_cmpnge_pd(D2, _mm_mul_pd(RS, RS));
    const int tmask = _mm_movemask_pd(touch);
    bool sh = false;  // an end of either pair is shared (mixed variant)
    if constexpr (Mixed) sh = (a.shared[i0] | a.shared[j0] | a.shared[i1] | a.shared[j1]) != 0;
    if (tmask == 0) {
      // Both open: the history is reset (the law's default state).
      _mm_storeu_pd(shear + c, zero);
      if (LITHODEM_UNLIKELY(sh)) detail::store_pair_records(a.rec, c, zero, zero, zero, zero);
      continue;
    }
    const __m128d D = _mm_sqrt_pd(D2);
    const __m128d OV = _mm_sub_pd(RS, D);  // overlap (r_i + r_j) - d
    // Lanes left to the scalar path: d not > 0 (normal undefined), overlap not > 0 (the law's
    // open branch), overlap > guard x min(r_i, r_j) (reported there).
    const __m128d odd = _mm_or_pd(_mm_or_pd(_mm_cmpngt_pd(D, zero), _mm_cmpngt_pd(OV, zero)),
                                  _mm_cmpgt_pd(OV, _mm_mul_pd(guard, _mm_min_pd(RI, RJ))));
    if (LITHODEM_UNLIKELY(_mm_movemask_pd(_mm_and_pd(odd, touch)) != 0)) {
      touching += static_cast<std::size_t>(scalar_pair(c));
      touching += static_cast<std::size_t>(scalar_pair(c + 1));
      continue;
    }
    const __m128d NX = _mm_div_pd(DX, D);
    const __m128d NY = _mm_div_pd(DY, D);
    const __m128d H = _mm_mul_pd(half, OV);
    const __m128d LI = _mm_sub_pd(RI, H);  // lever of i: r_i - overlap / 2
    const __m128d LJ = _mm_sub_pd(RJ, H);
    const __m128d VS = detail::tangential_velocity(v, i0, i1, j0, j1, detail::lanes(w, i0, i1),
                                                   detail::lanes(w, j0, j1), LI, LJ, NX, NY);
    const __m128d FN = _mm_mul_pd(kn, OV);  // > 0 here: max(F_n, 0) is F_n
    __m128d S = _mm_sub_pd(_mm_loadu_pd(shear + c), _mm_mul_pd(ks_dt, VS));
    const __m128d LIM = _mm_mul_pd(mu, FN);
    const __m128d MAG = _mm_and_pd(S, abs_mask);
    const __m128d slip = _mm_cmpgt_pd(MAG, LIM);
    if (_mm_movemask_pd(_mm_and_pd(slip, touch)) != 0) {
      // Sliding lanes: the spring sits on the Coulomb limit, s (mu F_n / |s|) (|s| > 0 there).
      const __m128d SL = _mm_mul_pd(S, _mm_div_pd(LIM, MAG));
      S = _mm_or_pd(_mm_and_pd(slip, SL), _mm_andnot_pd(slip, S));
    }
    // The next history: the spring of a touching lane, the default (0) of an open one.
    _mm_storeu_pd(shear + c, _mm_and_pd(touch, S));
    // Force on j: F_n n + F_s t, t = (-n_y, n_x).
    const __m128d FX = _mm_sub_pd(_mm_mul_pd(FN, NX), _mm_mul_pd(S, NY));
    const __m128d FY = _mm_add_pd(_mm_mul_pd(FN, NY), _mm_mul_pd(S, NX));
    // Torque lever x force: n x F (scalar z component), times each lever.
    const __m128d C = _mm_sub_pd(_mm_mul_pd(NX, FY), _mm_mul_pd(NY, FX));
    alignas(16) double ti[2], tj[2];
    _mm_store_pd(ti, _mm_mul_pd(LI, C));
    _mm_store_pd(tj, _mm_mul_pd(LJ, C));
    if (LITHODEM_UNLIKELY(sh)) {
      // T_i -= l_i c is recorded as +(-(l_i c)) (the same bits); an open lane records zeros.
      const __m128d sign = _mm_set1_pd(-0.0);
      detail::store_pair_records(a.rec, c, _mm_and_pd(touch, FX), _mm_and_pd(touch, FY),
                                 _mm_and_pd(touch, _mm_xor_pd(sign, _mm_mul_pd(LI, C))),
                                 _mm_and_pd(touch, _mm_xor_pd(sign, _mm_mul_pd(LJ, C))));
      // The ends that are not shared get their share straight.
      alignas(16) double fx[2], fy[2];
      _mm_store_pd(fx, FX);
      _mm_store_pd(fy, FY);
      const std::uint32_t ii[2] = {i0, i1}, jj[2] = {j0, j1};
      for (int l = 0; l < 2; ++l) {
        if (!(tmask & (1 << l))) continue;
        if (!a.shared[jj[l]]) {
          F[jj[l]] += Eigen::Vector2d(fx[l], fy[l]);
          T[jj[l]] -= tj[l];
        }
        if (!a.shared[ii[l]]) {
          F[ii[l]] -= Eigen::Vector2d(fx[l], fy[l]);
          T[ii[l]] -= ti[l];
        }
        ++touching;
      }
      continue;
    }
    // In pair order: F_j += f, F_i -= f, T_i -= l_i c, T_j -= l_j c (as the scalar loop).
    if (tmask & 1) {
      detail::add_pair_force(F, i0, j0, _mm_unpacklo_pd(FX, FY));
      T[i0] -= ti[0];
      T[j0] -= tj[0];
      ++touching;
    }
    if (tmask & 2) {
      detail::add_pair_force(F, i1, j1, _mm_unpackhi_pd(FX, FY));
      T[i1] -= ti[1];
      T[j1] -= tj[1];
      ++touching;
    }
  }
  if (c < end) touching += static_cast<std::size_t>(scalar_pair(c));
  return touching;
}

/// The pair kernel of basic_linear_law<space<2, double>, false> (its member pair_kernel): the
/// law's parameters for the step from the law; the engine's batch goes to linear_pairs_2d as it
/// is.
struct linear_pairs_2d_kernel {
  /// Dashpots stay on the scalar path.
  template <class Law>
  static bool applies(const Law& law) noexcept {
    return !law.damped();
  }
  template <bool Mixed, class Law, class ScalarPair>
  LITHODEM_ALWAYS_INLINE static std::size_t evaluate(
      const Law& law, const kernel::pair_batch<space<2, double>, typename Law::contact_state>& b,
      std::size_t begin, std::size_t end, ScalarPair&& scalar_pair) {
    linear_pairs_2d_params p;
    p.kn = law.params().kn;
    p.ks_dt = law.params().ks * b.dt;  // the law forms k_s dt v_s as (k_s dt) v_s
    p.mu = law.params().friction;
    return linear_pairs_2d<Mixed>(b, p, begin, end, scalar_pair);
  }
};

#else

using linear_pairs_2d_kernel = kernel::none;

#endif  // LITHODEM_HAS_SSE2

}  // namespace lithodem::contact::simd

#endif
