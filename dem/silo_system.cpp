#include "dem/silo_system.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "dem/thread_share.hpp"

namespace silo::dem {

ContactLaw grain_contact_law(const Case& c) {
  return ContactLaw::from_restitution(c.contact.stiffness * mean_grain_mass(c.grains.polydispersity),
                                      c.contact.restitution, c.contact.friction,
                                      c.contact.tangential_damping_ratio, c.contact.clip_attraction);
}

ContactLaw wall_contact_law(const Case& c) {
  // The walls' own tangential damping (issue 12), the grains' unless set (-1).
  const double ratio = c.contact.wall_tangential_damping_ratio < 0 ? c.contact.tangential_damping_ratio
                                                                    : c.contact.wall_tangential_damping_ratio;
  return ContactLaw::from_restitution(c.contact.stiffness * mean_grain_mass(c.grains.polydispersity),
                                      c.contact.wall_restitution, c.contact.wall_friction, ratio,
                                      c.contact.clip_attraction);
}

SiloSystem::SiloSystem(const Case& c, Particles grains, std::uint64_t seed)
    : SiloSystem(c, std::move(grains), seed, NoInitialForces{}) {
  rebuild();
  compute_forces();
}

SiloSystem::SiloSystem(const Case& c, Particles grains, std::uint64_t seed, NoInitialForces)
    : p_(std::move(grains)), dt_(c.dem.dt), skin_(c.dem.skin), rng_(seed) {
  geometry_.width = c.silo.width;
  geometry_.orifice = c.silo.orifice;
  geometry_.closed = true;
  pair_law_ = grain_contact_law(c);
  wall_law_ = wall_contact_law(c);
  for (std::size_t i = 0; i < p_.size(); ++i) p_.wall_eta[i] = wall_law_.eta_n(p_.mass[i]);
}

void SiloSystem::save(ArchiveWriter& w) const {
  if (!parked_.empty()) throw std::logic_error("SiloSystem::save with parked grains: call rebuild_now");
  for (const auto* array : p_.real_arrays()) w.put(*array);
  w.put(p_.id);
  w.put(geometry_.closed);
  w.put(steps_);
  w.put(reinserted_);
  w.put(outflow_mass_);
  w.put(gravity_x_);
  w.put(gravity_y_);
  w.put(list_.builds);
  std::ostringstream rng;
  rng << rng_;
  w.put(rng.str());
}

SiloSystem SiloSystem::restore(const Case& c, ArchiveReader& r) {
  Particles p;
  for (auto* array : p.real_arrays()) r.get(*array);
  r.get(p.id);
  SiloSystem s(c, std::move(p), 0, NoInitialForces{});
  s.geometry_.closed = r.get<bool>();
  s.steps_ = r.get<std::int64_t>();
  s.reinserted_ = r.get<std::int64_t>();
  s.outflow_mass_ = r.get<double>();
  s.gravity_x_ = r.get<double>();
  s.gravity_y_ = r.get<double>();
  const auto builds = r.get<std::int64_t>();
  std::string rng;
  r.get(rng);
  std::istringstream in(rng);
  in >> s.rng_;
  s.rebuild();  // the identity re-sort of a state saved right after a rebuild; forces kept
  s.list_.builds = builds;
  return s;
}

double SiloSystem::kinetic_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double inertia = 1.0 / p_.inv_inertia[i];
    e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i]) +
         0.5 * inertia * p_.omega[i] * p_.omega[i];
  }
  return e;
}

double SiloSystem::take_outflow_mass() {
  const double m = outflow_mass_;
  outflow_mass_ = 0;
  return m;
}

// Inside a run of steps, each step also starts the next one (step(true)); the last does not, so
// the state is at a whole step when the call returns.
void SiloSystem::advance(double duration) { advance_steps(std::llround(duration / dt_)); }

void SiloSystem::advance_steps(std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k) step(k + 1 < n);
}

void SiloSystem::advance_and_record(double duration) {
  const auto n = static_cast<std::int64_t>(std::llround(duration / dt_));
  for (std::int64_t k = 0; k + 1 < n; ++k) step(true);
  record_next_ = true;
  step(false);
  record_next_ = false;
}

