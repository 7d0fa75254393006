#include "simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <sstream>

#include "bytes.hpp"
#include "energy.hpp"
#include "errors.hpp"
#include "initial.hpp"
#include "neighbours.hpp"
#include "summation.hpp"
#include "tableau.hpp"

namespace slosh {

// ---------------------------------------------------------------- Series
void Series::set_names(std::vector<std::string> n) {
  names = std::move(n);
  columns.assign(names.size(), {});
}

void Series::add_row(const std::vector<double>& row) {
  for (std::size_t k = 0; k < columns.size(); ++k) columns[k].push_back(row[k]);
}

const std::vector<double>& Series::column(const std::string& name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return columns[k];
  throw std::out_of_range("no series column " + name);
}

// ---------------------------------------------------------------- Simulation
// the integrated fields are addressed through EnergyIntegrals::data() by these indices
static_assert(offsetof(EnergyIntegrals, E_V) == EnergyIntegrals::kV * sizeof(double));
static_assert(offsetof(EnergyIntegrals, E_ext) == EnergyIntegrals::kExt * sizeof(double));
static_assert(offsetof(EnergyIntegrals, E_friction) ==
              EnergyIntegrals::kFriction * sizeof(double));
static_assert(offsetof(EnergyIntegrals, E_hyd) == EnergyIntegrals::kHyd * sizeof(double));
struct Simulation::StageResult {
  StageTotals tot;
  double a_tank = 0, v_tank = 0;
  double dI[EnergyIntegrals::kCount] = {};
};

Simulation::Simulation(const Case& c, std::uint64_t seed)
    : case_(c), phys_(Physics::from_case(c)) {
  if (c.motion.law == MotionLawKind::Coupled) {
    coupled_ = std::make_unique<CoupledTank>(c.motion);
    tank_y_ = c.motion.y0;
    tank_v_ = c.motion.v0;
  } else {
    law_ = make_motion_law(c.motion);
  }
  rhs_ = std::make_unique<Rhs>(phys_);
  if (c.numerics.integrator == Integrator::ARK3) ark_ = &ark3_tableau();
  if (c.numerics.integrator == Integrator::ARK4) ark_ = &ark4_tableau();
  if (c.numerics.integrator == Integrator::ARK5) ark_ = &ark5_tableau();
  rhs_->set_delta_in_rho(ark_ == nullptr);
  rhs_->set_shift_implicit(ark_ != nullptr && case_.numerics.implicit_shifting);
  p_ = initial_particles(c, phys_.dr, seed);
  T_ = 1.0 / c.motion.f;
  M_ = compensated_sum(p_.m);
  const double H = c.tank.fill_height;
  dE_ = c.fluid.rho0 * c.tank.L * H * c.fluid.g * 2.0 * c.motion.A;
  const Energies e = particle_energies(p_, phys_.rho0, phys_.c0, phys_.g);
  if (!(dE_ > 0.0)) {  // tank at rest, zero gravity, periodic box
    dE_ = std::max(e.E_K, e.E_P);
    dE_rule_ = "max(E_K, E_P) at t = 0";
  }
  if (!(dE_ > 0.0)) {  // dry tank: the energies are the tank's
    dE_ = 1.0;
    dE_rule_ = "1 J/m";
  }
  E0_ = e.mechanical() + e.E_C;
  if (coupled_) Esys0_ = system_energy(e);
}

double Simulation::system_energy(const Energies& e) const {
  NeumaierSum mv;
  for (std::size_t i = 0; i < p_.size(); ++i) mv.add(p_.m[i] * p_.v[i]);
  const double vt = tank_v_, W = case_.tank.W;
  const double E_lab = e.E_K + vt * mv.value() + 0.5 * M_ * vt * vt + e.E_P + e.E_C;
  return E_lab + (coupled_->kinetic_energy(vt) + coupled_->spring_energy(tank_y_)) / W;
}

double Simulation::residual_system(const Energies& e) const {
  if (!coupled_) return 0.0;
  return system_energy(e) - Esys0_ + I_.E_diss() + I_.E_nc + I_.E_friction;
}

double Simulation::residual_system() const {
  if (!coupled_) return 0.0;
  return residual_system(particle_energies(p_, phys_.rho0, phys_.c0, phys_.g));
}

Simulation::~Simulation() = default;

TankKinematics Simulation::tank() const {
  if (coupled_) return {tank_y_, tank_v_, tank_a_};
  return law_->at(t_);
}

double Simulation::E_M_plus_C() const {
  const Energies e = particle_energies(p_, phys_.rho0, phys_.c0, phys_.g);
  return e.mechanical() + e.E_C;
}

double Simulation::residual(const Energies& e) const {
  return e.mechanical() + e.E_C - E0_ - I_.E_ext + I_.E_diss();
}

double Simulation::residual() const {
  return residual(particle_energies(p_, phys_.rho0, phys_.c0, phys_.g));
}

Simulation::StageResult Simulation::stage(const double* x, const double* y, const double* u,
                                          const double* v, const double* rho, double t,
                                          double ty, double tv, Derivatives& d, bool classify) {
  StageTotals tot;
  const std::size_t nf = p_.size();
  if (nf > 0) tot = rhs_->evaluate(x, y, u, v, rho, p_.m.data(), nf, d, classify);
  return finish_stage(tot, t, ty, tv, d);
}

Simulation::StageResult Simulation::finish_stage(const StageTotals& tot, double t, double ty,
                                                 double tv, Derivatives& d) {
  StageResult s;
  s.tot = tot;
  const std::size_t nf = p_.size();
  if (coupled_) {
    // F_slosh: 3D force of the liquid on the tank about the static equilibrium (eq. 10). With
    // the hydrostatic wall correction the wall force is F_y = Fy_wall + phi Fy_wall_phi,
    // phi = g + a_tank, and eq. (10) is linear in a_tank: m_s a = -W (F_y - M g) - ..., so
    // phi = (g + a_0) / (1 + W Fy_wall_phi / m_s) with a_0 the acceleration at phi = 0 (the
    // correction carries part of the liquid's weight and inertia, an added mass).
    const double W = case_.tank.W;
    const double a0 = coupled_->acceleration(ty, tv, -W * (s.tot.Fy_wall - M_ * phys_.g));
    const double phi = (phys_.g + a0) / (1.0 + W * s.tot.Fy_wall_phi / coupled_->m_s);
    s.a_tank = phi - phys_.g;
    s.v_tank = tv;
  } else {
    const TankKinematics k = law_->at(t);
    s.a_tank = k.a;
    s.v_tank = k.v;
  }
  if (nf > 0) rhs_->add_body_force(s.a_tank, d, s.tot);
  const StageTotals& T = s.tot;
  s.dI[EnergyIntegrals::kV] = -T.P_V;
  s.dI[EnergyIntegrals::kVTurb] = -T.P_V_turb;
  s.dI[EnergyIntegrals::kDelta] = -T.P_delta;
  s.dI[EnergyIntegrals::kShift] = -T.P_shift;
  s.dI[EnergyIntegrals::kTic] = -T.P_tic;
  s.dI[EnergyIntegrals::kExt] = T.P_ext;
  s.dI[EnergyIntegrals::kPc] = T.P_pc;
  s.dI[EnergyIntegrals::kWextDyn] = s.v_tank * (T.Fy_wall - M_ * (phys_.g + s.a_tank));
  s.dI[EnergyIntegrals::kFriction] =
      coupled_ ? coupled_->friction_power(tv) / case_.tank.W : 0.0;
  if (nf > 0) {
    NeumaierSum mdv;
    for (std::size_t i = 0; i < nf; ++i) mdv.add(p_.m[i] * d.v[i]);
    const double F_nc = mdv.value() - T.Fy_wall + M_ * (phys_.g + s.a_tank);
    s.dI[EnergyIntegrals::kNc] = -s.v_tank * F_nc;
  }
  s.dI[EnergyIntegrals::kHyd] = -T.P_hyd;
  return s;
}

const char* Simulation::step_limit_name(int k) {
  static const char* const names[kStepLimits] = {"acoustic",   "viscous",       "density_diffusion",
                                                 "body_force", "error_control", "dt_fixed",
                                                 "output_time"};
  return k >= 0 && k < kStepLimits ? names[k] : "";
}

double Simulation::adaptive_dt(const StageResult& s, int* limit) const {
  const auto& nm = case_.numerics;
  const double h = phys_.h;
  double dt = nm.cfl * h / (phys_.c0 + s.tot.max_speed);  // acoustic limit
  int which = kAcoustic;
  auto bound = [&](double d, int k) {  // std::min, and which limit it was
    if (d < dt) {
      dt = d;
      which = k;
    }
  };
  const double nu = phys_.mu / phys_.rho0 + s.tot.max_nu_T;
  if (nu > 0.0) bound(nm.visc_factor * h * h / nu, kViscous);  // viscous limit
  // density-diffusion limit of RK4: the delta term is an explicit diffusion of rho; its
  // operator has the diagonal -sum_j delta_ij (-F_ij) V_j, and an explicit step is stable
  // while dt times the largest diagonal stays inside the RK4 stability interval (2.78 on the
  // real axis; Gershgorin). delta_factor is the allowed dt * max_delta_rate. The IMEX schemes
  // integrate the term with an L-stable implicit tableau and have no such limit.
  if (!ark_) bound(delta_limit(s), kDensityDiffusion);
  const double f = std::fabs(phys_.g + s.a_tank);
  if (f > 0.0) bound(nm.force_factor * std::sqrt(h / f), kBodyForce);  // body-force limit
  if (limit) *limit = which;
  return dt;
}

double Simulation::delta_limit(const StageResult& s) const {
  return s.tot.max_delta_rate > 0.0 ? case_.numerics.delta_factor / s.tot.max_delta_rate
                                    : std::numeric_limits<double>::infinity();
}

void Simulation::reorder() {
  const std::size_t nf = p_.size();
  if (nf == 0) return;
  CellGrid grid;
  const double pad = rhs_->kernel().support();
  grid.setup(-pad, -pad, phys_.domain.L + pad, phys_.domain.D + pad, rhs_->kernel().support());
  grid.build(p_.x.data(), p_.y.data(), nf);
  p_.permute(grid.order());
  rhs_->invalidate_neighbours();
  bind_shift_state();
}

bool Simulation::shift_relaxed() const {
  return ark_ != nullptr && phys_.shifting && case_.numerics.shift_relax > 0.0;
}

void Simulation::bind_shift_state() {
  if (shift_relaxed() && p_.dux.size() == p_.size() && !p_.dux.empty())
    rhs_->set_shift_state(p_.dux.data(), p_.duy.data());
  else
    rhs_->set_shift_state(nullptr, nullptr);
}

// A particle that ends a step slightly beyond a wall is reflected specularly (position
// mirrored, normal velocity reversed). Only isolated spray does this: an isolated particle
// keeps the density it had when it left the bulk, and with a negative pressure its only
// neighbour, its own mirror ghost, cannot push it back, since the Wendland gradient vanishes
// at zero distance. The reflection keeps |u|, so its energy change is m g (y_new - y_old)
// only, which is booked in E_wall (part of E_N). Particles more than h beyond a wall are not
// reflected: check_state reports them as a divergence.
void Simulation::reflect_at_walls() {
  const double L = phys_.domain.L, D = phys_.domain.D, h = phys_.h, g = phys_.g;
  NeumaierSum dEP, dP;  // potential energy and vertical momentum the reflections change
  for (std::size_t i = 0; i < p_.size(); ++i) {
    double& x = p_.x[i];
    double& y = p_.y[i];
    if (x < 0.0 && x > -h) {
      x = -x;
      p_.u[i] = -p_.u[i];
      ++reflections_;
    } else if (x > L && x < L + h) {
      x = 2.0 * L - x;
      p_.u[i] = -p_.u[i];
      ++reflections_;
    }
    if (y < 0.0 && y > -h) {
      dEP.add(p_.m[i] * g * (-2.0 * y));
      dP.add(-2.0 * p_.m[i] * p_.v[i]);
      y = -y;
      p_.v[i] = -p_.v[i];
      ++reflections_;
    } else if (y > D && y < D + h) {
      dEP.add(p_.m[i] * g * (2.0 * (D - y)));
      dP.add(-2.0 * p_.m[i] * p_.v[i]);
      y = 2.0 * D - y;
      p_.v[i] = -p_.v[i];
      ++reflections_;
    }
  }
  I_.E_wall -= dEP.value();
  // lab frame: the particle's v + v_tank changes by the same dv, so E_lab gains v_tank dp
  if (coupled_) I_.E_nc -= tank_v_ * dP.value();
}

void Simulation::check_state(long step) const {
  const bool periodic = phys_.domain.periodic;
  const double L = phys_.domain.L, D = phys_.domain.D;
  const auto finite_values = [&](std::size_t i) {
    return std::isfinite(p_.x[i]) && std::isfinite(p_.y[i]) && std::isfinite(p_.u[i]) &&
           std::isfinite(p_.v[i]) && std::isfinite(p_.rho[i]);
  };
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const bool finite = finite_values(i) && p_.rho[i] > 0.0;
    if (finite && (periodic || (p_.x[i] >= 0.0 && p_.x[i] <= L && p_.y[i] >= 0.0 &&
                                p_.y[i] <= D)))
      continue;  // the stream below is built only for the particle that failed
    std::ostringstream os;
    os.precision(6);
    if (!finite) {
      os << "diverged at step " << step << ", t = " << t_ << " s: particle " << p_.id[i]
         << (finite_values(i) ? " has a non-positive density" : " has a non-finite state")
         << " (x = " << p_.x[i] << ", y = " << p_.y[i]
         << ", u = " << p_.u[i] << ", v = " << p_.v[i] << ", rho = " << p_.rho[i] << ")";
      throw DivergenceError(os.str());
    }
    if (!periodic && (p_.x[i] < 0.0 || p_.x[i] > L || p_.y[i] < 0.0 || p_.y[i] > D)) {
      os << "diverged at step " << step << ", t = " << t_ << " s: particle " << p_.id[i]
         << " left the tank at (x, y) = (" << p_.x[i] << ", " << p_.y[i] << ") m";
      throw DivergenceError(os.str());
    }
  }
}

