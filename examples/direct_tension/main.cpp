// direct_tension: the direct tension test of the weathering paper (Fig. 8b) on a bonded rock
// sample. The sample is prepared (multilayer under-compaction, consolidation under 529 kPa,
// bonding; or loaded with --load-sample), its walls are removed, particles are cut away from
// two notch polygons to narrow its middle (a dog-bone), and the gripped end bands are pulled
// apart at a controlled strain rate until the specimen fails. The program prints E, nu and the
// tensile strength, and writes into --out the same files as examples/ucs (curve.csv,
// summary.json, bond_breaks.csv, failure.svg and its panels, vtk/, config.toml) plus
// specimen.svg, the specimen before loading with its grips.
//
//     direct_tension --particles 400 --out dt_small
//     direct_tension --neck-width 1 --out dt_rect       (no notch: a rectangular specimen)
//     direct_tension --load-sample paper.ckpt --strain-rate 1 --out dt_paper (docs/performance.md)
//
// The stress is the grip force over the narrowest (neck) width; the axial strain is the grip
// separation over the free length between the grips.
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
  o.out = "direct_tension_out";
  lab::tension_params tp;
  lab::dog_bone_params shape;
  CLI::App app{"direct_tension: direct tension test of a dog-bone specimen cut from a bonded rock "
               "sample (Jiang bond, "
               "lithodem " +
               std::string(version_string) + ")"};
  lab_example::add_options(app, o);
  lab_example::add_loading_options(app, tp, 1e-6, 1e-9);
  lab_example::add_fit_options(app, tp);
  app.add_option("--neck-width", shape.neck_width,
                 "width of the narrowed middle / sample width (1: no notch)")
      ->check(CLI::Range(0.05, 1.0))
      ->capture_default_str();
  app.add_option("--neck-length", shape.neck_length, "length of the straight neck / sample height")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
  app.add_option("--taper-length", shape.taper_length, "length of each taper / sample height")
      ->check(CLI::Range(0.0, 0.45))
      ->capture_default_str();
  app.add_option("--grip-length", shape.grip_length,
                 "height of each gripped end band / sample height")
      ->check(CLI::Range(0.01, 0.45))
      ->capture_default_str();
  program::add_version(app, "direct_tension");

  return program::run_main("direct_tension", app, argc, argv, [&] {
    lab_example::choose_coefficients(o, tp.strain_rate, true);
    lab_example::check_files(o, {"specimen.svg"});
    return lab_example::with_law(o, [&]<class Law>() {
      using scene = lab_example::scene<Law>;
      scene sim(lab_example::law_of(o), damping::local{o.alpha});
      sim.set_threads(o.threads);
      double prep_s = 0;
      const auto t0 = std::chrono::steady_clock::now();
      using test_type = lab::direct_tension<scene>;
      auto test = lab_example::resume_or_set_up<test_type>(sim, o, prep_s, [&] {
        const sample::box_walls walls = lab::sample_walls(sim);
        const box<dim2> region = lab::sample_region(sim, walls);
        const lab::tension_specimen spec = lab::make_tension_specimen(sim, region, shape);
        std::cout << "specimen: " << spec.removed_by_cut << " particles cut, "
                  << spec.removed_unbonded << " loose ones removed, neck "
                  << units::to_mm(spec.neck_width) << " mm wide, grips of "
                  << spec.bottom_grip.size() << " and " << spec.top_grip.size() << " particles\n";
        std::vector<particle_id> grips = spec.bottom_grip;
        grips.insert(grips.end(), spec.top_grip.begin(), spec.top_grip.end());
        lab::write_specimen_svg(sim, std::filesystem::path(o.out) / "specimen.svg", grips,
                                "direct tension specimen (grips in blue)");
        std::cout << "direct tension: releasing the specimen\n" << std::flush;
        return test_type(sim, spec, tp);
      });
      const auto& su = test.setup();
      std::cout << "loading at " << su.strain_rate << " /s: grips at " << su.end_velocity
                << " m/s each, dt = " << su.time_step << " s, " << test.bonds_at_start()
                << " bonds, neck " << units::to_mm(su.width) << " mm, free length "
                << units::to_mm(su.length) << " mm"
                << (su.at_rest ? "" : " (release did not reach rest)") << '\n';
      io::vtk_series_options vo;
      vo.walls = false;
      lab_example::run_and_report(sim, test, o, vo, "tensile strength", t0, prep_s);
      return 0;
    });
  });
}
