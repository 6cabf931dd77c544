// The laboratory-test building blocks on constructed inputs (lab/): the evaluation of a
// record (E and nu from the initial linear part, peak, stop rule, force balance, inertial
// number), the CSV of a record, the state archive, the notch polygons and the cut, the grips,
// the particle gauges, the weathering-to-law mapping and the SVG pictures.
#include <doctest/doctest.h>

#include <lithodem/lithodem.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

using namespace lithodem;

namespace {

std::filesystem::path out(const std::string& name) {
  return std::filesystem::path(LITHODEM_TEST_OUTPUT_DIR) / ("lab_unit_" + name);
}

// A record with a straight pre-peak branch of slope E up to the peak at strain ep, a lateral
// strain -nu x axial, a gauge strain 0.8 x axial (the sample's middle strains less than the
// platen distance), then a linear drop.
std::vector<lab::test_record> synthetic(double E, double nu, double ep, std::size_t n_pre,
                                        std::size_t n_post, double drop_to) {
  std::vector<lab::test_record> r;
  const double de = ep / static_cast<double>(n_pre);
  for (std::size_t k = 0; k <= n_pre + n_post; ++k) {
    lab::test_record x;
    x.step = 100 * k;
    x.time = 1e-6 * static_cast<double>(k);
    x.axial_strain = de * static_cast<double>(k);
    x.gauge_strain = 0.8 * x.axial_strain;
    x.lateral_strain = -nu * x.axial_strain;
    if (k <= n_pre) {
      x.axial_stress = E * x.axial_strain;
    } else {
      const double f = static_cast<double>(k - n_pre) / static_cast<double>(n_post);
      x.axial_stress = E * ep * (1.0 - (1.0 - drop_to) * f);
    }
    x.stress_bottom = 1.01 * x.axial_stress;
    x.stress_top = 0.99 * x.axial_stress;
    x.broken_tension = k;
    x.broken_shear = k / 2;
    r.push_back(x);
  }
  return r;
}

// A hexagonal block of touching discs of radius r (nx per row, ny rows), lower left at 0.
template <class Sim>
void hex_block(Sim& sim, std::size_t nx, std::size_t ny, double r) {
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i)
      sim.add_particle(dim2::vec(r + 2 * r * static_cast<double>(i) + (j % 2 ? r : 0.0),
                                 r + std::sqrt(3.0) * r * static_cast<double>(j)),
                       r, 2700.0);
}

using loose_scene = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet,
                               damping::none, boundary::no_walls>;
using bonded_scene = simulation<dim2, detect::cell_grid, contact::jiang_bond<>,
                                integrate::velocity_verlet, damping::local>;

}  // namespace

