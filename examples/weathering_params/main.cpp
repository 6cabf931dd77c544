// weathering_params: the Jiang bond parameters of a weathered rock from the analytic weathering
// chain of the seed paper (Eqs. (1)-(14); docs/weathering.md).
//
//   weathering_params --rock basalt|rhyolite --time T [--coefficients paper|FILE] [--E0 GPa]
//                     [--allow-rt-rc-extrapolation]
//
// Prints one JSON object in SI (the key names carry the units). FILE is a coefficient set of
// Eqs. (5)-(10), either JSON (an object with the keys of lithodem::weathering::coefficient_fields
// plus "name") or the library's key = value text (coefficient_file.hpp). Out-of-range input
// (a flag, a time outside the chain's range, a coefficient file that cannot be read or is
// refused) ends with exit status 2 and an error naming it on stderr, nothing on stdout
// (docs/reliability.md). A Rt/Rc outside the range the set's Eq. (9) was fitted on is refused
// (exit 2) unless --allow-rt-rc-extrapolation, which records the warning in the JSON
// ("domain_warning"; docs/weathering.md, "Domain guard").
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "coefficient_json.hpp"
#include "lithodem_include.hpp"
#include "program.hpp"
#include "program_checks.hpp"

namespace lw = lithodem::weathering;
namespace units = lithodem::units;

namespace {

lw::macro_micro_coefficients load(const std::string& spec) {
  if (spec == "paper") return lw::paper::coefficients();
  program::check_input_file("--coefficients", spec);
  std::ifstream in(spec);
  if (!in) throw lithodem::io_error("cannot open coefficient file '" + spec + "'");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '{')
    return examples::coefficients_from_json(text, spec);
  return lw::parse_coefficients(text, spec);
}

int run(const std::string& rock_name, double time_ka, const std::string& coeff_spec,
        const double* E0_GPa, bool allow_extrapolation) {
  lithodem::check::finite("--time (ka)", time_ka);
  lw::unweathered_rock rock;
  if (rock_name == "basalt") {
    rock = lw::basalt_unweathered();  // Table 2, BW0
  } else {
    rock = lw::rhyolite_unweathered();  // Table 1 maxima, E0 from BW0's modulus ratio
  }
  if (E0_GPa) {
    lithodem::check::positive("--E0 (GPa)", *E0_GPa);
    rock.E0 = units::from_GPa(*E0_GPa);
  }
  const lw::macro_micro_coefficients coeffs = load(coeff_spec);
  const lw::weathering_chain chain(lw::paper::macro_laws(), lw::macro_micro_relations(coeffs), rock,
                                   {},
                                   allow_extrapolation ? lw::strength_ratio_domain::warn
                                                       : lw::strength_ratio_domain::refuse);
  const double t = units::from_ka(time_ka);
  const lw::jiang_micro_parameters m = chain.micro(t);
  const lw::macro_properties macro = chain.macro(t);
  const lw::macro_properties back = chain.macro_from_micro(m);
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  const double round_trip =
      std::max({rel(back.E, macro.E), rel(back.nu, macro.nu), rel(back.sigma_c, macro.sigma_c),
                rel(back.sigma_t, macro.sigma_t)});

  nlohmann::ordered_json j;
  j["rock"] = rock_name;
  j["coefficients"] = coeffs.name;
  j["time_ka"] = time_ka;
  j["ks_over_kn"] = m.ks_over_kn();
  j["kn_N_per_m"] = m.kn;
  j["ks_N_per_m"] = m.ks;
  j["Rt_N"] = m.rt;
  j["Rc_N"] = m.rc;
  j["Rt_over_Rc"] = m.rt_over_rc();
  j["density_kg_per_m3"] = m.density;
  j["mu_p"] = m.mu_p;
  j["beta_p"] = m.beta_p;
  j["mu_b"] = m.mu_b;
  j["beta_b"] = m.beta_b;
  j["E_Pa"] = macro.E;
  j["nu"] = macro.nu;
  j["sigma_c_Pa"] = macro.sigma_c;
  j["sigma_t_Pa"] = macro.sigma_t;
  j["E0_Pa"] = rock.E0;
  j["sigma_c0_Pa"] = rock.sigma_c0;
  j["sigma_t0_Pa"] = rock.sigma_t0;
  j["d50_m"] = coeffs.d50;
  j["thickness_m"] = units::unit_thickness;
  j["supported_time_ka"] = {units::to_ka(chain.supported_range().lo),
                            units::to_ka(chain.supported_range().hi)};
  j["round_trip_max_relative_error"] = round_trip;
  // The Rt/Rc range Eq. (9) was fitted on (null: the set does not record it) and the chain's
  // note at t: empty inside the range; the warning when extrapolated or the range is unknown.
  if (coeffs.has_strength_ratio_range())
    j["Rt_over_Rc_fitted_range"] = {coeffs.strength_ratio_min, coeffs.strength_ratio_max};
  else j["Rt_over_Rc_fitted_range"] = nullptr;
  const std::string warning = chain.domain_warning(t);
  j["domain_warning"] = warning;
  if (coeffs.has_strength_ratio_range() && !warning.empty())
    std::cerr << "weathering_params: " << warning << "\n";
  std::cout << j.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Jiang bond parameters of a weathered rock (seed paper, Eqs. (1)-(14)); SI JSON"};
  std::string rock;
  double time_ka = 0.0;
  std::string coefficients = "paper";
  double E0_GPa = 0.0;
  bool allow_extrapolation = false;
  app.add_option("--rock", rock, "basalt (Table 2, BW0) or rhyolite (Table 1)")
      ->required()
      ->check(CLI::IsMember({"basalt", "rhyolite"}));
  app.add_option("--time", time_ka, "weathering time (ka)")->required();
  app.add_option("--coefficients", coefficients,
                 "macro-micro coefficient set: 'paper' or a file (JSON or key = value)");
  auto* e0 = app.add_option("--E0", E0_GPa,
                            "unweathered modulus (GPa); default 46.51 (basalt), 4.124 (rhyolite)");
  app.add_flag("--allow-rt-rc-extrapolation", allow_extrapolation,
               "accept Rt/Rc outside the range the set's Eq. (9) was fitted on, with a warning "
               "in the output (default: refuse)");
  program::add_version(app, "weathering_params");
  return program::run_main("weathering_params", app, argc, argv, [&] {
    try {
      return run(rock, time_ka, coefficients, e0->count() ? &E0_GPa : nullptr, allow_extrapolation);
    } catch (const lithodem::error& e) {
      // Every value here comes from the command line or the coefficient file: a value the
      // chain refuses is a usage error (status 2), named in the message.
      throw program::usage_error(e.what());
    }
  });
}
