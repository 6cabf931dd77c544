/// \file jiang_bond_simd.hpp
/// \brief The Jiang bond (2D, double, contact part without dashpots) on two bonds at a time
/// (SSE2): the bond kernel (contact/kernel.hpp) that contact::jiang_bond declares.
///
/// The same arithmetic as jiang_bond_law<space<2, double>, ...>::bonded() (its unbonded
/// contact part, basic_linear_law<space<2, double>, true>::contact(), included) followed by
/// the engine's pair geometry, kinematics, commit and force accumulation
/// (scene/simulation.hpp), done in the two lanes of an SSE2 register, one bond per lane. As in
/// contact/linear_simd.hpp every lane operation is the scalar path's IEEE operation in the same
/// order (note the two orders of the tangential increments: (k_s dt) v_s for the contact part,
/// (k_s^b v_s) dt for the bond, as the laws write them), so the results are the same bits
/// where the compiler forms no fused multiply-add. The envelope check runs per lane on the
/// law's own envelope (bond_envelope::mode_of), so every shape and interaction policy is
/// served.
///
/// Only intact bonds that stay intact are vectorised: a group of two bonds where one breaks
/// this step, sits at zero distance or exceeds the overlap guard is handed back, untouched, to
/// the scalar path (which records the break or reports the guard), as is the last bond of an
/// odd range. Sign conventions are the laws': n from i to j, forces and moments on j,
/// tangential quantities along t = (-n_y, n_x), bond normal force compression positive.
#ifndef LITHODEM_CONTACT_JIANG_BOND_SIMD_HPP
#define LITHODEM_CONTACT_JIANG_BOND_SIMD_HPP

#include <lithodem/contact/bond_envelope.hpp>
#include <lithodem/contact/kernel.hpp>
#include <lithodem/contact/linear_simd.hpp>
#include <lithodem/core/config.hpp>
#include <lithodem/core/space.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