namespace {

// v += (dt/2) F / m and w += (dt/2) tau / I.
void half_kick(std::size_t n, double h, double* __restrict vx, double* __restrict vy,
               double* __restrict w, const double* __restrict fx, const double* __restrict fy,
               const double* __restrict tq, const double* __restrict im,
               const double* __restrict ii) {
  for (std::size_t i = 0; i < n; ++i) {
    vx[i] += h * fx[i] * im[i];
    vy[i] += h * fy[i] * im[i];
    w[i] += h * tq[i] * ii[i];
  }
}

// x += dt v, reading the state once for the list-rebuild, outflow and exit bookkeeping.
// Vectorises: the file is compiled with reassociation allowed for these reductions
// (dem/CMakeLists.txt); their order is still fixed by the build, so a run stays deterministic.
DriftSummary drift(std::size_t n, double dt, double* __restrict x, double* __restrict y,
                   const double* __restrict vx, const double* __restrict vy,
                   const double* __restrict m, const double* __restrict xr,
                   const double* __restrict yr, double outflow_depth, double parked_below) {
  double max_d2 = 0, crossed = 0, lowest = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double y_old = y[i];
    const double y_new = y_old + dt * vy[i];
    const double x_new = x[i] + dt * vx[i];
    x[i] = x_new;
    y[i] = y_new;
    // +m for a downward crossing of y = 0, -m for an upward one, 0 otherwise.
    const double down = y_old >= 0.0 ? 1.0 : 0.0, up = y_new >= 0.0 ? 1.0 : 0.0;
    crossed += m[i] * (down - up);
    const double ddx = x_new - xr[i], ddy = y_new - yr[i];
    const double d2 = y_new > outflow_depth ? ddx * ddx + ddy * ddy : 0.0;
    max_d2 = std::max(max_d2, d2);
    lowest = std::min(lowest, y_new > parked_below ? y_new : 0.0);
  }
  return {max_d2, crossed, lowest};
}

}  // namespace

// Velocity Verlet: half kick, drift, forces at the new positions (with the half-step velocities
// in the dashpots), half kick. The drift also tracks the largest displacement since the last
// list build, the mass crossing y = 0 and grains that have left, so the state is read once.
// The grain loops go chunk by chunk (kDriftChunk grains, whose arrays stay in the first-level
// cache): half kick, drift and the pair kernel's records of a chunk (open_step); after the pair
// kernel its sums, walls and second half kick, and with start_next the next step's open_step of
// the chunk while its arrays are still in cache (advance: the velocity, force and mass arrays are
// then read once per step instead of twice). Every value is the one of whole-array passes, in the
// same order, so fused and unfused steps give the same trajectory bit for bit. With threads_ > 1
// one OpenMP team runs the step (set_threads): each thread its own whole chunks, the pairs in
// contiguous ranges; the bookkeeping and the rebuild's preparation on one thread.
void SiloSystem::step() { step(false); }

void SiloSystem::open_step(std::size_t c) {
  const std::size_t n = p_.size();
  const std::size_t a = c * kDriftChunk, b = std::min(n, a + kDriftChunk);
  half_kick(a, b, 0.5 * dt_);
  drift_parts_[c] = drift(b - a, dt_, p_.x.data() + a, p_.y.data() + a, p_.vx.data() + a, p_.vy.data() + a,
                               p_.mass.data() + a, p_.x_ref.data() + a, p_.y_ref.data() + a, kOutflowDepth,
                               0.5 * kParkedY);
  pack_records(a, b);
}

