#include "ensemble.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "butterworth.hpp"
#include "case_io.hpp"
#include "json_io.hpp"
#include "stats.hpp"

namespace slosh {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kEnsembleSchema = "slosh-study.ensemble/1";
constexpr const char* kStatKeys[] = {"E_diss_over_dE", "F_y", "y_tank", "W_ext_dyn"};
constexpr double kFcOverF0 = 7.7;  // paper: f_cut = 7.7 f0 = 50 Hz at f0 = 6.51 Hz
constexpr int kFilterOrder = 4;

std::string member_path(int k) { return "members/" + std::to_string(k); }


/// f(t) on the grid. Grid points beyond the series' ends by round-off only (the last
/// output time is periods * T / T up to an ulp or so) are taken at the ends.
std::vector<double> on_grid(const std::vector<double>& t, const std::vector<double>& f,
                            const std::vector<double>& grid) {
  if (t.size() < 2) throw std::invalid_argument("fewer than two output rows");
  const double tol = 1e-9 * std::max(1.0, std::fabs(grid.back()));
  std::vector<double> g = grid;
  for (double& x : g) {
    if (x < t.front() && x >= t.front() - tol) x = t.front();
    if (x > t.back() && x <= t.back() + tol) x = t.back();
  }
  return interpolate_linear(t, f, g);
}

std::vector<double> column(const json& run, const char* name) {
  const json& s = run.at("series");
  if (!s.contains(name)) throw std::invalid_argument(std::string("no series column ") + name);
  std::vector<double> v;
  for (const json& x : s[name]) {
    if (!x.is_number()) throw std::invalid_argument(std::string("non-finite ") + name);
    v.push_back(x.get<double>());
  }
  return v;
}

json stats_json(const std::vector<std::vector<double>>& members) {
  const SeriesStats s = ensemble_stats(members);
  return {{"mean", s.mean}, {"std", s.std}};
}

/// One member's F_y, resampled uniformly at the output interval, low-pass filtered with
/// zero phase, on the common t/T grid.
std::vector<double> filtered_force(const json& run, double f0, double fs, double fc,
                                   const std::vector<double>& grid) {
  std::vector<double> tu;
  const std::vector<double> Fu = resample_uniform(column(run, "t"), column(run, "F_y"), fs, &tu);
  if (Fu.size() < 2) throw std::invalid_argument("fewer than two samples");
  const std::vector<double> Ff = butterworth_lowpass(Fu, fs, fc, kFilterOrder, true);
  for (double& x : tu) x *= f0;  // t -> t/T
  return on_grid(tu, Ff, grid);
}

struct Member {
  int index = 0;
  std::uint64_t seed = 0;
  json run;  // null when unreadable
  std::string status = "missing";
  std::string message;
  bool in_statistics = false;
};

}  // namespace

nlohmann::json study_report_header(const char* schema, const Case& resolved, int worst) {
  nlohmann::json j;
  j["schema"] = schema;
  j["version"] = SLOSH_VERSION;
  j["case"] = case_to_json(resolved);
  j["status"] = status_of_code(worst);
  j["exit_code"] = worst;
  j["threads"] = omp_get_max_threads();
  j["mpi_ranks"] = mpi_size();
  return j;
}

std::vector<WorkItem> ensemble_items(const Case& c, int N, int reps, const std::string& dir,
                                     const std::string& label) {
  Case mc = c;
  mc.numerics.N = N;
  std::vector<WorkItem> items;
  for (int k = 0; k < reps; ++k) {
    items.push_back({mc, member_seed(c.ensemble.seed, k), (fs::path(dir) / member_path(k)).string(),
                     label + "member " + std::to_string(k + 1) + "/" + std::to_string(reps)});
  }
  return items;
}

