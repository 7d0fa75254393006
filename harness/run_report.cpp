#include "run_report.hpp"

#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "bytes.hpp"
#include "case_io.hpp"
#include "checkpoint.hpp"
#include "slosh_build_id.hpp"
#include "errors.hpp"
#include "interrupt.hpp"
#include "json_io.hpp"
#include "motion.hpp"
#include "simulation.hpp"
#include "vtk.hpp"

namespace slosh {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kRunSchema = "slosh-study.run/1";

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::Ok:
      return "ok";
    case RunStatus::BalanceFailed:
      return "balance-failed";
    case RunStatus::Diverged:
      return "diverged";
    case RunStatus::Interrupted:
      return "interrupted";
  }
  return "?";
}

/// x / y, or null when y is zero (or the ratio is not finite).
json ratio_or_null(double x, double y) {
  if (y == 0.0 || !std::isfinite(x / y)) return nullptr;
  return x / y;
}

std::string format_17g(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

void write_series_csv(const std::string& path, const Series& s) {
  std::string text;
  for (std::size_t k = 0; k < s.names.size(); ++k) text += (k ? "," : "") + s.names[k];
  text += '\n';
  for (std::size_t r = 0; r < s.rows(); ++r) {
    for (std::size_t k = 0; k < s.columns.size(); ++k) {
      if (k) text += ',';
      text += format_17g(s.columns[k][r]);
    }
    text += '\n';
  }
  write_text_atomic(path, text);
}

/// Peak resident set size of this process so far, in bytes (getrusage ru_maxrss, which Linux
/// gives in KiB); 0 when it cannot be read.
double peak_rss_bytes() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  return static_cast<double>(ru.ru_maxrss) * 1024.0;
}

/// One-line progress on stderr: "member k/n  t/T = x/y  steps/s  ETA", at most 4 a second.
class ProgressLine {
 public:
  ProgressLine(std::string label, double T, bool enabled, double t0 = 0, long steps0 = 0,
               std::function<double(double)> study_left = {})
      : label_(std::move(label)), T_(T), enabled_(enabled), t0_(t0), steps0_(steps0),
        study_left_(std::move(study_left)), start_(Clock::now()) {}
  ~ProgressLine() {
    if (shown_) std::fprintf(stderr, "\n");
  }
  void update(double t, double t_end, long steps) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (shown_ && now - last_ < std::chrono::milliseconds(250)) return;
    last_ = now;
    const double wall = std::chrono::duration<double>(now - start_).count();
    char eta[32] = "--:--";
    double left = -1;
    if (study_left_) {
      left = study_left_(t_end > 0 ? std::clamp(t / t_end, 0.0, 1.0) : 0.0);
    } else if (t > t0_ && wall > 0) {
      left = (t_end - t) * wall / (t - t0_);
    }
    if (left >= 0) {
      const long s = std::lround(left);
      std::snprintf(eta, sizeof eta, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    }
    std::fprintf(stderr, "\r%s  t/T = %.3f/%.3f  %.0f steps/s  %s %s   ", label_.c_str(), t / T_,
                 t_end / T_, wall > 0 ? (steps - steps0_) / wall : 0.0,
                 study_left_ ? "study ETA" : "ETA", eta);
    std::fflush(stderr);
    shown_ = true;
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  double T_;
  bool enabled_;
  double t0_;  // where this process started (a continued run)
  long steps0_;
  std::function<double(double)> study_left_;
  bool shown_ = false;
  Clock::time_point start_, last_;
};

/// Particle snapshots OUT/vtk/snapshot_NNNNN.vtu and the collection OUT/vtk/run.pvd
/// (rewritten after each snapshot, so it stays valid when the run stops early).
class VtkSeries {
 public:
  /// earlier: the times of the snapshots a continued run wrote before (their files stay).
  VtkSeries(const std::string& out_dir, const std::vector<double>& earlier)
      : dir_((fs::path(out_dir) / "vtk").string()), pvd_((fs::path(dir_) / "run.pvd").string()) {
    ensure_directory(dir_);
    for (double t : earlier) pvd_.add(t, name(count_++));
  }
  void write(const Simulation& sim) {
    const std::string file = name(count_++);
    write_vtu((fs::path(dir_) / file).string(), sim.particles().x, sim.particles().y, fields(sim),
              sim.time());
    pvd_.add(sim.time(), file);
    pvd_.write();
  }

