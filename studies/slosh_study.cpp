// slosh-study: the command line of INTERFACE.md (run, ensemble, convergence, report,
// cases, show). Every option is validated before anything is written; bad input gives one
// line "slosh-study: error: ..." on stderr and exit code 2.
//
// Precedence of values: the case (built-in or file) < --preset < --set (in order) < the
// explicit options --N, --reps, --seed, --periods. --N and --reps default to the case's
// numerics.N (run, ensemble) or ensemble.N_list (convergence) and ensemble.reps.
#include <omp.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "case_io.hpp"
#include "case_schema.hpp"
#include "convergence_study.hpp"
#include "ensemble.hpp"
#include "interrupt.hpp"
#include "errors.hpp"
#include "json_io.hpp"
#include "motion.hpp"
#include "mpi_dist.hpp"
#include "run_report.hpp"
#include "simulation.hpp"
#include "slosh_build_id.hpp"

namespace {

namespace fs = std::filesystem;
using slosh::InputError;

// ---- presets ---------------------------------------------------------------------------------
// The presets (quick, the default of `convergence`; impact; paper) and why they are what they
// are: harness/convergence_study.cpp.

const std::map<std::string, std::string> kCaseDescriptions = {
    {"water-forced", "water in the tank under the damped-cosine heave motion (paper Fig. 3)"},
    {"oil-forced", "oil (rho0 900, mu 0.045, no-slip walls) under the same forced motion"},
    {"water-coupled", "water; tank on the 1-DoF spring-mass-damper, moved by the slosh force"},
    {"oil-coupled", "oil; tank on the 1-DoF spring-mass-damper"},
    {"hydrostatic", "water at rest in the fixed tank for 1 s (pressure and energy check)"},
    {"taylor-green", "decaying Taylor-Green vortex, doubly periodic 1 m box, Re = 100"},
};

// ---- value parsing (messages name the option) -----------------------------------------------

long long parse_integer(const std::string& option, const std::string& s) {
  long long v = 0;
  const char* end = s.data() + s.size();
  auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end) {
    throw InputError(option + ": expected an integer, got '" + s + "'");
  }
  return v;
}

int parse_int_between(const std::string& option, const std::string& s, int min, int max) {
  const long long v = parse_integer(option, s);
  if (v < min) throw InputError(option + ": must be >= " + std::to_string(min) + ", got " + s);
  if (v > max) throw InputError(option + ": must be <= " + std::to_string(max) + ", got " + s);
  return static_cast<int>(v);
}

int parse_int_at_least(const std::string& option, const std::string& s, int min) {
  return parse_int_between(option, s, min, std::numeric_limits<int>::max());
}

/// The most OpenMP threads --threads accepts: far above any core count this code is run on,
/// and below the counts at which starting the threads alone fails (each takes a stack).
constexpr int kMaxThreads = 1024;

double parse_number(const std::string& option, const std::string& s) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  // decimal only, as in case files (strtod would also read hexadecimal such as 0x1p-4)
  if (s.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v) ||
      s.find_first_of("xX") != std::string::npos) {
    throw InputError(option + ": expected a decimal number, got '" + s + "'");
  }
  return v;
}

double parse_positive(const std::string& option, const std::string& s) {
  const double v = parse_number(option, s);
  if (!(v > 0)) throw InputError(option + ": must be > 0, got " + s);
  return v;
}

std::uint64_t parse_seed(const std::string& s) {
  std::uint64_t v = 0;
  const char* end = s.data() + s.size();
  auto r = std::from_chars(s.data(), end, v);
  if (s.empty() || r.ec != std::errc() || r.ptr != end) {
    throw InputError("--seed: expected an unsigned 64-bit integer, got '" + s + "'");
  }
  return v;
}

