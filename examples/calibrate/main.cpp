// calibrate: the parametric study of the weathering paper's section 3.3 (Figs. 9-12) with
// lithodem's own sample and tests, and the coefficients of the macro-micro relations
// Eqs. (5)-(10) fitted to it, written as a coefficient file that weathering_params and
// weathering_series accept (--coefficients FILE).
//
//     calibrate [--particles N] [--seed S] [--out DIR] [--quick] [study lists]
//
// Around a base state (the paper's basalt at t = 0: kn, ks/kn, Rt, Rc of Eqs. 11-14, Table 3)
// one bonded sample is prepared and tested with
//   (a) ks/kn varied (uniaxial compression): E/kn and nu against ks/kn, Eqs. (5) and (6)
//       (the paper's Figs. 9 and 10);
//   (b) Rt varied at fixed Rt/Rc (direct tension): sigma_t against Rt, Eq. (7) (Fig. 11);
//   (c) Rt/Rc varied for several ks/kn and Rt (uniaxial compression): sigma_c d50^2/Rt against
//       ln(Rt/Rc), Eqs. (8)-(10) (Fig. 12).
// Writes into DIR: study.csv (every run), coefficients.txt (the fitted set, key = value),
// fit_report.json (coefficients, fit quality, the chain's supported range with the set) and
// calibration.svg (each fit beside the paper's curve, four panels).
#include "lithodem_include.hpp"

#include "../weathering_series/weathering_dem.hpp"
#include "relation_fits.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

namespace {

using namespace weathering_dem;

/// One run of the study.
struct run {
  std::string study;  // "ratio", "tensile", "compressive"
  weathering::jiang_micro_parameters m;
  double E = 0, nu = 0, sigma_c = 0, sigma_t = 0, seconds = 0;
  bool quasi_static = false;
};

}  // namespace