 private:
  static std::string name(int k) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "snapshot_%05d.vtu", k);
    return buf;
  }

 public:

 private:
  static std::vector<VtkField> fields(const Simulation& sim) {
    const Particles& p = sim.particles();
    const Rhs& rhs = sim.rhs();
    const Physics& ph = sim.physics();
    const std::size_t n = p.size();
    auto vector_field = [n](const char* name, std::span<const double> a,
                            std::span<const double> b) {
      VtkField f{name, 2, std::vector<double>(2 * n, 0.0)};
      for (std::size_t i = 0; i < n && i < a.size() && i < b.size(); ++i) {
        f.data[2 * i] = a[i];
        f.data[2 * i + 1] = b[i];
      }
      return f;
    };
    auto scalar_field = [n](const char* name, std::span<const double> a) {
      VtkField f{name, 1, std::vector<double>(n, 0.0)};
      for (std::size_t i = 0; i < n && i < a.size(); ++i) f.data[i] = a[i];
      return f;
    };
    std::vector<VtkField> out;
    out.push_back(scalar_field("rho", p.rho));
    out.push_back(scalar_field("p", rhs.pressure()));
    out.push_back(vector_field("u", p.u, p.v));
    out.push_back(vector_field("delta_u", rhs.shift_x(), rhs.shift_y()));
    // mu_T / mu = rho0 (C_S l)^2 ||D|| / mu (paper eq. 4); 0 for an inviscid fluid.
    VtkField muT = scalar_field("mu_T_over_mu", rhs.norm_D());
    const double scale = ph.mu > 0 ? ph.rho0 * std::pow(ph.C_S * ph.l, 2) / ph.mu : 0.0;
    for (double& x : muT.data) x *= scale;
    out.push_back(std::move(muT));
    VtkField vort{"vorticity", 1, std::vector<double>(n, 0.0)};
    const std::vector<double>& gu = rhs.grad_u();  // du/dx, du/dy, dv/dx, dv/dy
    for (std::size_t i = 0; i < n && 4 * i + 3 < gu.size(); ++i) {
      vort.data[i] = gu[4 * i + 2] - gu[4 * i + 1];
    }
    out.push_back(std::move(vort));
    VtkField fs{"free_surface", 1, std::vector<double>(n, 0.0), true};
    const std::vector<std::int8_t> flags = rhs.free_surface_flags(n);
    for (std::size_t i = 0; i < n; ++i) fs.data[i] = flags[i];
    out.push_back(std::move(fs));
    VtkField id{"id", 1, std::vector<double>(n, 0.0), true};
    for (std::size_t i = 0; i < n; ++i) id.data[i] = static_cast<double>(p.id[i]);
    out.push_back(std::move(id));
    return out;
  }

  std::string dir_;
  PvdWriter pvd_;
  int count_ = 0;
};

json series_json(const Series& s) {
  json j = json::object();
  for (std::size_t k = 0; k < s.names.size(); ++k) j[s.names[k]] = s.columns[k];
  return j;
}

json final_json(const Series& s) {
  json f = json::object();
  if (s.rows() == 0) return f;
  auto last = [&](const char* name) { return s.column(name).back(); };
  const double E_diss = last("E_diss");
  f["t_over_T"] = last("t_over_T");
  f["E_diss_over_dE"] = last("E_diss_over_dE");
  f["share_E_V"] = ratio_or_null(last("E_V"), E_diss);
  f["share_E_V_turb"] = ratio_or_null(last("E_V_turb"), E_diss);
  f["share_E_N"] = ratio_or_null(last("E_N"), E_diss);
  return f;
}