/// "25,50,100" -> {25, 50, 100}; every entry an integer >= 1, the list strictly increasing
/// (as ensemble.N_list in a case file, which the reports carry).
std::vector<int> parse_N_list(const std::string& s) {
  std::vector<int> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? comma : comma - start);
    try {
      out.push_back(parse_int_at_least("--N", item, 1));
    } catch (const InputError& e) {
      throw InputError(std::string(e.what()) + " (in the list '" + s + "')");
    }
    if (out.size() > 1 && out.back() <= out[out.size() - 2]) {
      throw InputError("--N " + s + ": must be strictly increasing (resolution " +
                       std::to_string(out.back()) + " after " +
                       std::to_string(out[out.size() - 2]) + ")");
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// ---- the options of the simulating commands ---------------------------------------------------

struct SimOptions {
  std::string command;
  std::string case_name;
  std::string N, reps, seed, periods, threads, out, vtk_every, preset, checkpoint_every;
  std::vector<std::string> sets;
  bool quiet = false;
  bool no_report = false;  // convergence: no report.html at the end
  bool dry_run = false;    // ensemble, convergence: print the resolved study, run nothing
};

void add_sim_options(CLI::App* app, SimOptions& o, bool list_N) {
  app->add_option("--N", o.N,
                  list_N ? "resolutions, a comma list (e.g. 25,50,100; dr = H / N)"
                         : "resolution: particles across the fill height (dr = H / N)")
      ->type_name(list_N ? "N,N,..." : "INT");
  app->add_option("--reps", o.reps, "number of seeded repetitions (members)")->type_name("INT");
  app->add_option("--seed", o.seed, "base seed (ensemble.seed); a run uses it as its seed")
      ->type_name("UINT64");
  app->add_option("--periods", o.periods, "simulated time in periods T = 1/f (time.periods)")
      ->type_name("X");
  app->add_option("--threads", o.threads, "OpenMP threads (default: the OpenMP default)")
      ->type_name("INT");
  app->add_option("--out", o.out, "output directory (default: out/<command>-<case>)")
      ->type_name("DIR");
  app->add_option("--set", o.sets, "override a case field (repeatable, applied in order)")
      ->type_name("KEY.PATH=VALUE")
      ->allow_extra_args(false);
  app->add_option("--checkpoint-every", o.checkpoint_every,
                  "wall seconds between checkpoints OUT/checkpoint.bin (default 900; 0: none); "
                  "a run continues from a matching checkpoint")
      ->type_name("SECONDS");
  app->add_flag("--quiet", o.quiet,
                "no progress line on stderr, no summary on stdout (a failure still says why)");
}

/// Everything a simulating command needs, validated.
struct Resolved {
  slosh::Case c;
  std::vector<int> N;  // one entry for run and ensemble
  int reps = 1;
  std::string preset;  // the preset's name, empty without one
  slosh::RunOptions run;
};

std::string fixed(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

/// About the peak memory of one run of c: the program, the particles at the peak RSS per
/// particle measured at N = 200 (1014 B with RK4; the IMEX schemes add their Krylov vectors),
/// and the cells of the neighbour search.
double estimated_run_bytes(const slosh::Case& c) {
  const slosh::CaseSize size = slosh::case_size(c);
  const bool imex = c.numerics.integrator != slosh::Integrator::RK4;
  const double per_particle = imex ? 1100.0 + 8.0 * (c.numerics.implicit_restart + 12) : 1100.0;
  return 32e6 + size.particles * per_particle + size.cells * 8.0;
}

/// The memory this process may use: the physical memory, or less under ulimit -v / -d.
double usable_bytes() {
  double limit = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) *
                 static_cast<double>(::sysconf(_SC_PAGE_SIZE));
  for (const int resource : {RLIMIT_AS, RLIMIT_DATA}) {
    rlimit rl{};
    if (::getrlimit(resource, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
      limit = std::min(limit, static_cast<double>(rl.rlim_cur));
  }
  return limit;
}

std::string gib(double bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  return buf;
}

/// The resolution N applied to the case, with the case's range checks named after --N.
void check_N(const slosh::Case& c, int N, const std::string& given) {
  slosh::Case probe = c;
  probe.numerics.N = N;
  try {
    slosh::validate_case(probe);
  } catch (const InputError& e) {
    throw InputError("--N " + given + ": " + e.what());
  }
  // Refused before anything is written, rather than failing part-way: a size past the 32-bit
  // indices of the neighbour lists (a typo such as tank.L = 1e10), or more memory than this
  // machine gives (the ranks of one machine run a member each at once).
  const slosh::CaseSize size = slosh::case_size(probe);
  const double kMaxCount = 1e9, kMaxCells = 1e8;  // cells: 0.8 GB of search arrays
  const std::string at_N = " (numerics.N = " + std::to_string(N) + ", dr = " +
                           fixed(slosh::particle_spacing(probe), 3) + " m)";
  if (size.particles > kMaxCount) {
    throw InputError("tank.L, tank.fill_height, numerics.N: the case would have about " +
                     fixed(size.particles, 3) + " particles" + at_N + "; at most " +
                     fixed(kMaxCount, 3));
  }
  if (size.cells > kMaxCells) {
    throw InputError("tank.L, tank.D, numerics.N: the neighbour search would have about " +
                     fixed(size.cells, 3) + " cells of side 4.4 dr" + at_N + "; at most " +
                     fixed(kMaxCells, 3));
  }
  const double need = estimated_run_bytes(probe) * slosh::mpi_local_size();
  const double have = usable_bytes();
  if (need > have) {
    throw InputError("--N " + given + ": about " + fixed(size.particles, 3) +
                     " particles need about " + gib(need) +
                     (slosh::mpi_local_size() > 1 ? " (all ranks of this machine)" : "") +
                     ", more than the " + gib(have) +
                     " this process may use (physical memory, ulimit -v / -d)");
  }
}

/// Forced laws are built once here so that a bad motion file is reported before any output;
/// a recorded motion must also cover the simulated time.
void check_motion(const slosh::Case& c) {
  if (c.motion.law == slosh::MotionLawKind::Coupled) return;
  const auto law = slosh::make_motion_law(c.motion);
  const double t_end = c.time.periods / c.motion.f;
  if (law->t_end() < t_end * (1 - 1e-12)) {
    throw InputError("motion.file " + c.motion.file + ": the motion ends at t = " +
                     std::to_string(law->t_end()) + " s, before the end of the run (" +
                     std::to_string(t_end) + " s = time.periods / motion.f)");
  }
}

/// An option followed by another option instead of its value ("--N --out X" gives --N the
/// value "--out", and CLI11 then blames X): named here, before the value is read as a number.
void check_option_values(const SimOptions& o) {
  const std::pair<const char*, const std::string*> values[] = {
      {"--N", &o.N},           {"--reps", &o.reps},   {"--seed", &o.seed},
      {"--periods", &o.periods}, {"--threads", &o.threads}, {"--out", &o.out},
      {"--vtk-every", &o.vtk_every}, {"--preset", &o.preset},
      {"--checkpoint-every", &o.checkpoint_every}};
  for (const auto& [option, value] : values) {
    if (value->size() > 2 && value->rfind("--", 0) == 0) {
      throw InputError(std::string(option) + ": expected a value, got the option '" + *value +
                       "'" + (option == std::string("--out") ? " (a folder of that name: ./" +
                                                                   *value + ")"
                                                             : ""));
    }
  }
  for (const std::string& s : o.sets) {
    if (s.rfind("--", 0) == 0) {
      throw InputError("--set: expected key.path=value, got the option '" + s + "'");
    }
  }
}

Resolved resolve(const SimOptions& o) {
  check_option_values(o);
  Resolved r;
  const slosh::StudyPreset* preset = nullptr;
  std::string case_name = o.case_name;
  if (!o.preset.empty()) preset = &slosh::study_preset(o.preset);
  if (o.command == "convergence" && case_name.empty() && !preset) {
    preset = &slosh::study_preset("quick");
  }
  if (case_name.empty() && preset) case_name = preset->case_name;
  if (preset) r.preset = preset->name;
  r.c = slosh::load_case(case_name, slosh::name_in_sets(o.sets));
  if (preset) r.c.time.periods = preset->periods;
  for (const std::string& s : o.sets) slosh::apply_set(r.c, s);
  if (!o.periods.empty()) {
    const double periods = parse_positive("--periods", o.periods);
    slosh::Case probe = r.c;
    probe.time.periods = periods;
    try {
      slosh::validate_case(probe);
    } catch (const InputError& e) {
      throw InputError("--periods " + o.periods + ": " + e.what());
    }
    r.c = probe;
  }
  if (!o.seed.empty()) r.c.ensemble.seed = parse_seed(o.seed);

  if (!o.N.empty()) {
    if (o.command == "convergence") {
      r.N = parse_N_list(o.N);
    } else {
      if (o.N.find(',') != std::string::npos) {
        throw InputError("--N: expected one integer, got '" + o.N +
                         "' (a list is for 'convergence')");
      }
      r.N = {parse_int_at_least("--N", o.N, 1)};
    }
  } else if (o.command == "convergence") {
    r.N = preset ? preset->N : r.c.ensemble.N_list;
  } else if (o.command == "ensemble" && preset) {
    r.N = {preset->N.back()};  // an ensemble at the preset's finest resolution
  } else {
    r.N = {r.c.numerics.N};
  }
  // (a list has no resolution twice: --N lists and ensemble.N_list are strictly increasing)
  for (int N : r.N) check_N(r.c, N, std::to_string(N));
  if (o.command == "run") r.c.numerics.N = r.N.front();

  r.reps = preset ? preset->reps : r.c.ensemble.reps;
  if (!o.reps.empty()) r.reps = parse_int_at_least("--reps", o.reps, 1);
  if (o.command == "run" && !o.reps.empty() && r.reps != 1) {
    throw InputError("--reps " + o.reps + ": a run is one simulation (use 'ensemble')");
  }
  if (!o.threads.empty()) {
    r.run.threads = parse_int_between("--threads", o.threads, 1, kMaxThreads);
  } else if (const char* env = std::getenv("OMP_NUM_THREADS"); env && *env) {
    // the OpenMP default then: held to --threads' limit (100 000 threads crash the runtime);
    // a value OpenMP cannot read, it ignores with its own warning
    const std::string s(env);
    const std::string first = s.substr(0, s.find(','));  // a nested list: the outer count
    char* end = nullptr;
    const long n = std::strtol(first.c_str(), &end, 10);
    if (end != first.c_str() && *end == '\0' && n > kMaxThreads) {
      throw InputError("OMP_NUM_THREADS=" + s + ": at most " + std::to_string(kMaxThreads) +
                       " threads, as --threads (give --threads or a smaller OMP_NUM_THREADS)");
    }
  }
  if (!o.vtk_every.empty()) r.run.vtk_every_periods = parse_positive("--vtk-every", o.vtk_every);
  if (!o.checkpoint_every.empty()) {
    const double v = parse_number("--checkpoint-every", o.checkpoint_every);
    if (v < 0) throw InputError("--checkpoint-every: must be >= 0, got " + o.checkpoint_every);
    r.run.checkpoint_every_seconds = v;
  }
  check_motion(r.c);
  // the series is held in memory and written into run.json; snapshots are files
  const double rows = r.c.time.periods / r.c.time.output_interval;
  if (rows > 1e5) {
    throw InputError("time.output_interval: " + fixed(r.c.time.output_interval) +
                     " periods gives " + fixed(rows, 3) + " series rows over " +
                     fixed(r.c.time.periods) + " periods; at most 1e+05 (the series goes into "
                     "run.json): give a larger interval");
  }
  if (r.run.vtk_every_periods > 0 && r.c.time.periods / r.run.vtk_every_periods > 1e4) {
    throw InputError("--vtk-every " + o.vtk_every + ": " +
                     fixed(r.c.time.periods / r.run.vtk_every_periods, 3) +
                     " snapshots; at most 1e+04 (a file each): give a larger interval");
  }
  // the first step and the state at t = 0, before anything is written (run_case checks them
  // too, but after an ensemble or a study has made its folders): on the finest level, whose
  // steps are the most (every limit of the step shrinks with dr)
  {
    slosh::Case finest = r.c;
    finest.numerics.N = r.N.back();
    slosh::Simulation sim(finest, finest.ensemble.seed);
    slosh::check_first_step(sim);
  }
  r.run.quiet = o.quiet || !slosh::mpi_is_root();
  r.run.out_dir = o.out.empty() ? "out/" + o.command + "-" + r.c.name : o.out;
  return r;
}

/// --threads, else under MPI (without OMP_NUM_THREADS) the node's cores shared among its
/// ranks: OpenMP threads of several ranks oversubscribing the cores slow every step down.
void set_threads(const Resolved& r) {
  if (r.run.threads > 0) {
    omp_set_num_threads(r.run.threads);
  } else if (slosh::mpi_size() > 1 && std::getenv("OMP_NUM_THREADS") == nullptr) {
    omp_set_num_threads(std::max(1, omp_get_num_procs() / slosh::mpi_local_size()));
  }
}

/// The size of one level of a plan: one member built (the particles as a run builds them, the
/// menisci included), the largest time step its first step could take and the steps the window
/// takes at that step: an estimate of the cost, not a bound (dt follows the flow: it shortens
/// as the velocities grow, and lengthens where the forced tank's acceleration, largest at t = 0,
/// falls).
nlohmann::json plan_level(const slosh::Case& level, double periods) {
  slosh::Simulation sim(level, level.ensemble.seed);
  int limit = 0;
  const double dt = sim.step_bound(&limit);
  // integers: check_first_step holds the steps to 1e9, check_N the particles to 1e9
  const auto particles = static_cast<long long>(sim.particles().size());
  const auto steps = static_cast<long long>(std::ceil(periods * sim.period() / dt));
  return {{"N", level.numerics.N},
          {"particles", sim.particles().size()},
          {"first_dt", dt},
          {"first_dt_limit", slosh::Simulation::step_limit_name(limit)},
          {"steps_at_first_dt", steps},
          {"particle_steps_at_first_dt", steps * particles}};
}

/// --dry-run: the study as it would run (the resolved case with the study's levels and
/// members, the window, the output folder, and each level's particles and estimated steps)
/// as JSON on stdout; nothing runs or is written.
int print_plan(const SimOptions& o, const Resolved& r) {
  if (!slosh::mpi_is_root()) return 0;
  set_threads(r);
  nlohmann::json levels = nlohmann::json::array();
  for (int N : r.N) {
    slosh::Case level = r.c;
    level.numerics.N = N;
    levels.push_back(plan_level(level, r.c.time.periods));
  }
  slosh::Case c = r.c;
  c.ensemble.reps = r.reps;
  if (o.command == "convergence") c.ensemble.N_list = r.N;
  if (o.command == "ensemble") c.numerics.N = r.N.front();
  nlohmann::json j = {{"schema", "slosh-study.plan/1"},
                      {"command", o.command},
                      {"preset", r.preset.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.preset)},
                      {"N", r.N},
                      {"reps", r.reps},
                      {"periods", r.c.time.periods},
                      {"out", r.run.out_dir},
                      {"levels", levels},
                      {"case", slosh::case_to_json(c)}};
  if (!r.preset.empty()) j["why"] = slosh::study_preset(r.preset).why;
  std::cout << j.dump(2) << std::endl;
  return 0;
}

// ---- commands -------------------------------------------------------------------------------

void say(const std::string& line) {
  if (slosh::mpi_is_root()) std::cout << slosh::escaped(line, 100000) << std::endl;
}

void complain(const std::string& line) {
  if (slosh::mpi_is_root()) std::cerr << "slosh-study: " << slosh::escaped(line) << std::endl;
}

int command_run(const SimOptions& o) {
  Resolved r = resolve(o);
  slosh::ensure_directory(r.run.out_dir);
  set_threads(r);
  if (!slosh::mpi_is_root()) return 0;  // a run is not distributed: rank 0 does it
  nlohmann::json report;
  const int code = slosh::run_case(r.c, r.c.ensemble.seed, r.run, &report);
  const std::string path = (fs::path(r.run.out_dir) / "run.json").string();
  if (code != 0) {
    complain(report["status"].get<std::string>() + ": " + report["message"].get<std::string>() +
             " (report: " + path + ")");
  } else if (!o.quiet) {
    say("run ok: E_diss/dE = " + fixed(report["final"]["E_diss_over_dE"].get<double>()) + ", " +
        std::to_string(report["steps"].get<long>()) + " steps, " +
        fixed(report["wall_seconds"].get<double>(), 3) + " s; " + path);
  }
  return code;
}

void report_members(const nlohmann::json& ens, const std::string& level = "") {
  for (const auto& m : ens["member_status"]) {
    if (m["status"] != "ok") {
      complain("member " + level + m["path"].get<std::string>() + " " +
               m["status"].get<std::string>() + ": " + m["message"].get<std::string>());
    }
  }
}

int command_ensemble(const SimOptions& o) {
  Resolved r = resolve(o);
  if (o.dry_run) return print_plan(o, r);
  slosh::ensure_directory(r.run.out_dir);
  set_threads(r);
  nlohmann::json ens;
  const int code = slosh::run_ensemble(r.c, r.N.front(), r.reps, r.run, &ens);
  if (!slosh::mpi_is_root()) return code;
  report_members(ens);
  const std::string path = (fs::path(r.run.out_dir) / "ensemble.json").string();
  if (!o.quiet || code != 0) {
    int reused = 0;
    for (const auto& m : ens["member_status"]) reused += m["reused"].get<bool>() ? 1 : 0;
    const auto& fin = ens["final"]["E_diss_over_dE"];
    std::string stats = fin["mean"].is_number()
                            ? "final E_diss/dE = " + fixed(fin["mean"].get<double>()) + " +- " +
                                  fixed(fin["std"].get<double>(), 2)
                            : "no statistics";
    say("ensemble " + ens["status"].get<std::string>() + ": " +
        std::to_string(ens["members_in_statistics"].get<int>()) + " of " + std::to_string(r.reps) +
        " members in the statistics (" + std::to_string(reused) + " reused), " + stats + "; " +
        path);
  }
  return code;
}

std::string formatted(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

/// The summary `convergence` ends with: one row per level, the order, the Richardson value,
/// the GCI and where the reports are.
void print_convergence_summary(const nlohmann::json& conv, const std::string& path) {
  auto num = [](const nlohmann::json& v, const char* format) {
    return v.is_number() ? formatted(format, v.get<double>()) : std::string("n/a");
  };
  const nlohmann::json& time = conv["case"]["time"];
  say("convergence " + conv["status"].get<std::string>() + ": " +
      conv["case"]["name"].get<std::string>() + ", t/T = 0 to " +
      num(time["periods"], "%g") + ", " + std::to_string(conv["levels"].size()) + " levels x " +
      std::to_string(conv["reps"].get<int>()) + " members");
  char row[200];
  std::snprintf(row, sizeof row, "  %6s %9s %8s %24s %12s %9s", "N", "particles", "members",
                "final E_diss/dE", "max |R|/dE", "wall [s]");
  say(row);
  for (const auto& l : conv["levels"]) {
    const auto& fin = l["final_E_diss_over_dE"];
    const std::string value = fin["mean"].is_number()
                                  ? num(fin["mean"], "%.5g") + " +- " + num(fin["std"], "%.2g")
                                  : "n/a";
    const std::string members = std::to_string(l["members_in_statistics"].get<int>()) + "/" +
                                std::to_string(conv["reps"].get<int>());
    std::snprintf(row, sizeof row, "  %6d %9s %8s %24s %12s %9s", l["N"].get<int>(),
                  num(l.value("particles", nlohmann::json()), "%.0f").c_str(), members.c_str(),
                  value.c_str(), num(l.value("max_abs_residual_over_dE", nlohmann::json()), "%.2e").c_str(),
                  num(l.value("members_wall_seconds", nlohmann::json()), "%.1f").c_str());
    say(row);
  }
  const auto& order = conv["observed_order"];
  const std::string reason = order["reason"].get<std::string>();
  say("observed order p = " + num(order["p"], "%.3g") + " (" + order["status"].get<std::string>() +
      (reason.empty() ? "" : ": " + reason) + ")");
  const auto& gci = conv["gci"];
  say("Richardson value of the final E_diss/dE = " + num(conv["richardson"]["value"], "%.5g") +
      ", GCI fine = " +
      (gci["fine"].is_number() ? formatted("%.3g %%", 100 * gci["fine"].get<double>()) : "n/a") +
      " (safety factor " + num(gci["safety_factor"], "%g") + ")");
  const auto& history = conv["observed_order_history"];
  say("order of the E_diss/dE(t/T) history p = " + num(history["p"], "%.3g") + " (" +
      history["status"].get<std::string>() + ")");
  say("convergence.json: " + path);
}

int run_report_script(const std::vector<std::string>& dirs, bool print_paths);

int command_convergence(const SimOptions& o) {
  Resolved r = resolve(o);
  if (o.dry_run) return print_plan(o, r);
  slosh::ensure_directory(r.run.out_dir);
  set_threads(r);
  const int code = slosh::run_convergence(r.c, r.N, r.reps, r.run);
  if (!slosh::mpi_is_root()) return code;
  const std::string path = (fs::path(r.run.out_dir) / "convergence.json").string();
  const nlohmann::json conv = slosh::read_json_file(path);
  for (const auto& level : conv["levels"]) {
    const std::string dir = (fs::path(r.run.out_dir) / level["path"].get<std::string>()).string();
    report_members(slosh::read_json_file((fs::path(dir) / "ensemble.json").string()),
                   level["path"].get<std::string>() + "/");
  }
  if (!o.quiet || code != 0) print_convergence_summary(conv, path);
  if (!o.no_report) {
    // The report is a view of the study: when it cannot be made, say how to get it and keep
    // the study's exit code.
    std::string problem;
    try {
      std::cout.flush();
      const int rc = run_report_script({r.run.out_dir}, false);
      if (rc != 0) problem = "make_report.py exited " + std::to_string(rc);
    } catch (const InputError& e) {
      problem = e.what();
    }
    const std::string html = (fs::path(r.run.out_dir) / "report.html").string();
    if (problem.empty()) {
      if (!o.quiet || code != 0) say("report: " + html);
    } else {
      complain("warning: no report written (" + problem + "); the study's results are in " +
               path + "; after fixing it: slosh-study report " + r.run.out_dir);
    }
  }
  return code;
}

/// reports/make_report.py: $SLOSH_REPORT_SCRIPT; else beside the executable's tree
/// (bin/slosh-study -> ../share/slosh/reports, build/slosh-study -> ../reports); else the
/// install location and the source tree recorded when the build was configured.
std::string find_report_script() {
  if (const char* env = std::getenv("SLOSH_REPORT_SCRIPT"); env && *env) {
    if (!fs::is_regular_file(env)) {
      throw InputError(std::string("SLOSH_REPORT_SCRIPT: no such file: ") + env);
    }
    return env;
  }
  std::error_code ec;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  std::vector<fs::path> candidates;
  for (const fs::path rel : {"../share/slosh/reports", "../reports", "../../reports"})
    candidates.push_back((exe_dir / rel / "make_report.py").lexically_normal());
  candidates.emplace_back(SLOSH_INSTALLED_REPORT_SCRIPT);
  candidates.emplace_back(SLOSH_SOURCE_REPORT_SCRIPT);
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p, ec)) return p.string();
  throw InputError("report: cannot find reports/make_report.py near " + exe_dir.string() +
                   ", at " SLOSH_INSTALLED_REPORT_SCRIPT " or at " SLOSH_SOURCE_REPORT_SCRIPT
                   " (set SLOSH_REPORT_SCRIPT to its path)");
}

/// Runs reports/make_report.py on the directories (print_paths: its stdout, the reports'
/// paths, goes to ours; else to /dev/null). Throws InputError when it cannot run or cannot
/// import matplotlib; returns its exit code otherwise.
int run_report_script(const std::vector<std::string>& dirs, bool print_paths) {
  const std::string python = "/usr/bin/python3";
  const std::string script = find_report_script();
  if (::access(python.c_str(), X_OK) != 0) {
    throw InputError("report: " + python +
                     " not found (install python3, python3-matplotlib and python3-numpy)");
  }
  std::vector<std::string> args = {python, "-B", script};
  args.insert(args.end(), dirs.begin(), dirs.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid < 0) throw InputError("report: cannot start " + python);
  if (pid == 0) {
    if (!print_paths) {
      const int null = ::open("/dev/null", O_WRONLY);
      if (null >= 0) ::dup2(null, 1);
    }
    ::execv(python.c_str(), argv.data());
    std::_Exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status)) throw InputError("report: " + script + " was killed");
  const int code = WEXITSTATUS(status);
  if (code == 3) {
    throw InputError("report: matplotlib or numpy cannot be imported by " + python +
                     " (install them: apt-get install python3-matplotlib python3-numpy)");
  }
  if (code == 127) throw InputError("report: cannot run " + python);
  return code;  // 2: the script has said what is wrong
}

