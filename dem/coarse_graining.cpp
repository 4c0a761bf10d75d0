#include "dem/coarse_graining.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "compare/fields/derived_fields.hpp"
#include "dem/cg_kernel.hpp"
#include "dem/coarse_graining_kernel.hpp"

namespace silo::dem {

FieldGrid coarse_graining_grid(const Case& c) {
  FieldGrid g;
  const double w = c.coarse_graining.width;
  g.nx = static_cast<std::size_t>(std::max(1.0, std::round(c.silo.width / w)));
  g.dx = c.silo.width / static_cast<double>(g.nx);  // = w when W is a multiple of w
  g.dy = g.dx;
  g.ny = static_cast<std::size_t>(std::max(1.0, std::ceil(c.silo.fill_height / g.dy)));
  g.x0 = -c.silo.width / 2;
  g.y0 = 0;
  return g;
}

CoarseSums::CoarseSums(const FieldGrid& g, SumsLayout l)
    : grid(g),
      layout(l),
      cells(channels(l) * g.size(), 0.0),
      base_fy(g.nx, 0.0),
      wall(wall_size(g.ny), 0.0) {}

void CoarseSums::add(const CoarseSums& other) {
  if (other.layout != layout || other.cells.size() != cells.size())
    throw std::invalid_argument("coarse-graining sums of different grids or kernels cannot be combined");
  for (std::size_t k = 0; k < cells.size(); ++k) cells[k] += other.cells[k];
  for (std::size_t k = 0; k < base_fy.size(); ++k) base_fy[k] += other.base_fy[k];
  for (std::size_t k = 0; k < wall.size(); ++k) wall[k] += other.wall[k];
  snapshots += other.snapshots;
}

void CoarseSums::subtract(const CoarseSums& other) {
  if (other.layout != layout || other.cells.size() != cells.size())
    throw std::invalid_argument("coarse-graining sums of different grids or kernels cannot be combined");
  for (std::size_t k = 0; k < cells.size(); ++k) cells[k] -= other.cells[k];
  for (std::size_t k = 0; k < base_fy.size(); ++k) base_fy[k] -= other.base_fy[k];
  for (std::size_t k = 0; k < wall.size(); ++k) wall[k] -= other.wall[k];
  snapshots -= other.snapshots;
}

namespace {

bool cell_of(const FieldGrid& g, double x, double y, std::size_t& cell) {
  const double cx = std::floor((x - g.x0) / g.dx), cy = std::floor((y - g.y0) / g.dy);
  if (cx < 0 || cy < 0 || cx >= static_cast<double>(g.nx) || cy >= static_cast<double>(g.ny))
    return false;
  cell = g.index(static_cast<std::size_t>(cx), static_cast<std::size_t>(cy));
  return true;
}

void add_branch(CoarseSums& sums, double px, double py, double qx, double qy, double fx,
                double fy) {
  // Branch vector r = q - p (from partner or contact point to the grain centre), force f on the
  // grain: the dyad f (x) r, shared among the cells along the branch.
  const double rx = qx - px, ry = qy - py;
  for_each_segment_cell(sums.grid, px, py, qx, qy, [&](std::size_t cell, double frac) {
    sums.at(kConXX, cell) += frac * fx * rx;
    sums.at(kConXY, cell) += frac * fx * ry;
    sums.at(kConYX, cell) += frac * fy * rx;
    sums.at(kConYY, cell) += frac * fy * ry;
  });
}

// One side-wall contact into the folded wall bins (signs: coarse_graining.hpp, WallChannel). The
// wall's inward normal is +x on the left wall (contact point x < 0) and -x on the right one.
void add_side_wall_contact(CoarseSums& sums, const Particles& p, const WallContactRecord& c,
                           double wall_friction) {
  const FieldGrid& g = sums.grid;
  const double bin = std::floor((c.py - g.y0) / g.dy);
  if (!(bin >= 0 && bin < static_cast<double>(g.ny))) {
    sums.wall_total(kWallShearOutside) += c.fy;
    return;
  }
  const auto k = static_cast<std::size_t>(bin);
  const double nx = c.px < 0 ? 1.0 : -1.0;
  const double slip = -p.vy[c.i];
  const double fn = c.fx * nx;  // on a vertical wall F_n = f_x n_x and F_t = f_y exactly (wall_forces)
  sums.wall_at(kWallContacts, k) += 1;
  sums.wall_at(kWallShear, k) += c.fy;
  sums.wall_at(kWallNormal, k) += fn;
  sums.wall_at(kWallSlip, k) += slip;
  sums.wall_at(kWallContactSlip, k) += slip + nx * p.radius[c.i] * p.omega[c.i];
  // The contact's mobilised friction m = |F_t| / (mu_w F_n).
  if (!(fn > 0) || !(wall_friction > 0)) return;
  const double m = std::fabs(c.fy) / (wall_friction * fn);
  const std::size_t slot =
      m >= 1 - kAtCoulombLimit
          ? kMobilisationBins
          : std::min(kMobilisationBins - 1, static_cast<std::size_t>(m * kMobilisationBins));
  sums.mobilisation(kMobilisationCount, slot) += 1;
  sums.mobilisation(kMobilisationNormal, slot) += fn;
}

}  // namespace

void accumulate_snapshot(const SiloSystem& s, CoarseSums& sums) {
  if (sums.layout != SumsLayout::heaviside)
    throw std::invalid_argument("accumulate_snapshot: the sums were made for a smooth kernel");
  const Particles& p = s.particles();
  const FieldGrid& g = sums.grid;
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::size_t cell;
    if (!cell_of(g, p.x[i], p.y[i], cell)) continue;
    const double m = p.mass[i];
    sums.at(kMass, cell) += m;
    sums.at(kArea, cell) += m;  // rho = 1: a grain's mass equals its area
    sums.at(kMomX, cell) += m * p.vx[i];
    sums.at(kMomY, cell) += m * p.vy[i];
    sums.at(kKinXX, cell) += m * p.vx[i] * p.vx[i];
    sums.at(kKinXY, cell) += m * p.vx[i] * p.vy[i];
    sums.at(kKinYY, cell) += m * p.vy[i] * p.vy[i];
  }
  for (const PairContactRecord& c : s.pair_contacts())
    add_branch(sums, p.x[c.j], p.y[c.j], p.x[c.i], p.y[c.i], c.fx, c.fy);
  for (const WallContactRecord& c : s.wall_contacts())
    add_branch(sums, c.px, c.py, p.x[c.i], p.y[c.i], c.fx, c.fy);
  accumulate_wall_records(s, sums);
}

