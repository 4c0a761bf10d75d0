// physics.md section 6, item 8 (coarse-graining exactness: contact and kinetic stress) and the
// static column's base stress.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem/coarse_graining.hpp"
#include "dem/discharge_run.hpp"
#include "dem/fill.hpp"
#include "dem_test_support.hpp"

namespace silo::dem {
namespace {

using testing::GrainInit;
using testing::make_grains;

TEST(SegmentFractions, SumToOneAndLandInTheCellsCrossed) {
  FieldGrid g;
  g.nx = 10;
  g.ny = 10;
  g.x0 = -5;
  g.y0 = 0;
  g.dx = g.dy = 1;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.5, 3.5), v(1.5, 8.5), len(-1.2, 1.2);  // inside
  for (int k = 0; k < 2000; ++k) {
    const double px = u(rng), py = v(rng), qx = px + len(rng), qy = py + len(rng);
    double sum = 0;
    for_each_segment_cell(g, px, py, qx, qy, [&](std::size_t, double f) { sum += f; });
    EXPECT_NEAR(sum, 1.0, 1e-14);
  }
  // A segment along a row from the centre of one cell to the next: half in each.
  std::vector<double> frac(g.size(), 0);
  for_each_segment_cell(g, 0.5, 2.5, 1.5, 2.5, [&](std::size_t c, double f) { frac[c] += f; });
  EXPECT_DOUBLE_EQ(frac[g.index(5, 2)], 0.5);
  EXPECT_DOUBLE_EQ(frac[g.index(6, 2)], 0.5);
}

Case lattice_case(double width, double height) { return testing::lattice_box_case(width, height); }

TEST(SquareLattice, UniformCompressionGivesTheExactStress) {
  // Grains of diameter d = 1 + eps on a square lattice of spacing a = 1 aligned with the cells:
  // every contact carries f = k_n eps, and each cell holds one grain with one horizontal and one
  // vertical contact's worth of branch: sigma_xx = sigma_yy = f a / w^2, sigma_xy = 0.
  const double eps = 1e-3;
  const int nx = 12, ny = 12;
  Case c = lattice_case(nx, ny);
  std::vector<GrainInit> grains;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      grains.push_back({-nx / 2.0 + 0.5 + i, 0.5 + j, 1 + eps});
  SiloSystem s(c, make_grains(grains), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  CoarseSums sums(coarse_graining_grid(c));
  accumulate_snapshot(s, sums);
  const FieldSet f = fields_from_sums(sums);
  const double expected = grain_contact_law(c).kn * eps;
  const FieldGrid& g = f.grid;
  // Interior cells (away from the walls, which push on the outer grains differently).
  for (std::size_t j = 2; j + 2 < g.ny; ++j) {
    for (std::size_t i = 2; i + 2 < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      EXPECT_NEAR(f.at("sigma_c_xx").value[k] / expected, 1.0, 1e-10);
      EXPECT_NEAR(f.at("sigma_c_yy").value[k] / expected, 1.0, 1e-10);
      EXPECT_NEAR(f.at("sigma_c_xy").value[k] / expected, 0.0, 1e-10);
    }
  }
}

TEST(StackedGrains, StressIsTheWeightAboveAndTheBaseCarriesIt) {
  // A vertical stack of N unit grains in a channel exactly one grain wide, at rest: the contact
  // between grains k and k+1 carries the weight of the N - k - 1 grains above, so cell k gets
  // half a branch from each side and sigma_yy = (N - k - 1/2) m g / w; the base force is N m g.
  // The overlaps (N - k) m g / k_n add up to N (N + 1) / 2 * 1e-6 = 7.8e-5 d below the top grain,
  // moving where the branches cross the cell boundaries by that much out of a half branch of 0.5:
  // tolerance 2e-4 relative.
  const int n = 12;
  Case c = lattice_case(1.0, n);
  std::vector<GrainInit> grains;
  for (int k = 0; k < n; ++k) grains.push_back({0.0, 0.5 + k, 1.0});
  SiloSystem s(c, make_grains(grains), 1);
  // The stack is released without overlaps; its slowest compression mode is damped only weakly
  // (the dashpots act on relative velocities: rate ~ eta omega^2 / 2 k_n ~ 0.4 per unit time).
  s.advance(40.0);
  s.advance_and_record(c.dem.dt);
  CoarseSums sums(coarse_graining_grid(c));
  accumulate_snapshot(s, sums);
  const FieldSet f = fields_from_sums(sums);
  const double m = disk_mass(1.0);
  for (int k = 0; k < n; ++k) {
    const double expected = (n - k - 0.5) * m;
    EXPECT_NEAR(f.at("sigma_c_yy").value[static_cast<std::size_t>(k)] / expected, 1.0, 2e-4) << k;
  }
  EXPECT_NEAR(s.wall_loads().base_fy / (n * m), 1.0, 1e-6);
  // Total virial: the cells' sigma_yy times their area equals sum f_y r_y over all contacts.
  double virial = 0, cells = 0;
  const auto& p = s.particles();
  for (const auto& pc : s.pair_contacts()) virial += pc.fy * (p.y[pc.i] - p.y[pc.j]);
  for (const auto& wc : s.wall_contacts()) virial += wc.fy * (p.y[wc.i] - wc.py);
  for (double v : f.at("sigma_c_yy").value) cells += v * f.grid.dx * f.grid.dy;
  EXPECT_NEAR(cells, virial, 1e-12 * virial);
}

// A 20 x 20 silo with an orifice of width D (0: closed), filled loosely and settled.
Case column_case(double orifice) {
  Case c;
  c.silo.width = 20;
  c.silo.orifice = orifice;
  c.silo.fill_height = 20;
  c.dem.settle_time = 25;
  return c;
}
SiloSystem settled_column(const Case& c) {
  SiloSystem s(c, loose_fill(c, 4), 4);
  bool settled = false;
  settle(s, c, settled, nullptr, "column");
  return s;
}

TEST(StaticColumn, BaseStressProfileIntegratesToTheBaseForce) {
  // The base profile (the recorded base contacts, binned along x) against an independent
  // quantity: the weight less the side walls' friction, from the global force balance. Velocity
  // Verlet makes that balance exact on every window of N steps (pair forces cancel):
  //   P_N - P_0 = dt [sum_{n=1..N} F_n - (F_N - F_0) / 2],  F = base + side + corner - weight,
  // so the mean base force over the N recorded steps is
  //   weight - <side friction> + (P_N - P_0) / (N dt) + (F_N - F_0) / (2 N).
  // The two momentum terms are what is left of the grains' vibrations (asserted small below); the
  // equality itself holds to round-off (1e-9 of the weight over 10000 steps).
  // How small: with a kinetic energy K below e M g d (M the total mass), |P| <= sqrt(2 M K) <=
  // M sqrt(2 e g d) (Cauchy-Schwarz), so over the window T = N dt the momentum rate is at most
  // 2 M sqrt(2 e) / T in units of the weight: 8.9e-3 at e = 1e-5 and T = 1 (N = 10000), below the
  // 1e-2 asserted. At the runs' settle_energy of 1e-3 and T = 0.2 the bound is 0.45, and the
  // vibrations left depend on the trajectory (0.6 % of the weight in the release build, 2.2 % in
  // the ASan one, which does not settle to 5e-7 in 100 sqrt(d/g)).
  Case c = column_case(0);
  c.dem.settle_energy = 1e-5;
  c.dem.settle_time = 100;
  SiloSystem s(c, loose_fill(c, 4), 4);
  bool settled = false;
  settle(s, c, settled, nullptr, "column");
  ASSERT_TRUE(settled) << "not settled to " << c.dem.settle_energy << " m g d per grain in " << c.dem.settle_time;
  const auto& p = s.particles();
  double weight = 0;
  for (double m : p.mass) weight += m;
  const double energy_bound = c.dem.settle_energy * weight;  // e M g d (g = d = 1)
  auto momentum = [&] {
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) sum += p.mass[i] * p.vy[i];
    return sum;
  };
  auto net_force = [&] {
    const WallLoads& l = s.wall_loads();
    return l.base_fy + l.side_fy + l.corner_fy - weight;
  };
  const double p0 = momentum(), f0 = net_force();
  CoarseSums sums(coarse_graining_grid(c));
  double side = 0;
  const int steps = 10000;
  for (int k = 0; k < steps; ++k) {
    s.advance_and_record(s.dt());  // one step, its contacts recorded
    accumulate_snapshot(s, sums);
    side += s.wall_loads().side_fy / steps;
  }
  const double momentum_rate = (momentum() - p0) / (steps * s.dt());
  const double end_correction = (net_force() - f0) / (2 * steps);
  const auto profile = base_stress_profile(sums);
  double integral = 0;
  for (double v : profile) integral += v * sums.grid.dx;
  EXPECT_NEAR(integral, weight - side + momentum_rate + end_correction, 1e-9 * weight);
  // The base carries nearly all of the weight: wall friction and vibrations are small here. The
  // bound above needs the kinetic energy still below e M g d at the window's end (a closed,
  // damped column at rest only loses energy).
  EXPECT_LT(s.kinetic_energy(), energy_bound);
  EXPECT_LT(std::fabs(momentum_rate) + std::fabs(end_correction), 1e-2 * weight);
  EXPECT_NEAR(integral / weight, 1.0, 0.05);
}

TEST(DiluteGas, KineticStressIsTheVelocityCovarianceTimesTheDensity) {
  // Free grains, far apart, no gravity: the kinetic stress of a cell is the closed form of an
  // ideal gas, sigma^k = (1/A) sum m (v - V) (x) (v - V). Each of 5 x 4 cells (w = 2, A = 4) holds
  // two grains of mass m with velocities U + u and U - u, so V = U and
  //   sigma^k_xx = 2 m u_x^2 / A, sigma^k_yy = 2 m u_y^2 / A, sigma^k_xy = 2 m u_x u_y / A,
  // whatever the common drift U (here large, to catch a missing -rho V V). No contacts, so the
  // contact stress is zero and the total equals the kinetic. One step moves the grains by
  // |v| dt < 1e-3, inside their cells.
  Case c = lattice_case(10, 8);
  c.coarse_graining.width = 2;
  const double d = 0.2, Ux = 0.7, Uy = -1.3;
  std::vector<GrainInit> grains;
  std::vector<std::pair<double, double>> u;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 5; ++i) {
      const double ux = 0.1 * (i + 1), uy = 0.05 * (j + 2);  // a different spread in every cell
      const double xc = -5 + 2 * i + 1, yc = 2 * j + 1;
      grains.push_back({xc - 0.5, yc - 0.3, d, Ux + ux, Uy + uy});
      grains.push_back({xc + 0.5, yc + 0.3, d, Ux - ux, Uy - uy});
      u.push_back({ux, uy});
    }
  SiloSystem s(c, make_grains(grains), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  ASSERT_TRUE(s.pair_contacts().empty());
  ASSERT_TRUE(s.wall_contacts().empty());
  CoarseSums sums(coarse_graining_grid(c));
  ASSERT_EQ(sums.grid.nx, 5u);
  ASSERT_EQ(sums.grid.ny, 4u);
  accumulate_snapshot(s, sums);
  const FieldSet f = fields_from_sums(sums);
  const double m = disk_mass(d), A = 4;
  for (std::size_t j = 0; j < 4; ++j)
    for (std::size_t i = 0; i < 5; ++i) {
      const std::size_t k = f.grid.index(i, j);
      const auto [ux, uy] = u[j * 5 + i];
      // Values ~1e-4 left after subtracting rho V V ~1e-2 from <m v v> / A: round-off ~1e-17, so
      // 1e-15 absolute is tight (a missing or mis-weighted rho V V is off by ~1e-2).
      EXPECT_NEAR(f.at("sigma_k_xx").value[k], 2 * m * ux * ux / A, 1e-15) << i << "," << j;
      EXPECT_NEAR(f.at("sigma_k_yy").value[k], 2 * m * uy * uy / A, 1e-15) << i << "," << j;
      EXPECT_NEAR(f.at("sigma_k_xy").value[k], 2 * m * ux * uy / A, 1e-15) << i << "," << j;
      EXPECT_NEAR(f.at("vx").value[k], Ux, 1e-12);
      EXPECT_NEAR(f.at("vy").value[k], Uy, 1e-12);
      EXPECT_EQ(f.at("sigma_c_yy").value[k], 0.0);
      EXPECT_DOUBLE_EQ(f.at("sigma_yy").value[k], f.at("sigma_k_yy").value[k]);
    }
}

TEST(SideWallTraction, OneSlidingGrainPerWallGivesTheContactLawFolded) {
  // One grain on each side wall, mirror images, sliding down at v = 1 without rotation, gravity
  // off. Overlap 1e-5: F_n = k_n delta = 7.9 m g, and eta_t |v_t| = 67 >> mu_w F_n, so each contact
  // is at the Coulomb cap: tau_w / sigma_n = mu_w to round-off, the wall pushes the grain up
  // (tau_w > 0), and the folded bin holds both walls' equal halves (physics.md section 6).
  Case c = lattice_case(1.0, 10);
  c.silo.width = 10;
  const double r = 0.5, delta = 1e-5;
  SiloSystem s(c, make_grains({{-5 + r - delta, 3.5, 1.0, 0, -1, 0}, {5 - r + delta, 3.5, 1.0, 0, -1, 0}}), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  CoarseSums sums(coarse_graining_grid(c));
  accumulate_snapshot(s, sums);
  const WallTractionProfile w = wall_traction_profile(sums);
  ASSERT_EQ(s.wall_contacts().size(), 2u);
  const auto& left = s.wall_contacts()[0].px < 0 ? s.wall_contacts()[0] : s.wall_contacts()[1];
  const auto& right = s.wall_contacts()[0].px < 0 ? s.wall_contacts()[1] : s.wall_contacts()[0];
  // Mirror images: equal normal magnitudes and equal upward friction.
  EXPECT_NEAR(left.fx, -right.fx, 1e-12 * left.fx);
  EXPECT_NEAR(left.fy, right.fy, 1e-12 * left.fy);
  const std::size_t k = 3;  // the bin [3, 4) holding the contact points y = 3.5
  const double dy = sums.grid.dy;
  EXPECT_GT(w.tau_w[k], 0);
  EXPECT_NEAR(w.sigma_n[k] * dy, left.fx, 1e-12 * left.fx);  // 2 contacts / (2 walls dy)
  EXPECT_NEAR(w.tau_w[k] * dy, left.fy, 1e-12 * left.fy);
  EXPECT_NEAR(w.mobilised_friction[k], c.contact.wall_friction, 1e-12);
  // Slip = -v_y after the step: the friction decelerates by mu_w F_n dt / m = 4e-4 in one step.
  EXPECT_NEAR(w.slip_velocity[k], 1.0, 1e-3);
  // The friction torque spins the grains (omega dt ~ 1e-3 after one step): the contact slip
  // differs from the centre's slip by R omega, the same on both walls by symmetry.
  EXPECT_NEAR(w.contact_slip_velocity[k], 1.0, 5e-3);
  for (std::size_t b = 0; b < w.y.size(); ++b) {
    if (b != k) {
      EXPECT_EQ(w.tau_w[b], 0.0) << b;
    }
  }
  EXPECT_NEAR(w.shear_force, s.wall_loads().side_fy, 1e-12 * w.shear_force);
  // Both contacts slide at the cap: the whole distribution sits in the Coulomb slot.
  ASSERT_EQ(w.mobilisation_contacts.size(), kMobilisationSlots);
  EXPECT_EQ(w.at_limit_contacts(), 1.0);
  EXPECT_EQ(w.at_limit_normal_force(), 1.0);
  for (std::size_t slot = 0; slot < kMobilisationBins; ++slot) EXPECT_EQ(w.mobilisation_contacts[slot], 0.0) << slot;
}

TEST(SideWallMobilisation, ASlowSlipBelowTheCapFallsInTheBinOfTheDashpotLaw) {
  // One grain per wall sliding slowly, so that the tangential dashpot stays below the cap: with
  // v_n = 0 the law gives F_n = k_n delta and |F_t| = eta_t |v_t| (dem/contact_law.hpp), so
  // m = eta_t |v_t| / (mu_w k_n delta). The speed is chosen for m = 0.525, the middle of bin 10 of
  // width 0.05. One step changes v (by mu_w F_n dt / m ~ 1e-4 relative) and delta (by ~4e-3
  // relative) far less than the half bin (5 %), so both contacts must land in bin 10.
  Case c = lattice_case(1.0, 10);
  c.silo.width = 10;
  const double r = 0.5, delta = 1e-5;
  const ContactLaw law = wall_contact_law(c);
  const double mass = disk_mass(2 * r);
  const double eta_t = law.tangential_ratio * law.eta_n(mass);
  const double m_target = 0.525;
  const double v = m_target * law.mu * law.kn * delta / eta_t;
  SiloSystem s(c, make_grains({{-5 + r - delta, 3.5, 1.0, 0, -v, 0}, {5 - r + delta, 3.5, 1.0, 0, -v, 0}}), 1);
  s.set_gravity(0, 0);
  s.advance_and_record(c.dem.dt);
  ASSERT_EQ(s.wall_contacts().size(), 2u);
  for (const WallContactRecord& rec : s.wall_contacts())
    EXPECT_NEAR(std::fabs(rec.fy) / (law.mu * std::fabs(rec.fx)), m_target, 0.01 * m_target);
  CoarseSums sums(coarse_graining_grid(c));
  accumulate_snapshot(s, sums);
  const WallTractionProfile w = wall_traction_profile(sums);
  ASSERT_EQ(w.mobilisation_contacts.size(), kMobilisationSlots);
  for (std::size_t slot = 0; slot < kMobilisationSlots; ++slot) {
    EXPECT_EQ(w.mobilisation_contacts[slot], slot == 10 ? 1.0 : 0.0) << slot;
    EXPECT_EQ(w.mobilisation_normal_force[slot], slot == 10 ? 1.0 : 0.0) << slot;
  }
  EXPECT_DOUBLE_EQ(w.mobilisation_lower[10], 0.5);
  EXPECT_DOUBLE_EQ(w.mobilisation_upper[10], 0.55);
  EXPECT_EQ(w.at_limit_contacts(), 0.0);
}

TEST(SideWallTraction, IntegratesToTheSideWallForceInADischargingSilo) {
  // Balance of physics.md section 6: 2 sum_k tau_w(y_k) dy (+ contacts above the grid) equals the
  // recorded total side-wall vertical force WallLoads::side_fy, per snapshot, to round-off (the
  // same contacts summed in another order: 1e-12 relative for ~100 contacts of O(10) each). And
  // the Coulomb bound of each contact, |F_t| <= mu_w F_n, bounds every bin's mobilised friction.
  const Case c = column_case(6);
  SiloSystem s = settled_column(c);
  s.open_orifice();
  s.advance(2.0);
  CoarseSums sums(coarse_graining_grid(c));
  const int samples = 40;
  for (int k = 0; k < samples; ++k) {
    s.advance_and_record(0.05);
    accumulate_snapshot(s, sums);
  }
  const WallTractionProfile w = wall_traction_profile(sums);
  ASSERT_GT(w.side_fy_loads, 0);  // the walls carry part of the weight
  EXPECT_NEAR(w.shear_force, w.side_fy_loads, 1e-12 * w.side_fy_loads);
  double integral = 0;
  for (double t : w.tau_w) integral += 2 * t * sums.grid.dy;
  EXPECT_NEAR(integral + sums.wall_total(kWallShearOutside) / samples, w.side_fy_loads,
              1e-12 * w.side_fy_loads);
  for (std::size_t k = 0; k < w.y.size(); ++k) {
    if (std::isfinite(w.mobilised_friction[k])) {
      EXPECT_LE(std::fabs(w.mobilised_friction[k]), c.contact.wall_friction * (1 + 1e-12)) << k;
    }
  }
  EXPECT_GT(w.mobilised_friction_overall, 0);
  EXPECT_LE(w.mobilised_friction_overall, c.contact.wall_friction);
  // The mobilisation distribution: fractions summing to 1 (round-off of ~1e3 terms), and the
  // normal-force-weighted mean of m bounding the overall mobilised friction from above:
  // sum F_t / sum F_n <= sum |F_t| / sum F_n = mu_w sum m F_n / sum F_n <= mu_w sum upper F_n / sum F_n.
  double contacts = 0, load = 0, upper_mean = 0;
  for (std::size_t slot = 0; slot < kMobilisationSlots; ++slot) {
    contacts += w.mobilisation_contacts[slot];
    load += w.mobilisation_normal_force[slot];
    upper_mean += w.mobilisation_normal_force[slot] * w.mobilisation_upper[slot];
  }
  EXPECT_NEAR(contacts, 1.0, 1e-12);
  EXPECT_NEAR(load, 1.0, 1e-12);
  EXPECT_LE(w.mobilised_friction_overall, c.contact.wall_friction * upper_mean * (1 + 1e-12));
  EXPECT_GE(w.at_limit_contacts(), 0.0);
  EXPECT_LE(w.at_limit_contacts(), 1.0);
}

}  // namespace
}  // namespace silo::dem