namespace {
inline double wrap(double x, double L) { return x - L * std::floor(x / L); }
}  // namespace

double Simulation::step(double t_limit) {
  return ark_ ? step_ark(t_limit) : step_rk4(t_limit);
}

double Simulation::choose_dt(const StageResult& s, double t_limit, int& limit,
                             double dt_cap) {
  double dt = uncapped_dt(s, &limit);
  if (limit != kFixed && dt_cap < dt) {
    dt = dt_cap;
    limit = kErrorControl;
  }
  if (dt0_ == 0.0) dt0_ = dt;
  if (dt < case_.numerics.dt_collapse * dt0_) {
    std::ostringstream os;
    os << "diverged at step " << steps_ << ", t = " << t_ << " s: time step collapsed to " << dt
       << " s (initial " << dt0_ << " s; max |u| = " << s.tot.max_speed << " m/s)";
    throw DivergenceError(os.str());
  }
  const double remaining = t_limit - t_;
  if (remaining > 0.0) {
    if (dt >= remaining) {
      dt = remaining;
      limit = kOutputTime;
    } else if (dt * 2.0 > remaining) {
      dt = 0.5 * remaining;  // two equal steps instead of a sliver
      limit = kOutputTime;
    }
  }
  return dt;
}

double Simulation::step_rk4(double t_limit) {
  const std::size_t nf = p_.size();
  if (steps_ % case_.numerics.reorder_every == 0) reorder();
  const bool periodic = phys_.domain.periodic;
  const double L = phys_.domain.L, D = phys_.domain.D;
  for (auto* a : {&ys_.x, &ys_.y, &ys_.u, &ys_.v, &ys_.rho}) a->resize(nf);  // no m, id
  k_.resize(nf);
  acc_.resize(nf);
  constexpr int NI = EnergyIntegrals::kCount;

  // stage 1 at the start state; the time step follows from its maxima
  StageResult s = stage(p_.x.data(), p_.y.data(), p_.u.data(), p_.v.data(), p_.rho.data(), t_,
                        tank_y_, tank_v_, k_, true);
  int limit;
  const double dt = choose_dt(s, t_limit, limit);
  ++limited_by_[limit];
  acoustic_steps_ += dt * (phys_.c0 + s.tot.max_speed) / (case_.numerics.cfl * phys_.h);

  double accI[NI], accTy = 0, accTv = 0, accFy = 0, accFtic = 0, accFud = 0;
  auto accumulate = [&](const StageResult& sr, double w, double tv) {
    for (int q = 0; q < NI; ++q) accI[q] += w * sr.dI[q];
    accTy += w * tv;
    accTv += w * sr.a_tank;
    accFy += w * sr.tot.Fy_wall;
    accFtic += w * sr.tot.Fy_tic;
    accFud += w * sr.tot.Fy_udiv;
  };
  std::fill(accI, accI + NI, 0.0);
  // fused: acc = w k, ys = y0 + c k
  auto combine = [&](double w, double c, bool first) {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      if (first) {
        acc_.x[i] = w * k_.x[i];
        acc_.y[i] = w * k_.y[i];
        acc_.u[i] = w * k_.u[i];
        acc_.v[i] = w * k_.v[i];
        acc_.rho[i] = w * k_.rho[i];
      } else {
        acc_.x[i] += w * k_.x[i];
        acc_.y[i] += w * k_.y[i];
        acc_.u[i] += w * k_.u[i];
        acc_.v[i] += w * k_.v[i];
        acc_.rho[i] += w * k_.rho[i];
      }
      double xs = p_.x[i] + c * k_.x[i], yv = p_.y[i] + c * k_.y[i];
      if (periodic) {
        xs = wrap(xs, L);
        yv = wrap(yv, D);
      }
      ys_.x[i] = xs;
      ys_.y[i] = yv;
      ys_.u[i] = p_.u[i] + c * k_.u[i];
      ys_.v[i] = p_.v[i] + c * k_.v[i];
      ys_.rho[i] = p_.rho[i] + c * k_.rho[i];
    }
  };
  const double ty0 = tank_y_, tv0 = tank_v_;
  // stage 1 -> 2
  accumulate(s, 1.0, tv0);
  combine(1.0, 0.5 * dt, true);
  double ty = ty0 + 0.5 * dt * tv0, tv = tv0 + 0.5 * dt * s.a_tank;
  // stage 2 -> 3
  s = stage(ys_.x.data(), ys_.y.data(), ys_.u.data(), ys_.v.data(), ys_.rho.data(),
            t_ + 0.5 * dt, ty, tv, k_, false);
  accumulate(s, 2.0, tv);
  combine(2.0, 0.5 * dt, false);
  const double tv2 = tv;
  ty = ty0 + 0.5 * dt * tv2;
  tv = tv0 + 0.5 * dt * s.a_tank;
  // stage 3 -> 4
  s = stage(ys_.x.data(), ys_.y.data(), ys_.u.data(), ys_.v.data(), ys_.rho.data(),
            t_ + 0.5 * dt, ty, tv, k_, false);
  accumulate(s, 2.0, tv);
  combine(2.0, dt, false);
  const double tv3 = tv;
  ty = ty0 + dt * tv3;
  tv = tv0 + dt * s.a_tank;
  // stage 4
  s = stage(ys_.x.data(), ys_.y.data(), ys_.u.data(), ys_.v.data(), ys_.rho.data(), t_ + dt, ty,
            tv, k_, false);
  accumulate(s, 1.0, tv);
  const double h6 = dt / 6.0;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    double x = p_.x[i] + h6 * (acc_.x[i] + k_.x[i]);
    double y = p_.y[i] + h6 * (acc_.y[i] + k_.y[i]);
    if (periodic) {
      x = wrap(x, L);
      y = wrap(y, D);
    }
    p_.x[i] = x;
    p_.y[i] = y;
    p_.u[i] += h6 * (acc_.u[i] + k_.u[i]);
    p_.v[i] += h6 * (acc_.v[i] + k_.v[i]);
    p_.rho[i] += h6 * (acc_.rho[i] + k_.rho[i]);
  }
  double* I = I_.data();
  for (int q = 0; q < NI; ++q) I[q] += h6 * accI[q];
  if (coupled_) {
    tank_y_ += h6 * accTy;
    tank_v_ += h6 * accTv;
    tank_a_ = s.a_tank;
  }
  if (!periodic && case_.numerics.wall_reflection) reflect_at_walls();
  last_Fy_ = accFy / 6.0;
  last_Fy_tic_ = accFtic / 6.0;
  last_Fy_udiv_ = accFud / 6.0;
  Fy_impulse_ += last_Fy_ * dt;
  Fy_window_ += dt;
  t_ += dt;
  ++steps_;
  return dt;
}

