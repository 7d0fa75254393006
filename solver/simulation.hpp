// One simulation: the initial state, classical RK4 with the adaptive time step of MODEL.md
// section 7, the energy budget integrated in the same stages, the balance check after every
// step, divergence detection, and the output series.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "case.hpp"
#include "energy.hpp"
#include "krylov.hpp"
#include "motion.hpp"
#include "particles.hpp"
#include "rhs.hpp"

namespace slosh {

/// Named equal-length columns.
struct Series {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  void set_names(std::vector<std::string> n);
  void add_row(const std::vector<double>& row);
  const std::vector<double>& column(const std::string& name) const;
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
};

enum class RunStatus { Ok, BalanceFailed, Diverged, Interrupted };

struct RunResult {
  RunStatus status = RunStatus::Ok;
  std::string message;  // what failed: step, time, particle
  long steps = 0;
  long checked_steps = 0;
  double t_reached = 0;
  double max_abs_residual_over_dE = 0;
  double tolerance = 0;
  long fail_step = -1;
  double fail_time = 0;
  double wall_seconds = 0;  // all segments of the run (see RunCursor)
  Series series;
};

/// Where run() stands between two steps, beside the Simulation's own state: with
/// Simulation::save_state, what a checkpoint holds to continue a run bit for bit.
struct RunCursor {
  long out_k = 1;  // the next series row is due at out_k * output interval
  long vtk_k = 1;  // the next VTK snapshot at vtk_k * vtk interval
  long checked_steps = 0;
  double max_abs_residual_over_dE = 0;
  double wall_seconds = 0;          // wall time of the run so far, earlier segments included
  double vtk_interval = 0;          // the snapshot interval (it caps the steps), 0 without
  std::vector<double> vtk_times;    // times of the snapshots written so far
  Series series;                    // the rows so far
};

class ByteWriter;
class ByteReader;
void save_cursor(const RunCursor& c, ByteWriter& w);
void load_cursor(RunCursor& c, ByteReader& r);

class Simulation;
/// What run() reports to and asks of its caller. Every member is optional.
struct RunControl {
  std::function<void(double t, double t_end, long steps)> progress;
  double vtk_interval = 0;  // > 0 with vtk: a snapshot at t = 0 and every vtk_interval s
  std::function<void(const Simulation&)> vtk;
  /// Asked after every checked step: is a checkpoint due now?
  std::function<bool()> checkpoint_due;
  /// Writes a checkpoint (when due, when stopped, and at the end of a successful run).
  std::function<void(const Simulation&, const RunCursor&)> checkpoint;
  /// Asked after every checked step: stop here (status Interrupted, after a checkpoint)?
  std::function<bool()> stop_requested;
  /// Continue a restored run (Simulation::load_state) from this cursor instead of t = 0.
  const RunCursor* resume = nullptr;
};

/// Integrals of the powers over time (J per metre), integrated with the RK4 weights.
/// Dissipated energies are positive when they remove energy: E_x = -int P_x dt.
struct EnergyIntegrals {
  double E_V = 0, E_V_turb = 0, E_delta = 0, E_shift = 0;
  double E_tic = 0;      // -int P_tic dt (tensile-instability control), part of E_N
  double E_ext = 0;      // int P_ext dt
  double E_pc = 0;       // int P_pc dt (pressure + continuity; zero up to round-off)
  double W_ext_dyn = 0;  // int v_tank [F_y - M (g + a_tank)] dt (paper eq. 9)
  double E_friction = 0; // coupled: friction work of B0 and B1 per metre of depth
  /// -int v_tank F_nc dt: the lab-frame work of the terms that do not conserve momentum
  /// (u div du, TIC), F_nc = sum m dv/dt - F_y + M (g + a_tank), plus -v_tank dp of each spray
  /// reflection at the floor or roof (its impulse dp = -2 m v is not the walls' F_y). Zero when
  /// the tank is at rest; it closes the lab-frame balance of the coupled system.
  double E_nc = 0;
  /// -int P_hyd dt: the work of the hydrostatic correction of the wall-ghost pressure on the
  /// fluid (numerics.wall_hydrostatic), part of E_N. The mirror part of the wall exchange
  /// cancels pairwise; the correction's does not (see Rhs), so it has its own power.
  double E_hyd = 0;
  double E_wall = 0;     // -(energy change of the wall reflections of spray), part of E_N;
                         // not a time integral: kept after the kCount integrated fields
  /// Positions of the RK4-integrated fields, E_V to E_hyd, in data() (the order above).
  enum Index : int { kV, kVTurb, kDelta, kShift, kTic, kExt, kPc, kWextDyn, kFriction, kNc,
                     kHyd, kCount };
  double* data() { return &E_V; }
  const double* data() const { return &E_V; }
  double E_N() const { return E_delta + E_shift + E_tic + E_hyd + E_wall; }
  double E_diss() const { return E_V + E_V_turb + E_N(); }
};

class Simulation {
 public:
  using Progress = std::function<void(double t, double t_end, long steps)>;