namespace lithodem::contact::simd {

/// True where the two-bond kernel is compiled (x86-64 and any target with SSE2).
inline constexpr bool has_jiang_bonds_2d = LITHODEM_HAS_SSE2 != 0;

/// The laws' parameters for one step.
struct jiang_bonds_2d_params {
  double kn = 0;            ///< particle normal stiffness k_n (N/m)
  double ks_dt = 0;         ///< particle tangential stiffness x dt, k_s dt
  double mu = 0;            ///< particle friction coefficient
  double beta = 0;          ///< particle rolling coefficient (contact width B = beta r_c)
  double kr_per_r2 = 0;     ///< particle rolling stiffness / r_c^2
  double limit_factor = 0;  ///< M* / (F_n B) of the particle rolling limit
  double kn_b = 0;          ///< bond normal stiffness (N/m)
  double ks_b = 0;          ///< bond shear stiffness (N/m)
  double kr_b_per_r2 = 0;   ///< bond rolling stiffness / r_c^2
  bool total = false;       ///< the envelope sees the total action (bond + contact part)
};

#if LITHODEM_HAS_SSE2

/// Evaluates the bonds [begin, end) and returns how many touch (every bond the kernel keeps:
/// an intact bond counts). \p scalar_bond(b) evaluates bond b on the scalar path and returns 1
/// when it counts as touching; it is called, in bond order, for both bonds of a group the
/// kernel leaves alone and for the last bond of an odd range. \p a is the engine's batch (dt,
/// the overlap guard and the no-contact marker are read from it). \tparam ContactState the
/// unbonded contact's state (members shear, rolling), \tparam BondState the bond's
/// (reference_distance, shear, moment). \tparam Mixed honour a.shared and a.rec
/// (\p scalar_bond must do the same).
template <bool Mixed = false, class ContactState, class BondState, class Envelope, class ScalarBond>
inline std::size_t jiang_bonds_2d(
    const kernel::bond_batch<space<2, double>, ContactState, BondState>& a,
    const jiang_bonds_2d_params& p, const Envelope& envelope, std::size_t begin, std::size_t end,
    ScalarBond&& scalar_bond) {
  const __m128d zero = _mm_setzero_pd();
  const __m128d half = _mm_set1_pd(0.5);
  const __m128d two = _mm_set1_pd(2.0);
  const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
  const __m128d kn = _mm_set1_pd(p.kn), ks_dt = _mm_set1_pd(p.ks_dt), mu = _mm_set1_pd(p.mu);
  const __m128d beta = _mm_set1_pd(p.beta), kr_r2 = _mm_set1_pd(p.kr_per_r2),
                lf = _mm_set1_pd(p.limit_factor);
  const __m128d kn_b = _mm_set1_pd(p.kn_b), ks_b = _mm_set1_pd(p.ks_b),
                krb_r2 = _mm_set1_pd(p.kr_b_per_r2);
  const __m128d dt = _mm_set1_pd(a.dt), guard = _mm_set1_pd(a.guard);
  const Eigen::Vector2d* const x = a.x;
  const Eigen::Vector2d* const v = a.v;
  const double* const w = a.w;
  const double* const r = a.r;
  ContactState* const cs = a.contacts;
  BondState* const bs = a.bonds;
  Eigen::Vector2d* const F = a.F;
  double* const T = a.T;
  const std::uint32_t none = a.no_contact;
  std::size_t touching = 0;
  std::size_t b = begin;
  for (; b + 2 <= end; b += 2) {
    const std::uint32_t i0 = a.si[b], i1 = a.si[b + 1];
    const std::uint32_t j0 = a.sj[b], j1 = a.sj[b + 1];
    __m128d DX, DY;
    detail::lane_differences(x, i0, i1, j0, j1, DX, DY);
    const __m128d D = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(DX, DX), _mm_mul_pd(DY, DY)));
    const __m128d RI = detail::lanes(r, i0, i1);
    const __m128d RJ = detail::lanes(r, j0, j1);
    const __m128d RS = _mm_add_pd(RI, RJ);
    const __m128d OV = _mm_sub_pd(RS, D);  // overlap (r_i + r_j) - d, negative when apart
    // Left to the scalar path: d not > 0 (normal undefined), overlap above the guard.
    const __m128d odd =
        _mm_or_pd(_mm_cmpngt_pd(D, zero), _mm_cmpgt_pd(OV, _mm_mul_pd(guard, _mm_min_pd(RI, RJ))));
    if (LITHODEM_UNLIKELY(_mm_movemask_pd(odd) != 0)) {
      touching += static_cast<std::size_t>(scalar_bond(b));
      touching += static_cast<std::size_t>(scalar_bond(b + 1));
      continue;
    }
    const __m128d NX = _mm_div_pd(DX, D);
    const __m128d NY = _mm_div_pd(DY, D);
    const __m128d RC =
        _mm_div_pd(_mm_mul_pd(_mm_mul_pd(two, RI), RJ), RS);  // 2 r_i r_j / (r_i + r_j)
    const __m128d H = _mm_mul_pd(half, OV);
    const __m128d LI = _mm_sub_pd(RI, H);
    const __m128d LJ = _mm_sub_pd(RJ, H);
    const __m128d WI = detail::lanes(w, i0, i1);
    const __m128d WJ = detail::lanes(w, j0, j1);
    const __m128d WREL = _mm_sub_pd(WJ, WI);  // omega_j - omega_i
    const __m128d VS = detail::tangential_velocity(v, i0, i1, j0, j1, WI, WJ, LI, LJ, NX, NY);

