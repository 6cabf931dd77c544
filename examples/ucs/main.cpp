// ucs: the uniaxial compression test of the weathering paper (sections 3.2, 4.1, 4.3) on a
// bonded rock sample. The sample is prepared (multilayer under-compaction, consolidation under
// 529 kPa, bonding; or loaded with --load-sample), its lateral walls are removed, and the
// platens compress it at a controlled strain rate until the stress has dropped after the peak.
// The program prints E, nu and the strength, and writes into --out:
//   curve.csv         the record: strains, stresses, bonds broken by mode (Fig. 15)
//   summary.json      E_Pa, nu, peak_stress_Pa, strain_at_peak, broken bonds by mode, checks
//   bond_breaks.csv   every bond breakage (step, time, ids, position, mode, energy)
//   failure.svg       post-failure sample, bond network, failed bonds by mode (Fig. 16), and
//                     the three panels as sample.svg, bond_network.svg, failed_bonds.svg
//   vtk/              particles, contacts and walls snapshots with .pvd series (ParaView)
// tools/plot_stress_strain.py OUT draws the curves (OUT/stress_strain.png).
//
//     ucs --particles 400 --out ucs_small          (about a minute)
//     ucs --particles 10000 --strain-rate 1 --out ucs_paper   (the paper's sample;
//     docs/performance.md) ucs --weathering-time 12 --out ucs_12ka      (the basalt weathered for
//     12 ka)
//
// The micro-parameters come from the weathering chain of --rock (basalt or rhyolite) at
// --weathering-time (Eqs. 1-14, Table 3) with the coefficient set of --coefficients (default:
// lithodem's calibrated set for the rock at the nearest sample size; docs/lab-tests.md);
// every one can be overridden. Options can also come from --config FILE; the run writes
// OUT/config.toml, which repeats it.
#include "lithodem_include.hpp"

#include "lab_example.hpp"
#include "program.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  using namespace lithodem;
  lab_example::options o;
  o.out = "ucs_out";
  lab::compression_params cp;
  CLI::App app{"ucs: uniaxial compression test of a bonded rock sample (Jiang bond, lithodem " +
               std::string(version_string) + ")"};
  lab_example::add_options(app, o);
  lab_example::add_loading_options(app, cp, 1e-5, 1e-8);
  app.add_option("--seating-stress", cp.seating_stress,
                 "platen stress while the released sample comes to rest (Pa)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  lab_example::add_fit_options(app, cp);
  program::add_version(app, "ucs");

  return program::run_main("ucs", app, argc, argv, [&] {
    lab_example::choose_coefficients(o, cp.strain_rate, false);
    lab_example::check_files(o);
    return lab_example::with_law(o, [&]<class Law>() {
      using scene = lab_example::scene<Law>;
      scene sim(lab_example::law_of(o), damping::local{o.alpha});
      sim.set_threads(o.threads);
      double prep_s = 0;
      const auto t0 = std::chrono::steady_clock::now();
      using test_type = lab::uniaxial_compression<scene>;
      auto test = lab_example::resume_or_set_up<test_type>(sim, o, prep_s, [&] {
        std::cout << "uniaxial compression: lateral walls removed, seating the sample\n"
                  << std::flush;
        return test_type(sim, lab::sample_walls(sim), cp);
      });
      const auto& su = test.setup();
      std::cout << "loading at " << su.strain_rate << " /s: platens at " << su.end_velocity
                << " m/s each, dt = " << su.time_step << " s, " << test.bonds_at_start()
                << " bonds, sample " << units::to_mm(su.width) << " mm x "
                << units::to_mm(su.length) << " mm"
                << (su.at_rest ? "" : " (seating did not reach rest)") << '\n';
      lab_example::run_and_report(sim, test, o, io::vtk_series_options{},
                                  "uniaxial compressive strength", t0, prep_s);
      return 0;
    });
  });
}