json run_json(const Case& c, std::uint64_t seed, const Simulation& sim, const RunResult& r,
              const std::vector<RunSegment>& segments) {
  const Physics& ph = sim.physics();
  const double particles = static_cast<double>(sim.particles().size());
  const double wall = r.wall_seconds;
  const bool failed = r.status != RunStatus::Ok;
  json j;
  j["schema"] = kRunSchema;
  j["version"] = SLOSH_VERSION;
  j["build"] = SLOSH_BUILD;
  j["case"] = case_to_json(c);
  j["case_hash"] = case_hash(c, seed);
  j["seed"] = seed;
  j["N"] = c.numerics.N;
  j["dr"] = ph.dr;
  j["h"] = ph.h;
  j["particles"] = sim.particles().size();
  j["steps"] = r.steps;
  j["t_reached"] = r.t_reached;
  j["wall_seconds"] = wall;
  j["threads"] = omp_get_max_threads();
  j["particle_steps_per_second"] = ratio_or_null(particles * r.steps, wall);
  j["acoustic_throughput"] = ratio_or_null(particles * r.t_reached * ph.c0 / ph.h, wall);
  // the time-step penalty of the limits other than the acoustic one (Simulation::acoustic_steps)
  j["time_step"] = {{"integrator", j["case"]["numerics"]["integrator"]},
                    {"acoustic_steps", sim.acoustic_steps()},
                    {"kappa", ratio_or_null(static_cast<double>(sim.steps()),
                                            sim.acoustic_steps())},
                    {"implicit_solves", sim.implicit_solves()},
                    {"implicit_products", sim.implicit_products()},
                    {"implicit_products_per_solve",
                     ratio_or_null(static_cast<double>(sim.implicit_products()),
                                   static_cast<double>(sim.implicit_solves()))},
                    {"implicit_max_products", sim.implicit_max_products()},
                    {"rejected_steps", sim.rejected_steps()}};
  json lim = json::object();
  for (int k = 0; k < Simulation::kStepLimits; ++k)
    lim[Simulation::step_limit_name(k)] = sim.limited_by()[k];
  j["time_step"]["limited_by"] = lim;
  // the process peak: in a serial ensemble or study it includes the members run before this one
  const double rss = peak_rss_bytes();
  j["peak_rss_bytes"] = static_cast<std::int64_t>(rss);
  j["bytes_per_particle"] = ratio_or_null(rss, particles);
  j["dE"] = sim.dE();
  j["dE_rule"] = sim.dE_rule();
  j["T"] = sim.period();
  j["M"] = sim.liquid_mass();
  j["status"] = status_name(r.status);
  j["exit_code"] = exit_code_of_status(status_name(r.status));
  j["message"] = r.message;
  if (failed) {
    j["fail_step"] = r.fail_step;
    j["fail_time"] = r.fail_time;
  }
  const bool balance_failed = r.status == RunStatus::BalanceFailed;
  // a run that stopped before its first check (diverged at step 1) has no verdict
  const bool checked = r.checked_steps > 0;
  j["balance"] = {{"checked_steps", r.checked_steps},
                  {"max_abs_residual_over_dE",
                   checked ? json(r.max_abs_residual_over_dE) : json(nullptr)},
                  {"tolerance", r.tolerance},
                  {"passed", checked || balance_failed ? json(!balance_failed) : json(nullptr)},
                  {"fail_step", balance_failed ? json(r.fail_step) : json(nullptr)},
                  {"fail_time", balance_failed ? json(r.fail_time) : json(nullptr)}};
  j["final"] = final_json(r.series);
  json segs = json::array();
  for (const RunSegment& g : segments) {
    segs.push_back({{"threads", g.threads},
                    {"steps_from", g.steps_from},
                    {"steps_to", g.steps_to},
                    {"t_from", g.t_from},
                    {"t_to", g.t_to},
                    {"wall_seconds", g.wall_seconds},
                    {"particle_steps_per_second",
                     ratio_or_null(particles * (g.steps_to - g.steps_from), g.wall_seconds)},
                    {"version", g.version}});
  }
  j["segments"] = segs;
  j["series"] = series_json(r.series);
  return j;
}

}  // namespace