    // Unbonded contact part (basic_linear_law<.., true>::contact without dashpots); lanes
    // without overlap give no force and the default state.
    const std::uint32_t c0 = a.contact[b], c1 = a.contact[b + 1];
    const __m128d touch = _mm_cmpgt_pd(OV, zero);
    const __m128d PS = _mm_set_pd(c1 != none ? cs[c1].shear : 0.0, c0 != none ? cs[c0].shear : 0.0);
    const __m128d PR =
        _mm_set_pd(c1 != none ? cs[c1].rolling : 0.0, c0 != none ? cs[c0].rolling : 0.0);
    const __m128d FN = _mm_mul_pd(kn, OV);  // > 0 on touching lanes: max(F_n, 0) is F_n
    __m128d S = _mm_sub_pd(PS, _mm_mul_pd(ks_dt, VS));
    const __m128d LIM = _mm_mul_pd(mu, FN);
    const __m128d MAG = _mm_and_pd(S, abs_mask);
    const __m128d slip = _mm_and_pd(_mm_cmpgt_pd(MAG, LIM), touch);
    if (_mm_movemask_pd(slip) != 0)
      S = _mm_or_pd(_mm_and_pd(slip, _mm_mul_pd(S, _mm_div_pd(LIM, MAG))), _mm_andnot_pd(slip, S));
    const __m128d KR = _mm_mul_pd(_mm_mul_pd(kr_r2, RC), RC);
    __m128d MR = _mm_sub_pd(PR, _mm_mul_pd(_mm_mul_pd(KR, dt), WREL));
    const __m128d MLIM = _mm_mul_pd(_mm_mul_pd(FN, _mm_mul_pd(beta, RC)), lf);
    const __m128d MMAG = _mm_and_pd(MR, abs_mask);
    const __m128d rslip = _mm_and_pd(_mm_cmpgt_pd(MMAG, MLIM), touch);
    if (_mm_movemask_pd(rslip) != 0)
      MR = _mm_or_pd(_mm_and_pd(rslip, _mm_mul_pd(MR, _mm_div_pd(MLIM, MMAG))),
                     _mm_andnot_pd(rslip, MR));
    S = _mm_and_pd(touch, S);
    MR = _mm_and_pd(touch, MR);
    const __m128d CFX = _mm_and_pd(touch, _mm_sub_pd(_mm_mul_pd(FN, NX), _mm_mul_pd(S, NY)));
    const __m128d CFY = _mm_and_pd(touch, _mm_add_pd(_mm_mul_pd(FN, NY), _mm_mul_pd(S, NX)));

    // Bond part.
    const __m128d REF = _mm_set_pd(bs[b + 1].reference_distance, bs[b].reference_distance);
    const __m128d BS = _mm_set_pd(bs[b + 1].shear, bs[b].shear);
    const __m128d BM = _mm_set_pd(bs[b + 1].moment, bs[b].moment);
    const __m128d KRB = _mm_mul_pd(_mm_mul_pd(krb_r2, RC), RC);
    const __m128d FNB = _mm_mul_pd(kn_b, _mm_sub_pd(REF, D));
    const __m128d NBS = _mm_sub_pd(BS, _mm_mul_pd(_mm_mul_pd(ks_b, VS), dt));
    const __m128d NBM = _mm_sub_pd(BM, _mm_mul_pd(_mm_mul_pd(KRB, WREL), dt));
    __m128d EFN = FNB, EFS = NBS, EM = NBM;
    if (p.total) {
      EFN = _mm_add_pd(EFN, _mm_add_pd(_mm_mul_pd(CFX, NX), _mm_mul_pd(CFY, NY)));
      EFS = _mm_add_pd(EFS, _mm_sub_pd(_mm_mul_pd(CFY, NX), _mm_mul_pd(CFX, NY)));
      EM = _mm_add_pd(EM, MR);
    }
    alignas(16) double efn[2], efs[2], em[2], rc[2];
    _mm_store_pd(efn, EFN);
    _mm_store_pd(efs, EFS);
    _mm_store_pd(em, EM);
    _mm_store_pd(rc, RC);
    if (LITHODEM_UNLIKELY(envelope.mode_of(efn[0], efs[0], em[0], rc[0]) != failure_mode::none ||
                          envelope.mode_of(efn[1], efs[1], em[1], rc[1]) != failure_mode::none)) {
      // A bond breaks: the scalar path records the event in bond order.
      touching += static_cast<std::size_t>(scalar_bond(b));
      touching += static_cast<std::size_t>(scalar_bond(b + 1));
      continue;
    }

    // Commit: the contact part's next state (where the bond has a contact entry), the bond's.
    alignas(16) double s_out[2], m_out[2], bs_out[2], bm_out[2];
    _mm_store_pd(s_out, S);
    _mm_store_pd(m_out, MR);
    _mm_store_pd(bs_out, NBS);
    _mm_store_pd(bm_out, NBM);
    if (c0 != none) {
      cs[c0].shear = s_out[0];
      cs[c0].rolling = m_out[0];
    }
    if (c1 != none) {
      cs[c1].shear = s_out[1];
      cs[c1].rolling = m_out[1];
    }
    bs[b].shear = bs_out[0];
    bs[b].moment = bm_out[0];
    bs[b + 1].shear = bs_out[1];
    bs[b + 1].moment = bm_out[1];