int write_ensemble_report(const Case& c, int N, int reps, const std::string& dir,
                          const std::vector<bool>& reused, double wall_seconds, json* out) {
  Case rc = c;
  rc.numerics.N = N;
  rc.ensemble.reps = reps;
  const double periods = c.time.periods, f0 = c.motion.f;
  const auto n_grid = static_cast<std::size_t>(std::llround(periods / c.time.output_interval)) + 1;
  const std::vector<double> grid = uniform_grid(0.0, periods, n_grid);
  json notes = json::array();

  // Read the members; keep the successful ones whose series reach the grid.
  std::vector<Member> members(reps);
  int worst = 0;
  double member_wall = 0;
  std::vector<double> finals;
  std::vector<std::vector<std::vector<double>>> on(std::size(kStatKeys));
  for (int k = 0; k < reps; ++k) {
    Member& m = members[k];
    m.index = k;
    m.seed = member_seed(c.ensemble.seed, k);
    const std::string path = (fs::path(dir) / member_path(k) / "run.json").string();
    try {
      m.run = read_json_file(path);
      m.status = m.run.value("status", "missing");
      m.message = m.run.value("message", "");
      member_wall += m.run.value("wall_seconds", 0.0);
    } catch (const std::exception& e) {
      m.run = nullptr;
      m.message = e.what();
    }
    int code = exit_code_of_status(m.status);
    if (code == 0) {
      try {
        const std::vector<double> t = column(m.run, "t_over_T");
        std::vector<std::vector<double>> g;
        for (const char* key : kStatKeys) g.push_back(on_grid(t, column(m.run, key), grid));
        const double final_value = m.run.at("final").at("E_diss_over_dE").get<double>();
        for (std::size_t q = 0; q < g.size(); ++q) on[q].push_back(std::move(g[q]));
        finals.push_back(final_value);
        m.in_statistics = true;
      } catch (const std::exception& e) {
        m.status = "unusable";
        m.message = std::string("series not usable for the statistics: ") + e.what();
        code = 2;
      }
    }
    worst = std::max(worst, code);
  }

  json j = study_report_header(kEnsembleSchema, rc, worst);
  j["N"] = N;
  j["reps"] = reps;
  j["wall_seconds"] = wall_seconds;
  j["members_wall_seconds"] = member_wall;
  json seeds = json::array(), paths = json::array(), status = json::array(),
       excluded = json::array();
  for (const Member& m : members) {
    seeds.push_back(m.seed);
    paths.push_back(member_path(m.index));
    status.push_back({{"index", m.index},
                      {"path", member_path(m.index)},
                      {"seed", m.seed},
                      {"status", m.status},
                      {"message", m.message},
                      {"reused", m.index < static_cast<int>(reused.size()) && reused[m.index]},
                      {"in_statistics", m.in_statistics}});
    if (!m.in_statistics) excluded.push_back(m.index);
  }
  j["seeds"] = seeds;
  j["members"] = paths;
  j["member_status"] = status;
  j["excluded_members"] = excluded;
  const std::size_t n_ok = on[0].size();
  j["members_in_statistics"] = n_ok;
  if (!excluded.empty()) {
    notes.push_back(std::to_string(excluded.size()) + " of " + std::to_string(reps) +
                    " members failed and are excluded from the statistics (see member_status)");
  }
  const Member* first_ok = nullptr;
  for (const Member& m : members) {
    if (m.in_statistics && !first_ok) first_ok = &m;
  }
  j["dE"] = first_ok ? first_ok->run.value("dE", json(nullptr)) : json(nullptr);
  j["particles"] = first_ok ? first_ok->run.value("particles", json(nullptr)) : json(nullptr);
  // The largest balance residual of every member that reports one (failed ones included).
  json worst_residual = nullptr;
  for (const Member& m : members) {
    if (!m.run.is_object()) continue;
    const json r = m.run.value("balance", json::object()).value("max_abs_residual_over_dE", json());
    if (r.is_number() && (worst_residual.is_null() || r.get<double>() > worst_residual.get<double>()))
      worst_residual = r;
  }
  j["max_abs_residual_over_dE"] = worst_residual;
  j["T"] = 1.0 / f0;
  j["t_over_T"] = grid;

  if (n_ok == 0) {
    notes.push_back("no member succeeded: no statistics");
    for (const char* key : kStatKeys) j[key] = {{"mean", nullptr}, {"std", nullptr}};
    j["final"] = {{"E_diss_over_dE", {{"mean", nullptr}, {"std", nullptr}}}};
  } else {
    for (std::size_t q = 0; q < std::size(kStatKeys); ++q) j[kStatKeys[q]] = stats_json(on[q]);
    j["final"] = {{"E_diss_over_dE", {{"mean", mean(finals)}, {"std", stddev(finals)}}}};

    const double fs = f0 / c.time.output_interval, fc = kFcOverF0 * f0;
    if (fs > 2.0 * fc) {
      try {
        std::vector<std::vector<double>> ff;
        for (const Member& m : members) {
          if (m.in_statistics) ff.push_back(filtered_force(m.run, f0, fs, fc, grid));
        }
        j["F_y_filtered"] = stats_json(ff);
        j["F_y_filtered"]["fc_hz"] = fc;
        j["F_y_filtered"]["fs_hz"] = fs;
        j["F_y_filtered"]["order"] = kFilterOrder;
        j["F_y_filtered"]["zero_phase"] = true;
      } catch (const std::exception& e) {
        notes.push_back(std::string("F_y_filtered omitted: ") + e.what());
      }
    } else {
      notes.push_back("F_y_filtered omitted: the output rate fs = " + std::to_string(fs) +
                      " Hz is not above 2 fc = " + std::to_string(2 * fc) +
                      " Hz (fc = 7.7 f0); lower time.output_interval");
    }
  }
  // Members of one version computed by different builds can differ in the last digits
  // (docs/numerics.md, Reproducibility): say so when the statistics mix builds.
  std::set<std::string> builds;
  for (const Member& m : members) {
    if (!m.in_statistics) continue;
    const json b = m.run.value("build", json());
    builds.insert(b.is_string() ? b.get<std::string>() : std::string("(not recorded)"));
  }
  if (builds.size() > 1) {
    std::string list;
    for (const std::string& b : builds) list += (list.empty() ? "" : ", ") + b;
    notes.push_back("the members in the statistics come from " + std::to_string(builds.size()) +
                    " builds (" + list + "): each is reproducible with its own build only");
  }
  j["notes"] = notes;
  write_json_atomic((fs::path(dir) / "ensemble.json").string(), j);
  if (out) *out = std::move(j);
  return worst;
}

int run_ensemble(const Case& c, int N, int reps, const RunOptions& opt, json* out) {
  const auto start = std::chrono::steady_clock::now();
  check_report_files(opt.out_dir, {"ensemble.json"});
  ensure_directory(opt.out_dir);  // every rank: safe against the race, fails alike
  const std::vector<WorkItem> items = ensemble_items(c, N, reps, opt.out_dir, "");
  const WorkOutcome w = run_work_items(items, opt);
  if (out) *out = nullptr;
  return run_on_root([&] {
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return write_ensemble_report(c, N, reps, opt.out_dir, w.reused, wall, out);
  });
}

}  // namespace slosh