// One step of an additive Runge-Kutta scheme (solver/tableau.hpp): every term explicit with
// the tableau ae except the density diffusion D_0 (Rhs::apply_delta), which is integrated
// with the L-stable ESDIRK tableau ai. Stage s (s >= 1) predicts positions, velocities and the
// tank from the explicit part, and the density rho* from both parts of the earlier stages;
// with the positions, volumes, L and ||D|| of that predicted state frozen, D_0 is linear in
// rho, and the stage density solves (I - gamma dt D_0) rho_s = rho* (one GMRES solve). The
// implicit rate of the stage is fi_s = (rho_s - rho*) / (gamma dt): the rate that the
// integrator uses, and the one whose power P_delta = sum m p / rho^2 fi_s is booked, so the
// energy budget integrates what the state integrates. The powers are integrated with the
// weights b of the same stages (b is shared by both tableaux).
Simulation::StageResult Simulation::implicit_stage(int s, double dt, double t, double ty,
                                                   double tv, Derivatives& d,
                                                   std::vector<double>& fi,
                                                   const std::vector<double>& guess) {
  const std::size_t nf = p_.size();
  const double* m = p_.m.data();
  StageTotals tot;
  if (nf == 0) return finish_stage(tot, t, ty, tv, d);
  if (!phys_.diffusion) {
    std::fill(fi.begin(), fi.end(), 0.0);
    tot = rhs_->evaluate(ys_.x.data(), ys_.y.data(), ys_.u.data(), ys_.v.data(),
                         ys_.rho.data(), m, nf, d, false);
    return finish_stage(tot, t, ty, tv, d);
  }
  const auto& nm = case_.numerics;
  const double z = ark_->ai[s][s] * dt;
  rhs_->prepare_delta(ys_.x.data(), ys_.y.data(), ys_.u.data(), ys_.v.data(), ys_.rho.data(),
                      m, nf);
  for (auto* a : {&imp_b_, &imp_x_, &imp_inv_, &imp_k_}) a->resize(nf);
  // (I - z D_0) drho = z D_0 rho*, drho = rho_s - rho*, from the first iterate z f_{s-1} (the
  // rate changes little from stage to stage: about 8 % fewer products than from zero, measured
  // on the violent flow at 1e-8)
  rhs_->apply_delta(ys_.rho.data(), imp_b_.data());
  const std::vector<double>& rate = rhs_->delta_rate();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    imp_b_[i] *= z;
    // Jacobi; with implicit_shifting S_0's diagonal can bring the diagonal near zero or below
    // (where du converges), and such a row is left unscaled: the preconditioner only changes
    // the iterations, not the solution
    const double diag = 1.0 + z * rate[i];
    imp_inv_[i] = diag > 0.1 ? 1.0 / diag : 1.0;
    imp_x_[i] = z * guess[i];
  }
  std::vector<double>& Ax = imp_k_;  // scratch of the operator
  const LinearOperator op = [&](const double* in, double* out) {
    rhs_->apply_delta(in, Ax.data());
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) out[i] = in[i] - z * Ax[i];
  };
  const KrylovResult kr =
      gmres(op, imp_b_.data(), imp_x_.data(), nf, imp_inv_.data(), nm.implicit_tolerance, 0.0,
            nm.implicit_max_iterations, nm.implicit_restart, false, krylov_);
  ++implicit_solves_;
  implicit_products_ += kr.products + 1;  // and the one for the right-hand side
  implicit_max_products_ = std::max<long>(implicit_max_products_, kr.products + 1);
  if (!kr.converged) {
    std::ostringstream os;
    os.precision(6);
    os << "diverged at step " << steps_ << ", t = " << t_ << " s: the implicit density-diffusion"
       << " solve of stage " << s + 1 << " did not converge in " << kr.iterations
       << " iterations (residual " << kr.residual_norm << " against " << nm.implicit_tolerance
       << " x " << kr.rhs_norm << "; numerics.implicit_max_iterations)";
    throw DivergenceError(os.str());
  }
  const double inv_z = 1.0 / z, c02 = phys_.c0 * phys_.c0, rho0 = phys_.rho0;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < nf; ++i) {
    const double rho = ys_.rho[i] + imp_x_[i];
    ys_.rho[i] = rho;
    fi[i] = imp_x_[i] * inv_z;
    imp_k_[i] = m[i] * c02 * (rho - rho0) / (rho * rho);  // m p / rho^2 at the stage state
  }
  tot = rhs_->evaluate_density(ys_.rho.data(), m, nf, d);
  if (rhs_->shift_implicit()) {
    // fi = (D_0 + S_0) rho_s: the shifting's part S_0 rho_s, from its pair formula, is booked
    // in P_shift, the rest of the rate the integrator uses in P_delta
    imp_s_.resize(nf);
    rhs_->apply_shift(ys_.rho.data(), imp_s_.data());
    tot.P_shift += block_dot(imp_k_.data(), imp_s_.data(), nf, krylov_.partial);
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) imp_s_[i] = fi[i] - imp_s_[i];
    tot.P_delta = block_dot(imp_k_.data(), imp_s_.data(), nf, krylov_.partial);
  } else {
    tot.P_delta = block_dot(imp_k_.data(), fi.data(), nf, krylov_.partial);  // eq. 7 with fi
  }
  return finish_stage(tot, t, ty, tv, d);
}