TEST_CASE("fit_line recovers a line exactly and refuses degenerate input") {
  const std::vector<double> x{0, 1, 2, 3}, y{1, 3, 5, 7};
  const auto f = lab::fit_line(x, y);
  CHECK(f.slope == doctest::Approx(2.0).epsilon(1e-14));
  CHECK(f.intercept == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(f.r_squared == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(f.points == 4);
  // Scatter lowers r^2 below 1 and keeps the least-squares slope.
  const auto g = lab::fit_line({0, 1, 2, 3}, {0, 1.1, 1.9, 3.0});
  CHECK(g.slope == doctest::Approx(0.98).epsilon(1e-12));
  CHECK(g.r_squared < 1.0);
  CHECK_THROWS_AS(lab::fit_line({1}, {1}), invalid_parameter);
  CHECK_THROWS_AS(lab::fit_line({1, 2}, {1}), invalid_parameter);
  CHECK_THROWS_WITH_AS(lab::fit_line({2, 2, 2}, {1, 2, 3}), doctest::Contains("x spread"),
                       invalid_parameter);
}

TEST_CASE("E and nu come from the records between 10 % and 50 % of the peak") {
  // 45 records up to the peak (no window bound falls on a record), then a drop to 40 %
  // whose last records pass through the window again.
  const double E = 50e9, nu = 0.2, ep = 0.004;
  const auto r = synthetic(E, nu, ep, 45, 25, 0.4);
  const lab::peak_point p = lab::find_peak(r);
  CHECK(p.index == 45);
  CHECK(p.stress == doctest::Approx(E * ep).epsilon(1e-14));
  CHECK(p.strain == doctest::Approx(ep).epsilon(1e-14));
  REQUIRE(r.back().axial_stress < 0.5 * p.stress);
  const lab::elastic_fit f = lab::fit_elastic(r);
  // Exact: only the straight pre-peak branch entered the fit, not the post-peak records.
  CHECK(f.E == doctest::Approx(E).epsilon(1e-12));
  CHECK(f.nu == doctest::Approx(nu).epsilon(1e-12));
  CHECK(f.E_gauge == doctest::Approx(E / 0.8).epsilon(1e-12));
  CHECK(f.nu_gauge == doctest::Approx(nu / 0.8).epsilon(1e-12));
  CHECK(f.r_squared == doctest::Approx(1.0).epsilon(1e-12));
  // Records 5..22 of 45 have stresses of 10 %..50 % of the peak (4.5 and 22.5 of 45).
  CHECK(f.first == 5);
  CHECK(f.last == 22);
  CHECK(f.points == 18);
  CHECK(f.stress_low >= 0.1 * p.stress);
  CHECK(f.stress_high <= 0.5 * p.stress);
  // Another window: 25 %..45 %, records 12..20.
  const lab::elastic_fit f2 = lab::fit_elastic(r, lab::fit_range{0.25, 0.45});
  CHECK(f2.first == 12);
  CHECK(f2.last == 20);
  // Too few records in the window, and a bad window.
  const auto coarse = synthetic(E, nu, ep, 3, 2, 0.4);
  CHECK_THROWS_WITH_AS(lab::fit_elastic(coarse), doctest::Contains("fit window"),
                       invalid_parameter);
  CHECK_THROWS_WITH_AS(lab::fit_elastic(r, lab::fit_range{0.5, 0.4}),
                       doctest::Contains("fit_range.low"), invalid_parameter);
  CHECK_THROWS_AS(lab::find_peak({}), invalid_parameter);
}

TEST_CASE("the stop rule fires after the post-peak drop, not on an early transient") {
  lab::stop_rule rule;  // 70 %, peak not among the first 10 records, max strain 0.02
  const auto r = synthetic(50e9, 0.2, 0.004, 45, 25, 0.4);
  // Walk through the record as a test would.
  std::size_t fired = 0;
  for (std::size_t n = 1; n <= r.size(); ++n) {
    const std::vector<lab::test_record> part(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(n));
    if (lab::check_stop(part, rule) != lab::stop_reason::running) {
      fired = n - 1;
      CHECK(lab::check_stop(part, rule) == lab::stop_reason::post_peak_drop);
      break;
    }
  }
  // The stress 1 - 0.6 f of the peak falls below 70 % for f > 1/2: record 45 + 13.
  CHECK(fired == 58);
  // An early spike (record 3) followed by a dip is not a failure.
  std::vector<lab::test_record> early = r;
  early[3].axial_stress = 1e12;
  const std::vector<lab::test_record> head(early.begin(), early.begin() + 6);
  CHECK(lab::check_stop(head, rule) == lab::stop_reason::running);
  // Max strain: record 12 is the first at or beyond 1e-3.
  lab::stop_rule tight = rule;
  tight.max_strain = 0.001;
  const std::vector<lab::test_record> first12(r.begin(), r.begin() + 12),
      first13(r.begin(), r.begin() + 13);
  CHECK(lab::check_stop(first12, tight) == lab::stop_reason::running);
  CHECK(lab::check_stop(first13, tight) == lab::stop_reason::max_strain);
  CHECK(std::string(lab::to_string(lab::stop_reason::post_peak_drop)) == "post_peak_drop");
  lab::stop_rule bad = rule;
  bad.post_peak_fraction = 1.0;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("post_peak_fraction"), invalid_parameter);
}

TEST_CASE("summary: force balance, inertial number, failures") {
  const auto r = synthetic(50e9, 0.2, 0.004, 45, 25, 0.4);
  // The two ends differ by 2 % of their mean everywhere.
  CHECK(lab::max_force_imbalance(r) == doctest::Approx(0.02).epsilon(1e-12));
  // I = eps_dot d sqrt(rho / p).
  CHECK(lab::inertial_number(2.0, 1e-3, 2700, 1e6) ==
        doctest::Approx(2.0 * 1e-3 * std::sqrt(2700 / 1e6)).epsilon(1e-14));
  CHECK(std::isinf(lab::inertial_number(1.0, 1e-3, 2700, 0.0)));
  const lab::test_summary s =
      lab::summarize(r, {}, {}, 5.0, 1.3e-3, 2700, 1000, lab::stop_reason::post_peak_drop);
  CHECK(s.elastic_ok);
  CHECK(s.peak.index == 45);
  CHECK(s.force_imbalance == doctest::Approx(0.02).epsilon(1e-12));
  CHECK(s.inertial_number ==
        doctest::Approx(5.0 * 1.3e-3 * std::sqrt(2700 / (0.5 * 50e9 * 0.004))).epsilon(1e-12));
  CHECK(s.quasi_static);
  CHECK(s.broken_tension == r.back().broken_tension);
  CHECK(s.broken_shear == r.back().broken_shear);
  CHECK(s.bonds_at_start == 1000);
  lab::quasi_static_limits strict;
  strict.force_imbalance = 0.01;
  CHECK_FALSE(
      lab::summarize(r, {}, strict, 5.0, 1.3e-3, 2700, 1000, lab::stop_reason::post_peak_drop)
          .quasi_static);
  // Too coarse a record: summarised, with elastic_ok false, not thrown.
  CHECK_FALSE(lab::summarize(synthetic(50e9, 0.2, 0.004, 3, 2, 0.4), {}, {}, 5.0, 1.3e-3, 2700, 10,
                             lab::stop_reason::max_strain)
                  .elastic_ok);
}

TEST_CASE("the record CSV reads back bit-identical") {
  const auto r = synthetic(50e9, 0.2, 0.004, 45, 25, 0.4);
  const auto file = out("curve.csv");
  lab::write_records_csv(file, r, 400);
  const io::csv_table t = io::read_csv(file);
  REQUIRE(t.rows() == r.size());
  CHECK(t.columns() == lab::record_csv_columns());
  const auto stress = t.column("axial_stress_Pa"), strain = t.column("axial_strain"),
             rate = t.column("tension_failure_rate");
  const auto sr = t.column("shear_rolling_failure_rate");
  for (std::size_t k = 0; k < r.size(); ++k) {
    CHECK(stress[k] == r[k].axial_stress);
    CHECK(strain[k] == r[k].axial_strain);
    CHECK(rate[k] == static_cast<double>(r[k].broken_tension) / 400.0);
    CHECK(sr[k] == static_cast<double>(r[k].broken_shear + r[k].broken_rolling) / 400.0);
  }
}

namespace {
struct toy_state {
  double a = 0;
  std::uint64_t b = 0;
  std::vector<lab::test_record> records;
  std::vector<particle_id> ids;
  template <class V>
  void visit(V& v) {
    v.value("a", a);
    v.value("b", b);
    v.array("records", records);
    v.array("ids", ids);
  }
};
}  // namespace

TEST_CASE("state archive: exact round trip; wrong, truncated and corrupted files are refused") {
  toy_state s;
  s.a = 1.0 / 3.0;
  s.b = 123456789012345ull;
  s.records = synthetic(50e9, 0.2, 0.004, 10, 5, 0.4);
  s.ids = {3, 1, 4, 1, 5};
  const auto file = out("toy.lab");
  lab::save_state(s, "toy", file);
  toy_state t;
  lab::load_state(t, "toy", file);
  CHECK(t.a == s.a);
  CHECK(t.b == s.b);
  CHECK(t.ids == s.ids);
  REQUIRE(t.records.size() == s.records.size());
  CHECK(std::memcmp(t.records.data(), s.records.data(),
                    s.records.size() * sizeof(lab::test_record)) == 0);
  toy_state u;
  u.a = 7;
  CHECK_THROWS_WITH_AS(lab::load_state(u, "other", file), doctest::Contains("'toy' test"),
                       io_error);
  CHECK(u.a == 7);
  // Truncated.
  std::string bytes;
  {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    bytes = ss.str();
  }
  const auto cut = out("toy_cut.lab");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 40);
  CHECK_THROWS_AS(lab::load_state(u, "toy", cut), io_error);
  // One flipped byte.
  std::string bad = bytes;
  bad[bad.size() / 2] = static_cast<char>(bad[bad.size() / 2] ^ 1);
  const auto flip = out("toy_flip.lab");
  std::ofstream(flip, std::ios::binary) << bad;
  CHECK_THROWS_WITH_AS(lab::load_state(u, "toy", flip), doctest::Contains("hash"), io_error);
  CHECK(u.a == 7);
  CHECK_THROWS_AS(lab::load_state(u, "toy", out("missing.lab")), io_error);
}

