#include "convergence_study.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "case_io.hpp"
#include "convergence.hpp"
#include "ensemble.hpp"
#include "errors.hpp"
#include "json_io.hpp"
#include "mpi_dist.hpp"
#include "stats.hpp"

namespace slosh {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kConvergenceSchema = "slosh-study.convergence/1";

json opt_json(const std::optional<double>& x) { return x ? json(*x) : json(nullptr); }

json order_json(const OrderEstimate& e, const std::string& quantity) {
  // the levels are resolutions N, integers like the summary's "N" (the estimate keeps them in
  // double for its ratios)
  std::vector<long> N_used;
  for (double N : e.N_used) N_used.push_back(std::lround(N));
  return {{"p", opt_json(e.p)},
          {"status", e.status},
          {"reason", e.reason},
          {"method", e.method},
          {"quantity", quantity},
          {"r21", e.r21 > 0 ? json(e.r21) : json(nullptr)},
          {"r32", e.r32 > 0 ? json(e.r32) : json(nullptr)},
          {"eps21", opt_json(e.eps21)},
          {"eps32", opt_json(e.eps32)},
          {"e_a21", opt_json(e.e_a21)},
          {"e_ext21", opt_json(e.e_ext21)},
          {"N_used", N_used}};
}

/// A result with status "insufficient" and the reason, for levels that cannot be used.
OrderEstimate insufficient(const std::string& method, const std::string& reason) {
  OrderEstimate e;
  e.status = "insufficient";
  e.method = method;
  e.reason = reason;
  return e;
}

std::string level_dir(int N) {
  std::string d = "N";  // += : GCC 12 gives a false -Wrestrict for "literal" + std::string&&
  d += std::to_string(N);
  return d;
}

}  // namespace

// The presets. Measurements behind them (single members, seed 1, 1 thread, the 2-core machine
// loaded by other work; CPU seconds from /usr/bin/time):
//   water-forced to t/T = 1.5: N = 12, 16: E_diss/dE 0.0100, 0.0183 (the first roof impact of
//     the coarse levels is under way at 1.45-1.5), 15 and 50 CPU s; N = 24 reached only
//     t/T = 0.99 in 398 CPU s (30 028 steps: the violent flow's short steps); N = 50
//     (reports/runs): 0.77. N = 16 from 1.5 to 1.75 T (the impact): 11 000 steps, 66 CPU s.
//   to t/T = 2 (E_diss/dE at 1.8 / 1.9 / 2.0):
//     water N = 8, 10, 12: 0.230/0.255/0.356, 0.222/0.239/0.323, 0.304/0.343/0.477: not monotone;
//     oil   N = 8, 10, 12: 0.160/0.169/0.257, 0.181/0.192/0.278, 0.196/0.212/0.298: monotone, the
//       differences shrink at 1.8 (0.021, 0.015), hardly at 1.9 and 2.0 (the second impact);
//     11, 23, 49 CPU s (water), 13, 25, 50 (oil).
//   oil-forced at A = 5 mm (no lift-off), N = 16 to 2 T: E_diss/dE = -0.003, the energy that
//     particle shifting feeds in: numerics only, no physical dissipation to converge.
//   The quick study with 3 members (ensembles, 1 thread): oil-forced N = 8, 10, 12 to 1.8 T:
//     E_diss/dE = 0.111 +- 0.048, 0.188 +- 0.038, 0.218 +- 0.048, p = 3.51 (monotone),
//     Richardson 0.252, GCI 19 %; 23, 51, 117 CPU s for the 3 members of each level (192 in
//     all: about 2 minutes on the idle 2-core machine). The finest difference (0.030) is about
//     the standard error of a 3-member mean (0.028): hence 6 members (384 CPU s, 3-4 min).
//     (The 1.8 T value is taken during the impact at N = 8, after most of it at N = 12.)
const std::vector<StudyPreset>& study_presets() {
  static const std::vector<StudyPreset> presets = {
      // quick, the default `convergence`: oil through the first roof impact of the liquid
      // slab. Oil's viscosity (no-slip walls, mu = 0.045 Pa s) keeps the coarse levels' flow
      // laminar and coherent, so their dissipation at the impact converges where water's does
      // not. The window ends at 1.8 T: the impact starts at 1.5 T and is mostly over at N = 12,
      // still under way at N = 8; from 1.9 T the next rise begins.
      {"quick", "oil-forced", {8, 10, 12}, 6, 1.8,
       "oil-forced through the first roof impact of the liquid slab (t/T 1.5-1.7 at these N) "
       "to t/T = 1.8; the coarse levels that fit in 10 minutes on 2 cores, where the oil "
       "ensemble means converge monotonically (water's members at the same levels do not); 6 "
       "members because the members' spread (std 0.04-0.05) is as large as the finest "
       "levels' difference"},
      // impact: the violent window the quick study cannot afford: water through the first
      // roof impact at the resolutions where it is violent (N = 24 takes 398 CPU s a member
      // to t/T = 1, N = 36 several times that: an hour or more on 2 cores).
      {"impact", "water-forced", {16, 24, 36}, 3, 1.5,
       "water-forced through the first roof impact (t/T = 1.5), N = 16, 24, 36 (ratio 1.5): "
       "the violent case at the smallest affordable-in-an-hour levels"},
      {"paper", "water-forced", {50, 100, 200}, 10, 25,
       "the paper's set-up: N = 50, 100, 200, 10 members, 25 periods"},
  };
  return presets;
}