double Simulation::step_ark(double t_limit) {
  const ArkTableau& A = *ark_;
  const int S = A.stages;
  const std::size_t nf = p_.size();
  if (steps_ % case_.numerics.reorder_every == 0) reorder();
  const bool periodic = phys_.domain.periodic;
  const double L = phys_.domain.L, D = phys_.domain.D;
  constexpr int NI = EnergyIntegrals::kCount;
  for (auto* a : {&ys_.x, &ys_.y, &ys_.u, &ys_.v, &ys_.rho}) a->resize(nf);  // no m, id
  fe_.resize(S);
  fi_.resize(S);
  for (int k = 0; k < S; ++k) {
    fe_[k].resize(nf);
    fi_[k].resize(nf);
  }
  // a state (stage or new) of particle i, positions wrapped into the periodic box
  auto store = [&](auto& out, std::size_t i, double x, double y, double u, double v,
                   double rho) {
    if (periodic) {
      x = wrap(x, L);
      y = wrap(y, D);
    }
    out.x[i] = x;
    out.y[i] = y;
    out.u[i] = u;
    out.v[i] = v;
    out.rho[i] = rho;
  };
  double accI[NI] = {}, accFy = 0, accFtic = 0, accFud = 0;
  double tv_s[ArkTableau::kMaxStages] = {}, a_s[ArkTableau::kMaxStages] = {};
  auto accumulate = [&](const StageResult& sr, int k, double tv) {
    const double w = A.b[k];
    for (int q = 0; q < NI; ++q) accI[q] += w * sr.dI[q];
    accFy += w * sr.tot.Fy_wall;
    accFtic += w * sr.tot.Fy_tic;
    accFud += w * sr.tot.Fy_udiv;
    tv_s[k] = tv;
    a_s[k] = sr.a_tank;
  };
  // The relaxed shifting velocity du (numerics.shift_relax): d du/dt = (du*(y) - du) / tau with
  // du* the model's shifting velocity at the state, -du / tau in the implicit tableau (a
  // diagonal, solved exactly) and du* / tau in the explicit one. It starts as du* of the first
  // state.
  const bool relax = shift_relaxed();
  const double inv_tau = relax ? phys_.c0 / (case_.numerics.shift_relax * phys_.h) : 0.0;
  if (relax) {
    if (p_.dux.size() != nf) {
      rhs_->set_shift_state(nullptr, nullptr);
      stage(p_.x.data(), p_.y.data(), p_.u.data(), p_.v.data(), p_.rho.data(), t_, tank_y_,
            tank_v_, fe_[0], true);
      p_.dux.assign(rhs_->shift_x().begin(), rhs_->shift_x().end());
      p_.duy.assign(rhs_->shift_y().begin(), rhs_->shift_y().end());
    }
    for (auto* a : {&fedux_, &feduy_, &fidux_, &fiduy_}) {
      a->resize(S);
      for (auto& r : *a) r.resize(nf);
    }
    ysdux_.resize(nf);
    ysduy_.resize(nf);
    bind_shift_state();
  }
  // the two rates of du at stage k, whose du is (dx, dy), from the target of its evaluation
  auto relax_rates = [&](int k, const double* dx, const double* dy) {
    if (!relax) return;
    const double* tx = rhs_->shift_target_x().data();
    const double* ty = rhs_->shift_target_y().data();
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      fedux_[k][i] = tx[i] * inv_tau;
      feduy_[k][i] = ty[i] * inv_tau;
      fidux_[k][i] = -dx[i] * inv_tau;
      fiduy_[k][i] = -dy[i] * inv_tau;
    }
  };
  // stage 1 at the start state (explicit in both tableaux); the time step follows from it
  const StageResult s0 = stage(p_.x.data(), p_.y.data(), p_.u.data(), p_.v.data(),
                               p_.rho.data(), t_, tank_y_, tank_v_, fe_[0], true);
  relax_rates(0, p_.dux.data(), p_.duy.data());
  fi_[0] = fe_[0].rho_delta;
  const double control = case_.numerics.dt_fixed > 0.0 ? 0.0 : case_.numerics.error_per_period;
  ynew_.resize(nf);
  StageResult s = s0;
  double dt = 0;
  int limit = kAcoustic;  // what set dt (the accepted try's)
  // The control's shortest step is the one RK4 would take here (its density-diffusion limit):
  // a step that short is accepted whatever its estimate. In a roof impact the estimate can
  // stay above the budget while dt falls 100-fold (measured: water-forced N = 20, two of four
  // seeded members stopped with a collapsed step at t/T 1.18 and 1.36, their residuals 5e-5
  // and 2.5e-4 of dE); the balance check after every step still guards the result.
  const double floor_dt = delta_limit(s0);
  const double rk4_dt = std::min(adaptive_dt(s0), floor_dt);
  while (true) {  // until the step-size control accepts the step
    dt = choose_dt(s0, t_limit, limit,
                   dt_err_ > 0.0 ? std::max(dt_err_, floor_dt)
                                 : std::numeric_limits<double>::infinity());
    std::fill(accI, accI + NI, 0.0);
    accFy = accFtic = accFud = 0.0;
    double errQ = 0.0;  // sum_s (b_s - d_s) of the residual rate (the quadrature part)
    auto residual_rate = [](const StageResult& sr) {
      const double* q = sr.dI;
      using E = EnergyIntegrals;
      return -q[E::kExt] + q[E::kV] + q[E::kVTurb] + q[E::kDelta] + q[E::kShift] + q[E::kTic] +
             q[E::kHyd];
    };
    accumulate(s0, 0, tank_v_);
    errQ += (A.b[0] - A.d[0]) * residual_rate(s0);
    for (int st = 1; st < S; ++st) {
      double ae[ArkTableau::kMaxStages], ai[ArkTableau::kMaxStages];
      for (int k = 0; k < st; ++k) {
        ae[k] = dt * A.ae[st][k];
        ai[k] = dt * A.ai[st][k];
      }
#pragma omp parallel for schedule(static)
      for (std::size_t i = 0; i < nf; ++i) {
        double x = p_.x[i], y = p_.y[i], u = p_.u[i], v = p_.v[i], rho = p_.rho[i];
        for (int k = 0; k < st; ++k) {
          const Derivatives& f = fe_[k];
          x += ae[k] * f.x[i];
          y += ae[k] * f.y[i];
          u += ae[k] * f.u[i];
          v += ae[k] * f.v[i];
          rho += ae[k] * f.rho[i] + ai[k] * fi_[k][i];
        }
        store(ys_, i, x, y, u, v, rho);
      }
      double ty = tank_y_, tv = tank_v_;
      for (int k = 0; k < st; ++k) {
        ty += ae[k] * tv_s[k];
        tv += ae[k] * a_s[k];
      }
      if (relax) {  // du_s = (du_n + dt sum_k<s (ae fe + ai fi)) / (1 + gamma dt / tau)
        const double den = 1.0 + dt * A.ai[st][st] * inv_tau;
#pragma omp parallel for schedule(static)
        for (std::size_t i = 0; i < nf; ++i) {
          double hx = p_.dux[i], hy = p_.duy[i];
          for (int k = 0; k < st; ++k) {
            hx += ae[k] * fedux_[k][i] + ai[k] * fidux_[k][i];
            hy += ae[k] * feduy_[k][i] + ai[k] * fiduy_[k][i];
          }
          ysdux_[i] = hx / den;
          ysduy_[i] = hy / den;
        }
        rhs_->set_shift_state(ysdux_.data(), ysduy_.data());
      }
      s = implicit_stage(st, dt, t_ + A.c[st] * dt, ty, tv, fe_[st], fi_[st], fi_[st - 1]);
      relax_rates(st, ysdux_.data(), ysduy_.data());
      accumulate(s, st, tv);
      errQ += (A.b[st] - A.d[st]) * residual_rate(s);
    }
    // the new state with the weights b, and the energy difference to the embedded state
    // (weights d), summed per block in a fixed order
    double bw[ArkTableau::kMaxStages], ew[ArkTableau::kMaxStages];
    for (int k = 0; k < S; ++k) {
      bw[k] = dt * A.b[k];
      ew[k] = dt * (A.b[k] - A.d[k]);
    }
    const double g = phys_.g, rho0 = phys_.rho0, c0 = phys_.c0;
    constexpr std::size_t kBlock = 256;
    const std::size_t nblocks = (nf + kBlock - 1) / kBlock;
    std::vector<double>& partial = krylov_.partial;
    partial.assign(nblocks, 0.0);
#pragma omp parallel for schedule(static)
    for (std::size_t blk = 0; blk < nblocks; ++blk) {
      NeumaierSum dE;
      for (std::size_t i = blk * kBlock; i < std::min(nf, (blk + 1) * kBlock); ++i) {
        double x = p_.x[i], y = p_.y[i], u = p_.u[i], v = p_.v[i], rho = p_.rho[i];
        double ey = 0, eu = 0, ev = 0, erho = 0;  // y_b - y_d
        for (int k = 0; k < S; ++k) {
          const Derivatives& f = fe_[k];
          const double fr = f.rho[i] + fi_[k][i];
          x += bw[k] * f.x[i];
          y += bw[k] * f.y[i];
          u += bw[k] * f.u[i];
          v += bw[k] * f.v[i];
          rho += bw[k] * fr;
          ey += ew[k] * f.y[i];
          eu += ew[k] * f.u[i];
          ev += ew[k] * f.v[i];
          erho += ew[k] * fr;
        }
        const double m = p_.m[i];
        // E(y_b) - E(y_d): kinetic, potential and compressible parts of particle i
        dE.add(0.5 * m * (eu * (2.0 * u - eu) + ev * (2.0 * v - ev)) + m * g * ey +
               m * (compressible_energy(rho, rho0, c0) - compressible_energy(rho - erho, rho0, c0)));
        store(ynew_, i, x, y, u, v, rho);
      }
      partial[blk] = dE.value();
    }
    if (!(control > 0.0)) break;
    // The embedded estimate of this step's balance error, against its share of the budget:
    // ratio = err / (error_per_period dE dt / T), of order dt^p (p the embedded order). The
    // next step aims at ratio 1/2 (dt x (0.5 / ratio)^(1/p), within [0.2, 1.5] of this one);
    // a step is redone only when its ratio exceeds 4: the estimate fluctuates by a factor of 2
    // or 3 from step to step in the acoustic noise, and rejecting at 1 redid half the steps
    // (measured at N = 20, period 1) without lowering the residual that the run checks.
    const double err = std::fabs(compensated_sum(partial.data(), nblocks) + dt * errQ);
    const double ratio = err / (control * dE_ * dt / T_);
    const double fac = ratio > 0.0 ? std::pow(0.5 / ratio, 1.0 / A.embedded_order) : 1.5;
    dt_err_ = dt * std::clamp(fac, 0.2, 1.5);
    if (ratio <= 4.0 || dt <= rk4_dt) break;
    ++rejected_steps_;  // the retry reuses stage 1; each later stage sets its own du
  }
  acoustic_steps_ += dt * (phys_.c0 + s0.tot.max_speed) / (case_.numerics.cfl * phys_.h);
  ++limited_by_[limit];
  if (relax) {
    double bw[ArkTableau::kMaxStages];
    for (int k = 0; k < S; ++k) bw[k] = dt * A.b[k];
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < nf; ++i) {
      double dx = p_.dux[i], dy = p_.duy[i];
      for (int k = 0; k < S; ++k) {
        dx += bw[k] * (fedux_[k][i] + fidux_[k][i]);
        dy += bw[k] * (feduy_[k][i] + fiduy_[k][i]);
      }
      p_.dux[i] = dx;
      p_.duy[i] = dy;
    }
    bind_shift_state();
  }
  std::swap(p_.x, ynew_.x);
  std::swap(p_.y, ynew_.y);
  std::swap(p_.u, ynew_.u);
  std::swap(p_.v, ynew_.v);
  std::swap(p_.rho, ynew_.rho);
  double* I = I_.data();
  for (int q = 0; q < NI; ++q) I[q] += dt * accI[q];
  if (coupled_) {
    for (int k = 0; k < S; ++k) {
      tank_y_ += dt * A.b[k] * tv_s[k];
      tank_v_ += dt * A.b[k] * a_s[k];
    }
    tank_a_ = s.a_tank;
  }
  if (!periodic && case_.numerics.wall_reflection) reflect_at_walls();
  last_Fy_ = accFy;
  last_Fy_tic_ = accFtic;
  last_Fy_udiv_ = accFud;
  Fy_impulse_ += last_Fy_ * dt;
  Fy_window_ += dt;
  t_ += dt;
  ++steps_;
  return dt;
}

