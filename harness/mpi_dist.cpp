#include "mpi_dist.hpp"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>

#include "errors.hpp"
#include "interrupt.hpp"

namespace slosh {
namespace {

const MpiContext* g_context = nullptr;

bool launched_by_mpirun() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr;
}

bool mpi_active() { return g_context != nullptr && g_context->active; }

}  // namespace

MpiContext::MpiContext(int* argc, char*** argv) {
  if (launched_by_mpirun()) {
    MPI_Init(argc, argv);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    active = true;
  }
  g_context = this;
}

MpiContext::~MpiContext() {
  if (active) MPI_Finalize();
  if (g_context == this) g_context = nullptr;
}

const MpiContext* MpiContext::current() { return g_context; }

int mpi_rank() { return mpi_active() ? g_context->rank : 0; }
int mpi_size() { return mpi_active() ? g_context->size : 1; }

void mpi_barrier() {
  if (mpi_active()) MPI_Barrier(MPI_COMM_WORLD);
}

int mpi_max(int v) {
  if (!mpi_active()) return v;
  int out = v;
  MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

int mpi_bcast_root(int v) {
  if (mpi_active()) MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return v;
}

int mpi_local_size() {
  if (!mpi_active()) return 1;
  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
  int n = 1;
  MPI_Comm_size(node, &n);
  MPI_Comm_free(&node);
  return n;
}

int run_on_root(const std::function<int()>& fn) {
  if (!mpi_active()) return fn();
  int code = 2;
  std::exception_ptr error;
  if (mpi_is_root()) {
    try {
      code = fn();
    } catch (...) {
      error = std::current_exception();
      code = 2;
    }
  }
  code = mpi_bcast_root(code);
  if (error) std::rethrow_exception(error);
  return code;
}

// Steps per period ~ N^1.7: measured over the quick preset's window (oil- and water-forced,
// N = 8, 10, 12 to t/T = 2: steps ~ N^1.9, CPU seconds ~ N^3.6 to N^3.9). The violent flow of
// the larger levels, where the density-diffusion limit sets the step, has N^0.6 (docs/performance.md, "Cost
// model"); the ETA is calibrated on the measured wall time anyway, the exponent only
// extrapolates it to the finer levels still to run.
constexpr double kStepExponent = 1.7;

double work_weight(const Case& c) {
  return std::pow(static_cast<double>(c.numerics.N), 2.0 + kStepExponent) * c.time.periods;
}

StudyEta::StudyEta(std::vector<double> weights) : weights_(std::move(weights)) {
  for (double w : weights_) {
    before_.push_back(total_);
    total_ += w;
  }
}

double StudyEta::seconds_left(std::size_t k, double fraction, double elapsed) const {
  if (k >= weights_.size()) return -1;
  const double done = before_[k] + weights_[k] * std::clamp(fraction, 0.0, 1.0);
  if (!(done > 0) || !(elapsed > 0)) return -1;
  return elapsed * (total_ - done) / done;
}

namespace {

/// The ETA of this rank's items still to run (the progress line is rank 0's), attached to
/// each item's run options by run_one.
struct RankEta {
  RankEta(const std::vector<WorkItem>& items, const std::vector<bool>& reused, int rank,
          int size) {
    std::vector<double> w;
    for (std::size_t i = static_cast<std::size_t>(rank); i < items.size(); i += size) {
      if (reused[i]) continue;
      position[i] = w.size();
      w.push_back(work_weight(items[i].c));
    }
    eta = StudyEta(std::move(w));
  }
  RunOptions options(const RunOptions& opt, std::size_t i) const {
    RunOptions o = opt;
    const std::size_t k = position.at(i);
    o.study_seconds_left = [this, k](double fraction) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return eta.seconds_left(k, fraction, elapsed);
    };
    return o;
  }
  std::map<std::size_t, std::size_t> position;  // item -> index among this rank's items
  StudyEta eta{std::vector<double>{}};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
};

}  // namespace

WorkOutcome run_work_items(const std::vector<WorkItem>& items, const RunOptions& opt) {
  WorkOutcome out;
  out.reused.resize(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    out.reused[i] = run_is_reusable(items[i].dir, items[i].c, items[i].seed);
  }
  mpi_barrier();  // every rank has decided before any rank writes
  const RankEta rank_eta(items, out.reused, mpi_rank(), mpi_size());

  if (!mpi_active()) {  // serial: errors propagate as they are
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (out.reused[i]) continue;
      if (interrupt_signal() != 0)
        throw InterruptedError("stopped by signal " + std::to_string(interrupt_signal()) +
                                   " between members; rerun the same command to continue",
                               interrupt_signal());
      RunOptions o = rank_eta.options(opt, i);
      o.out_dir = items[i].dir;
      o.label = items[i].label;
      run_case(items[i].c, items[i].seed, o, nullptr);
    }
    return out;
  }

  const int rank = mpi_rank(), size = mpi_size();
  int failed = 0, signal = 0;
  for (std::size_t i = static_cast<std::size_t>(rank); i < items.size(); i += size) {
    if (out.reused[i]) continue;
    if (interrupt_signal() != 0) {
      signal = interrupt_signal();
      break;
    }
    RunOptions o = rank_eta.options(opt, i);
    o.out_dir = items[i].dir;
    o.label = items[i].label;
    o.quiet = opt.quiet || rank != 0;
    try {
      run_case(items[i].c, items[i].seed, o, nullptr);
    } catch (const InterruptedError& e) {
      std::fprintf(stderr, "slosh-study: rank %d: %s\n", rank, escaped(e.what()).c_str());
      signal = e.signal;
      break;
    } catch (const std::exception& e) {
      // Reported here, by the rank that saw it; the study then stops on every rank.
      std::fprintf(stderr, "slosh-study: error (rank %d): %s\n", rank,
                   escaped(e.what()).c_str());
      failed = 1;
      break;
    }
  }
  signal = mpi_max(signal);
  if (signal != 0) {
    throw InterruptedError("stopped by signal " + std::to_string(signal) +
                               "; rerun the same command to continue (see each rank's message)",
                           signal);
  }
  if (mpi_max(failed) != 0) {
    throw InputError("a member could not be run or written (see the rank's message above)");
  }
  mpi_barrier();
  return out;
}

}  // namespace slosh