  Simulation(const Case& c, std::uint64_t seed);
  ~Simulation();

  const Case& config() const { return case_; }
  const Physics& physics() const { return phys_; }
  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  double time() const { return t_; }
  double period() const { return T_; }
  double dE() const { return dE_; }
  /// How dE was set: "rho0 L H g 2A" (the paper's scale), "max(E_K, E_P) at t = 0" where that
  /// is zero (a tank at rest, zero gravity, the periodic box), "1 J/m" where both are (a dry
  /// tank): the normalisation of every _over_dE value.
  const char* dE_rule() const { return dE_rule_; }
  double liquid_mass() const { return M_; }
  const EnergyIntegrals& integrals() const { return I_; }
  const Rhs& rhs() const { return *rhs_; }
  /// Tank kinematics at the current time (lab frame).
  TankKinematics tank() const;

  /// Runs to the case's end time (time.periods * T). `vtk` is called at t = 0 and every
  /// `vtk_interval` seconds if given (> 0).
  RunResult run(const Progress& progress = {}, double vtk_interval = 0,
                const std::function<void(const Simulation&)>& vtk = {});
  /// The same with checkpoints, a stop request and resumption (RunControl).
  RunResult run(const RunControl& control);

  /// The state that a run continues from, bit for bit: time, step count, tank state, the
  /// energy integrals and references, the force window and the particles in their current
  /// (cell-sorted) order. Everything else follows from the case and is rebuilt every step.
  void save_state(ByteWriter& w) const;
  /// Restores save_state's state into a Simulation built from the same case and seed. Throws
  /// std::runtime_error when the state does not fit (particle count, masses).
  void load_state(ByteReader& r);

  /// Advances one step of the case's integrator (RK4, or an IMEX scheme with the density
  /// diffusion implicit) with the adaptive (or fixed) time step, shortened so as not to pass
  /// t_limit (two equal steps instead of a sliver). Returns the dt used. Throws
  /// DivergenceError when the time step collapses or an implicit solve fails.
  double step(double t_limit = std::numeric_limits<double>::infinity());

  /// Raises DivergenceError naming the particle if the state is non-finite or a particle
  /// is outside the tank.
  void check_state(long step) const;

  /// Refreshes the derived fields (pressure, lambda, ...) at the current state and makes
  /// last_force() (and a coupled tank's acceleration) those of the current state.
  void evaluate_fields();
  /// The largest time step the next step could take from the current state (numerics.dt_fixed,
  /// or the adaptive control's explicit limits, which an IMEX scheme's error control only
  /// shortens), and in *limit which limit sets it (step_limit_name). Evaluates the fields.
  double step_bound(int* limit);
  /// Refreshes the derived fields at the current state for output (VTK snapshots), leaving
  /// everything the series and the next step read untouched: after a step the fields
  /// otherwise belong to its last RK stage, evaluated at the predicted state.
  void refresh_fields();

