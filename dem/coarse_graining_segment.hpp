// Segment-grid clipping for the contact stress (included by coarse_graining.hpp).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace silo::dem {

// The segment p + t (q - p), t in [0, 1], is cut at every grid line it crosses; each piece lies
// in one cell, found from its midpoint, and carries its length fraction. The fractions of all
// pieces sum to one, so the virial of a contact is conserved exactly (inside the grid).
template <class Visit>
void for_each_segment_cell(const FieldGrid& g, double px, double py, double qx, double qy,
                           Visit&& visit) {
  constexpr std::size_t kMaxCuts = 16;
  std::array<double, kMaxCuts + 2> t{};
  std::size_t n = 0;
  t[n++] = 0.0;
  const double dx = qx - px, dy = qy - py;
  auto add_cuts = [&](double p, double d, double origin, double h) {
    if (d == 0) return;
    const double a = (std::min(p, p + d) - origin) / h, b = (std::max(p, p + d) - origin) / h;
    for (double k = std::floor(a) + 1; k < b && n < kMaxCuts + 1; k += 1)
      t[n++] = (origin + k * h - p) / d;
  };
  add_cuts(px, dx, g.x0, g.dx);
  add_cuts(py, dy, g.y0, g.dy);
  t[n++] = 1.0;
  std::sort(t.begin(), t.begin() + static_cast<long>(n));
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double frac = t[k + 1] - t[k];
    if (frac <= 0) continue;
    const double tm = 0.5 * (t[k] + t[k + 1]);
    const double cx = std::floor((px + tm * dx - g.x0) / g.dx);
    const double cy = std::floor((py + tm * dy - g.y0) / g.dy);
    if (cx < 0 || cy < 0 || cx >= static_cast<double>(g.nx) || cy >= static_cast<double>(g.ny))
      continue;
    visit(g.index(static_cast<std::size_t>(cx), static_cast<std::size_t>(cy)), frac);
  }
}

}  // namespace silo::dem