void SiloSystem::step(bool start_next) {
  const std::size_t n = p_.size();
  const double h = 0.5 * dt_;
  const std::size_t chunks = (n + kDriftChunk - 1) / kDriftChunk;
  drift_parts_.resize(chunks);
  const bool opened = opened_;  // the previous step did this one's open_step
  opened_ = false;
  std::exception_ptr failure;
#pragma omp parallel num_threads(threads_) if (threads_ > 1)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const auto [c0, c1] = thread_share(chunks, t, nt);
    const std::size_t g0 = std::min(n, c0 * kDriftChunk), g1 = std::min(n, c1 * kDriftChunk);
    if (!opened)
      for (std::size_t c = c0; c < c1; ++c) open_step(c);
#pragma omp barrier
#pragma omp single
    {
      try {
        // The chunks in order: the same sums for every thread count.
        DriftSummary d;
        for (std::size_t c = 0; c < chunks; ++c) {
          d.max_d2 = std::max(d.max_d2, drift_parts_[c].max_d2);
          d.crossed += drift_parts_[c].crossed;
          d.lowest = std::min(d.lowest, drift_parts_[c].lowest);
        }
        outflow_mass_ += d.crossed;
        ++steps_;
        if (d.lowest < kExitDepth) {
          for (std::size_t i = 0; i < n; ++i)
            if (p_.y[i] < kExitDepth && p_.y[i] > 0.5 * kParkedY) park(i);
        }
        const bool park_expired = !parked_.empty() && steps_ - first_park_step_ >= kMaxParkSteps;
        rebuilding_ = rebuild_due_ || park_expired || d.max_d2 > 0.25 * skin_ * skin_;
        if (rebuilding_) prepare_rebuild();
      } catch (...) {
        failure = std::current_exception();
      }
    }
    // The list itself by the whole team (every thread sees the same flags after the single), and
    // the records of the re-sorted grains.
    if (!failure && rebuilding_) {
      rebuild_list(t, nt);
      pack_records(g0, g1);
#pragma omp barrier
    }
    if (!failure) {
      pair_pass(t, nt);
      // The thread's sums, walls and second half kick on the grains of its chunks (a rebuild
      // re-sorted the grains, not their count), so the kick needs no barrier before it.
      if (record_next_) {
        grain_pass<true>(g0, g1);
        half_kick(g0, g1, h);
        if (start_next)
          for (std::size_t c = c0; c < c1; ++c) open_step(c);
      } else {
        for (std::size_t c = c0; c < c1; ++c) {
          const std::size_t a = c * kDriftChunk, b = std::min(n, a + kDriftChunk);
          grain_pass<false>(a, b);
          half_kick(a, b, h);
          if (start_next) open_step(c);
        }
      }
    }
  }
  if (failure) std::rethrow_exception(failure);
  opened_ = start_next;
  listed_pair_steps_ += static_cast<double>(list_.pairs());
  sum_wall_loads();
}

// v += h F / m and w += h tau / I for grains [a, b).
void SiloSystem::half_kick(std::size_t a, std::size_t b, double h) {
  silo::dem::half_kick(b - a, h, p_.vx.data() + a, p_.vy.data() + a, p_.omega.data() + a, p_.fx.data() + a,
                       p_.fy.data() + a, p_.torque.data() + a, p_.inv_mass.data() + a, p_.inv_inertia.data() + a);
}

void SiloSystem::pack_records(std::size_t a, std::size_t b) {
  pack_grain_records(kernel_, {p_.x.data(), p_.y.data(), p_.vx.data(), p_.vy.data(), p_.omega.data(), p_.radius.data()},
                     a, b, grain_records_.data());
}

// A parked grain sits far outside the silo, at rest and out of every contact, until reinserted.
void SiloSystem::park(std::size_t i) {
  if (parked_.empty()) first_park_step_ = steps_;
  parked_.push_back(static_cast<std::uint32_t>(i));
  p_.x[i] = p_.x_ref[i] = 1e9 + 4.0 * static_cast<double>(p_.id[i]);
  p_.y[i] = p_.y_ref[i] = kParkedY;
  p_.vx[i] = p_.vy[i] = p_.omega[i] = 0;
  pack_records(i, i + 1);  // parked after its chunk's records were written: the pair kernel must see it
}

void SiloSystem::reinsert_parked() {
  if (parked_.empty()) return;
  const double half = geometry_.half_width();
  const double band_lo = surface_ + kInsertGap;
  // Grains that could overlap a new one in the band: everything above the band's floor minus a
  // diameter (parked grains lie far below).
  std::vector<std::uint32_t> nearby;
  for (std::size_t j = 0; j < p_.size(); ++j)
    if (p_.y[j] > band_lo - 1.2) nearby.push_back(static_cast<std::uint32_t>(j));
  for (const std::uint32_t i : parked_) {
    const double r = p_.radius[i];
    std::uniform_real_distribution<double> ux(-half + r, half - r);
    for (int attempt = 0;; ++attempt) {
      // The band rises a little after every 50 failed attempts, so insertion always succeeds.
      const double lo = band_lo + 0.5 * static_cast<double>(attempt / 50);
      std::uniform_real_distribution<double> uy(lo, lo + kInsertBand);
      const double xc = ux(rng_), yc = uy(rng_);
      bool free = true;
      for (const std::uint32_t j : nearby) {
        const double dx = xc - p_.x[j], dy = yc - p_.y[j], s = r + p_.radius[j];
        if (dx * dx + dy * dy < s * s) {
          free = false;
          break;
        }
      }
      if (!free) continue;
      p_.x[i] = xc;
      p_.y[i] = yc;
      p_.vx[i] = p_.vy[i] = p_.omega[i] = 0;
      nearby.push_back(i);
      break;
    }
  }
  reinserted_ += static_cast<std::int64_t>(parked_.size());
  parked_.clear();
  first_park_step_ = -1;
}