const char* status_of_code(int code) {
  switch (code) {
    case 0:
      return "ok";
    case 3:
      return "balance-failed";
    case 4:
      return "diverged";
  }
  return "missing";
}

int exit_code_of_status(const std::string& status) {
  if (status == "ok") return 0;
  if (status == "balance-failed") return 3;
  if (status == "diverged") return 4;
  return 2;
}

std::uint64_t fnv1a(const char* bytes, std::size_t n) {
  return fnv1a_continue(kFnv1aBasis, bytes, n);
}

std::string case_hash(const Case& c, std::uint64_t seed) {
  const std::string text = case_to_json(c).dump() + "\nseed=" + std::to_string(seed);
  const std::uint64_t h = fnv1a(text.data(), text.size());
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

namespace {
/// A report's series spans the run (t/T from 0 to time.periods, increasing, every column of
/// numbers as long as it) and its final E_diss/dE is a number: what the ensemble statistics
/// read. A report edited or cut by hand fails this and its run is made again.
bool series_spans_run(const json& j, double periods) {
  const json* s = j.contains("series") ? &j["series"] : nullptr;
  if (!s || !s->is_object() || !s->contains("t_over_T")) return false;
  const json& t = (*s)["t_over_T"];
  if (!t.is_array() || t.size() < 2) return false;
  double last = -1;
  for (const json& x : t) {
    if (!x.is_number() || x.get<double>() <= last) return false;
    last = x.get<double>();
  }
  if (t.front().get<double>() > 1e-9 || last < periods * (1 - 1e-9)) return false;
  for (const auto& [name, col] : s->items()) {
    if (!col.is_array() || col.size() != t.size()) return false;
    for (const json& x : col)
      if (!x.is_number()) return false;
  }
  const json* f = j.contains("final") ? &j["final"] : nullptr;
  return f && f->is_object() && f->contains("E_diss_over_dE") && (*f)["E_diss_over_dE"].is_number();
}
}  // namespace

bool run_is_reusable(const std::string& dir, const Case& c, std::uint64_t seed) {
  const std::string path = (fs::path(dir) / "run.json").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    const json j = read_json_file(path);
    return j.is_object() && j.value("schema", "") == kRunSchema &&
           j.value("version", "") == SLOSH_VERSION && j.value("status", "") == "ok" &&
           j.value("case_hash", "") == case_hash(c, seed) && j.contains("seed") &&
           j["seed"].is_number_unsigned() && j["seed"].get<std::uint64_t>() == seed &&
           series_spans_run(j, c.time.periods);
  } catch (const std::exception&) {
    return false;  // unreadable or malformed: run it again
  }
}

std::string checkpoint_path(const std::string& dir) {
  return (fs::path(dir) / "checkpoint.bin").string();
}

