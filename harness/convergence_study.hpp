// Convergence studies (convergence.json "slosh-study.convergence/1"): one ensemble per
// resolution under OUT/N<n>/, then the observed order of the final E_diss / dE (Celik et
// al. 2008, three finest levels), of its ensemble-mean history, the Richardson value and
// the GCI (harness/convergence.hpp).
#pragma once
#include <string>
#include <vector>

#include "case.hpp"
#include "run_report.hpp"

namespace slosh {

/// A named size of a convergence study (`slosh-study convergence --preset NAME`): the case
/// that runs when no CASE is given, the levels, the members per level and the simulated
/// window. The quick preset is what `slosh-study convergence` runs with no arguments.
struct StudyPreset {
  std::string name;
  std::string case_name;  // the case run when the command names none
  std::vector<int> N;     // levels (particles across the fill height)
  int reps = 1;           // seeded members per level
  double periods = 0;     // the window: t/T from 0 to periods
  std::string why;        // one sentence: why this case, window and these levels
};

/// Every preset, quick first.
const std::vector<StudyPreset>& study_presets();

/// The preset of that name; throws InputError "--preset: unknown preset ..." otherwise.
const StudyPreset& study_preset(const std::string& name);

/// The names of the presets, in the order of study_presets().
std::vector<std::string> study_preset_names();

/// Runs (or reuses) every level's members, all (level, member) items dealt round-robin
/// over the MPI ranks; rank 0 writes each OUT/N<n>/ensemble.json and OUT/convergence.json.
/// Returns the worst member exit code (0, 3, 4) on every rank.
int run_convergence(const Case& c, const std::vector<int>& N_list, int reps, const RunOptions& opt);

}  // namespace slosh
