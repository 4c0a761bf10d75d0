// Initial configurations: grain sizes, the default grain count, and a loose placement that is
// then settled under gravity with the orifice closed.
#pragma once

#include <cstdint>

#include "compare/case/case.hpp"
#include "dem/particles.hpp"

namespace silo::dem {

// The paper's packing: N for W = 40 at each fill height H = 50..350 gives the packing fraction
// phi(H) = N <A> / (W H); phi is interpolated linearly in H (clamped outside 50..350), so the
// default count reproduces the paper's N at its fill heights.
double paper_packing_fraction(double fill_height, double polydispersity);
std::int64_t default_grain_count(const Case& c);
std::int64_t grain_count(const Case& c);  // case value or the default

// Grains with diameters uniform in [1-p, 1+p], placed on a jittered square lattice of spacing
// slightly above the largest diameter, from the base up, at rest. Deterministic given `seed`.
Particles loose_fill(const Case& c, std::uint64_t seed);

}  // namespace silo::dem