void accumulate_wall_records(const SiloSystem& s, CoarseSums& sums) {
  const Particles& p = s.particles();
  const FieldGrid& g = sums.grid;
  for (const WallContactRecord& c : s.wall_contacts()) {
    if (c.kind == WallKind::base) {
      const double bin = std::floor((c.px - g.x0) / g.dx);
      if (bin >= 0 && bin < static_cast<double>(g.nx)) sums.base_fy[static_cast<std::size_t>(bin)] += c.fy;
    }
    if (c.kind == WallKind::side) add_side_wall_contact(sums, p, c, s.wall_law().mu);
  }
  sums.wall_total(kWallLoadsSideFy) += s.wall_loads().side_fy;
  ++sums.snapshots;
}

CoarseGraining::CoarseGraining(const Case& c)
    : grid_(coarse_graining_grid(c)), kernel_(make_cg_kernel(c.coarse_graining)) {}

CoarseGraining::~CoarseGraining() = default;

CoarseSums CoarseGraining::empty_sums() const {
  return CoarseSums(grid_, kernel_ ? SumsLayout::kernel : SumsLayout::heaviside);
}

void CoarseGraining::accumulate(const SiloSystem& s, CoarseSums& sums) const {
  if (kernel_) accumulate_kernel_snapshot(s, *kernel_, sums);
  else accumulate_snapshot(s, sums);
}

