// Issue 11 item 1: the paths of the force computation that the collision tests of
// test_contact_verification.cpp leave out: grain-grain friction and torques, the orifice corners,
// the polydisperse mean mass in k_n, and the pair loop against the scalar law on a dense packing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "dem/contact_law.hpp"
#include "dem/fill.hpp"
#include "dem/pair_kernel.hpp"
#include "dem_test_support.hpp"

namespace silo::dem {
namespace {

using namespace silo::dem::testing;  // make_grains, index_of, wide_box_case, GrainInit

constexpr double kEps = std::numeric_limits<double>::epsilon();

// The law of physics.md section 2 written out for one contact, independently of contact_law.hpp:
// the force on grain a (F_n n + F_t t) and F_t, for a at ra with radius Ra touching b.
struct HandForce {
  double fx, fy, ft;
};
HandForce hand_force(double kn, double eta_n, double eta_t, double mu, double nx, double ny,
                     double delta, double dvx, double dvy, double slip_spin) {
  const double vn = dvx * nx + dvy * ny;
  const double vt = -dvx * ny + dvy * nx - slip_spin;
  const double fn = std::max(kn * delta - eta_n * vn, 0.0);
  const double viscous = eta_t * std::fabs(vt), coulomb = mu * fn;
  const double ft = (vt > 0 ? -1.0 : 1.0) * (viscous < coulomb ? viscous : coulomb);
  return {fn * nx - ft * ny, fn * ny + ft * nx, ft};
}

// Two polydisperse disks touching at 35 degrees with a given relative velocity and spins, gravity
// off: one force evaluation against the hand-written law, Newton's third law and both torques.
void check_pair_evaluation(double slip_scale) {
  Case c = wide_box_case();
  const double da = 1.08, db = 0.93, delta = 2e-3, theta = 35 * std::numbers::pi / 180;
  const double dist = 0.5 * (da + db) - delta;
  const double nx = std::cos(theta), ny = std::sin(theta);  // from b to a
  const GrainInit b{0.0, 10.0, db, -0.2, 0.1 * slip_scale, 1.5 * slip_scale};
  const GrainInit a{dist * nx, 10.0 + dist * ny, da, 0.3, -0.4 * slip_scale, -2.0 * slip_scale};
  SiloSystem s(c, make_grains({a, b}), 1);
  s.set_gravity(0, 0);  // recomputes the forces without gravity
  const auto& p = s.particles();
  const std::size_t ia = index_of(s, 0), ib = index_of(s, 1);
  const ContactLaw& law = s.pair_law();
  const double ma = disk_mass(da), mb = disk_mass(db);
  const double eta = law.damping_scale * std::sqrt(ma * mb / (ma + mb));
  const HandForce f = hand_force(law.kn, eta, law.tangential_ratio * eta, law.mu, nx, ny, delta,
                                 a.vx - b.vx, a.vy - b.vy, 0.5 * da * a.omega + 0.5 * db * b.omega);
  // Round-off: delta = R_a + R_b - |r_a - r_b| carries an absolute error of a few eps (R_a + R_b),
  // so k_n delta is known to ~k_n * 4 eps; the dashpot terms add eta |v| eps each.
  const double tol = 8 * kEps * (law.kn * (0.5 * (da + db)) + 4 * eta * 3 * slip_scale);
  EXPECT_NEAR(p.fx[ia], f.fx, tol);
  EXPECT_NEAR(p.fy[ia], f.fy, tol);
  EXPECT_NEAR(p.fx[ib], -f.fx, tol);  // Newton's third law
  EXPECT_NEAR(p.fy[ib], -f.fy, tol);
  EXPECT_NEAR(p.torque[ia], -0.5 * da * f.ft, tol);
  EXPECT_NEAR(p.torque[ib], -0.5 * db * f.ft, tol);
  EXPECT_GT(std::fabs(f.ft), 1.0);  // the tangential force is not negligible
}

TEST(GrainFriction, ViscousTangentialForceAndTorques) {
  // Slow slip: eta_t |v_t| < mu F_n, the tangential dashpot acts.
  Case c = wide_box_case();
  const ContactLaw law = grain_contact_law(c);
  const double eta = law.eta_n(effective_mass(disk_mass(1.08), disk_mass(0.93)));
  ASSERT_LT(eta * 3 * 0.05, law.mu * law.kn * 2e-3);
  check_pair_evaluation(0.05);
}

TEST(GrainFriction, CoulombTangentialForceAndTorques) {
  // Fast slip: |F_t| = mu F_n.
  check_pair_evaluation(300.0);
}

TEST(GrainFriction, SlidingCollisionSlipSpinAndEnergy) {
  // Two equal disks meet head on along x at relative speed 2 v, both spinning at W, so the contact
  // point slips at v_t0 = -(R w_a + R w_b) = -2 R W, far more than friction can remove: they slide
  // for the whole contact, |F_t| = mu F_n at every step. On a, n = (-1, 0) and t = (0, -1). With
  // the normal impulse J_n and J_t = mu J_n (closed form, section 2):
  //   each spin changes by -R J_t / I = -2 J_t / (m R) (tau = -R F_t on both disks, same sign),
  //   a moves along t by J_t / m and b the other way, so the slip changes by 3 J_t / m_eff;
  //   friction dissipates W_f = mu (|v_t0| J_n - 3 mu J_n^2 / (2 m_eff)) (mu F_n |v_t| integrated
  //   while the slip falls linearly in the accumulated J_n).
  Case c = wide_box_case(2e-5);
  c.grains.polydispersity = 0;
  const double v = 0.25, spin = 6.0, mu = c.contact.friction, radius = 0.5;
  const double m = disk_mass(1.0), m_eff = m / 2;
  SiloSystem s(c, make_grains({{-0.51, 5, 1.0, v, 0, spin}, {0.51, 5, 1.0, -v, 0, spin}}), 1);
  s.set_gravity(0, 0);
  const double e0 = s.kinetic_energy();
  const std::size_t a = index_of(s, 0), b = index_of(s, 1);
  const auto& p = s.particles();
  int sliding_steps = 0;
  while (s.time() < 0.2) {
    s.step();
    const double dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], dist = std::hypot(dx, dy);
    if (dist >= 1.0) continue;
    // Each step: the force on a splits into F_n n + F_t t with |F_t| = mu F_n, torques -R F_t.
    const double nx = dx / dist, ny = dy / dist;
    const double fn = p.fx[a] * nx + p.fy[a] * ny, ft = -p.fx[a] * ny + p.fy[a] * nx;
    const double tol = 16 * kEps * std::hypot(p.fx[a], p.fy[a]);
    EXPECT_NEAR(ft, mu * fn, tol) << s.time();
    EXPECT_NEAR(p.torque[a], -radius * ft, tol);
    EXPECT_EQ(p.torque[b], p.torque[a]);
    ++sliding_steps;
  }
  ASSERT_GT(sliding_steps, 50);  // t_c / dt = 110
  ASSERT_GT(p.x[b] - p.x[a], 1.0);  // apart again
  // The spins integrate tau = -R F_t exactly: J_t = (W - w) m R / 2, and J_n = J_t / mu.
  EXPECT_EQ(p.omega[a], p.omega[b]);
  const double jt = (spin - p.omega[a]) * m * radius / 2, jn = jt / mu;
  EXPECT_GT(jn, 0);
  // The translational velocities see the impulse along the contact normal, which turns by the
  // disks' tangential displacement over the contact, at most (2 J_t / m) t_c = 8e-4 rad: the
  // x and y components of the impulses carry errors up to that (plus mu times it) relative.
  const double turn = 1e-3;
  EXPECT_NEAR(m * (v - p.vx[a]), jn, turn * jn);
  EXPECT_NEAR(m * (p.vx[b] + v), jn, turn * jn);
  EXPECT_NEAR(m * -p.vy[a], jt, turn * jn);
  EXPECT_NEAR(m * p.vy[b], jt, turn * jn);
  const double slip0 = -2 * radius * spin;
  const double slip = -(p.vy[a] - p.vy[b]) - radius * (p.omega[a] + p.omega[b]);
  EXPECT_NEAR(slip, slip0 + 3 * jt / m_eff, 2 * turn * jn / m_eff);
  // Energy: the normal dashpot removes (1 - e^2) of the normal kinetic energy (e measured),
  // friction W_f; the discrete contact integrates W_f to O(dt / t_c) = 1e-2 of the slip change's
  // share, well under 1e-3 of W_f.
  const double e_n = (p.vx[b] - p.vx[a]) / (2 * v);
  const double w_normal = 0.5 * m_eff * (2 * v) * (2 * v) * (1 - e_n * e_n);
  const double w_friction = mu * (std::fabs(slip0) * jn - 1.5 * mu * jn * jn / m_eff);
  EXPECT_NEAR(e0 - s.kinetic_energy(), w_normal + w_friction, 1e-3 * w_friction);
  EXPECT_NEAR(p.vx[a] * m + p.vx[b] * m, 0.0, 1e-13);  // momentum
}

// A grain inside the open orifice touching the corner (D/2, 0) (or its mirror): one evaluation.
void check_corner(double side) {
  Case c = wide_box_case();
  c.silo.width = 40;
  c.silo.orifice = 14;
  c.grains.polydispersity = 0;
  const double corner_x = side * 7.0;
  const GrainInit g{corner_x - side * 0.3, 0.35, 1.0, 0.2 * side, -0.5, 1.0};
  SiloSystem s(c, make_grains({g}), 1);
  s.open_orifice();
  s.set_gravity(0, 0);
  const auto& p = s.particles();
  const ContactLaw& law = s.wall_law();
  const double dx = g.x - corner_x, dy = g.y, dist = std::hypot(dx, dy);
  const double eta = law.damping_scale * std::sqrt(disk_mass(1.0));
  const HandForce f = hand_force(law.kn, eta, law.tangential_ratio * eta, law.mu, dx / dist,
                                 dy / dist, 0.5 - dist, g.vx, g.vy, 0.5 * g.omega);
  const double tol = 8 * kEps * (law.kn + 4 * eta);
  EXPECT_NEAR(p.fx[0], f.fx, tol);
  EXPECT_NEAR(p.fy[0], f.fy, tol);
  EXPECT_NEAR(p.torque[0], -0.5 * f.ft, tol);
  EXPECT_EQ(s.wall_loads().corner_fy, p.fy[0]);
  EXPECT_EQ(s.wall_loads().base_fy, 0.0);
  EXPECT_EQ(s.wall_loads().side_fy, 0.0);
  EXPECT_GT(p.fy[0], 0);                // the corner pushes up and
  EXPECT_LT(side * p.fx[0], 0);         // towards the orifice centre
}

TEST(OrificeCorner, PointContactAtBothCorners) {
  check_corner(+1);
  check_corner(-1);
}

TEST(OrificeCorner, ClosedSiloUsesTheBaseInstead) {
  Case c = wide_box_case();
  c.silo.width = 40;
  c.silo.orifice = 14;
  c.grains.polydispersity = 0;
  SiloSystem s(c, make_grains({{6.7, 0.49, 1.0}}), 1);  // closed until open_orifice()
  s.set_gravity(0, 0);
  EXPECT_NEAR(s.particles().fy[0], s.wall_law().kn * 0.01, 1e-6);
  EXPECT_EQ(s.particles().fx[0], 0.0);
  EXPECT_EQ(s.wall_loads().corner_fy, 0.0);
}

// contact.wall_tangential_damping_ratio (issue 12): a grain sliding on the base in the viscous
// regime (eta_t |v_t| << mu F_n) feels F_t = -eta_t v_t with eta_t the walls' ratio times eta_n
// (disk-wall m_eff = m); unset (-1), the grains' ratio; the grain pairs keep theirs.
TEST(WallTangentialDamping, OwnRatioAtWallsDefaultTheGrains) {
  Case c = wide_box_case();
  c.silo.width = 40;
  c.silo.orifice = 14;
  c.grains.polydispersity = 0;
  c.contact.tangential_damping_ratio = 0.5;
  const double vx = 0.2;
  auto base_fx = [&](const Case& k) {
    SiloSystem s(k, make_grains({{6.7, 0.49, 1.0, vx, 0.0, 0.0}}), 1);  // closed base, overlap 0.01
    s.set_gravity(0, 0);
    const ContactLaw& law = s.wall_law();
    const double eta = law.damping_scale * std::sqrt(disk_mass(1.0));
    return std::pair{s.particles().fx[0], eta};
  };
  const auto [fx_default, eta] = base_fx(c);
  const double tol = 8 * kEps * (wall_contact_law(c).kn + 4 * eta);
  EXPECT_NEAR(fx_default, -0.5 * eta * vx, tol);
  c.contact.wall_tangential_damping_ratio = 3.0;
  EXPECT_NEAR(base_fx(c).first, -3.0 * eta * vx, tol);
  EXPECT_EQ(wall_contact_law(c).tangential_ratio, 3.0);
  EXPECT_EQ(grain_contact_law(c).tangential_ratio, 0.5);
  c.contact.wall_tangential_damping_ratio = 0.0;  // no tangential force at the walls
  EXPECT_EQ(base_fx(c).first, 0.0);
}

TEST(Polydispersity, MeanMassAndStiffnessCarryOnePlusPSquaredOverThree) {
  // physics.md section 1: diameters uniform in [1 - p, 1 + p] give <m> = pi/4 (1 + p^2/3), the unit
  // of k_n. At p = 0.3 that is 3 % above pi/4, 12 standard errors of the 20,000-grain mean below.
  Case c = wide_box_case();
  c.grains.polydispersity = 0.3;
  c.grains.count = 20000;
  const Particles g = loose_fill(c, 5);
  double sum = 0, sum2 = 0;
  for (double m : g.mass) {
    sum += m;
    sum2 += m * m;
  }
  const double n = static_cast<double>(g.size());
  const double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / n);
  const double expected = std::numbers::pi / 4 * (1 + 0.09 / 3);
  EXPECT_NEAR(mean, expected, 4 * se);
  EXPECT_GT(std::fabs(mean - std::numbers::pi / 4), 8 * se);
  EXPECT_NEAR(mean_grain_mass(0.3), expected, 1e-15);
  // k_n = stiffness * m: a grain of the mean mass rests on the base with overlap m g / k_n = 1e-6.
  EXPECT_NEAR(grain_contact_law(c).kn, 1e6 * expected, 1e-9 * 1e6);
  const double d_mean = std::sqrt(1 + 0.09 / 3);
  SiloSystem s(c, make_grains({{0, 0.5 * d_mean, d_mean}}), 1);
  s.advance(1.0);
  EXPECT_NEAR(0.5 * d_mean - s.particles().y[0], 1e-6, 1e-12);
}

