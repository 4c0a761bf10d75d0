#include "continuum/stall_detector.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace silo::continuum {

namespace {

struct Band {
  double mean = 0, range = 0;
};

Band band_of(std::vector<double>::const_iterator first, std::vector<double>::const_iterator last) {
  const auto [lo, hi] = std::minmax_element(first, last);
  Band b;
  b.mean = std::accumulate(first, last, 0.0) / static_cast<double>(last - first);
  b.range = *hi - *lo;
  return b;
}

}  // namespace

std::optional<double> StallDetector::observe(double q, double du_rel) {
  q_.push_back(q);
  du_.push_back(du_rel);
  if (!(tolerance_ > 0) || window_ < 2 || q_.size() < 2 * window_) return std::nullopt;
  const auto end = q_.cend();
  const auto mid = end - static_cast<std::ptrdiff_t>(window_);
  const auto begin = mid - static_cast<std::ptrdiff_t>(window_);
  const Band last = band_of(mid, end), previous = band_of(begin, mid);
  const double scale = std::abs(last.mean);
  if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
  const double amplitude = last.range / scale;
  const bool settled = amplitude <= tolerance_ && previous.range / scale <= tolerance_ &&
                       std::abs(last.mean - previous.mean) / scale <= 0.1 * tolerance_;
  const auto du_end = du_.cend(), du_mid = du_end - static_cast<std::ptrdiff_t>(window_);
  const double du_last = *std::max_element(du_mid, du_end);
  const double du_previous = *std::max_element(du_mid - static_cast<std::ptrdiff_t>(window_), du_mid);
  if (!settled || !(du_last <= tolerance_) || !(du_last >= 0.8 * du_previous)) return std::nullopt;
  return amplitude;
}

}  // namespace silo::continuum
