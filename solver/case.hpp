// Plain parameter structs of a case. Filled from JSON in harness/case_io.cpp (one place,
// validated there); the solver only reads them. Units are SI; lengths in m.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace slosh {

enum class WallCondition { FreeSlip, NoSlip };

/// Time integration (MODEL.md section 7; docs/numerics.md, "Time step of RK4"): classical RK4 with every term
/// explicit, or an additive Runge-Kutta scheme of Kennedy & Carpenter (2003) with the density
/// diffusion implicit (solver/tableau.hpp): ARK3(2)4L[2]SA, ARK4(3)6L[2]SA or ARK5(4)8L[2]SA.
enum class Integrator { RK4, ARK3, ARK4, ARK5 };

struct TankParams {
  double L = 0.10;                 // width (x)
  double D = 0.06;                 // height (y)
  double W = 0.06;                 // depth out of plane; 3D quantities = 2D per metre x W
  double fill_height = 0.03;       // liquid depth H; 0 = dry tank (coupled dry tests)
  double meniscus_height = 1.5e-3; // height of the meniscus triangle at each vertical wall
  double meniscus_angle_deg = 45;  // angle of that triangle with the wall
  bool periodic = false;           // doubly periodic box of side L x D (no walls, no gravity)
  // Periodic box only: the initial field is the Taylor-Green vortex of amplitude vortex_U
  // (MODEL.md section 8; u = -U cos kx sin ky, v = U sin kx cos ky, k = 2 pi / L, with its
  // pressure -rho0 U^2 / 4 (cos 2kx + cos 2ky)); 0 = fluid at rest.
  double vortex_U = 0;
};

struct FluidParams {
  std::string name = "water";
  double rho0 = 1000;  // kg/m^3
  double mu = 1.0e-3;  // Pa s
  double c0 = 40;      // artificial speed of sound, m/s
  double g = 9.81;     // m/s^2
  WallCondition wall = WallCondition::FreeSlip;
};

struct NumericsParams {
  int N = 50;                    // resolution: dr = H / N (or D / N in the periodic box)
  double support_over_dr = 4;    // kernel support radius l = 2h in units of dr
  double C_S = 0.18;             // Smagorinsky constant (paper eq. 4)
  double C_delta = 6;            // density-diffusion constant (paper eq. 3)
  bool viscosity = true;         // laminar viscous term
  bool turbulence = true;        // Smagorinsky turbulent viscosity
  bool density_diffusion = true; // delta term D_i
  bool shifting = true;          // particle shifting velocity delta u
  bool shifting_u_div_du = true; // ALE term -rho0 u_i div(delta u) in the momentum equation
  double shift_R = 0.2;          // anti-clustering coefficient R of delta u*
  int shift_n = 4;               // exponent n of delta u*
  double shift_U = 0;            // velocity scale U_max of delta u* (m/s); 0 = 2 pi A f of the motion
  double shift_cap = 0.5;        // |delta u| <= shift_cap * U_max
  double shift_cap_knee = 1;     // soft (C2) cap above shift_cap_knee * cap; 1: hard cap
  double fs_lambda_surface = 0.4;  // lambda below: free-surface particle, delta u = 0
  double fs_lambda_layer = 0.75;   // lambda below: surface layer, tangential delta u only
  double fs_blend_surface = 0;     // width in lambda of the smooth surface switch (0: sharp)
  double fs_blend_layer = 0;       // width in lambda of the smooth layer switch (0: sharp)
  // IMEX: the shifting velocity relaxes to the model's delta u over tau = shift_relax h / c0,
  // a state of its own (docs/numerics.md, "Relaxed shifting velocity"); 0 = delta u itself
  double shift_relax = 0;
                                   // (both unused in the periodic box, which has no surface)
  bool wall_reflection = true;   // reflect spray that ends a step just beyond a wall
  bool wall_hydrostatic = true;  // ghost pressure p_s + rho_s f.(x_g - x_s) (Adami et al. 2012)
  bool tensile_control = true;   // TIC of Sun et al. (2018): p_j - p_i for interior p_i < 0
  double lambda_renorm = 0.2;    // no renormalisation (L = I) where min eig(B) < this
  Integrator integrator = Integrator::RK4;
  double implicit_tolerance = 1e-6;  // IMEX: ||residual|| <= this x ||rhs|| in each implicit stage
  int implicit_max_iterations = 300; // IMEX: GMRES products per stage before it is a failure
  int implicit_restart = 20;         // IMEX: GMRES restart length (Krylov vectors kept)
  // IMEX: the shifting's continuity terms implicit with the density diffusion (docs/numerics.md)
  bool implicit_shifting = true;
  // IMEX step-size control: the embedded estimate of a step's energy-balance error must stay
  // below error_per_period x dE x dt / T (a rejected step is redone shorter); 0 = off
  double error_per_period = 1e-4;
  double cfl = 1.5;              // acoustic limit dt <= cfl h / (c0 + max|u|)
  double visc_factor = 0.125;    // viscous limit dt <= visc_factor h^2 / (nu + max nu_T)
  double delta_factor = 0.5;     // RK4: density-diffusion limit dt <= delta_factor / max_i sum_j delta_ij |F_ij| V_j;
                                 // IMEX: the step-size control's shortest step, the same expression
                                 // (0.7: the largest value the energy check accepts; docs/numerics.md, "Time step of RK4")
  double force_factor = 0.25;    // body-force limit dt <= force_factor sqrt(h / max|f|)
  double dt_fixed = 0;           // > 0: fixed time step (s), for convergence tests of the integrator
  double dt_collapse = 1e-3;     // divergence when dt < dt_collapse x initial dt
  int reorder_every = 10;        // steps between cell reorderings of the particle arrays
  // Verlet skin of the neighbour lists, as a fraction of the support radius 2h: candidates
  // within (1 + skin) 2h are searched again only when a particle has moved skin h (half the
  // skin) or the arrays are reordered; each stage keeps those within 2h. The lists, and so
  // the results, are the same bits for any skin; 0 searches at every stage.
  double neighbour_skin = 0.1;
};

