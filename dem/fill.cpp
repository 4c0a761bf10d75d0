#include "dem/fill.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>

namespace silo::dem {

namespace {

struct PaperFill {
  double height;
  double count;
};
// Bhateja, section II: [H : N] for W = 40 d.
constexpr std::array<PaperFill, 7> kPaperFills{{{50, 2150}, {100, 4300}, {150, 6505}, {200, 8700},
                                                {250, 10920}, {300, 13160}, {350, 15345}}};
constexpr double kPaperWidth = 40;


}  // namespace

double paper_packing_fraction(double fill_height, double polydispersity) {
  auto phi = [&](const PaperFill& f) {
    return f.count * mean_grain_mass(polydispersity) / (kPaperWidth * f.height);
  };
  if (fill_height <= kPaperFills.front().height) return phi(kPaperFills.front());
  for (std::size_t k = 1; k < kPaperFills.size(); ++k) {
    if (fill_height <= kPaperFills[k].height) {
      const double s = (fill_height - kPaperFills[k - 1].height) /
                       (kPaperFills[k].height - kPaperFills[k - 1].height);
      return (1 - s) * phi(kPaperFills[k - 1]) + s * phi(kPaperFills[k]);
    }
  }
  return phi(kPaperFills.back());
}

std::int64_t default_grain_count(const Case& c) {
  const double p = c.grains.polydispersity;
  const double phi = paper_packing_fraction(c.silo.fill_height, p);
  return std::llround(phi * c.silo.width * c.silo.fill_height / mean_grain_mass(p));
}

std::int64_t grain_count(const Case& c) {
  return c.grains.count > 0 ? c.grains.count : default_grain_count(c);
}

Particles loose_fill(const Case& c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double p = c.grains.polydispersity;
  const auto n = static_cast<std::size_t>(grain_count(c));
  std::uniform_real_distribution<double> diameter(1 - p, 1 + p);
  const double d_max = 1 + p;
  const double spacing = d_max * 1.05;
  const double jitter = 0.5 * (spacing - d_max);
  std::uniform_real_distribution<double> shake(-jitter, jitter);
  const auto columns = static_cast<std::size_t>(std::floor(c.silo.width / spacing));
  const double margin = 0.5 * (c.silo.width - static_cast<double>(columns) * spacing);

  Particles g;
  g.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    g.set_diameter(i, diameter(rng));
    g.id[i] = static_cast<std::int64_t>(i);
    const std::size_t row = i / columns, col = i % columns;
    g.x[i] = -c.silo.width / 2 + margin + (static_cast<double>(col) + 0.5) * spacing + shake(rng);
    g.y[i] = (static_cast<double>(row) + 0.5) * spacing + shake(rng);
  }
  return g;
}

}  // namespace silo::dem