  /// The balance residual R = [E_M + E_C](t) - [E_M + E_C](0) - E_ext + E_diss.
  double residual() const;
  /// E_M + E_C at the current state.
  double E_M_plus_C() const;
  /// Coupled runs: the residual of the whole system in the lab frame,
  ///   [E_lab + (1/2 m_s v^2 + 1/2 K y^2) / W](t) - [...](0) + E_diss + E_nc + E_friction,
  /// E_lab = E_K + v_tank sum m v + 1/2 M v_tank^2 + E_P + E_C (the liquid's weight at the
  /// static equilibrium is carried by the spring preload, so it has no M g y_tank term).
  double residual_system() const;

 private:
  // The same from particle energies already summed (one O(N) pass per step for both).
  double residual(const Energies& e) const;
  double residual_system(const Energies& e) const;
  double system_energy(const Energies& e) const;
  struct StageResult;
  StageResult stage(const double* x, const double* y, const double* u, const double* v,
                    const double* rho, double t, double ty, double tv, Derivatives& d,
                    bool classify);
  // The tank equation, the body force and the powers of a stage whose terms are evaluated.
  StageResult finish_stage(const StageTotals& tot, double t, double ty, double tv,
                           Derivatives& d);
  // The time step of a step whose first stage is s, at most dt_cap, shortened so as not to
  // pass t_limit; limit: what set it (StepLimit).
  double choose_dt(const StageResult& s, double t_limit, int& limit,
                   double dt_cap = std::numeric_limits<double>::infinity());
  double step_rk4(double t_limit);
  double step_ark(double t_limit);
  // IMEX: solves stage s's implicit density diffusion at the state ys_ (rho: the predictor)
  // and evaluates the stage there; returns the stage with d = its explicit derivatives.
  // guess: the implicit rate of the stage before (z guess is GMRES's first iterate).
  StageResult implicit_stage(int s, double dt, double t, double ty, double tv, Derivatives& d,
                             std::vector<double>& fi, const std::vector<double>& guess);
  // One classifying stage at the current state (the fields and the force of that state).
  StageResult stage_at_current_state();
  // limit (may be null): which of the limits set it (StepLimit)
  double adaptive_dt(const StageResult& s, int* limit = nullptr) const;
  /// numerics.dt_fixed where given, else adaptive_dt: the step before any error-control cap.
  double uncapped_dt(const StageResult& s, int* limit) const;
  /// RK4's density-diffusion limit delta_factor / max_i sum_j delta_ij |F_ij| V_j (infinite
  /// where no particle diffuses); for the IMEX schemes the step-size control's shortest step.
  double delta_limit(const StageResult& s) const;
  void reorder();
  void reflect_at_walls();
  /// Whether the shifting velocity is a relaxed state (numerics.shift_relax > 0 with an IMEX
  /// integrator and shifting on), and pointing the right-hand side at it (p_.dux, p_.duy, or
  /// delta u itself while they are not set yet).
  bool shift_relaxed() const;
  void bind_shift_state();
  void add_series_row(Series& series);  // and restarts the F_y averaging window