TEST_CASE("dog-bone notches: two trapezoids that leave the neck and spare the grips") {
  const box<dim2> region{dim2::vec(0, 0), dim2::vec(0.04, 0.08)};
  const lab::dog_bone_params p;  // neck 0.5 W over 0.2 H, tapers 0.15 H, grips 0.15 H
  const auto notches = lab::dog_bone_notches(region, p);
  REQUIRE(notches.size() == 2);
  // Area of each notch: the trapezoid inside the region, depth d = 0.25 W, plus the strip
  // beyond the side (0.25 W wide, over neck + 2 tapers).
  const double W = 0.04, H = 0.08, d = 0.25 * W, a = 0.2 * H, t = 0.15 * H;
  const double inside = d * a + d * t, beyond = 0.25 * W * (a + 2 * t);
  for (const auto& n : notches)
    CHECK(boost::geometry::area(n) == doctest::Approx(inside + beyond).epsilon(1e-12));
  // No notch for a full-width neck.
  lab::dog_bone_params rect = p;
  rect.neck_width = 1.0;
  CHECK(lab::dog_bone_notches(region, rect).empty());
  // Notches reaching into the grips, and a zero-length cut, are refused.
  lab::dog_bone_params long_cut = p;
  long_cut.neck_length = 0.5;
  CHECK_THROWS_WITH_AS(lab::dog_bone_notches(region, long_cut), doctest::Contains("grip"),
                       invalid_parameter);
  lab::dog_bone_params flat = p;
  flat.neck_length = 0;
  flat.taper_length = 0;
  CHECK_THROWS_AS(lab::dog_bone_notches(region, flat), invalid_parameter);
  CHECK_THROWS_AS(lab::make_polygon({{0, 0}, {1, 1}, {2, 2}}), invalid_parameter);
}

