// Small hand-placed systems for the DEM verification tests (physics.md section 6).
#pragma once

#include <vector>

#include <gtest/gtest.h>

#include "compare/case/case.hpp"
#include "dem/discharge_run.hpp"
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

// Two runs of one case that must be the same bit for bit (a resumed or a threaded run against the
// plain one): the flow rate and its samples, the packing, the counters and every field block.
inline void expect_identical_runs(const RunResult& got, const RunResult& reference) {
  EXPECT_EQ(got.mass_flow_rate, reference.mass_flow_rate);
  EXPECT_EQ(got.sample_outflow_rate, reference.sample_outflow_rate);
  EXPECT_EQ(got.phi0, reference.phi0);
  EXPECT_EQ(got.steps, reference.steps);
  EXPECT_EQ(got.reinserted, reference.reinserted);
  EXPECT_EQ(got.neighbor_builds, reference.neighbor_builds);
  ASSERT_EQ(got.field_blocks.size(), reference.field_blocks.size());
  for (std::size_t b = 0; b < reference.field_blocks.size(); ++b) {
    EXPECT_EQ(got.field_blocks[b].cells, reference.field_blocks[b].cells) << "block " << b;
    EXPECT_EQ(got.field_blocks[b].base_fy, reference.field_blocks[b].base_fy) << "block " << b;
    EXPECT_EQ(got.field_blocks[b].wall, reference.field_blocks[b].wall) << "block " << b;
  }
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