// A dense random packing (a jittered triangular lattice of polydisperse disks, spacing below the
// mean diameter, so most neighbours overlap) with random velocities and spins.
Particles dense_packing(std::uint64_t seed, int columns, int rows) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> diameter(0.9, 1.1), jitter(-0.04, 0.04);
  std::normal_distribution<double> velocity(0.0, 5.0), spin(0.0, 100.0);
  std::vector<GrainInit> init;
  const double a = 0.985;
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < columns; ++k)
      init.push_back({(k + 0.5 * (r % 2) - 0.5 * columns) * a + jitter(rng),
                      5 + r * a * std::sqrt(3.0) / 2 + jitter(rng), diameter(rng), velocity(rng),
                      velocity(rng), spin(rng)});
  return make_grains(init);
}

TEST(PairKernel, ForcesAndTorquesEqualTheScalarLawOnADensePacking) {
  // Every pair of the packing (brute force over all i < j, no neighbour list) through
  // contact_force, against the system's forces. Both sum the same contact forces in different
  // orders and may contract different products: per contact the force is known to a few eps of
  // S = k_n (R_i + R_j) + eta_n (1 + eta_t/eta_n) (|v_i - v_j| + R_i |w_i| + R_j |w_j|) (delta is
  // a difference of O(R_i + R_j) numbers; each dashpot term is a sum of O(|v|) products), and the
  // sum over z <= 6 contacts adds z eps |f| <= z eps S. Bound per grain: 16 eps sum of S.
  Case c = wide_box_case();
  SiloSystem s(c, dense_packing(17, 40, 30), 1);
  const Particles& p = s.particles();
  const ContactLaw& law = s.pair_law();
  const std::size_t n = p.size();
  std::vector<double> fx(n, 0.0), fy(n), tq(n, 0.0), bound(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) fy[i] = -p.mass[i];  // gravity (0, -1)
  int viscous = 0, coulomb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double sum = p.radius[i] + p.radius[j], dist = std::hypot(dx, dy);
      if (dist >= sum) continue;
      const double nx = dx / dist, ny = dy / dist;
      const double dvx = p.vx[i] - p.vx[j], dvy = p.vy[i] - p.vy[j];
      const double vn = dvx * nx + dvy * ny;
      const double spin = p.radius[i] * p.omega[i] + p.radius[j] * p.omega[j];
      const double vt = -dvx * ny + dvy * nx - spin;
      const double eta = law.eta_n(effective_mass(p.mass[i], p.mass[j]));
      const ContactForce f = contact_force(law, sum - dist, vn, vt, eta);
      if (std::fabs(f.ft) < law.mu * f.fn) ++viscous;
      else if (f.fn > 0) ++coulomb;
      const double fcx = f.fn * nx - f.ft * ny, fcy = f.fn * ny + f.ft * nx;
      fx[i] += fcx, fy[i] += fcy, tq[i] -= p.radius[i] * f.ft;
      fx[j] -= fcx, fy[j] -= fcy, tq[j] -= p.radius[j] * f.ft;
      const double scale =
          law.kn * sum + eta * (1 + law.tangential_ratio) *
                             (std::hypot(dvx, dvy) + std::fabs(p.radius[i] * p.omega[i]) +
                              std::fabs(p.radius[j] * p.omega[j]));
      bound[i] += 16 * kEps * scale;
      bound[j] += 16 * kEps * scale;
    }
  }
  // The packing exercises both branches of the tangential law and most grains touch.
  EXPECT_GT(viscous, 100);
  EXPECT_GT(coulomb, 100);
  int touching = 0;
  for (std::size_t i = 0; i < n; ++i) touching += bound[i] > 0;
  EXPECT_GT(touching, static_cast<int>(n) * 9 / 10);
  // Every variant of the kernel this CPU runs (dem/pair_kernel.hpp) against the same reference,
  // and against the scalar variant bit for bit: the lanes do the scalar loop's IEEE operations.
  s.set_kernel_variant(KernelVariant::scalar);
  const std::vector<double> scalar_fx = p.fx, scalar_fy = p.fy, scalar_tq = p.torque;
  for (const auto v : {KernelVariant::scalar, KernelVariant::avx2, KernelVariant::avx512}) {
    if (!kernel_supported(v)) continue;
    s.set_kernel_variant(v);
    EXPECT_EQ(p.fx, scalar_fx) << kernel_name(v);
    EXPECT_EQ(p.fy, scalar_fy) << kernel_name(v);
    EXPECT_EQ(p.torque, scalar_tq) << kernel_name(v);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_NEAR(p.fx[i], fx[i], bound[i]) << kernel_name(v) << " grain " << p.id[i];
      EXPECT_NEAR(p.fy[i], fy[i], bound[i]) << kernel_name(v) << " grain " << p.id[i];
      EXPECT_NEAR(p.torque[i], tq[i], bound[i]) << kernel_name(v) << " grain " << p.id[i];
    }
  }
  EXPECT_EQ(s.wall_loads().base_fy, 0.0);  // the packing stays clear of the walls
}