Simulation::StageResult Simulation::stage_at_current_state() {
  Derivatives d;
  return stage(p_.x.data(), p_.y.data(), p_.u.data(), p_.v.data(), p_.rho.data(), t_, tank_y_,
               tank_v_, d, true);
}

void Simulation::evaluate_fields() {
  const StageResult s = stage_at_current_state();
  last_Fy_ = s.tot.Fy_wall;
  if (coupled_) tank_a_ = s.a_tank;
}

void Simulation::refresh_fields() { stage_at_current_state(); }

double Simulation::uncapped_dt(const StageResult& s, int* limit) const {
  if (case_.numerics.dt_fixed > 0.0) {
    if (limit) *limit = kFixed;
    return case_.numerics.dt_fixed;
  }
  return adaptive_dt(s, limit);
}

double Simulation::step_bound(int* limit) { return uncapped_dt(stage_at_current_state(), limit); }

std::vector<std::string> Simulation::series_names() const {
  std::vector<std::string> n = {"t",       "t_over_T", "E_K",    "E_P",     "E_C",
                                "E_V",     "E_V_turb", "E_delta", "E_shift", "E_tic",
                                "E_hyd",   "E_wall",   "E_N",     "E_ext",   "E_diss",
                                "E_diss_over_dE", "residual", "F_y", "y_tank", "v_tank",
                                "a_tank",  "W_ext_dyn", "E_pc", "steps", "acoustic_steps"};
  if (coupled_) {
    n.push_back("E_tank_K");
    n.push_back("E_tank_spring");
    n.push_back("E_friction");
    n.push_back("E_nc");
    n.push_back("residual_system");
  }
  return n;
}