double pile_surface(const Particles& p, double width) {
  constexpr double kDense = 0.5;
  std::vector<double> slab_area;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.y[i] < 0) continue;  // below the base, or parked
    const auto k = static_cast<std::size_t>(p.y[i]);
    if (k >= slab_area.size()) slab_area.resize(k + 1, 0.0);
    slab_area[k] += p.mass[i];  // rho = 1: mass = area
  }
  double previous = 1;
  for (std::size_t k = 0; k < slab_area.size(); ++k) {
    const double phi = slab_area[k] / width;
    if (phi < kDense) return static_cast<double>(k) + std::min(1.0, phi / previous);
    previous = phi;
  }
  return static_cast<double>(slab_area.size());
}

void SiloSystem::rebuild() {
  prepare_rebuild();
  rebuild_list(0, 1);
}

// The neighbour list (by every thread of a team, or by one with nt = 1) and the arrays sized to it.
void SiloSystem::rebuild_list(int t, int nt) {
  list_.rebuild(p_, pair_law_, skin_, -geometry_.half_width(), geometry_.half_width(), 0.0, t, nt);
#pragma omp single
  {
    rebuild_due_ = false;
    size_pair_arrays();
  }
}

// What comes before a list rebuild, on one thread: the pile surface and the parked grains' return.
void SiloSystem::prepare_rebuild() {
  surface_ = pile_surface(p_, geometry_.width);
  reinsert_parked();
}

// Pair forces in two passes over the half list (dem/pair_kernel.hpp): the vectorised per-pair
// force, then per grain the sum of its pairs' forces and gravity; walls last. kRecord (once per
// field sample) also stores the force of each pair that exerted one, for the coarse graining
// (pairs out of contact, and contacts whose force the clip has set to 0, add nothing to a stress).
template <bool kRecord>
void SiloSystem::compute_forces() {
  size_pair_arrays();
  pack_records(0, p_.size());
  pair_pass(0, 1);
  grain_pass<kRecord>(0, p_.size());
  sum_wall_loads();
}

void SiloSystem::size_pair_arrays() {
  const std::size_t pairs = list_.pairs();
  pair_fx_.resize(pairs);
  pair_fy_.resize(pairs);
  pair_ft_.resize(pairs);
  wall_parts_.resize(4 * list_.near_wall.size());
  grain_records_.resize(p_.size());
}

// Orphaned worksharing: called inside step()'s parallel region by every thread of its team, the
// single and barrier constructs bind to that team; called outside one (nt = 1), they are no-ops.
// The per-pair arrays must have the list's size (size_pair_arrays) and the grain records be
// packed. The pair kernel over thread t's range of pairs; the barrier makes every pair's force
// visible to the grain passes that follow.
void SiloSystem::pair_pass(int t, int nt) {
  const auto [k0, k1] = thread_share(list_.pairs(), t, nt);
  const PairKernelInput in{grain_records_.data(), list_.first.data() + k0, list_.partner.data() + k0,
                           list_.pair_eta.data() + k0, k1 - k0, pair_law_};
  pair_forces(kernel_, in, {pair_fx_.data() + k0, pair_fy_.data() + k0, pair_ft_.data() + k0});
#pragma omp barrier
}

