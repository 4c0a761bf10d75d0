// Accepting a steady iteration that has stalled in a limit cycle (docs/continuum-numerics.md
// section 12). The nonlocal model's coupled Picard iteration can end, at small A, in a cycle in
// which the orifice flux Q no longer moves beyond a few 1e-4 of itself while du/u stays near 1e-4
// and the fluidity keeps changing at ~1e-3 in the walls' shear zones: the inner Newton solve of
// the fluidity does not converge there (the cusp of xi and the kink of g_loc at mu = mu_s), so the
// iterate wanders around the fixed point instead of reaching it. Such a state is a solution to
// within the cycle's amplitude. StallDetector decides when the iteration has stalled in a band:
// over two consecutive windows of W iterations,
//  - Q has settled: each window's range (max - min) / |mean| is below the tolerance and the window
//    mean moved by less than a tenth of it (a drift of at most tol / 10 per W iterations);
//  - the velocity update is small but has stopped falling: the last window's largest du/u is below
//    the tolerance too (no velocity moves by more than that fraction of max |u| per iteration; the
//    compressible model's non-converging central-flux solve keeps Q flat to 4e-5 while du/u grows
//    past 1e-3) and at least 0.8 of the previous window's (a converging linear tail falls faster:
//    0.99 per iteration gives 0.6).
// The amplitude it returns, the last window's relative range of Q, is the solve's iteration error
// of Q; the caller reports it and the grid error (grid_error.cpp) adds it to the discretisation
// error.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

namespace silo::continuum {

class StallDetector {
 public:
  // tolerance: the largest relative band of Q accepted (0: never accept); window: W iterations.
  StallDetector(double tolerance, std::size_t window) : tolerance_(tolerance), window_(window) {}

  // Records one iteration's Q and velocity update du/u. Returns the band's relative amplitude once
  // the last two windows show a stall as above, else nothing.
  std::optional<double> observe(double q, double du_rel);

 private:
  double tolerance_;
  std::size_t window_;
  std::vector<double> q_, du_;
};

}  // namespace silo::continuum