FieldSet fields_from_sums(const CoarseSums& sums) {
  const FieldGrid& g = sums.grid;
  const std::size_t n = g.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool kernel = sums.layout == SumsLayout::kernel;
  const double snapshots = static_cast<double>(std::max<std::size_t>(sums.snapshots, 1));
  // Heaviside cell sums are per cell, kernel sums already per unit area.
  const double norm = kernel ? 1.0 / snapshots : 1.0 / (snapshots * g.dx * g.dy);
  FieldSet fs;
  fs.grid = g;
  auto make = [&](const char* name, const char* unit, const char* description) -> std::vector<double>& {
    Field& f = fs.fields[name];
    f.unit = unit;
    f.description = description;
    f.value.assign(n, nan);
    return f.value;
  };
  auto& phi = make("phi", "1", kernel ? "packing fraction (kernel-weighted grain area per unit area)"
                                     : "packing fraction (grain area of centres in the cell / cell area)");
  auto& rho = make("density", "rho", "mass density");
  auto& vx = make("vx", "sqrt(g d)", "mass-weighted velocity, x");
  auto& vy = make("vy", "sqrt(g d)", "mass-weighted velocity, y");
  auto& kxx = make("sigma_k_xx", "rho g d", "kinetic stress xx");
  auto& kxy = make("sigma_k_xy", "rho g d", "kinetic stress xy");
  auto& kyy = make("sigma_k_yy", "rho g d", "kinetic stress yy");
  auto& cxx = make("sigma_c_xx", "rho g d", "contact stress xx");
  auto& cxy = make("sigma_c_xy", "rho g d", "contact stress xy (symmetric part)");
  auto& cyy = make("sigma_c_yy", "rho g d", "contact stress yy");
  auto& sxx = make("sigma_xx", "rho g d", "total stress xx, compressive positive");
  auto& sxy = make("sigma_xy", "rho g d", "total stress xy");
  auto& syy = make("sigma_yy", "rho g d", "total stress yy, compressive positive");
  for (std::size_t c = 0; c < n; ++c) {
    const double mass = sums.at(kMass, c);
    phi[c] = sums.at(kArea, c) * norm;
    rho[c] = mass * norm;
    cxx[c] = sums.at(kConXX, c) * norm;
    cxy[c] = 0.5 * (sums.at(kConXY, c) + sums.at(kConYX, c)) * norm;
    cyy[c] = sums.at(kConYY, c) * norm;
    if (mass > 0) {
      vx[c] = sums.at(kMomX, c) / mass;
      vy[c] = sums.at(kMomY, c) / mass;
      kxx[c] = sums.at(kKinXX, c) * norm - rho[c] * vx[c] * vx[c];
      kxy[c] = sums.at(kKinXY, c) * norm - rho[c] * vx[c] * vy[c];
      kyy[c] = sums.at(kKinYY, c) * norm - rho[c] * vy[c] * vy[c];
    } else {
      kxx[c] = kxy[c] = kyy[c] = 0;
    }
    sxx[c] = kxx[c] + cxx[c];
    sxy[c] = kxy[c] + cxy[c];
    syy[c] = kyy[c] + cyy[c];
  }
  if (kernel) add_kernel_velocity_gradient(sums, fs);  // before the derived fields, which use it
  add_derived_fields(fs);
  return fs;
}

std::vector<double> base_stress_profile(const CoarseSums& sums) {
  std::vector<double> profile(sums.base_fy.size());
  const double snapshots = static_cast<double>(std::max<std::size_t>(sums.snapshots, 1));
  for (std::size_t k = 0; k < profile.size(); ++k)
    profile[k] = sums.base_fy[k] / (snapshots * sums.grid.dx);
  return profile;
}

WallTractionProfile wall_traction_profile(const CoarseSums& sums) {
  const FieldGrid& g = sums.grid;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double snapshots = static_cast<double>(std::max<std::size_t>(sums.snapshots, 1));
  const double per_length = 1.0 / (2.0 * snapshots * g.dy);  // two walls, per unit height
  WallTractionProfile w;
  double shear = 0, normal = 0;
  for (std::size_t k = 0; k < g.ny; ++k) {
    const double n = sums.wall_at(kWallContacts, k);
    const double tau = sums.wall_at(kWallShear, k) * per_length;
    const double sn = sums.wall_at(kWallNormal, k) * per_length;
    w.y.push_back(g.y_centre(k));
    w.tau_w.push_back(tau);
    w.sigma_n.push_back(sn);
    w.slip_velocity.push_back(n > 0 ? sums.wall_at(kWallSlip, k) / n : nan);
    w.contact_slip_velocity.push_back(n > 0 ? sums.wall_at(kWallContactSlip, k) / n : nan);
    w.mobilised_friction.push_back(sn > 0 ? tau / sn : nan);
    shear += sums.wall_at(kWallShear, k);
    normal += sums.wall_at(kWallNormal, k);
  }
  w.shear_force = (shear + sums.wall_total(kWallShearOutside)) / snapshots;
  w.normal_force = normal / snapshots;
  w.side_fy_loads = sums.wall_total(kWallLoadsSideFy) / snapshots;
  w.mobilised_friction_overall = normal > 0 ? shear / normal : nan;
  double contacts = 0, load = 0;
  for (std::size_t slot = 0; slot < kMobilisationSlots; ++slot) {
    contacts += sums.mobilisation(kMobilisationCount, slot);
    load += sums.mobilisation(kMobilisationNormal, slot);
  }
  for (std::size_t slot = 0; slot < kMobilisationSlots; ++slot) {
    const bool cap = slot == kMobilisationBins;
    w.mobilisation_lower.push_back(cap ? 1.0 : static_cast<double>(slot) / kMobilisationBins);
    w.mobilisation_upper.push_back(cap ? 1.0 : static_cast<double>(slot + 1) / kMobilisationBins);
    w.mobilisation_contacts.push_back(contacts > 0 ? sums.mobilisation(kMobilisationCount, slot) / contacts : nan);
    w.mobilisation_normal_force.push_back(load > 0 ? sums.mobilisation(kMobilisationNormal, slot) / load : nan);
  }
  return w;
}

}  // namespace silo::dem