void Simulation::add_series_row(Series& series) {
  series.add_row(series_row());
  Fy_impulse_ = 0.0;
  Fy_window_ = 0.0;
}

std::vector<double> Simulation::series_row() const {
  const Energies e = particle_energies(p_, phys_.rho0, phys_.c0, phys_.g);
  const TankKinematics k = tank();
  const double R = residual(e);
  const double Fy = Fy_window_ > 0.0 ? Fy_impulse_ / Fy_window_ : last_Fy_;
  std::vector<double> r = {t_,        t_ / T_,     e.E_K,      e.E_P,      e.E_C,
                           I_.E_V,    I_.E_V_turb, I_.E_delta, I_.E_shift, I_.E_tic,
                           I_.E_hyd,  I_.E_wall,   I_.E_N(),   I_.E_ext,   I_.E_diss(),
                           I_.E_diss() / dE_, R, Fy, k.y, k.v,
                           k.a,       I_.W_ext_dyn, I_.E_pc,
                           static_cast<double>(steps_), acoustic_steps_};
  if (coupled_) {
    const double W = case_.tank.W;
    r.push_back(coupled_->kinetic_energy(tank_v_) / W);
    r.push_back(coupled_->spring_energy(tank_y_) / W);
    r.push_back(I_.E_friction);
    r.push_back(I_.E_nc);
    r.push_back(residual_system(e));
  }
  return r;
}