// The sums and walls of grains [i0, i1), which are this thread's and nobody else's. The walls'
// loads are left in wall_parts_ for sum_wall_loads (after the team has joined).
template <bool kRecord>
void SiloSystem::grain_pass(std::size_t i0, std::size_t i1) {
  const PairSumInput sum{i1 - i0,           p_.mass.data() + i0,        p_.radius.data() + i0,
                         gravity_x_,          gravity_y_,                 list_.start.data() + i0,
                         list_.in_start.data() + i0, list_.in_pair.data(), pair_fx_.data(),
                         pair_fy_.data(),     pair_ft_.data()};
  sum_pair_forces(sum, p_.fx.data() + i0, p_.fy.data() + i0, p_.torque.data() + i0);
  if constexpr (kRecord) {
    // A recorded step (once per field sample): the records in list order, on one thread.
#pragma omp barrier
#pragma omp single
    {
      const std::size_t pairs = list_.pairs();
      pair_records_.clear();
      for (std::size_t k = 0; k < pairs; ++k)
        if (pair_fx_[k] != 0 || pair_fy_[k] != 0)
          pair_records_.push_back({list_.first[k], list_.partner[k], pair_fx_[k], pair_fy_[k]});
      wall_records_.clear();
      wall_forces<true>(0, list_.near_wall.size());
    }
  } else {
    // The grains' walls, right after their sums (the same per grain as serially).
    const auto& near = list_.near_wall;
    const auto e0 = static_cast<std::size_t>(std::lower_bound(near.begin(), near.end(), i0) - near.begin());
    const auto e1 = static_cast<std::size_t>(std::lower_bound(near.begin(), near.end(), i1) - near.begin());
    wall_forces<false>(e0, e1);
  }
}

template void SiloSystem::compute_forces<true>();
template void SiloSystem::compute_forces<false>();

// Wall contacts of the grains near a wall: the same law with m_eff = m_i. n points from the wall
// (or corner) into the grain, t = (-n_y, n_x); the wall is at rest. Entries [e0, e1) of the list's
// near_wall (sorted by grain, so a thread's grains are a contiguous run of it): each adds its
// contacts to its own grain and keeps its vertical loads in wall_parts_ (left side, right side,
// base, corner), which sum_wall_loads adds up in list order (the order of one thread).
template <bool kRecord>
void SiloSystem::wall_forces(std::size_t e0, std::size_t e1) {
  const double half = geometry_.half_width(), half_d = geometry_.half_orifice();
  const bool closed = geometry_.closed;
  for (std::size_t e = e0; e < e1; ++e) {
    const std::uint32_t i = list_.near_wall[e];
    double* load = &wall_parts_[4 * e];
    load[0] = load[1] = load[2] = load[3] = 0.0;
    auto apply = [&](double delta, double nx, double ny, double& into, WallKind kind) {
      const double vn = p_.vx[i] * nx + p_.vy[i] * ny;
      const double vt = -p_.vx[i] * ny + p_.vy[i] * nx - p_.radius[i] * p_.omega[i];
      const ContactForce f = contact_force(wall_law_, delta, vn, vt, p_.wall_eta[i]);
      const double fcx = f.fn * nx - f.ft * ny, fcy = f.fn * ny + f.ft * nx;
      p_.fx[i] += fcx;
      p_.fy[i] += fcy;
      p_.torque[i] -= p_.radius[i] * f.ft;
      into = fcy;
      if constexpr (kRecord) {
        // The contact point lies on the wall, a distance r - delta from the centre along -n.
        const double reach = p_.radius[i] - delta;
        wall_records_.push_back({i, kind, p_.x[i] - reach * nx, p_.y[i] - reach * ny, fcx, fcy});
      }
    };
    const double xi = p_.x[i], yi = p_.y[i], ri = p_.radius[i];
    if (yi < 0.5 * kParkedY) continue;  // parked since the list was built: out of the silo
    if (const double d = ri - (xi + half); d > 0) apply(d, 1, 0, load[0], WallKind::side);
    if (const double d = ri - (half - xi); d > 0) apply(d, -1, 0, load[1], WallKind::side);
    if (closed || (std::fabs(xi) >= half_d && yi > 0)) {
      if (const double d = ri - yi; d > 0 && yi > 0) apply(d, 0, 1, load[2], WallKind::base);
      continue;
    }
    // Open orifice: the nearest point of the base is one of the corners (+-D/2, 0).
    const double cx = xi < 0 ? -half_d : half_d;
    const double dx = xi - cx, dy = yi;
    const double d2 = dx * dx + dy * dy;
    if (d2 < ri * ri && d2 > 0) {
      const double dist = std::sqrt(d2);
      apply(ri - dist, dx / dist, dy / dist, load[3], WallKind::corner);
    }
  }
}

// The walls' loads in near_wall order, a contact at a time (an absent contact adds +0).
void SiloSystem::sum_wall_loads() {
  loads_ = {};
  for (std::size_t e = 0; e < list_.near_wall.size(); ++e) {
    const double* load = &wall_parts_[4 * e];
    loads_.side_fy += load[0];
    loads_.side_fy += load[1];
    loads_.base_fy += load[2];
    loads_.corner_fy += load[3];
  }
}

}  // namespace silo::dem