TEST_CASE("cut_particles removes exactly the particles whose centre lies in a notch") {
  loose_scene sim;
  const double r = 5e-4;
  hex_block(sim, 20, 46, r);  // about 2 cm x 4 cm
  const box<dim2> region{dim2::vec(0, 0), dim2::vec(41 * r, (1 + 45 * std::sqrt(3.0)) * r + r)};
  const lab::dog_bone_params p;
  const auto notches = lab::dog_bone_notches(region, p);
  // The notch as inequalities: |y - ym| <= a + t and x beyond the notch's slanted or
  // vertical edge, on either side.
  const double W = region.hi[0] - region.lo[0], H = region.hi[1] - region.lo[1];
  const double ym = 0.5 * H, a = 0.5 * p.neck_length * H, t = p.taper_length * H,
               d = 0.5 * (1 - p.neck_width) * W;
  auto in_notch = [&](const dim2::vec& x) {
    const double dy = std::abs(x[1] - ym);
    if (dy > a + t) return false;
    const double depth = dy <= a ? d : d * (a + t - dy) / t;
    return x[0] <= depth || x[0] >= W - depth;
  };
  std::size_t expected = 0;
  std::vector<particle_id> kept_expected;
  for (std::size_t s = 0; s < sim.particles().size(); ++s) {
    if (in_notch(sim.particles().positions()[s])) ++expected;
    else kept_expected.push_back(sim.particles().ids()[s]);
  }
  REQUIRE(expected > 20);
  CHECK(lab::cut_particles(sim, notches) == expected);
  CHECK(sim.particles().ids() == kept_expected);
}