void check_first_step(Simulation& sim) {
  int limit = 0;
  const double dt = sim.step_bound(&limit);
  // the state at t = 0 (densities of the liquid at rest, its energies): an overflow here is a
  // case far outside the model's range that the key checks let through, not a divergence
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!(std::isfinite(p.rho[i]) && p.rho[i] > 0.0 && std::isfinite(p.x[i]) &&
          std::isfinite(p.y[i]) && std::isfinite(p.u[i]) && std::isfinite(p.v[i]))) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "particle %u at t = 0 has x = %.3g, y = %.3g, rho = %.3g",
                    static_cast<unsigned>(p.id[i]), p.x[i], p.y[i], p.rho[i]);
      throw InputError("fluid.rho0, fluid.c0, fluid.g, tank.fill_height: the initial state is "
                       "not finite: " + std::string(buf));
    }
  }
  if (!std::isfinite(sim.E_M_plus_C()) || !std::isfinite(dt)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "E_M + E_C = %.3g J/m, the first step %.3g s",
                  sim.E_M_plus_C(), dt);
    throw InputError("fluid.rho0, fluid.c0, fluid.g, tank: the energies at t = 0 are not "
                     "finite: " + std::string(buf));
  }
  const double t_end = sim.config().time.periods * sim.period();
  const double steps = (t_end - sim.time()) / dt;
  constexpr double kMaxSteps = 1e9;
  if (steps <= kMaxSteps) return;
  const std::string name = Simulation::step_limit_name(limit);
  const std::map<std::string, std::string> keys_of = {
      {"acoustic", "fluid.c0, numerics.cfl"},
      {"viscous", "fluid.mu, fluid.rho0, numerics.visc_factor"},
      {"density_diffusion", "numerics.C_delta, numerics.delta_factor"},
      {"body_force", "fluid.g, motion.A, motion.f, numerics.force_factor"},
      {"dt_fixed", "numerics.dt_fixed"}};
  const auto it = keys_of.find(name);
  const std::string keys = it != keys_of.end() ? it->second : "the case";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "the first time step is at most %.3g s (%s limit): %.3g s (time.periods / "
                "motion.f) take at least %.3g steps, more than %.0e",
                dt, name.c_str(), t_end, steps, kMaxSteps);
  throw InputError(keys + ": " + buf);
}

