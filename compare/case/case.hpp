// The case as a user describes it: one TOML file drives both the DEM and the continuum side.
// Every quantity is in the paper's dimensionless units (mean diameter d, grain areal density rho,
// gravity g); docs/cases.md documents each key with its unit, default and range.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace silo {

// The values of rheology.model, one model file each (continuum/rheology_model.hpp): the case
// schema, the commands' checks and their help list them from here.
inline const std::vector<std::string>& rheology_model_names() {
  static const std::vector<std::string> names{"mu_of_I", "mu_of_I_phi_of_I", "mu_of_I_dilatancy", "nonlocal"};
  return names;
}
// "a, b, c": the names for a message.
inline std::string rheology_model_list() {
  std::string s;
  for (const auto& n : rheology_model_names()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

struct SiloSpec {
  double width = 40.0;        // W [d]
  double orifice = 14.0;      // D [d]; 0 closes the silo (static Janssen column)
  double fill_height = 50.0;  // H [d]
};

struct GrainSpec {
  double polydispersity = 0.1;  // p: diameters uniform in [1-p, 1+p] [d]
  std::int64_t count = 0;       // N; 0 = derived from fill_height at the paper's packing
};

struct ContactSpec {
  double stiffness = 1e6;               // k_n [m g / d], m the mean grain mass
  double restitution = 0.9;             // e_p between grains
  double friction = 0.4;                // mu_p between grains
  double wall_restitution = 0.9;        // e_w grain-wall
  double wall_friction = 0.4;           // mu_w grain-wall
  double tangential_damping_ratio = 1;  // eta_t / eta_n
  // eta_t / eta_n of grain-wall contacts; -1 (default): the grains' tangential_damping_ratio
  double wall_tangential_damping_ratio = -1;
  bool clip_attraction = true;          // F_n >= 0 (no cohesion)
};

struct DemSpec {
  double dt = 1e-4;               // time step [sqrt(d/g)]
  std::int64_t runs = 1;          // independent runs in the ensemble
  std::int64_t seed = 1;          // base seed; run r uses a seed derived from (seed, r)
  double settle_time = 40.0;      // longest settling with the orifice closed [sqrt(d/g)]
  double settle_energy = 1e-3;    // settled when kinetic energy per grain < this [m g d]
  double transient_time = 20.0;   // discharge before measuring [sqrt(d/g)]
  double average_time = 80.0;     // steady window that is measured [sqrt(d/g)]
  double sample_interval = 0.5;   // time between samples of the flow and fields [sqrt(d/g)]
  double block_time = 5.0;        // block length for block-averaged standard errors [sqrt(d/g)]
  double skin = 0.3;              // Verlet-list skin [d]
  double checkpoint_interval = 0; // wall-clock seconds between checkpoints; 0 = only on signal
};

struct CoarseGrainingSpec {
  double width = 1.0;  // w: side of the Heaviside (square) cells and of the output grid's cells [d]
  // How a grain's contributions are spread (dem/cg_kernel.hpp, physics.md section 6.1):
  // "heaviside" (the paper's square cells), "lucy" or "gaussian" (smooth, evaluated at the
  // output grid's cell centres, velocity gradients from the kernel's derivative).
  std::string kernel = "heaviside";
  double lucy_cutoff = 1.5;      // c: support radius of the Lucy kernel [d]
  double gaussian_sigma = 0.5;   // standard deviation of the Gaussian [d]
  double gaussian_cutoff = 3.0;  // the Gaussian's support radius, in units of gaussian_sigma
  double critical_gradient = 0.01;  // |dv_y/dy| that defines the transition point [sqrt(g/d)]
};

struct RheologySpec {
  double mu_s = 0.32;
  double mu_2 = 0.60;
  double I0 = 0.40;
  double eta_min = 1.0;    // [rho d sqrt(g d)]
  double eta_max = 1e4;    // [rho d sqrt(g d)]
  double p_min = 1e-3;     // pressure floor used in mu(I) [rho g d]
  std::string regularisation = "clamp";  // "clamp" or "barker_gray" (partial, Barker & Gray 2017)
  double barker_gray_alpha = 1.9;
  // The model (continuum/rheology_model.hpp, docs/physics.md section 11).
  std::string model = "mu_of_I";  // one of rheology_model_names()
  // mu_of_I_phi_of_I and mu_of_I_dilatancy: Phi(I) = phi_max - (phi_max - phi_min) I / (I_phi + I);
  // mu_of_I_phi_of_I: bulk friction mu_b; mu_of_I_dilatancy: div u = K gammadot (phi - Phi(I)).
  double phi_max = 0.84;
  double phi_min = 0.60;
  double I_phi = 0.8;
  double bulk_friction = 1.5;
  double dilatancy_K = 5.0;
  // nonlocal: xi = A d / sqrt(|mu - mu_s|) capped at xi_max, g_loc from mu = mu_s + b I.
  double nonlocal_A = 0.48;
  double nonlocal_b = 0;           // 0 = (mu_2 - mu_s) / I0, the Jop law's slope at I = 0
  double nonlocal_xi_max = 10;     // [d]
  std::string fluidity_boundary = "neumann";  // at the top and the orifice: "neumann" or "local"
};

struct ContinuumSpec {
  double cell_size = 0.5;         // [d]
  std::string wall = "friction";  // "no_slip", "friction" (Coulomb) or "rate_dependent"
  double wall_slip_velocity = 0.8;  // u_c of the rate-dependent wall [sqrt(g d)] (the demo DEM's fit)
  double wall_friction_limit = 0;   // mu_w of the wall laws; 0 = contact.wall_friction
  double bulk_density = 0;        // rho_b / rho; 0 = the DEM's phi0 (bulk packing fraction 0.84)
  double steady_tolerance = 1e-3; // relative change of the flow rate per unit time at steady state
  double t_max = 60.0;            // longest integration [sqrt(d/g)]
  double cfl = 0.5;               // advective Courant number of the time step
  std::string solver = "steady";  // "steady" (Picard on the steady equations) or "transient"
  double picard_tolerance = 1e-5; // steady solver: relative Picard update at convergence
  bool grid_error = true;         // also solve at 2 cell_size: the discretisation error estimate
};

struct Case {
  std::string name;         // from [case] name, default the file's stem
  std::string description;  // [case] description
  std::string source_path;  // the file it was read from
  // [rheology] from, resolved: the [rheology] block file whose keys were applied under the case's
  // own ("" = none). Not a key of the case as run: case.toml holds the applied values instead.
  std::string rheology_from;
  SiloSpec silo;
  GrainSpec grains;
  ContactSpec contact;
  DemSpec dem;
  CoarseGrainingSpec coarse_graining;
  RheologySpec rheology;
  ContinuumSpec continuum;
  std::map<std::string, std::string> petsc_options;  // [continuum.petsc]: option -> value
};

}  // namespace silo
