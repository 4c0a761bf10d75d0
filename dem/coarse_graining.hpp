// Coarse graining with a Heaviside kernel of width w: square cells of side w (physics.md section 3).
// Per snapshot, with A = w^2 the cell area and sums over grains whose centre is in the cell:
//   mass, area (-> rho, phi), momentum m v, kinetic sum m v (x) v,
//   contact sum f_ij (x) r_ij lambda_ij,c over pairs (f_ij the force on i from j, r_ij = r_i - r_j,
//   lambda the fraction of the branch r_j -> r_i inside cell c; walls: the branch from the contact
//   point to the grain centre), and the base load per x bin (vertical force of the base contacts).
// Numerators and denominators are summed separately over snapshots (and runs) and divided at the
// end: V = <m v>/<m>, sigma^k = <m v (x) v>/A - <rho> V (x) V, sigma^c = <sum f (x) r lambda>/A.
// Sign: compressive positive. The sums are one flat vector, so runs and MPI ranks add them.
// Side walls (physics.md section 6, "wall traction"): per bin of height dy (by the contact point's
// y), both walls folded together, the number of contacts, their upward (shear) force, their normal
// force, and the downward velocity of the touching grain (centre, and at the contact point).
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "compare/case/case.hpp"
#include "compare/fields/field_set.hpp"
#include "dem/silo_system.hpp"

namespace silo::dem {

// The coarse-graining grid of a case: cells of side ~w over x in [-W/2, W/2], y in [0, H].
FieldGrid coarse_graining_grid(const Case& c);

// Channels of the per-cell sums, in this order, each grid.size() long, then the base bins.
enum Channel : std::size_t {
  kMass, kArea, kMomX, kMomY, kKinXX, kKinXY, kKinYY, kConXX, kConXY, kConYX, kConYY, kChannels
};
// Sums made with a smooth kernel (coarse_graining_kernel.hpp) have six more channels after these:
// the kernel-derivative sums grad rho and grad (rho V), i.e. sum m grad W and sum m v_a grad W.
enum GradientChannel : std::size_t {
  kDMassDx = kChannels, kDMassDy, kDMomXDx, kDMomXDy, kDMomYDx, kDMomYDy, kKernelChannels
};
// How the per-cell sums were made. heaviside: over the grains whose centre is in the cell (divided
// by the cell area at the end), kChannels channels. kernel: kernel-weighted sums at the cell
// centres, already per unit area, kKernelChannels channels. Fixed by the number of channels, so
// the run records (checkpoints, finished runs, MPI messages) need no more than the cells.
enum class SumsLayout { heaviside, kernel };

// Side-wall channels, each grid.ny bins of height dy, both walls summed. Signs (folded by the
// left-right mirror symmetry): shear = the wall's vertical force on the grain (upward positive,
// the direction that resists the downward flow); normal = the wall's force along its inward normal
// (>= 0); slip = -v_y of the touching grain's centre (downward positive); contact slip = the
// downward velocity of the grain's surface at the contact point, -v_y + R omega on the left wall
// (n = +x) and -v_y - R omega on the right one (the DEM's |v_t|, with the sign of the slip).
enum WallChannel : std::size_t {
  kWallContacts, kWallShear, kWallNormal, kWallSlip, kWallContactSlip, kWallChannels
};
// After the bins: the summed WallLoads::side_fy of the recorded steps (independent of the
// records, for the balance check) and the shear force of contacts outside the bins (above the
// grid, e.g. reinserted grains high on a wall).
enum WallTotal : std::size_t { kWallLoadsSideFy, kWallShearOutside, kWallTotals };
// After the totals: the distribution of the side-wall contacts' mobilised friction
// m = |F_t| / (mu_w F_n) inside the bins (physics.md section 6, "wall mobilisation"), which tells
// sliding (m = 1, the Coulomb cap) from the dashpot's partial grip (m < 1: a slow slip, the grain
// rolling on the wall). kMobilisationBins bins of width 1 / kMobilisationBins over [0, 1), then one
// for the contacts at the cap (m >= 1 - kAtCoulombLimit); the slots count contacts, then the same
// slots sum their normal force. Contacts without normal force, or walls without friction, are left out.
constexpr std::size_t kMobilisationBins = 20;
constexpr std::size_t kMobilisationSlots = kMobilisationBins + 1;
// At the cap the law gives |F_t| = mu_w |F_n| exactly (dem/contact_law.hpp), and on a vertical wall
// the recorded components are F_n and F_t themselves, so m = 1 to the last bit; the margin only
// guards against a compiler's contraction of mu_w |F_n|.
constexpr double kAtCoulombLimit = 1e-12;
enum MobilisationSum : std::size_t { kMobilisationCount, kMobilisationNormal, kMobilisationSums };

struct CoarseSums {
  FieldGrid grid;
  SumsLayout layout = SumsLayout::heaviside;
  std::vector<double> cells;    // channels(layout) * grid.size()
  std::vector<double> base_fy;  // grid.nx bins of width dx along x: summed vertical base force
  std::vector<double> wall;     // wall_size(grid.ny): side-wall bins, kWallTotals, mobilisation
  std::size_t snapshots = 0;

