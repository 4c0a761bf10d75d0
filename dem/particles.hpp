// Grain state as flat structure-of-arrays, so the step loops stream through memory and vectorise.
// Units: d = 1, g = 1, rho = 1 (areal grain density), so a disk of diameter d_i has mass
// m_i = pi d_i^2 / 4 and mass rates are the paper's m_f / (rho g^1/2 d^3/2) directly.
#pragma once

#include <cstdint>
#include <numbers>
#include <vector>

namespace silo::dem {

// Mass of a disk of diameter d (rho = 1), and the mean mass for diameters uniform in [1-p, 1+p]:
// <d^2> = 1 + p^2/3. The mean mass m is the unit of k_n (m g / d) and of energies (m g d).
inline double disk_mass(double diameter) { return std::numbers::pi / 4 * diameter * diameter; }
inline double mean_grain_mass(double polydispersity) {
  return std::numbers::pi / 4 * (1 + polydispersity * polydispersity / 3);
}

struct Particles {
  std::vector<double> x, y, vx, vy, omega;   // position [d], velocity [sqrt(g d)], spin [sqrt(g/d)]
  std::vector<double> fx, fy, torque;        // force [rho g d^2], torque [rho g d^3]
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<double> wall_eta;              // eta_n of a wall contact (m_eff = m_i)
  std::vector<double> x_ref, y_ref;          // positions at the last neighbour-list build
  std::vector<std::int64_t> id;              // identity, stable across re-sorting

  std::size_t size() const { return x.size(); }

  // Size and the mass properties that follow from it (disk: I = m r^2 / 2).
  void set_diameter(std::size_t i, double diameter) {
    radius[i] = diameter / 2;
    mass[i] = disk_mass(diameter);
    inv_mass[i] = 1 / mass[i];
    inv_inertia[i] = 2 / (mass[i] * radius[i] * radius[i]);
  }

  void resize(std::size_t n) {
    for (auto* v : real_arrays()) v->assign(n, 0.0);
    id.assign(n, 0);
  }

  // One list of every per-grain real array (mutable or const through Self).
  template <class Self>
  static auto arrays_of(Self& p) {
    return std::vector{&p.x, &p.y, &p.vx, &p.vy, &p.omega, &p.fx, &p.fy, &p.torque, &p.radius,
                       &p.mass, &p.inv_mass, &p.inv_inertia, &p.wall_eta, &p.x_ref, &p.y_ref};
  }

  // Every per-grain real array, so a re-sort permutes (and a checkpoint saves) each exactly once.
  std::vector<std::vector<double>*> real_arrays() { return arrays_of(*this); }
  std::vector<const std::vector<double>*> real_arrays() const { return arrays_of(*this); }
};

}  // namespace silo::dem