TEST(PairKernel, ContactLawLanesGiveTheScalarLaw) {
  // contact_force on a GCC vector of four doubles (what the SIMD variants instantiate, with lanes::
  // max_of, min_of, abs_of and copysign_of) against contact_force on each lane's double, over
  // overlaps, normal and slip velocities of both signs and zero (both zeros), with and without the
  // clip. The expressions are the same, but the compiler may contract a product and a sum into an
  // FMA in one instantiation and not in the other (it does at -O2: 1 ulp), which changes a product
  // by at most 1 ulp of itself: F_n and F_t agree to 4 eps (k_n |delta| + eta |v_n| + eta_t |v_t|).
  // Where the law gives a zero, the sign of the zero must agree (std::max keeps -0 on a tie, so a
  // wrong operand order in max_of shows here); the release build's variants agree bit for bit
  // (ForcesAndTorquesEqualTheScalarLawOnADensePacking).
  using Lanes4 = double __attribute__((vector_size(32)));
  const double values[] = {-0.7, -1e-3, -0.0, 0.0, 2e-4, 0.05, 3.0};
  for (const bool clip : {true, false}) {
    const ContactLaw law = ContactLaw::from_restitution(2e5, 0.9, 0.5, 1.0, clip);
    int compared = 0, coulomb = 0, zeros = 0;
    for (const double delta : values)
      for (const double vn : values) {
        const Lanes4 d{delta, delta, delta, delta}, n{vn, vn, vn, vn};
        const Lanes4 t{values[0], values[2], values[3], values[6]}, e{0.3, 0.3, 7.0, 7.0};
        const ContactForceOf<Lanes4> lanes = contact_force(law, d, n, t, e);
        for (int l = 0; l < 4; ++l) {
          const ContactForce one = contact_force(law, delta, vn, t[l], e[l]);
          const double bound = 4 * kEps *
                               (law.kn * std::fabs(delta) + e[l] * std::fabs(vn) +
                                law.tangential_ratio * e[l] * std::fabs(t[l]));
          const auto where = [&] {
            return "clip " + std::to_string(clip) + " delta " + std::to_string(delta) + " vn " +
                   std::to_string(vn) + " lane " + std::to_string(l);
          };
          EXPECT_NEAR(lanes.fn[l], one.fn, bound) << where();
          EXPECT_NEAR(lanes.ft[l], one.ft, bound) << where();
          if (one.fn == 0) {
            EXPECT_EQ(std::signbit(lanes.fn[l]), std::signbit(one.fn)) << where();
            ++zeros;
          }
          if (one.ft == 0) {
            EXPECT_EQ(std::signbit(lanes.ft[l]), std::signbit(one.ft)) << where();
          }
          ++compared;
          coulomb += one.ft != 0 && std::fabs(one.ft) == law.mu * std::fabs(one.fn);
        }
      }
    EXPECT_EQ(compared, 196);
    EXPECT_GT(coulomb, 0);  // both branches of the tangential law are compared
    EXPECT_GT(zeros, 0);    // and zero normal forces, whose sign comes from max_of
  }
}