TEST_CASE("make_tension_specimen: walls go, debris goes, grips are the end bands") {
  bonded_scene sim(contact::jiang_bond_params{}, damping::local{0.7});
  const double r = 5e-4;
  hex_block(sim, 20, 46, r);
  REQUIRE(sim.install_bonds(1e-9) > 0);
  const box<dim2> region{dim2::vec(0, 0), dim2::vec(41 * r, (2 + 45 * std::sqrt(3.0)) * r)};
  sim.add_wall(bonded_scene::wall_type::plane(region.lo, dim2::vec(0, 1)));
  const std::size_t n0 = sim.particles().size();
  const auto spec = lab::make_tension_specimen(sim, region);
  CHECK(sim.walls().empty());
  CHECK(spec.removed_by_cut > 0);
  CHECK(sim.particles().size() == n0 - spec.removed_by_cut - spec.removed_unbonded);
  const double H = region.hi[1] - region.lo[1], W = region.hi[0] - region.lo[0];
  CHECK(spec.neck_width == doctest::Approx(0.5 * W).epsilon(1e-14));
  CHECK(spec.free_length == doctest::Approx(0.7 * H).epsilon(1e-14));
  CHECK(spec.neck_hi - spec.neck_lo == doctest::Approx(0.2 * H).epsilon(1e-12));
  // Every remaining particle carries a bond; the grips are exactly the end bands.
  std::vector<int> bonds(sim.particles().size(), 0);
  for (const auto& k : sim.bonds().keys()) {
    ++bonds[sim.particles().slot_of(k.lo)];
    ++bonds[sim.particles().slot_of(k.hi)];
  }
  for (int b : bonds) CHECK(b > 0);
  std::size_t bottom = 0, top = 0;
  for (std::size_t s = 0; s < sim.particles().size(); ++s) {
    const double y = sim.particles().positions()[s][1];
    bottom += y < 0.15 * H;
    top += y > 0.85 * H;
  }
  CHECK(spec.bottom_grip.size() == bottom);
  CHECK(spec.top_grip.size() == top);
  for (particle_id id : spec.bottom_grip)
    CHECK(sim.particles().positions()[sim.particles().slot_of(id)][1] < 0.15 * H);
}

TEST_CASE("gauges follow their particles: an affine deformation is measured exactly") {
  loose_scene sim;
  const double r = 5e-4;
  hex_block(sim, 12, 24, r);
  const double H = (1 + 23 * std::sqrt(3.0)) * r + r;
  const auto side = lab::side_gauge::select(sim, 0.1 * H, 0.9 * H, 8);
  const auto axial = lab::axial_gauge::select(sim, 0.25 * H, 0.75 * H, r);
  // One left and one right marker per slice; the left ones are on the left edge.
  CHECK(side.left().size() == 8);
  CHECK(side.right().size() == 8);
  for (particle_id id : side.left())
    CHECK(sim.particles().positions()[sim.particles().slot_of(id)][0] < 2.5 * r);
  CHECK(side.initial_width() > 22 * r);
  CHECK(axial.initial_length() == doctest::Approx(0.5 * H).epsilon(0.1));
  // Stretch x by 1e-3 and y by -2e-3 about the origin (radii unchanged).
  const double ex = 1e-3, ey = -2e-3;
  const double centre_span = side.initial_width() - 2 * r;
  for (auto& x : sim.particles().positions()) {
    x[0] *= 1 + ex;
    x[1] *= 1 + ey;
  }
  CHECK(side.extension(sim) ==
        doctest::Approx(ex * centre_span / side.initial_width()).epsilon(1e-9));
  CHECK(axial.extension(sim) == doctest::Approx(ey).epsilon(1e-9));
  // A gauge whose particle was removed cannot measure.
  const particle_id gone = side.left().front();
  sim.remove_particles([&](slot_index s) { return sim.particles().ids()[s] == gone; });
  CHECK_THROWS_WITH_AS(side.width(sim), doctest::Contains("gauge particle was removed"),
                       invalid_parameter);
  CHECK_THROWS_AS(lab::axial_gauge::select(sim, 0.5 * H, 0.4 * H, r), invalid_parameter);
  CHECK_THROWS_AS(lab::side_gauge::select(sim, 10 * H, 11 * H, 4), invalid_parameter);
}