 public:
  /// Column names of the output series (INTERFACE.md run.json `series`, plus E_pc and the
  /// step counts steps and acoustic_steps).
  std::vector<std::string> series_names() const;
  /// The series row at the current state. F_y is the mean wall force over the steps since
  /// the previous row (their impulse divided by their duration; the instantaneous force at
  /// t = 0): a box filter over the output interval, so that a series sampled every 0.02 T
  /// does not alias the liquid's acoustic ringing (c0 / 4H = 333 Hz for water against a
  /// 325 Hz sampling) into the frequencies the 50 Hz Butterworth filter keeps.
  std::vector<double> series_row() const;
  /// The RK4-weighted mean of the stage wall forces of the last step (the force whose
  /// integral is that step's momentum change).
  double last_force() const { return last_Fy_; }
  /// With set_momentum_diagnostics(true): the RK4-weighted net forces of the last step's
  /// tensile control and fluid-pair u div du terms (StageTotals::Fy_tic, Fy_udiv), so that
  /// last_force() + these = the step's momentum change / dt + M (g + a_tank) (0 when off).
  double last_force_tic() const { return last_Fy_tic_; }
  double last_force_udiv() const { return last_Fy_udiv_; }
  void set_momentum_diagnostics(bool on) { rhs_->set_momentum_diagnostics(on); }
  long steps() const { return steps_; }
  /// The acoustic-limit step count of the run so far: sum over the steps of dt / dt_ac with
  /// dt_ac = numerics.cfl h / (c0 + max|u|) at the step's first stage. steps() / this is the
  /// time-step penalty kappa of the other limits (1 when the acoustic limit sets every step).
  double acoustic_steps() const { return acoustic_steps_; }
  /// IMEX integrators: implicit density-diffusion solves so far, their GMRES operator
  /// products in all, and the most products one solve took (0 with RK4).
  long implicit_solves() const { return implicit_solves_; }
  long implicit_products() const { return implicit_products_; }
  long implicit_max_products() const { return implicit_max_products_; }
  /// IMEX steps redone with a shorter dt by the step-size control (numerics.error_per_period).
  long rejected_steps() const { return rejected_steps_; }
  /// What set the time step of each step taken (kStepLimits counts, StepLimit order): the
  /// acoustic, viscous, density-diffusion (RK4) or body-force limit, the IMEX step-size
  /// control, numerics.dt_fixed, or an output time (a step shortened to end on a series row,
  /// a VTK snapshot or the end of the run).
  enum StepLimit { kAcoustic, kViscous, kDensityDiffusion, kBodyForce, kErrorControl,
                   kFixed, kOutputTime, kStepLimits };
  static const char* step_limit_name(int k);
  const std::array<long, kStepLimits>& limited_by() const { return limited_by_; }
  /// Number of wall reflections of spray particles so far.
  long reflections() const { return reflections_; }

 private:

  Case case_;
  Physics phys_;
  std::unique_ptr<MotionLaw> law_;
  std::unique_ptr<CoupledTank> coupled_;
  std::unique_ptr<Rhs> rhs_;
  Particles p_;
  double t_ = 0, T_ = 1, dE_ = 1, M_ = 0;
  const char* dE_rule_ = "rho0 L H g 2A";
  double tank_y_ = 0, tank_v_ = 0, tank_a_ = 0;  // coupled state (and last a)
  double E0_ = 0;                                  // [E_M + E_C](0)
  double Esys0_ = 0;                               // coupled: system energy at t = 0
  double dt0_ = 0;
  double last_Fy_ = 0;
  double last_Fy_tic_ = 0, last_Fy_udiv_ = 0;  // diagnostics, not part of the state
  double Fy_impulse_ = 0, Fy_window_ = 0;  // sum of last_Fy_ dt since the last series row
  long steps_ = 0;
  long reflections_ = 0;
  EnergyIntegrals I_;
  double acoustic_steps_ = 0;
  long implicit_solves_ = 0, implicit_products_ = 0, implicit_max_products_ = 0;
  long rejected_steps_ = 0;
  std::array<long, kStepLimits> limited_by_{};
  double dt_err_ = 0;  // IMEX: the step the error control allows next (0: no bound yet)
  // RK4 work arrays
  Particles ys_;
  Derivatives k_, acc_;
  // IMEX: the tableau (null for RK4), the explicit derivatives and the implicit density rates
  // of every stage, the solver's work vectors
  const struct ArkTableau* ark_ = nullptr;
  std::vector<Derivatives> fe_;
  std::vector<std::vector<double>> fi_;
  std::vector<double> imp_b_, imp_x_, imp_inv_, imp_k_, imp_s_;
  Derivatives ynew_;  // IMEX: the new state until the step is accepted
  // IMEX with numerics.shift_relax: the stage values of the relaxed shifting velocity and, per
  // stage, its explicit rate (the model's delta u at the stage) / tau and implicit rate -du / tau
  std::vector<double> ysdux_, ysduy_;
  std::vector<std::vector<double>> fedux_, feduy_, fidux_, fiduy_;
  KrylovWork krylov_;
};

}  // namespace slosh
