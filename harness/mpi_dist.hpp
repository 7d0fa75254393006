// MPI distribution of ensemble work. MPI is initialised only when the program was
// launched by mpirun/mpiexec (OMPI_COMM_WORLD_SIZE or PMI_SIZE in the environment), so a
// serial run needs no MPI runtime. The (level, member) work items are dealt round-robin
// to the ranks (item i runs on rank i mod size); every rank writes its members' directories
// on the shared filesystem, and after a barrier rank 0 alone builds the reports from the
// members' run.json files. Items, seeds and directories do not depend on the rank count,
// so an MPI study equals the serial one member for member.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "case.hpp"
#include "run_report.hpp"

namespace slosh {

class MpiContext {
 public:
  MpiContext(int* argc, char*** argv);
  ~MpiContext();
  MpiContext(const MpiContext&) = delete;
  MpiContext& operator=(const MpiContext&) = delete;

  int rank = 0, size = 1;
  bool active = false;  // MPI_Init was called

  /// The context of this process (the last one constructed), or null.
  static const MpiContext* current();
};

// Collective helpers: trivial without an active context.
int mpi_rank();
int mpi_size();
inline bool mpi_is_root() { return mpi_rank() == 0; }
void mpi_barrier();
/// The maximum of v over all ranks.
int mpi_max(int v);
/// Rank 0's v on every rank.
int mpi_bcast_root(int v);
/// Number of ranks on this rank's node (MPI_Comm_split_type shared memory); 1 if serial.
int mpi_local_size();

/// Runs fn() on rank 0 and gives its exit code to every rank. An exception on rank 0 is
/// rethrown there after the broadcast (the other ranks get exit code 2), so no rank waits
/// forever.
int run_on_root(const std::function<int()>& fn);

/// One simulation of a study.
struct WorkItem {
  Case c;              // numerics.N set
  std::uint64_t seed;  // member_seed(c.ensemble.seed, member)
  std::string dir;     // its output directory (run.json, series.csv, ...)
  std::string label;   // progress prefix
};

struct WorkOutcome {
  std::vector<bool> reused;  // per item: a valid earlier run.json was kept
};

/// The relative cost of one run of the case: particles x steps ~ N^2 N^1.7 x periods (the
/// steps per period measured over the quick preset's window, harness/mpi_dist.cpp).
double work_weight(const Case& c);

/// The study-wide ETA of the progress line: the wall time so far divided by the work done so
/// far (finished items and the fraction of the current one, weighted by work_weight) times
/// the work left.
class StudyEta {
 public:
  /// weights: one per item still to run, in the order they run.
  explicit StudyEta(std::vector<double> weights);
  /// Wall seconds left when item k has done `fraction` (0..1) of its simulated time and the
  /// study has run for `elapsed` seconds; -1 before any work is done.
  double seconds_left(std::size_t k, double fraction, double elapsed) const;

 private:
  std::vector<double> before_;  // sum of the weights of the items before k
  std::vector<double> weights_;
  double total_ = 0;
};

/// Every rank first decides which items are reusable (run_is_reusable; the same answer on
/// all ranks, as nothing is written before the barrier that follows), then runs its share
/// of the others, then waits for all ranks. Progress is shown on rank 0 only. Throws
/// InputError on every rank when an item could not be written on some rank.
WorkOutcome run_work_items(const std::vector<WorkItem>& items, const RunOptions& opt);

}  // namespace slosh