const StudyPreset& study_preset(const std::string& name) {
  for (const StudyPreset& p : study_presets())
    if (p.name == name) return p;
  std::string names;
  for (const std::string& n : study_preset_names()) names += (names.empty() ? "" : ", ") + n;
  throw InputError("--preset: unknown preset '" + name + "' (presets: " + names + ")");
}

std::vector<std::string> study_preset_names() {
  std::vector<std::string> names;
  for (const StudyPreset& p : study_presets()) names.push_back(p.name);
  return names;
}

int run_convergence(const Case& c, const std::vector<int>& N_list, int reps,
                    const RunOptions& opt) {
  const auto start = std::chrono::steady_clock::now();
  check_report_files(opt.out_dir, {"convergence.json", "report.html"});
  for (int N : N_list) check_report_files((fs::path(opt.out_dir) / level_dir(N)).string(),
                                          {"ensemble.json"});
  ensure_directory(opt.out_dir);
  const fs::path out(opt.out_dir);
  std::vector<WorkItem> items;
  for (std::size_t l = 0; l < N_list.size(); ++l) {
    const int N = N_list[l];
    const std::vector<WorkItem> level =
        ensemble_items(c, N, reps, (out / level_dir(N)).string(),
                       "level " + std::to_string(l + 1) + "/" + std::to_string(N_list.size()) +
                           "  N = " + std::to_string(N) + "  ");
    items.insert(items.end(), level.begin(), level.end());
  }
  const WorkOutcome w = run_work_items(items, opt);

  return run_on_root([&] {
    int worst = 0;
    json levels = json::array();
    std::vector<double> N_ok, phi_ok;
    std::vector<std::vector<double>> hist_ok;
    double wall_members = 0;
    for (std::size_t l = 0; l < N_list.size(); ++l) {
      const int N = N_list[l];
      const auto first = w.reused.begin() + static_cast<std::ptrdiff_t>(l * reps);
      const std::vector<bool> reused(first, first + reps);
      json ens;
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      worst = std::max(worst, write_ensemble_report(c, N, reps, (out / level_dir(N)).string(),
                                                    reused, wall, &ens));
      wall_members += ens.value("members_wall_seconds", 0.0);
      const json& fin = ens["final"]["E_diss_over_dE"];
      levels.push_back({{"N", N},
                        {"path", level_dir(N)},
                        {"status", ens["status"]},
                        {"members_in_statistics", ens["members_in_statistics"]},
                        {"particles", ens["particles"]},
                        {"max_abs_residual_over_dE", ens["max_abs_residual_over_dE"]},
                        {"members_wall_seconds", ens["members_wall_seconds"]},
                        {"final_E_diss_over_dE", fin}});
      if (fin["mean"].is_number()) {
        N_ok.push_back(N);
        phi_ok.push_back(fin["mean"].get<double>());
        hist_ok.push_back(ens["E_diss_over_dE"]["mean"].get<std::vector<double>>());
      }
    }

    OrderEstimate order, history;
    const std::string note =
        N_ok.size() < N_list.size() ? " (levels without a successful member are left out)" : "";
    try {
      order = observed_order(N_ok, phi_ok);
      order.reason += note;
    } catch (const std::invalid_argument& e) {
      order = insufficient("celik2008-three-level", e.what());
    }
    try {
      history = observed_order_history(N_ok, hist_ok);
      history.reason += note;
    } catch (const std::invalid_argument& e) {
      history = insufficient("l2-norm-history", e.what());
    }

    Case rc = c;
    rc.ensemble.N_list = N_list;
    rc.ensemble.reps = reps;
    json seeds = json::array();
    for (int k = 0; k < reps; ++k) seeds.push_back(member_seed(c.ensemble.seed, k));
    json j = study_report_header(kConvergenceSchema, rc, worst);
    j["N"] = N_list;
    j["reps"] = reps;
    j["seeds"] = seeds;
    j["wall_seconds"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    j["members_wall_seconds"] = wall_members;
    j["levels"] = levels;
    j["observed_order"] = order_json(order, "final E_diss_over_dE (ensemble mean)");
    j["observed_order_history"] =
        order_json(history, "E_diss_over_dE(t/T) (ensemble mean on the common grid)");
    j["richardson"] = {{"value", opt_json(order.phi_extrapolated)},
                       {"quantity", "final E_diss_over_dE (ensemble mean)"}};
    j["gci"] = {{"fine", opt_json(order.gci_fine)},
                {"coarse", opt_json(order.gci_coarse)},
                {"safety_factor", order.safety_factor}};
    write_json_atomic((out / "convergence.json").string(), j);
    return worst;
  });
}

}  // namespace slosh