int command_report(const std::vector<std::string>& dirs) { return run_report_script(dirs, true); }

int command_cases() {
  for (const std::string& name : slosh::builtin_case_names()) {
    auto it = kCaseDescriptions.find(name);
    std::printf("%-14s %s\n", name.c_str(),
                it == kCaseDescriptions.end() ? "" : it->second.c_str());
  }
  return 0;
}

int command_show(const std::string& case_name, const std::vector<std::string>& sets,
                 bool schema) {
  if (schema) {  // docs/cases.md: every key's default, unit, range and meaning
    if (!case_name.empty() || !sets.empty()) {
      throw InputError("show --schema: takes no CASE or --set (it documents every key, with "
                       "water-forced's defaults)");
    }
    std::cout << slosh::case_schema_markdown();
    return 0;
  }
  if (case_name.empty()) throw InputError("show: CASE is required (or --schema)");
  slosh::Case c = slosh::load_case(case_name, slosh::name_in_sets(sets));
  for (const std::string& s : sets) slosh::apply_set(c, s);
  std::cout << slosh::case_to_json(c).dump(2) << std::endl;
  return 0;
}

const char* const kCommands[] = {"run", "ensemble", "convergence", "report", "cases", "show"};

std::string command_list() {
  std::string s;
  for (const char* c : kCommands) s += (s.empty() ? "" : ", ") + std::string(c);
  return s;
}