enum class MotionLawKind { DampedCosine, File, Coupled, None };

struct MotionParams {
  MotionLawKind law = MotionLawKind::DampedCosine;
  double A = 0.057;      // amplitude (m); y(0) = -A
  double f = 6.51;       // frequency (Hz); also the reference f0 for t/T
  double sigma = 0.9475; // decay rate (1/s) of the damped cosine
  std::string file;      // CSV with t,y[,v,a] for law = file
  // coupled 1-DoF law (paper eq. 10)
  double m_s = 2.403;    // kg
  double K = 4321.62;    // N/m
  double B0 = 0.38;      // Coulomb friction (N)
  double B1 = 1.73;      // viscous friction (kg/s)
  double y0 = -0.057;    // initial position (m)
  double v0 = 0;         // initial velocity (m/s)
  double sign_eps = 1e-3; // sign(v) ~ tanh(v / sign_eps), m/s
};

struct TimeParams {
  double periods = 25;          // simulated time in periods T = 1/f
  double output_interval = 0.02; // series output interval, in periods
};

struct EnsembleParams {
  std::vector<int> N_list{50, 100, 200};
  int reps = 10;
  double noise = 0.01;      // amplitude of the uniform position noise, in units of dr
  std::uint64_t seed = 1;   // base seed
};

struct BalanceParams {
  double tolerance = 1e-3;  // max |R| / dE allowed at any step
};

struct Case {
  std::string name = "water-forced";
  TankParams tank;
  FluidParams fluid;
  NumericsParams numerics;
  MotionParams motion;
  TimeParams time;
  EnsembleParams ensemble;
  BalanceParams balance;
};

/// The particle spacing dr = H / N; D / N in the periodic box and in a dry tank.
inline double particle_spacing(const Case& c) {
  const double H = c.tank.fill_height;
  return (c.tank.periodic || H <= 0.0) ? c.tank.D / c.numerics.N : H / c.numerics.N;
}

/// The kernel support 2h (m): numerics.support_over_dr x dr.
inline double kernel_support(const Case& c) {
  return c.numerics.support_over_dr * particle_spacing(c);
}

/// The Verlet skin of the neighbour lists (m): numerics.neighbour_skin x 2h, or 0 where the band
/// of ghosts 2h + skin would reach half the box (ghosts.hpp: one image per wall). The cells of
/// the neighbour search have side 2h + skin, the band of ghosts the same width.
inline double neighbour_skin(const Case& c) {
  const double support = kernel_support(c);
  const double skin = c.numerics.neighbour_skin * support;
  return support + skin >= 0.5 * std::min(c.tank.L, c.tank.D) ? 0.0 : skin;
}

/// The size of a case before it is built: the fluid particles (the lattice round(L/dr) x
/// round(H/dr), the menisci left out) and the cells of the neighbour search over the tank and
/// its ghost band (Rhs: cells of side 2h + skin, the tank padded by one cell on each side). In
/// double, so that an absurd case gives a large number rather than an overflow.
struct CaseSize {
  double particles = 0;
  double cells = 0;
};
inline CaseSize case_size(const Case& c) {
  const double dr = particle_spacing(c);
  const double height = c.tank.periodic ? c.tank.D : c.tank.fill_height;
  CaseSize s;
  s.particles = std::max(1.0, std::round(c.tank.L / dr)) * std::round(height / dr);
  const double cell = kernel_support(c) + neighbour_skin(c);
  s.cells = std::max(1.0, std::ceil((c.tank.L + 2.0 * cell) / cell)) *
            std::max(1.0, std::ceil((c.tank.D + 2.0 * cell) / cell));
  return s;
}

}  // namespace slosh
