// The DEM silo: grains, walls and the velocity Verlet step (physics.md sections 1-2).
// Walls: side walls x = -W/2 and x = W/2, the base y = 0 on both sides of the orifice |x| < D/2,
// and the two orifice corners (+-D/2, 0) as point contacts; all use the wall contact law.
// Continuous discharge: a grain whose centre falls below exit_depth is parked and reinserted at
// the next neighbour-list rebuild at a random x in a band just above the pile surface, at rest,
// overlapping none. The surface is where the dense pile ends (pile_surface below), not the highest
// grain: a band that followed the highest grain would climb on the falling grains themselves.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "compare/case/case.hpp"
#include "compare/io/binary_archive.hpp"
#include "dem/contact_law.hpp"
#include "dem/neighbor_list.hpp"
#include "dem/pair_kernel.hpp"
#include "dem/particles.hpp"

namespace silo::dem {

// Forces the walls exerted during the last force evaluation, for global balances.
struct WallLoads {
  double base_fy = 0;     // vertical force of the base segments on the grains
  double corner_fy = 0;   // vertical force of the orifice corners
  double side_fy = 0;     // vertical (friction) force of the side walls
};

// A contact force of the last recorded step: on grain i from j (pairs) or from a wall, acting at
// the contact point (px, py). For pairs the branch runs from grain j's centre to grain i's.
enum class WallKind : unsigned char { side, base, corner };
struct PairContactRecord {
  std::uint32_t i, j;
  double fx, fy;
};
struct WallContactRecord {
  std::uint32_t i;
  WallKind kind;
  double px, py, fx, fy;
};

struct SiloGeometry {
  double width = 40, orifice = 14;
  bool closed = true;  // the orifice is shut (filling, settling, or orifice = 0)
  double half_width() const { return width / 2; }
  double half_orifice() const { return orifice / 2; }
};

// The contact laws of a case: k_n from [contact] stiffness in units of m g / d (m the mean mass).
ContactLaw grain_contact_law(const Case& c);
ContactLaw wall_contact_law(const Case& c);

// The pile surface: scanning 1 d slabs up from the base, the first slab whose area fraction
// (grain centres in the slab) falls below 0.5, entered by the fraction it is filled relative to
// the slab below. Falling reinserted grains (area fraction ~0.3) do not count as pile.
double pile_surface(const Particles& p, double width);

// The reductions of the drift over a chunk of grains (SiloSystem::step).
struct DriftSummary {
  double max_d2 = 0;   // largest squared displacement since the list build (outflow excluded)
  double crossed = 0;  // net mass through y = 0, downwards positive
  double lowest = 0;   // lowest centre of a grain that is not parked
};

class SiloSystem {
 public:
  static constexpr double kExitDepth = -3.0;     // grains below this have left the silo [d]
  static constexpr double kInsertGap = 1.0;      // band starts this far above the surface [d]
  static constexpr double kInsertBand = 3.0;     // band height [d]
  static constexpr double kParkedY = -1e9;       // parked grains wait here, out of every contact
  static constexpr std::int64_t kMaxParkSteps = 1000;  // a parked grain waits at most this long
  // Grains more than a diameter below the base are in free fall out of the silo: they touch only
  // each other, so their displacement does not trigger list rebuilds (the fastest grains of the
  // system would otherwise set the rebuild rate).
  static constexpr double kOutflowDepth = -1.5;

  SiloSystem(const Case& c, Particles grains, std::uint64_t seed);

  // The complete dynamic state (grains with their forces, counters, random stream). Saved right
  // after rebuild_now(), restore() continues the trajectory bit for bit: the re-sort is then the
  // identity and the stored forces are the ones the next half kick needs.
  void save(ArchiveWriter& w) const;
  static SiloSystem restore(const Case& c, ArchiveReader& r);

  void step();                         // one velocity Verlet step of dt
  void advance(double duration);       // whole steps covering `duration`
  void advance_steps(std::int64_t n);  // n steps
  // Like advance, but the last step records every contact force it applied (for coarse
  // graining); the records stay valid until the next step or rebuild.
  void advance_and_record(double duration);
  const std::vector<PairContactRecord>& pair_contacts() const { return pair_records_; }
  const std::vector<WallContactRecord>& wall_contacts() const { return wall_records_; }
  // Re-sorts and rebuilds the neighbour list now. Forces are carried along, so the trajectory is
  // unchanged up to summation order; a checkpoint written right after it restarts exactly.
  void rebuild_now() { rebuild(); }
  void open_orifice() { geometry_.closed = geometry_.orifice <= 0; }  // orifice 0 stays shut