int dispatch(int argc, char** argv) {
  CLI::App app{"slosh-study: delta-LES-SPH sloshing studies (INTERFACE.md)", "slosh-study"};
  const std::string version =
      std::string("slosh-study ") + SLOSH_VERSION + " (build " + SLOSH_BUILD + ")";
  app.set_version_flag("--version", version);
  app.require_subcommand(0, 1);

  SimOptions sim;
  CLI::App* run = app.add_subcommand("run", "one simulation: OUT/run.json, series.csv, ...");
  CLI::App* ens = app.add_subcommand("ensemble", "r seeded repetitions at one resolution");
  CLI::App* conv = app.add_subcommand("convergence", "ensembles over several N, observed order");
  run->add_option("CASE", sim.case_name, "built-in case name or case JSON file")->required();
  ens->add_option("CASE", sim.case_name, "built-in case name or case JSON file")->required();
  conv->add_option("CASE", sim.case_name, "built-in case or file (default: the quick preset's)");
  add_sim_options(run, sim, false);
  add_sim_options(ens, sim, false);
  add_sim_options(conv, sim, true);
  run->add_option("--vtk-every", sim.vtk_every, "VTK snapshot every X periods (OUT/vtk/)")
      ->type_name("X");
  std::string preset_names;
  for (const std::string& n : slosh::study_preset_names())
    preset_names += (preset_names.empty() ? "" : " | ") + n;
  ens->add_option("--preset", sim.preset, preset_names + " (reps, periods, the finest N)")
      ->type_name("NAME");
  conv->add_option("--preset", sim.preset,
                   preset_names + " (N list, reps, periods; default without CASE: quick)")
      ->type_name("NAME");
  conv->add_flag("--no-report", sim.no_report, "do not write OUT/report.html at the end");
  for (CLI::App* sub : {ens, conv}) {
    sub->add_flag("--dry-run", sim.dry_run,
                  "print the resolved study (case, levels, members, window) as JSON; run nothing");
  }

  std::vector<std::string> report_dirs;
  CLI::App* report = app.add_subcommand("report", "plots and report.html from existing reports");
  report->add_option("DIR", report_dirs, "run, ensemble or convergence directories")->required();
  CLI::App* cases = app.add_subcommand("cases", "list the built-in cases");
  std::string show_case;
  std::vector<std::string> show_sets;
  bool show_schema = false;
  CLI::App* show = app.add_subcommand("show", "print the fully resolved case as JSON");
  show->add_option("CASE", show_case, "built-in case name or case JSON file");
  show->add_flag("--schema", show_schema,
                 "print every case key (default, unit, range, meaning) as Markdown instead");
  show->add_option("--set", show_sets, "override a case field (repeatable, applied in order)")
      ->type_name("KEY.PATH=VALUE")
      ->allow_extra_args(false);

  for (CLI::App* sub : {run, ens, conv, report, cases, show}) {
    sub->set_version_flag("--version", version);
  }

  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const char* c : kCommands) known = known || std::string(argv[1]) == c;
    if (!known) {
      throw InputError("unknown command '" + std::string(argv[1]) +
                       "' (commands: " + command_list() + ")");
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help, --version
      if (slosh::mpi_is_root()) app.exit(e);
      return 0;
    }
    std::string where =
        app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name() + ": ";
    // an option that took the next option as its value makes CLI11 blame what follows
    if (!app.get_subcommands().empty() && app.get_subcommands().front() != report &&
        app.get_subcommands().front() != show) {
      try {
        check_option_values(sim);
      } catch (const InputError& named) {
        throw InputError(where + named.what());
      }
    }
    throw InputError(where + e.what());
  }
  for (CLI::App* sub : {run, ens, conv, report, show}) {
    if (!sub->parsed()) continue;
    // an option given with an empty value ("--N ''") is an error, not the option left out
    for (const CLI::Option* opt : sub->get_options()) {
      if (opt->count() == 0 || opt->get_type_size_max() == 0) continue;  // absent, or a flag
      for (const std::string& value : opt->results()) {
        if (value.empty()) {
          const std::string name = opt->get_name(false, true);
          throw InputError(sub->get_name() + ": " + name + ": empty value");
        }
      }
    }
  }
  for (CLI::App* sub : {run, ens, conv}) {
    if (sub->parsed()) sim.command = sub->get_name();
  }
  if (run->parsed()) return command_run(sim);
  if (ens->parsed()) return command_ensemble(sim);
  if (conv->parsed()) return command_convergence(sim);
  if (!slosh::mpi_is_root()) return 0;  // the other commands do not simulate
  if (report->parsed()) return command_report(report_dirs);
  if (cases->parsed()) return command_cases();
  if (show->parsed()) return command_show(show_case, show_sets, show_schema);
  throw InputError("no command given (commands: " + command_list() + "; see --help)");
}

}  // namespace

int main(int argc, char** argv) {
  slosh::MpiContext mpi(&argc, &argv);
  // Every rank from the start, so that a rank waiting between members does not die of the
  // SIGTERM that the ranks in a run answer with a checkpoint.
  slosh::install_interrupt_handlers();
  try {
    return dispatch(argc, argv);
  } catch (const InputError& e) {
    // one line whatever the input echoed in it (escaped: control characters, length)
    if (mpi.rank == 0) std::cerr << "slosh-study: error: " << slosh::escaped(e.what()) << std::endl;
    return 2;
  } catch (const slosh::InterruptedError& e) {
    // the progress line, where one was drawn, has been ended by its destructor
    if (mpi.rank == 0) std::cerr << "slosh-study: " << slosh::escaped(e.what()) << std::endl;
    return 128 + e.signal;
  } catch (const std::exception& e) {  // not expected; still one line and a defined code
    if (mpi.rank == 0) {
      std::cerr << "slosh-study: error: internal: " << slosh::escaped(e.what()) << std::endl;
    }
    return 2;
  }
}