    // Total action on j: (contact force + F_n^b n) + F_s^b t, moment M_c + M_b.
    const __m128d FX = _mm_sub_pd(_mm_add_pd(CFX, _mm_mul_pd(FNB, NX)), _mm_mul_pd(NBS, NY));
    const __m128d FY = _mm_add_pd(_mm_add_pd(CFY, _mm_mul_pd(FNB, NY)), _mm_mul_pd(NBS, NX));
    const __m128d M = _mm_add_pd(MR, NBM);
    const __m128d C = _mm_sub_pd(_mm_mul_pd(NX, FY), _mm_mul_pd(NY, FX));  // n x F
    alignas(16) double ti[2], tj[2];
    _mm_store_pd(ti, _mm_add_pd(_mm_mul_pd(LI, C), M));  // l_i c + M
    _mm_store_pd(tj, _mm_sub_pd(M, _mm_mul_pd(LJ, C)));  // M - l_j c
    if constexpr (Mixed) {
      if (LITHODEM_UNLIKELY((a.shared[i0] | a.shared[j0] | a.shared[i1] | a.shared[j1]) != 0)) {
        // T_i -= l_i c + M is recorded as +(-(l_i c + M)) (the same bits).
        const __m128d TI = _mm_load_pd(ti);
        detail::store_pair_records(a.rec, b, FX, FY, _mm_xor_pd(_mm_set1_pd(-0.0), TI),
                                   _mm_load_pd(tj));
        alignas(16) double fx[2], fy[2];
        _mm_store_pd(fx, FX);
        _mm_store_pd(fy, FY);
        const std::uint32_t ii[2] = {i0, i1}, jj[2] = {j0, j1};
        for (int l = 0; l < 2; ++l) {
          if (!a.shared[jj[l]]) {
            F[jj[l]] += Eigen::Vector2d(fx[l], fy[l]);
            T[jj[l]] += tj[l];
          }
          if (!a.shared[ii[l]]) {
            F[ii[l]] -= Eigen::Vector2d(fx[l], fy[l]);
            T[ii[l]] -= ti[l];
          }
        }
        touching += 2;
        continue;
      }
    }
    detail::add_pair_force(F, i0, j0, _mm_unpacklo_pd(FX, FY));
    T[i0] -= ti[0];
    T[j0] += tj[0];
    detail::add_pair_force(F, i1, j1, _mm_unpackhi_pd(FX, FY));
    T[i1] -= ti[1];
    T[j1] += tj[1];
    touching += 2;
  }
  if (b < end) touching += static_cast<std::size_t>(scalar_bond(b));
  return touching;
}

/// The bond kernel of jiang_bond_law<space<2, double>, Shape, Interaction> (its member
/// bond_kernel): the laws' parameters for the step from the law and its contact part; the
/// engine's batch goes to jiang_bonds_2d as it is.
struct jiang_bonds_2d_kernel {
  /// A contact part with dashpots stays on the scalar path.
  template <class Law>
  static bool applies(const Law& law) noexcept {
    return !law.contact_law().damped();
  }
  template <bool Mixed, class Law, class ScalarBond>
  LITHODEM_ALWAYS_INLINE static std::size_t evaluate(
      const Law& law,
      const kernel::bond_batch<space<2, double>, typename Law::contact_state,
                               typename Law::bond_state>& b,
      std::size_t begin, std::size_t end, ScalarBond&& scalar_bond) {
    const auto& cl = law.contact_law();
    jiang_bonds_2d_params p;
    p.kn = cl.params().kn;
    p.ks_dt = cl.params().ks * b.dt;  // the contact part forms (k_s dt) v_s
    p.mu = cl.params().friction;
    p.beta = cl.params().rolling_coefficient;
    p.kr_per_r2 = cl.rolling_stiffness_per_r2();
    p.limit_factor = cl.rolling_limit_factor();
    p.kn_b = law.bond_normal_stiffness();
    p.ks_b = law.bond_shear_stiffness();
    p.kr_b_per_r2 = law.bond_rolling_stiffness_per_r2();
    p.total = law.envelope_on_total();
    return jiang_bonds_2d<Mixed>(b, p, law.envelope(), begin, end, scalar_bond);
  }
};

#else

using jiang_bonds_2d_kernel = kernel::none;

#endif  // LITHODEM_HAS_SSE2

}  // namespace lithodem::contact::simd

#endif