RunResult Simulation::run(const Progress& progress, double vtk_interval,
                          const std::function<void(const Simulation&)>& vtk) {
  RunControl control;
  control.progress = progress;
  control.vtk_interval = vtk_interval;
  control.vtk = vtk;
  return run(control);
}

RunResult Simulation::run(const RunControl& control) {
  RunResult res;
  const auto start = std::chrono::steady_clock::now();
  const double t_end = case_.time.periods * T_;
  const double out_dt = case_.time.output_interval * T_;
  const double eps = 1e-9 * out_dt;
  const bool vtk_on = control.vtk && control.vtk_interval > 0;
  const double vtk_interval = control.vtk_interval;
  res.tolerance = case_.balance.tolerance;
  RunCursor cur;
  if (control.resume) {
    cur = *control.resume;
    if (cur.series.names != series_names())
      throw std::invalid_argument("the resumed series has other columns than this run's");
    if (cur.vtk_interval != (vtk_on ? vtk_interval : 0.0))
      throw std::invalid_argument("the resumed run had another VTK interval (it sets steps)");
  } else {
    cur.series.set_names(series_names());
    cur.vtk_interval = vtk_on ? vtk_interval : 0.0;
  }
  const double wall_before = cur.wall_seconds;
  auto wall_now = [&] {
    return wall_before +
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  auto vtk_snapshot = [&] {
    control.vtk(*this);
    cur.vtk_times.push_back(t_);
  };
  auto save = [&] {
    cur.wall_seconds = wall_now();
    control.checkpoint(*this, cur);
  };
  try {
    if (!control.resume) {
      evaluate_fields();
      add_series_row(cur.series);
      if (vtk_on) vtk_snapshot();
    }
    while (t_ < t_end - eps) {
      double t_limit = std::min(t_end, cur.out_k * out_dt);
      if (vtk_on) t_limit = std::min(t_limit, cur.vtk_k * vtk_interval);
      step(t_limit);
      check_state(steps_);
      const Energies e = particle_energies(p_, phys_.rho0, phys_.c0, phys_.g);
      ++cur.checked_steps;
      const double r_liquid = residual(e), r_system = residual_system(e);
      const double r = std::max(std::fabs(r_liquid), std::fabs(r_system)) / dE_;
      if (!std::isfinite(r_liquid) || !std::isfinite(r_system) || !std::isfinite(r)) {
        // finite particles (check_state) but energies past double's range: a divergence, not
        // a failed balance
        std::ostringstream os;
        os.precision(6);
        // the particle of the largest kinetic and potential energy m (|u|^2 / 2 + g y)
        std::size_t k = 0;
        double largest = -1.0;
        for (std::size_t i = 0; i < p_.size(); ++i) {
          const double ei = p_.m[i] * (0.5 * (p_.u[i] * p_.u[i] + p_.v[i] * p_.v[i]) +
                                       phys_.g * std::fabs(p_.y[i]));
          if (!(ei <= largest)) {
            largest = ei;
            k = i;
            if (!std::isfinite(ei)) break;
          }
        }
        os << "diverged at step " << steps_ << ", t = " << t_
           << " s: the energy balance is not finite (E_K = " << e.E_K << ", E_P = " << e.E_P
           << ", E_C = " << e.E_C << ", E_diss = " << I_.E_diss() << " J/m)";
        if (p_.size() > 0) {
          os << "; the most energetic particle is " << p_.id[k] << " (x = " << p_.x[k]
             << ", y = " << p_.y[k] << ", u = " << p_.u[k] << ", v = " << p_.v[k]
             << ", rho = " << p_.rho[k] << ", m = " << p_.m[k] << ")";
        }
        throw DivergenceError(os.str());
      }
      if (!(r <= cur.max_abs_residual_over_dE)) cur.max_abs_residual_over_dE = r;
      if (!(r <= res.tolerance)) {
        res.status = RunStatus::BalanceFailed;
        res.fail_step = steps_;
        res.fail_time = t_;
        std::ostringstream os;
        os << "energy balance failed at step " << steps_ << ", t = " << t_
           << " s: |R| / dE = " << r << " > tolerance " << res.tolerance;
        res.message = os.str();
        add_series_row(cur.series);
        break;
      }
      if (t_ >= cur.out_k * out_dt - eps || t_ >= t_end - eps) {
        add_series_row(cur.series);
        while (cur.out_k * out_dt <= t_ + eps) ++cur.out_k;
      }
      if (vtk_on && t_ >= cur.vtk_k * vtk_interval - eps) {
        refresh_fields();
        vtk_snapshot();
        while (cur.vtk_k * vtk_interval <= t_ + eps) ++cur.vtk_k;
      }
      if (control.progress) control.progress(t_, t_end, steps_);
      if (t_ >= t_end - eps) break;  // the final checkpoint follows below
      const bool stop = control.stop_requested && control.stop_requested();
      if (control.checkpoint && (stop || (control.checkpoint_due && control.checkpoint_due())))
        save();
      if (stop) {
        res.status = RunStatus::Interrupted;
        std::ostringstream os;
        os << "interrupted at step " << steps_ << ", t = " << t_ << " s";
        res.message = os.str();
        break;
      }
    }
    if (res.status == RunStatus::Ok && control.checkpoint) save();
  } catch (const DivergenceError& e) {
    res.status = RunStatus::Diverged;
    res.message = e.what();
    res.fail_step = steps_;
    res.fail_time = t_;
  }
  res.steps = steps_;
  res.t_reached = t_;
  res.checked_steps = cur.checked_steps;
  res.max_abs_residual_over_dE = cur.max_abs_residual_over_dE;
  res.wall_seconds = wall_now();
  res.series = std::move(cur.series);
  return res;
}

// ---------------------------------------------------------------- checkpoint state
void save_cursor(const RunCursor& c, ByteWriter& w) {
  w.put(c.out_k);
  w.put(c.vtk_k);
  w.put(c.checked_steps);
  w.put(c.max_abs_residual_over_dE);
  w.put(c.wall_seconds);
  w.put(c.vtk_interval);
  w.put_vector(c.vtk_times);
  w.put<std::uint64_t>(c.series.names.size());
  for (std::size_t k = 0; k < c.series.names.size(); ++k) {
    w.put_string(c.series.names[k]);
    w.put_vector(c.series.columns[k]);
  }
}

void load_cursor(RunCursor& c, ByteReader& r) {
  c.out_k = r.get<long>();
  c.vtk_k = r.get<long>();
  c.checked_steps = r.get<long>();
  c.max_abs_residual_over_dE = r.get<double>();
  c.wall_seconds = r.get<double>();
  c.vtk_interval = r.get<double>();
  c.vtk_times = r.get_vector<double>();
  const auto ncol = r.get<std::uint64_t>();
  if (ncol > 1000) throw std::runtime_error("implausible series column count");
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  for (std::uint64_t k = 0; k < ncol; ++k) {
    names.push_back(r.get_string());
    cols.push_back(r.get_vector<double>());
    if (cols.back().size() != cols.front().size())
      throw std::runtime_error("series columns of unequal length");
  }
  c.series.names = std::move(names);
  c.series.columns = std::move(cols);
}

void Simulation::save_state(ByteWriter& w) const {
  for (double x : {t_, tank_y_, tank_v_, tank_a_, E0_, Esys0_, dt0_, last_Fy_, Fy_impulse_,
                   Fy_window_})
    w.put(x);
  w.put(steps_);
  w.put(reflections_);
  w.put(acoustic_steps_);
  w.put(implicit_solves_);
  w.put(implicit_products_);
  w.put(implicit_max_products_);
  w.put(rejected_steps_);
  for (long n : limited_by_) w.put(n);
  w.put(dt_err_);
  w.put_array(I_.data(), EnergyIntegrals::kCount);
  w.put(I_.E_wall);
  w.put_vector(p_.x);
  w.put_vector(p_.y);
  w.put_vector(p_.u);
  w.put_vector(p_.v);
  w.put_vector(p_.rho);
  w.put_vector(p_.m);
  w.put_vector(p_.id);
  w.put_vector(p_.dux);  // the relaxed shifting velocity (empty without it)
  w.put_vector(p_.duy);
}

void Simulation::load_state(ByteReader& r) {
  for (double* x : {&t_, &tank_y_, &tank_v_, &tank_a_, &E0_, &Esys0_, &dt0_, &last_Fy_,
                    &Fy_impulse_, &Fy_window_})
    *x = r.get<double>();
  steps_ = r.get<long>();
  reflections_ = r.get<long>();
  acoustic_steps_ = r.get<double>();
  implicit_solves_ = r.get<long>();
  implicit_products_ = r.get<long>();
  implicit_max_products_ = r.get<long>();
  rejected_steps_ = r.get<long>();
  for (long& n : limited_by_) n = r.get<long>();
  dt_err_ = r.get<double>();
  r.get_array(I_.data(), EnergyIntegrals::kCount);
  I_.E_wall = r.get<double>();
  const std::size_t n = p_.size();
  Particles q;
  q.x = r.get_vector<double>();
  q.y = r.get_vector<double>();
  q.u = r.get_vector<double>();
  q.v = r.get_vector<double>();
  q.rho = r.get_vector<double>();
  q.m = r.get_vector<double>();
  q.id = r.get_vector<std::int64_t>();
  q.dux = r.get_vector<double>();
  q.duy = r.get_vector<double>();
  if (q.dux.size() != q.duy.size() || (!q.dux.empty() && q.dux.size() != q.x.size()))
    throw std::runtime_error("its relaxed shifting velocity has the wrong length");
  for (const std::size_t k : {q.y.size(), q.u.size(), q.v.size(), q.rho.size(), q.m.size(),
                              q.id.size()})
    if (k != q.x.size()) throw std::runtime_error("particle arrays of unequal length");
  if (q.size() != n)
    throw std::runtime_error("it holds " + std::to_string(q.size()) + " particles, the case " +
                             std::to_string(n));
  // the masses belong to the case and seed: the same multiset, each on its own particle id
  std::vector<double> m_of_id(n, -1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t id = p_.id[i];
    if (id >= 0 && static_cast<std::size_t>(id) < n) m_of_id[id] = p_.m[i];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t id = q.id[i];
    if (id < 0 || static_cast<std::size_t>(id) >= n || m_of_id[id] != q.m[i])
      throw std::runtime_error("its particle masses are not this case's");
  }
  p_ = std::move(q);
  rhs_->invalidate_neighbours();
  bind_shift_state();
}

}  // namespace slosh
