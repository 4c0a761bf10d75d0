// Small hand-placed systems for the DEM verification tests (physics.md section 6).
#pragma once

#include <vector>

#include "compare/case/case.hpp"
#include "dem/particles.hpp"
#include "dem/silo_system.hpp"

namespace silo::dem::testing {

// A small discharging silo (W 20, D 8, H 15: ~320 grains) with short phases: a whole run takes
// about a second (the checkpoint and threads-per-run identity tests).
inline Case small_discharge_case() {
  Case c;
  c.silo.width = 20;
  c.silo.orifice = 8;
  c.silo.fill_height = 15;
  c.dem.settle_time = 20;
  c.dem.transient_time = 4;
  c.dem.average_time = 6;
  c.dem.block_time = 1.5;
  return c;
}

struct GrainInit {
  double x, y, diameter, vx = 0, vy = 0, omega = 0;
};

inline Particles make_grains(const std::vector<GrainInit>& init) {
  Particles p;
  p.resize(init.size());
  for (std::size_t i = 0; i < init.size(); ++i) {
    p.set_diameter(i, init[i].diameter);
    p.x[i] = init[i].x;
    p.y[i] = init[i].y;
    p.vx[i] = init[i].vx;
    p.vy[i] = init[i].vy;
    p.omega[i] = init[i].omega;
    p.id[i] = static_cast<std::int64_t>(i);
  }
  return p;
}

// A wide closed box with the paper's contact parameters, for grains placed far from the walls.
inline Case wide_box_case(double dt = 1e-4) {
  Case c;
  c.silo.width = 200;
  c.silo.orifice = 0;
  c.silo.fill_height = 10;
  c.dem.dt = dt;
  return c;
}

// The wide box narrowed to W x H with monodisperse grains: for lattices and gases filling the box.
inline Case lattice_box_case(double width, double height) {
  Case c = wide_box_case();
  c.silo.width = width;
  c.silo.fill_height = height;
  c.grains.polydispersity = 0;
  return c;
}

// Index of the grain with identity `id` (the neighbour list re-sorts the arrays).
inline std::size_t index_of(const SiloSystem& s, std::int64_t id) {
  const auto& ids = s.particles().id;
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (ids[i] == id) return i;
  return ids.size();
}

}  // namespace silo::dem::testing