  explicit CoarseSums(const FieldGrid& g = {}, SumsLayout l = SumsLayout::heaviside);
  static std::size_t channels(SumsLayout l) {
    return l == SumsLayout::heaviside ? std::size_t{kChannels} : std::size_t{kKernelChannels};
  }
  double& at(std::size_t ch, std::size_t cell) { return cells[ch * grid.size() + cell]; }
  double at(std::size_t ch, std::size_t cell) const { return cells[ch * grid.size() + cell]; }
  double& wall_at(WallChannel ch, std::size_t bin) { return wall[ch * grid.ny + bin]; }
  double wall_at(WallChannel ch, std::size_t bin) const { return wall[ch * grid.ny + bin]; }
  double& wall_total(WallTotal t) { return wall[kWallChannels * grid.ny + t]; }
  double wall_total(WallTotal t) const { return wall[kWallChannels * grid.ny + t]; }
  double& mobilisation(MobilisationSum m, std::size_t slot) {
    return wall[kWallChannels * grid.ny + kWallTotals + m * kMobilisationSlots + slot];
  }
  double mobilisation(MobilisationSum m, std::size_t slot) const {
    return wall[kWallChannels * grid.ny + kWallTotals + m * kMobilisationSlots + slot];
  }
  static std::size_t wall_size(std::size_t ny) {
    return kWallChannels * ny + kWallTotals + kMobilisationSums * kMobilisationSlots;
  }
  void add(const CoarseSums& other);       // same grid and layout
  void subtract(const CoarseSums& other);  // same grid and layout (leave-one-out ensembles)
};

// Adds one snapshot of `s` (its last recorded contacts, see SiloSystem::advance_and_record) with
// Heaviside cells; `sums` must have the heaviside layout.
void accumulate_snapshot(const SiloSystem& s, CoarseSums& sums);

// The part of a snapshot every layout shares: the base load per x bin, the side-wall bins and the
// recorded side-wall force; counts the snapshot.
void accumulate_wall_records(const SiloSystem& s, CoarseSums& sums);

class CgKernel;

// The case's coarse graining: its grid and its kernel (coarse_graining.kernel; none for the
// Heaviside cells). What a discharge run uses, so that it need not know which kernel it is.
class CoarseGraining {
 public:
  explicit CoarseGraining(const Case& c);
  ~CoarseGraining();
  const FieldGrid& grid() const { return grid_; }
  CoarseSums empty_sums() const;
  void accumulate(const SiloSystem& s, CoarseSums& sums) const;

 private:
  FieldGrid grid_;
  std::unique_ptr<const CgKernel> kernel_;
};

// Fraction of the segment p -> q inside each grid cell it crosses; calls visit(cell, fraction)
// for the cells inside the grid (fractions of the parts outside the grid are dropped).
template <class Visit>
void for_each_segment_cell(const FieldGrid& g, double px, double py, double qx, double qy,
                           Visit&& visit);

// Averaged fields from the sums: phi, density, vx, vy, sigma_k_*, sigma_c_*, sigma_* (total,
// xy the symmetric part), then the derived fields of compare/fields/derived_fields.hpp. Kernel
// sums (layout kernel) go to fields_from_kernel_sums (coarse_graining_kernel.hpp), which adds
// the velocity gradient from the kernel's derivative.
FieldSet fields_from_sums(const CoarseSums& sums);

// The base stress profile sigma_yy^b(x_k) = <base force in bin k> / w.
std::vector<double> base_stress_profile(const CoarseSums& sums);

// The side walls' traction against height, per bin k of height dy (one wall: the folded sums / 2):
//   tau_w(y_k) = <shear force in bin k> / (2 dy),   sigma_n(y_k) = <normal force in bin k> / (2 dy),
//   slip(y_k) = sum of slips / number of contacts (NaN in a bin without contacts), likewise the
//   contact slip; mobilised friction tau_w / sigma_n (NaN where sigma_n = 0).
// shear_force = 2 sum_k tau_w dy + the force outside the bins = the mean total side-wall vertical
// force of the records; it equals side_fy_loads (WallLoads::side_fy averaged) to round-off.
// The mobilisation distribution (NaN without contacts): per slot the fraction of the contacts and
// the fraction of their normal force; slot kMobilisationBins is the Coulomb cap. at_limit_* are
// that slot's fractions: the share of the contacts, and of the normal load, that slide.
struct WallTractionProfile {
  std::vector<double> y, tau_w, sigma_n, slip_velocity, contact_slip_velocity, mobilised_friction;
  double shear_force = 0, normal_force = 0, side_fy_loads = 0;  // per snapshot, both walls
  double mobilised_friction_overall = 0;  // shear_force / normal_force (inside the bins)
  std::vector<double> mobilisation_lower, mobilisation_upper;           // slot edges of m
  std::vector<double> mobilisation_contacts, mobilisation_normal_force;  // fractions per slot
  double at_limit_contacts() const { return cap_slot(mobilisation_contacts); }
  double at_limit_normal_force() const { return cap_slot(mobilisation_normal_force); }
  static double cap_slot(const std::vector<double>& v) {
    return v.size() == kMobilisationSlots ? v.back() : std::numeric_limits<double>::quiet_NaN();
  }
};
WallTractionProfile wall_traction_profile(const CoarseSums& sums);

}  // namespace silo::dem

#include "dem/coarse_graining_segment.hpp"