TEST(PairKernel, PackedRecordsHoldEachGrainsStateInEveryVariant) {
  // Grains [3, 37) of 40: the AVX-512 variant's transposed blocks of eight and its one-at-a-time
  // tail, and the scalar loop, write each grain's six fields and nothing outside the range.
  constexpr std::size_t n = 40, i0 = 3, i1 = 37;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10, 10);
  std::vector<double> fields[6];
  for (auto& f : fields) {
    f.resize(n);
    for (double& v : f) v = u(rng);
  }
  const GrainArrays arrays{fields[0].data(), fields[1].data(), fields[2].data(),
                           fields[3].data(), fields[4].data(), fields[5].data()};
  for (const auto v : {KernelVariant::scalar, KernelVariant::avx2, KernelVariant::avx512}) {
    if (!kernel_supported(v)) continue;
    std::vector<GrainRecord> records(n, GrainRecord{-1, -1, -1, -1, -1, -1, {-1, -1}});
    pack_grain_records(v, arrays, i0, i1, records.data());
    for (std::size_t i = 0; i < n; ++i) {
      const GrainRecord& r = records[i];
      const double got[8] = {r.x, r.y, r.vx, r.vy, r.omega, r.radius, r.unused[0], r.unused[1]};
      for (int f = 0; f < 8; ++f) {
        const double want = i < i0 || i >= i1 ? -1.0 : f < 6 ? fields[f][i] : 0.0;
        EXPECT_EQ(got[f], want) << kernel_name(v) << " grain " << i << " field " << f;
      }
    }
  }
}

}  // namespace
}  // namespace silo::dem