TEST_CASE("the weathering chain's micro-parameters map onto the Jiang bond") {
  const auto m = lab::paper_basalt_micro(0.0);
  // The paper's basalt at t = 0 (docs/weathering.md, "E in GPa, sigma_t in Pa" reading).
  CHECK(m.kn == doctest::Approx(1.051e11).epsilon(1e-3));
  CHECK(m.rt == doctest::Approx(7.966e4).epsilon(1e-3));
  const auto p = lab::jiang_bond_params_from(m);
  CHECK(p.kn == m.kn);
  CHECK(p.ks == m.ks);
  CHECK(p.tensile_strength == m.rt);
  CHECK(p.compressive_strength == m.rc);
  CHECK(p.friction == m.mu_p);
  CHECK(p.rolling_coefficient == m.beta_p);
  CHECK(p.bond_friction == m.mu_b);
  CHECK(p.bond_rolling_coefficient == m.beta_b);
  CHECK(p.bond_normal_stiffness_ratio == 1.0);
  // Weathering lowers stiffness and strength (Eqs. 11, 13).
  const auto w = lab::jiang_bond_params_from(lab::paper_basalt_micro(units::from_ka(12)));
  CHECK(w.kn < p.kn);
  CHECK(w.tensile_strength < p.tensile_strength);
  weathering::jiang_micro_parameters bad = m;
  bad.rc = 0.5 * bad.rt;
  CHECK_THROWS_WITH_AS(lab::jiang_bond_params_from(bad), doctest::Contains("tensile_strength"),
                       invalid_parameter);
  CHECK_THROWS_AS(lab::jiang_bond_params_from(m, 0.0), invalid_parameter);
}

TEST_CASE("paper_sample scales the paper's sample; parameters are checked") {
  const auto p = lab::paper_sample(2500, 3);
  CHECK(p.particles == 2500);
  CHECK(p.seed == 3);
  CHECK(p.width == doctest::Approx(0.5 * 6.9e-2).epsilon(1e-12));
  CHECK(p.height == doctest::Approx(0.5 * 13.8e-2).epsilon(1e-12));
  CHECK_THROWS_AS(lab::paper_sample(10), invalid_parameter);
  lab::compression_params c;
  c.strain_rate = 0;
  CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("compression.strain_rate"),
                       invalid_parameter);
  lab::tension_params t;
  t.record_strain = 1.0;
  CHECK_THROWS_WITH_AS(t.validate(), doctest::Contains("tension.record_strain"), invalid_parameter);
  lab::rock_sample_params rp;
  rp.bond_gap_ratio = -1;
  CHECK_THROWS_WITH_AS(rp.validate(), doctest::Contains("bond_gap_ratio"), invalid_parameter);
  using walled = simulation<dim2, detect::cell_grid, contact::linear, integrate::velocity_verlet>;
  walled w;
  CHECK_THROWS_WITH_AS(lab::sample_walls(w), doctest::Contains("number of walls"),
                       invalid_parameter);
}

