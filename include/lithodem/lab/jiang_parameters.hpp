/// \file jiang_parameters.hpp
/// \brief From the weathering chain's micro-parameters (weathering/jiang_micro_parameters.hpp)
/// to the parameters of the Jiang bond law (contact/jiang_bond.hpp): the adapter the
/// weathering module leaves to its users.
///
/// The mapping (docs/contact-laws.md, "Using the weathering paper's micro-parameters"):
///   kn, ks             <- k_n, k_s (Eqs. 12-13), N/m per unit thickness
///   tensile_strength   <- R_t (Eq. 11), N
///   compressive_strength <- R_c = R_t / (R_t/R_c) (Eq. 14), N
///   friction, rolling_coefficient, bond_friction, bond_rolling_coefficient
///                      <- mu_p, beta_p, mu_b, beta_b (Table 3)
/// The bond springs get k_n^b = bond_stiffness_ratio k_n and k_s^b = bond_stiffness_ratio k_s
/// (default 1: cement as stiff as the grain contact, the law's default). The density
/// (Table 3) is a property of the particles, not of the law: it goes to the sample
/// generation (undercompaction_params::density).
#ifndef LITHODEM_LAB_JIANG_PARAMETERS_HPP
#define LITHODEM_LAB_JIANG_PARAMETERS_HPP

#include <lithodem/contact/jiang_bond.hpp>
#include <lithodem/core/error.hpp>
#include <lithodem/weathering/datasets.hpp>
#include <lithodem/weathering/jiang_micro_parameters.hpp>
#include <lithodem/weathering/micro_laws.hpp>

namespace lithodem::lab {

/// The Jiang bond parameters for the micro-parameters \p m (see the file comment).
/// \throws invalid_parameter if a value is out of the law's range (e.g. R_c <= R_t).
inline contact::jiang_bond_params jiang_bond_params_from(
    const weathering::jiang_micro_parameters& m, double bond_stiffness_ratio = 1.0) {
  check::positive("jiang_parameters.bond_stiffness_ratio", bond_stiffness_ratio);
  contact::jiang_bond_params p;
  p.kn = m.kn;
  p.ks = m.ks;
  p.friction = m.mu_p;
  p.rolling_coefficient = m.beta_p;
  p.bond_normal_stiffness_ratio = bond_stiffness_ratio;
  p.bond_shear_stiffness_ratio = bond_stiffness_ratio;
  p.tensile_strength = m.rt;
  p.compressive_strength = m.rc;
  p.bond_friction = m.mu_b;
  p.bond_rolling_coefficient = m.beta_b;
  const contact::jiang_bond_law<dim2> check_law(p);  // validates every field, naming it
  (void)check_law;
  return p;
}

/// The weathering paper's basalt (Table 2, BW0 as the unweathered state) at weathering time
/// \p t (s) through the paper's chain, Eqs. (11)-(14) with Table 3.
/// \throws out_of_range_error outside the chain's supported range.
inline weathering::jiang_micro_parameters paper_basalt_micro(double t = 0.0) {
  return weathering::paper_chain(weathering::basalt_unweathered()).micro(t);
}

}  // namespace lithodem::lab

#endif