int run_case(const Case& c, std::uint64_t seed, const RunOptions& opt, json* summary_out) {
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  Simulation sim(c, seed);
  const fs::path out(opt.out_dir);
  const std::string ckpt = checkpoint_path(opt.out_dir);
  // A run that starts at t = 0 (no checkpoint to continue) is checked before OUT is touched;
  // one whose checkpoint turns out not to fit, once that is known
  std::error_code exists_ec;
  const bool had_checkpoint = fs::exists(ckpt, exists_ec);
  if (!had_checkpoint) check_first_step(sim);
  check_report_files(opt.out_dir, {"run.json", "series.csv", "tank_motion.csv"});
  ensure_directory(opt.out_dir);

  RunCursor cursor;
  std::vector<RunSegment> segments;
  std::string why;
  const CheckpointMatch match = read_checkpoint(ckpt, c, seed, sim, cursor, segments, &why);
  const bool resumed = match == CheckpointMatch::Resumed;
  if (resumed) {
    // a checkpoint that cannot be continued as asked is refused before anything is said or
    // made (the VTK folder)
    if (cursor.series.names != sim.series_names())
      throw InputError(ckpt + ": its series has other columns than this program writes; "
                              "delete it to start the run afresh");
    const double vtk_interval = opt.vtk_every_periods > 0 ? opt.vtk_every_periods * sim.period()
                                                          : 0.0;
    if (cursor.vtk_interval != vtk_interval) {
      const auto every = [&](double interval) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "--vtk-every %.6g", interval / sim.period());
        return interval > 0 ? std::string(buf) : std::string("no --vtk-every");
      };
      throw InputError(ckpt + ": written with " + every(cursor.vtk_interval) + ", asked for " +
                       every(vtk_interval) + "; the snapshot times set the time steps: continue "
                       "with the same option or delete the checkpoint");
    }
  }
  if (!opt.quiet) {
    if (resumed) {
      std::fprintf(stderr, "%s: continuing %s from t/T = %.4f (step %ld)\n", opt.label.c_str(),
                   escaped(ckpt).c_str(), sim.time() / sim.period(), sim.steps());
    } else if (match != CheckpointMatch::Absent) {
      std::fprintf(stderr, "%s: not continuing %s: %s; starting at t = 0\n", opt.label.c_str(),
                   escaped(ckpt).c_str(), escaped(why).c_str());
    }
  }
  RunSegment segment;
  segment.threads = omp_get_max_threads();
  segment.steps_from = sim.steps();
  segment.t_from = sim.time();
  segment.version = SLOSH_VERSION;
  const double wall_before = cursor.wall_seconds;

  ProgressLine progress(opt.label, sim.period(), !opt.quiet && ::isatty(2), sim.time(),
                        sim.steps(), opt.study_seconds_left);
  std::unique_ptr<VtkSeries> vtk;
  RunControl control;
  control.progress = [&](double t, double t_end, long steps) { progress.update(t, t_end, steps); };
  if (opt.vtk_every_periods > 0) {
    vtk = std::make_unique<VtkSeries>(opt.out_dir, resumed ? cursor.vtk_times
                                                           : std::vector<double>{});
    control.vtk_interval = opt.vtk_every_periods * sim.period();
    control.vtk = [&](const Simulation& s) { vtk->write(s); };
  }
  if (resumed) control.resume = &cursor;
  if (!resumed && had_checkpoint) check_first_step(sim);
  // From here on OUT holds no run.json until this run's: an earlier report there (a
  // shorter run being extended, another run) must not pass for this run while it is going.
  {
    std::error_code ec;
    fs::remove(out / "run.json", ec);
  }
  install_interrupt_handlers();
  control.stop_requested = [] { return interrupt_signal() != 0; };
  bool checkpoint_written = false;
  if (opt.checkpoint_every_seconds > 0) {
    using Clock = std::chrono::steady_clock;
    auto last = Clock::now();
    control.checkpoint_due = [&, last]() mutable {
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last).count() < opt.checkpoint_every_seconds)
        return false;
      last = now;
      return true;
    };
    control.checkpoint = [&](const Simulation& s, const RunCursor& cur) {
      std::vector<RunSegment> segs = segments;
      RunSegment now = segment;
      now.steps_to = s.steps();
      now.t_to = s.time();
      now.wall_seconds = cur.wall_seconds - wall_before;
      segs.push_back(now);
      try {
        write_checkpoint(ckpt, c, seed, s, cur, segs);
        checkpoint_written = true;
      } catch (const InputError& e) {
        // a full disk must not cost the run itself: warn and go on without this checkpoint
        checkpoint_written = false;
        std::fprintf(stderr, "\n%s: warning: checkpoint not written: %s\n", opt.label.c_str(),
                     escaped(e.what()).c_str());
      }
    };
  }
  const RunResult r = sim.run(control);
  segment.steps_to = r.steps;
  segment.t_to = r.t_reached;
  segment.wall_seconds = r.wall_seconds - wall_before;
  segments.push_back(segment);
  if (r.status == RunStatus::Interrupted) {
    std::string what = "run stopped by signal " + std::to_string(interrupt_signal()) + ": " +
                       r.message + "; ";
    what += checkpoint_written ? "checkpoint " + ckpt + " written; rerun the same command to continue"
                               : "no checkpoint written, so a rerun starts afresh";
    throw InterruptedError(what, interrupt_signal());
  }
  if (r.status != RunStatus::Ok && opt.checkpoint_every_seconds > 0) {
    std::error_code ec;
    fs::remove(ckpt, ec);  // a failed run is not continued
  }

  json report = run_json(c, seed, sim, r, segments);
  // The CSV files first: run.json is the file that says the run is complete.
  write_series_csv((out / "series.csv").string(), r.series);
  if (r.series.rows() > 0) {
    write_tank_motion_csv((out / "tank_motion.csv").string(), r.series.column("t"),
                          r.series.column("y_tank"), r.series.column("v_tank"),
                          r.series.column("a_tank"));
  }
  write_json_atomic((out / "run.json").string(), report);
  if (interrupt_signal() != 0) {  // it came during the last step or the reports: stop here
    throw InterruptedError("stopped by signal " + std::to_string(interrupt_signal()) +
                               " after the run completed (" + (out / "run.json").string() + ")",
                           interrupt_signal());
  }
  const int code = report["exit_code"].get<int>();
  if (summary_out) *summary_out = std::move(report);
  return code;
}

}  // namespace slosh