TEST_CASE("failure pictures: every particle, intact bond and failed bond is drawn") {
  bonded_scene sim(contact::jiang_bond_params{}, damping::local{0.7});
  const double r = 5e-4;
  hex_block(sim, 6, 6, r);
  const std::size_t bonds = sim.install_bonds(1e-9);
  REQUIRE(bonds > 0);
  // Break the bonds of the top row by pulling it up; they fail in tension.
  const std::size_t first = sim.events().size();
  for (std::size_t s = 0; s < sim.particles().size(); ++s) {
    if (sim.particles().positions()[s][1] > 5 * std::sqrt(3.0) * r) {
      sim.particles().fixities()[s] = fix_all;
      sim.particles().velocities()[s] = dim2::vec(0, 5.0);
    }
    if (sim.particles().positions()[s][1] < 2 * r) sim.particles().fixities()[s] = fix_all;
  }
  sim.set_time_step_from_critical(0.5);
  sim.run(1000);
  const std::size_t broken = sim.events().size() - first;
  REQUIRE(broken > 0);
  auto count = [](const std::filesystem::path& f, const std::string& what) {
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string s = ss.str();
    std::size_t n = 0;
    for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
    CHECK(s.rfind("</svg>") != std::string::npos);
    return n;
  };
  const std::size_t n = sim.particles().size();
  lab::write_sample_svg(sim, out("sample.svg"), first);
  CHECK(count(out("sample.svg"), "<circle") == n);
  lab::write_bond_network_svg(sim, out("bonds.svg"));
  CHECK(count(out("bonds.svg"), "<line") == sim.bond_count());
  lab::write_failed_bonds_svg(sim, out("failed.svg"), first);
  // Outlines, one line per failed bond, four legend lines.
  CHECK(count(out("failed.svg"), "<circle") == n);
  CHECK(count(out("failed.svg"), "<line") == broken + 4);
  CHECK(count(out("failed.svg"), "stroke=\"#d62728\"") >=
        sim.events().count(contact::failure_mode::tension));
  lab::write_failure_figure_svg(sim, out("figure.svg"), first);
  CHECK(count(out("figure.svg"), "<circle") == 2 * n);
  CHECK(count(out("figure.svg"), "<line") == sim.bond_count() + broken + 4);
  lab::picture_options bad;
  bad.panel_width = 0;
  CHECK_THROWS_AS(lab::write_sample_svg(sim, out("bad.svg"), first, bad), invalid_parameter);
  CHECK_THROWS_AS(lab::write_sample_svg(sim, "/nonexistent/dir/x.svg", first), io_error);
}

TEST_CASE("a test whose ends move less per step than the scalar resolves is refused") {
  // Ends at 0.17 m/s (5 /s on a 7 cm sample) with a step of 1e-7 s: 1.7e-8 m per step.
  const double step = 0.17 * 1e-7, x = 0.07;
  CHECK_NOTHROW(lab::check_motion_resolution<double>(step, x, "uniaxial_compression"));
  // float resolves 0.07 m to 8.3e-9 m: the step is 2 resolutions, not 1000.
  CHECK_THROWS_AS(lab::check_motion_resolution<float>(step, x, "uniaxial_compression"),
                  domain_error);
  try {
    lab::check_motion_resolution<float>(step, x, "direct_tension");
  } catch (const domain_error& e) {
    const std::string m = e.what();
    CHECK(m.find("direct_tension") != std::string::npos);
    CHECK(m.find("float") != std::string::npos);
    CHECK(m.find("double space") != std::string::npos);
  }
  // The threshold: 1000 x epsilon x |x|, in either scalar.
  const double res = std::numeric_limits<float>::epsilon() * x;
  CHECK_NOTHROW(lab::check_motion_resolution<float>(1001 * res, x, "t"));
  CHECK_THROWS_AS(lab::check_motion_resolution<float>(999 * res, x, "t"), domain_error);
  CHECK_NOTHROW(
      lab::check_motion_resolution<float>(step, 0.0, "t"));  // at the origin any step is resolved
}