  const Particles& particles() const { return p_; }
  Particles& mutable_particles() { return p_; }
  const ContactLaw& pair_law() const { return pair_law_; }
  const ContactLaw& wall_law() const { return wall_law_; }
  const SiloGeometry& geometry() const { return geometry_; }
  const NeighborList& neighbors() const { return list_; }
  const WallLoads& wall_loads() const { return loads_; }
  double time() const { return static_cast<double>(steps_) * dt_; }
  double dt() const { return dt_; }
  std::int64_t steps() const { return steps_; }
  // The listed pairs summed over the steps this object has taken (not checkpointed): what the
  // pair kernel has looped over (bench).
  double listed_pair_steps() const { return listed_pair_steps_; }
  std::int64_t reinserted() const { return reinserted_; }
  double kinetic_energy() const;       // translational + rotational [rho g d^3]
  // Net mass that crossed y = 0 downwards since the last call, and reset.
  double take_outflow_mass();
  double surface_height() const { return surface_; }  // pile_surface at the last rebuild [d]
  // Gravity in units of g; (0, -1) by default. Verification tests switch it off or tilt it.
  void set_gravity(double gx, double gy) {
    gravity_x_ = gx;
    gravity_y_ = gy;
    compute_forces();
  }
  // Threads of one run (docs/performance.md, issue 11): step() spreads the half kicks, the drift,
  // the pair kernel and the per-grain sums over a team of this many OpenMP threads, each on a
  // contiguous range of pairs or of grains (the grains are sorted by cell, so a range is a slab of
  // the silo). Every per-pair and per-grain value is computed by the same code in the same order
  // whatever the count, and the drift's reductions are taken over fixed chunks of kDriftChunk
  // grains summed in chunk order, so T threads give the serial trajectory and outflow bit for bit
  // (tested). The team rebuilds the neighbour list; parking and reinsertion stay on one thread;
  // each thread does the walls of its own grains.
  void set_threads(int threads) { threads_ = threads < 1 ? 1 : threads; }
  int threads() const { return threads_; }
  static constexpr std::size_t kDriftChunk = 256;
  // The pair kernel variant (dem/pair_kernel.hpp; default_kernel_variant() at construction).
  // Setting it recomputes the forces; tests compare the variants.
  KernelVariant kernel_variant() const { return kernel_; }
  void set_kernel_variant(KernelVariant v) {
    kernel_ = v;
    compute_forces();
  }

 private:
  struct NoInitialForces {};
  SiloSystem(const Case& c, Particles grains, std::uint64_t seed, NoInitialForces);
  template <bool kRecord>
  void compute_forces();
  void compute_forces() { compute_forces<false>(); }
  // The force evaluation by thread t of a team of nt (nt = 1 outside a parallel region): the pair
  // kernel over the thread's pairs (then a barrier), and the sums and walls of grains [i0, i1)
  // (the team's ranges cover every grain once).
  void pair_pass(int t, int nt);
  template <bool kRecord>
  void grain_pass(std::size_t i0, std::size_t i1);
  void half_kick(std::size_t a, std::size_t b, double h);  // grains [a, b)
  // One step; with start_next it also does the next step's open_step, chunk by chunk, so the next
  // call must be a step (advance and advance_and_record; the state between is not a whole step).
  void step(bool start_next);
  void open_step(std::size_t chunk);  // half kick, drift (its reductions) and records of a chunk
  void pack_records(std::size_t a, std::size_t b);          // grain_records_ of grains [a, b)
  void size_pair_arrays();  // the pair, wall and grain-record arrays to the list's sizes
  template <bool kRecord>
  void wall_forces(std::size_t e0, std::size_t e1);
  void sum_wall_loads();
  void park(std::size_t i);
  void reinsert_parked();
  void rebuild();
  void prepare_rebuild();
  void rebuild_list(int t, int nt);

  Particles p_;
  SiloGeometry geometry_;
  ContactLaw pair_law_, wall_law_;
  NeighborList list_;
  KernelVariant kernel_ = default_kernel_variant();
  int threads_ = 1;
  bool rebuilding_ = false;          // this step rebuilds the list (set by one thread of the team)
  std::vector<DriftSummary> drift_parts_;  // per drift chunk
  std::vector<double> wall_parts_;   // per near_wall entry: fy of left, right side, base, corner
  std::vector<double> pair_fx_, pair_fy_, pair_ft_;  // per listed pair (dem/pair_kernel.hpp)
  std::vector<GrainRecord> grain_records_;           // the pair kernel's copy of the grain state
  WallLoads loads_;
  double dt_, skin_;
  std::int64_t steps_ = 0, reinserted_ = 0;
  double outflow_mass_ = 0;
  std::vector<std::uint32_t> parked_;
  std::int64_t first_park_step_ = -1;
  double surface_ = 0;
  double gravity_x_ = 0, gravity_y_ = -1;
  bool rebuild_due_ = true;
  std::mt19937_64 rng_;
  bool record_next_ = false;
  double listed_pair_steps_ = 0;
  bool opened_ = false;              // the last step did the next one's open_step (step(true))
  std::vector<PairContactRecord> pair_records_;
  std::vector<WallContactRecord> wall_records_;
};

}  // namespace silo::dem