int main(int argc, char** argv) {
  std::size_t particles = 300;
  std::uint64_t seed = 1;
  std::string out = "calibrate_out";
  std::string load_sample;
  std::string name;
  bool quick = false;
  std::vector<double> ratios{0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  std::vector<double> rt_factors{0.5, 0.75, 1.0, 1.25, 1.5};
  // Rt/Rc down to 1e-4: with a lithodem set, Eq. (14) asks for Rt/Rc of about 2e-3 at t = 0
  // and 1e-4 at 12 ka (docs/weathering.md, section 10); the fit must cover what the chain uses.
  std::vector<double> strength_ratios{0.0001, 0.0003, 0.001, 0.003, 0.01, 0.1};
  std::vector<double> sc_ratios{0.5, 0.7};
  std::vector<double> sc_rt_factors{0.6, 1.0};
  CLI::App app{"calibrate: parametric DEM study and fit of the macro-micro relations, Eqs. (5)-(10) (lithodem " +
               std::string(lithodem::version_string) + ")"};
  app.add_option("-n,--particles", particles, "discs of the study's sample")
      ->check(CLI::Range(std::size_t{50}, std::size_t{2000000}))->capture_default_str();
  app.add_option("--seed", seed, "seed of the sample generation")->capture_default_str();
  app.add_option("--out", out, "output folder")->capture_default_str();
  app.add_option("--name", name, "name of the coefficient set (default: lithodem-<N>discs-seed<S>)");
  app.add_option("--load-sample", load_sample, "use this saved sample instead of preparing one")->check(CLI::ExistingFile);
  app.add_flag("--quick", quick, "smoke variant: 100 discs, 3 + 2 + 2 runs");
  app.add_option("--ratios", ratios, "ks/kn of study (a); their range is the calibration range")->delimiter(',')
      ->capture_default_str();
  app.add_option("--rt-factors", rt_factors, "Rt / Rt0 of study (b)")->delimiter(',')->capture_default_str();
  app.add_option("--strength-ratios", strength_ratios, "Rt/Rc of study (c)")->delimiter(',')->capture_default_str();
  app.add_option("--sc-ratios", sc_ratios, "ks/kn of study (c)")->delimiter(',')->capture_default_str();
  app.add_option("--sc-rt-factors", sc_rt_factors, "Rt / Rt0 of study (c)")->delimiter(',')->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (quick) {
    if (app.count("--particles") == 0) particles = 100;
    // ks/kn up to 0.7 only: at 100 discs a ks/kn = 1 sample may fail inside the E window
    // (E 10 GPa, nu 3 in one realisation) and spoil the three-point fit of Eq. (5).
    ratios = {0.4, 0.55, 0.7};
    rt_factors = {0.5, 1.0};
    strength_ratios = {0.03, 0.1};
    sc_ratios = {0.7};
    sc_rt_factors = {1.0};
  }
  if (name.empty()) name = "lithodem-" + std::to_string(particles) + "discs-seed" + std::to_string(seed);

  try {
    const auto t_start = std::chrono::steady_clock::now();
    auto require = [](const std::vector<double>& v, std::size_t n, const char* flag) {
      if (v.size() < n) throw invalid_parameter(std::string(flag) + ": number of values", double(v.size()), ">= " + std::to_string(n));
      for (double x : v) check::positive(flag, x);
    };
    require(ratios, 3, "--ratios");
    require(rt_factors, 1, "--rt-factors");
    require(strength_ratios, 2, "--strength-ratios");
    require(sc_ratios, 1, "--sc-ratios");
    require(sc_rt_factors, 1, "--sc-rt-factors");
    for (double x : strength_ratios)
      if (x >= 1) throw invalid_parameter("--strength-ratios (Rt/Rc)", x, "< 1 (the Jiang bond needs Rc > Rt)");
    fs::create_directories(out);
    const weathering::macro_micro_coefficients paper = weathering::paper::coefficients();
    const double d50 = paper.d50;  // the study's sample has the paper's PSD (lab::paper_sample)
    const weathering::jiang_micro_parameters base = lab::paper_basalt_micro(0.0);
    std::printf("calibration study around the paper's basalt at t = 0: kn = %.4g N/m, ks/kn = %.4f, Rt = %.4g N, "
                "Rt/Rc = %.4g\n",
                base.kn, base.ks_over_kn(), base.rt, base.rt_over_rc());
    fs::path sample = load_sample;
    double prep_s = 0;
    if (sample.empty()) {
      sample = fs::path(out) / "sample.ckpt";
      prep_s = prepare_sample(particles, seed, base, sample, false);
    }
    const std::size_t total =
        ratios.size() + rt_factors.size() + strength_ratios.size() * sc_ratios.size() * sc_rt_factors.size();
    std::vector<run> runs;
    auto report = [&](const run& r) {
      std::printf("[%zu/%zu] %-11s ks/kn = %.3f, Rt = %.4g N, Rt/Rc = %.4g: ", runs.size(), total, r.study.c_str(),
                  r.m.ks_over_kn(), r.m.rt, r.m.rt_over_rc());
      if (r.study == "tensile")
        std::printf("sigma_t = %.4g MPa", units::to_MPa(r.sigma_t));
      else
        std::printf("E = %.4g GPa, nu = %.4f, sigma_c = %.4g MPa", units::to_GPa(r.E), r.nu, units::to_MPa(r.sigma_c));
      std::printf(" (%.1f s%s)\n", r.seconds, r.quasi_static ? "" : ", not quasi-static");
      std::fflush(stdout);
    };
    auto compression = [&](const std::string& study, const weathering::jiang_micro_parameters& m) {
      const test_outcome o = run_compression(sample, m);
      run r{study, m, o.summary.elastic.E, o.summary.elastic.nu, o.summary.peak.stress, 0, o.seconds,
            o.summary.quasi_static && o.summary.elastic_ok};
      runs.push_back(r);
      report(r);
    };
    // (a) ks/kn
    for (double r : ratios) {
      weathering::jiang_micro_parameters m = base;
      m.ks = r * m.kn;
      compression("ratio", m);
    }
    // (b) Rt at fixed Rt/Rc
    for (double f : rt_factors) {
      weathering::jiang_micro_parameters m = base;
      m.rt = f * base.rt;
      m.rc = f * base.rc;
      const test_outcome o = run_tension(sample, m);
      run r{"tensile", m, o.summary.elastic.E, o.summary.elastic.nu, 0, o.summary.peak.stress, o.seconds,
            o.summary.quasi_static};
      runs.push_back(r);
      report(r);
    }
    // (c) Rt/Rc for several ks/kn and Rt
    for (double r : sc_ratios)
      for (double f : sc_rt_factors)
        for (double rho : strength_ratios) {
          weathering::jiang_micro_parameters m = base;
          m.ks = r * m.kn;
          m.rt = f * base.rt;
          m.rc = m.rt / rho;
          compression("compressive", m);
        }

    // Fits.
    std::vector<double> ra, ea, na, rtb, stb, lnc, kc;
    for (const run& r : runs) {
      if (r.study == "ratio") {
        // A 2D Poisson's ratio outside (0, 1), or E <= 0, is no elastic measurement: the
        // sample failed inside the E window (seen with 100 discs at ks/kn 0.9-1). Fitting it
        // would give garbage coefficients; say which run and what to change instead.
        if (!(r.nu > 0 && r.nu < 1) || !(r.E > 0)) {
          std::ostringstream os;
          os << "the ks/kn study run at ks/kn = " << r.m.ks_over_kn() << " gave E = " << units::to_GPa(r.E)
             << " GPa, nu = " << r.nu << ": not an elastic measurement (a 2D nu lies in (0, 1)); the sample "
             << "failed inside the E window. Use more particles, a lower --ratios maximum or a lower strain rate";
          throw std::domain_error(os.str());
        }
        ra.push_back(r.m.ks_over_kn());
        ea.push_back(r.E / r.m.kn);
        na.push_back(r.nu);
      } else if (r.study == "tensile") {
        rtb.push_back(r.m.rt);
        stb.push_back(r.sigma_t);
      } else {
        lnc.push_back(std::log(r.m.rt_over_rc()));
        kc.push_back(r.sigma_c * d50 * d50 / r.m.rt);
      }
    }
    const relation_fits::modulus_fit fe = relation_fits::fit_modulus(ra, ea, d50);
    const relation_fits::poisson_fit fn = relation_fits::fit_poisson(ra, na);
    const relation_fits::tensile_fit ft = relation_fits::fit_tensile(rtb, stb, d50);
    const relation_fits::compressive_fit fc = relation_fits::fit_compressive(lnc, kc);
    weathering::macro_micro_coefficients c;
    c.name = name;
    c.d50 = d50;
    c.modulus_c = fe.c;
    c.modulus_q = fe.q;
    c.modulus_p = fe.p;
    c.poisson_a = fn.a;
    c.poisson_b = fn.b;
    c.poisson_c = fn.c;
    c.tensile_c = ft.c;
    c.compressive_k0 = fc.k0;
    c.compressive_k1 = fc.k1;
    c.ratio_min = *std::min_element(ratios.begin(), ratios.end());
    c.ratio_max = *std::max_element(ratios.begin(), ratios.end());
    c.validate();
    {
      std::ofstream f(fs::path(out) / "coefficients.txt");
      f << "# fitted by examples/calibrate: " << particles << " discs, seed " << seed << ", " << runs.size()
        << " runs\n";
      weathering::write_coefficients(f, c);
    }
    {
      std::ofstream f(fs::path(out) / "study.csv");
      f << "study,ks_over_kn,kn_N_per_m,Rt_N,Rc_N,Rt_over_Rc,E_Pa,nu,sigma_c_Pa,sigma_t_Pa,quasi_static,seconds\n";
      f.precision(10);
      for (const run& r : runs)
        f << r.study << ',' << r.m.ks_over_kn() << ',' << r.m.kn << ',' << r.m.rt << ',' << r.m.rc << ','
          << r.m.rt_over_rc() << ',' << r.E << ',' << r.nu << ',' << r.sigma_c << ',' << r.sigma_t << ','
          << r.quasi_static << ',' << r.seconds << '\n';
    }
    auto qj = [](const relation_fits::quality& q) {
      return nlohmann::json{{"rms", q.rms}, {"rms_relative", q.rms_relative}, {"r_squared", q.r_squared}, {"points", q.points}};
    };
    nlohmann::ordered_json rep;
    rep["name"] = name;
    rep["particles"] = particles;
    rep["seed"] = seed;
    rep["runs"] = runs.size();
    rep["eq5_modulus"] = {{"modulus_c", fe.c}, {"modulus_q", fe.q}, {"modulus_p", fe.p},
                          {"p_at_search_bound", fe.p_at_search_bound}, {"quality_E_over_kn", qj(fe.fit)}};
    rep["eq6_poisson"] = {{"poisson_a", fn.a}, {"poisson_b", fn.b}, {"poisson_c", fn.c},
                          {"c_at_search_bound", fn.c_at_search_bound}, {"quality_nu", qj(fn.fit)}};
    rep["eq7_tensile"] = {{"tensile_c", ft.c}, {"quality_sigma_t_Pa", qj(ft.fit)}};
    rep["eq9_compressive"] = {{"compressive_k0", fc.k0}, {"compressive_k1", fc.k1}, {"quality_k_d50sq", qj(fc.fit)}};
    std::printf("\nfitted coefficient set '%s' (paper's in brackets):\n", name.c_str());
    std::printf("  Eq. (5) c_E = %.4g [%.4g], q_E = %.4g [%.4g], p_E = %.4g [%.4g]; rms %.2f %% of E/kn, R^2 = %.4f%s\n",
                fe.c, paper.modulus_c, fe.q, paper.modulus_q, fe.p, paper.modulus_p, 100 * fe.fit.rms_relative,
                fe.fit.r_squared, fe.p_at_search_bound ? " (p_E at the search bound)" : "");
    std::printf("  Eq. (6) a = %.4g [%.4g], b = %.4g [%.4g], c = %.4g [%.4g]; rms %.4f in nu, R^2 = %.4f%s\n", fn.a,
                paper.poisson_a, fn.b, paper.poisson_b, fn.c, paper.poisson_c, fn.fit.rms, fn.fit.r_squared,
                fn.c_at_search_bound ? " (c at the search bound)" : "");
    std::printf("  Eq. (7) c_t = %.5g [%.5g]; rms %.2f %% of sigma_t, R^2 = %.4f\n", ft.c, paper.tensile_c,
                100 * ft.fit.rms_relative, ft.fit.r_squared);
    std::printf("  Eq. (9) k0 = %.5g [%.5g], k1 = %.5g [%.5g]; rms %.2f %% of sigma_c d50^2/Rt, R^2 = %.4f\n", fc.k0,
                paper.compressive_k0, fc.k1, paper.compressive_k1, 100 * fc.fit.rms_relative, fc.fit.r_squared);
    std::printf("  calibration range ks/kn in [%g, %g]\n", c.ratio_min, c.ratio_max);
    for (const char* rock : {"basalt", "rhyolite"}) {
      const weathering::weathering_chain chain(weathering::paper::macro_laws(), weathering::macro_micro_relations(c),
                                               rock_by_name(rock));
      const auto& sr = chain.supported_range();
      const bool empty = !(sr.hi >= sr.lo);
      rep["supported_time_ka"][rock] = {units::to_ka(sr.lo), units::to_ka(sr.hi)};
      rep["limited_by"][rock] = chain.range_limited_by();
      std::printf("  chain with this set, %s: supported t in [%g, %g] ka (limited by %s)%s\n", rock, units::to_ka(sr.lo),
                  units::to_ka(sr.hi), chain.range_limited_by().c_str(),
                  empty || sr.lo > 0 || sr.hi < units::from_ka(12.0) ? "  -- does not cover [0, 12] ka" : "");
    }
    rep["timing_s"] = {{"preparation", prep_s}, {"total", seconds_since(t_start)}};
    std::ofstream(fs::path(out) / "fit_report.json") << rep.dump(2) << '\n';

    // Figures: each fit beside the paper's curve.
    const relation_fits::modulus_fit pe{paper.modulus_c, paper.modulus_q, paper.modulus_p, d50, false, {}};
    const relation_fits::poisson_fit pn{paper.poisson_a, paper.poisson_b, paper.poisson_c, false, {}};
    auto curve = [](double lo, double hi, auto f, std::string label, const char* color, bool dashed) {
      plot_series s;
      for (int i = 0; i <= 100; ++i) {
        const double x = lo + (hi - lo) * i / 100.0;
        s.x.push_back(x);
        s.y.push_back(f(x));
      }
      s.label = std::move(label);
      s.color = color;
      s.dashed = dashed;
      return s;
    };
    auto points = [](std::vector<double> x, std::vector<double> y, std::string label, const char* color) {
      plot_series s{std::move(x), std::move(y), std::move(label), color, false, true, false};
      return s;
    };
    const double rlo = std::min(c.ratio_min, 0.3), rhi = std::max(c.ratio_max, 0.9);
    std::vector<plot_panel> p(4);
    p[0] = {"(a) Eq. (5): E/kn against ks/kn (Fig. 9)", "ks/kn", "E/kn (-, per m thickness)",
            {points(ra, ea, "DEM (lithodem)", "#d62728"), curve(rlo, rhi, fe, "fit", "#d62728", false),
             curve(rlo, rhi, pe, "paper's Eq. (5)", "#1f77b4", true)}};
    p[1] = {"(b) Eq. (6): nu against ks/kn (Fig. 10)", "ks/kn", "nu",
            {points(ra, na, "DEM (lithodem)", "#d62728"), curve(rlo, rhi, fn, "fit", "#d62728", false),
             curve(rlo, rhi, pn, "paper's Eq. (6)", "#1f77b4", true)}};
    std::vector<double> rtk, stm;
    for (std::size_t i = 0; i < rtb.size(); ++i) rtk.push_back(rtb[i] / 1e3), stm.push_back(units::to_MPa(stb[i]));
    const double rt_hi = *std::max_element(rtb.begin(), rtb.end()) * 1.1;
    p[2] = {"(c) Eq. (7): sigma_t against Rt (Fig. 11)", "Rt (kN)", "sigma_t (MPa)",
            {points(rtk, stm, "DEM (lithodem)", "#d62728"),
             curve(0, rt_hi / 1e3, [&](double x) { return units::to_MPa(ft(x * 1e3)); }, "fit", "#d62728", false),
             curve(0, rt_hi / 1e3, [&](double x) { return units::to_MPa(x * 1e3 / (paper.tensile_c * d50 * d50)); },
                   "paper's Eq. (7)", "#1f77b4", true)}};
    const double llo = *std::min_element(lnc.begin(), lnc.end()), lhi = *std::max_element(lnc.begin(), lnc.end());
    std::vector<plot_series> pc;
    std::size_t k = 0;
    for (double r : sc_ratios)
      for (double f : sc_rt_factors) {
        plot_series s;
        for (const run& x : runs)
          if (x.study == "compressive" && std::abs(x.m.ks_over_kn() - r) < 1e-9 && std::abs(x.m.rt - f * base.rt) < 1e-6 * base.rt) {
            s.x.push_back(std::log(x.m.rt_over_rc()));
            s.y.push_back(x.sigma_c * d50 * d50 / x.m.rt * 1e3);
          }
        char lab[64];
        std::snprintf(lab, sizeof lab, "ks/kn %.2g, Rt x %.2g", r, f);
        s.label = lab;
        s.color = palette(2 + k++);
        s.line = false;
        s.markers = true;
        pc.push_back(s);
      }
    pc.push_back(curve(llo, lhi, [&](double x) { return 1e3 * fc(x); }, "fit", "#d62728", false));
    pc.push_back(curve(llo, lhi, [&](double x) { return 1e3 * (paper.compressive_k0 - paper.compressive_k1 * x); },
                       "paper's Eq. (9)", "#1f77b4", true));
    p[3] = {"(d) Eqs. (8)-(10): sigma_c d50^2/Rt against ln(Rt/Rc) (Fig. 12)", "ln(Rt/Rc)", "sigma_c d50^2/Rt (x 1e-3)", pc};
    write_plot_svg(fs::path(out) / "calibration.svg", p);
    std::printf("time: sample %.1f s, study %.1f s in all\n", prep_s, seconds_since(t_start));
    std::printf("outputs in %s: coefficients.txt fit_report.json study.csv calibration.svg\n", out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::string s = e.what();
    for (char& ch : s)
      if (ch == '\n') ch = ' ';
    std::cerr << "calibrate: error: " << s << '\n';
    return 1;
  }
}
