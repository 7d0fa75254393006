// One simulation and its reports (INTERFACE.md "Reports"): OUT/run.json
// ("slosh-study.run/1"), OUT/series.csv, OUT/tank_motion.csv and optional VTK snapshots.
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "case.hpp"

namespace slosh {

class Simulation;

struct RunOptions {
  int threads = 0;               // > 0: omp_set_num_threads; 0: the OpenMP default
  double vtk_every_periods = 0;  // > 0: a .vtu snapshot every X periods under OUT/vtk/
  std::string out_dir;           // OUT
  bool quiet = false;            // no progress line on stderr
  std::string label = "run";     // progress prefix, e.g. "member 2/3"
  /// Wall seconds between checkpoints OUT/checkpoint.bin (also written at the end of a
  /// successful run and on SIGINT/SIGTERM/SIGHUP); 0 writes none. A matching checkpoint found in
  /// OUT is always continued.
  double checkpoint_every_seconds = 900;
  /// Set by a study of several runs: the wall seconds left of the whole study once this run
  /// has done `fraction` (0..1) of its simulated time, negative while unknown. The progress
  /// line then ends with that "study ETA" instead of the run's own.
  std::function<double(double fraction)> study_seconds_left;
};

/// The checkpoint file of a run directory: DIR/checkpoint.bin.
std::string checkpoint_path(const std::string& dir);

/// A case whose first time step is absurdly short (a key far from its physical range) would
/// run for years: throws InputError naming the keys of the limit that sets the step where the
/// run from sim's state to the case's end would take more than 1e9 steps at the largest step
/// the control could take (Simulation::step_bound; the flow's later steps are mostly shorter).
void check_first_step(Simulation& sim);

/// Runs the case with the seed and writes the reports into opt.out_dir (created if
/// needed); run.json is written whatever the outcome, except on SIGINT/SIGTERM/SIGHUP, where
/// the run writes its checkpoint and throws InterruptedError. When OUT holds a checkpoint of this run
/// (the same case apart from time.periods, seed and program version, not past the end), the
/// run continues from it. Returns the exit code: 0 ok, 3 energy balance failed, 4 diverged.
/// *summary_out (if given) receives run.json. Throws InputError when the directory or a file
/// cannot be written or the checkpoint is damaged.
int run_case(const Case& c, std::uint64_t seed, const RunOptions& opt, nlohmann::json* summary_out);

/// The resume key of a run: 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime
/// 0x100000001b3) of the bytes of case_to_json(c).dump() (compact, with c.numerics.N
/// already set to the run's N), followed by "\nseed=" and the decimal seed; written as
/// 16 lower-case hex digits.
std::string case_hash(const Case& c, std::uint64_t seed);

/// 64-bit FNV-1a of n bytes (the hash of case_hash and of the checkpoints' checksum).
std::uint64_t fnv1a(const char* bytes, std::size_t n);

/// True when DIR/run.json is valid JSON with status "ok" and the schema, program
/// version, seed and case_hash of this run: the run need not be repeated.
bool run_is_reusable(const std::string& dir, const Case& c, std::uint64_t seed);

/// Exit code of a run.json status: "ok" 0, "balance-failed" 3, "diverged" 4, else 2.
int exit_code_of_status(const std::string& status);

/// The report status of a worst exit code: 0 "ok", 3 "balance-failed", 4 "diverged", else
/// "missing" (the inverse of exit_code_of_status for ensembles and convergence studies).
const char* status_of_code(int code);

}  // namespace slosh
