// bench: Google Benchmark timings of the solver's hot paths (issue 7, "measure first"), on the
// water-forced initial state (builtin_case("water-forced"), its ensemble seed) at N = 50, 100
// and 200, the particles in cell order as Simulation::step sorts them before its first stage.
//
//   Rhs/N            one right-hand side at a step's first stage (classify = true): ghosts, cell
//                    list, neighbour lists, renormalisation, bulk marking, shifting, the fused
//                    main pass with every term and every power, the body force
//   RhsLater/N       the same at a step's stages 2-4 (classify = false: no bulk marking)
//   Ghosts/N         build_ghosts alone (mirror ghosts of the walls)
//   Neighbours/N     one neighbour-list rebuild: the cell list (counting sort) of the fluid and
//                    ghost points and the per-particle neighbour lists
//   DeltaProduct/N   one product of the IMEX schemes' frozen density-diffusion operator
//                    (Rhs::apply_delta), about 50 per `ark4` step
//   DeltaShiftProduct/N  the same with the shifting's continuity terms in the operator
//                    (numerics.implicit_shifting, the default of the IMEX schemes)
//   Step/N           one Simulation::step (four stages, RK4 combination, reordering every
//                    numerics.reorder_every steps, wall reflection); the state advances from
//                    t = 0 as the iterations run
//   StepArk4/N       the same with numerics.integrator = ark4 on the smoothed model (six
//                    stages, five implicit solves, the step-size control)
//   StepFrom/rk4, StepFrom/ark4   only with SLOSH_BENCH_FROM=DIR: Step and StepArk4 from the
//                    state of a checkpoint, DIR/checkpoint.bin of the run whose DIR/run.json
//                    names its case and seed (e.g. a validation member's last state, t/T = 5,
//                    amid the roof impacts, where Step/N starts from the calm release); the
//                    case's own numerics with only the integrator set, at the case's N
//
// items/s is particles per second: particle-evaluations (Rhs, Ghosts, Neighbours) or
// particle-steps (Step). Counters: threads (omp_get_max_threads, set it with OMP_NUM_THREADS),
// particles, ghosts, neighbours per particle. Times are wall-clock (UseRealTime), since the
// OpenMP threads do the work.
//
//   build/bench                                   # everything
//   OMP_NUM_THREADS=1 build/bench --benchmark_filter='Rhs/100'
//   SLOSH_BENCH_FROM=runs/water-forced-N50 build/bench --benchmark_filter='Step'
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "bytes.hpp"
#include "case_io.hpp"
#include "checkpoint.hpp"
#include "ghosts.hpp"
#include "neighbours.hpp"
#include "rhs.hpp"
#include "simulation.hpp"

namespace {

using namespace slosh;

Case water_forced(int N) {
  Case c = builtin_case("water-forced");
  c.numerics.N = N;
  return c;
}

/// The cell list of Rhs (cells of side 2h over the tank padded by 2h).
void setup_grid(CellGrid& grid, const Physics& ph) {
  const double pad = 2.0 * ph.h;
  grid.setup(-pad, -pad, ph.domain.L + pad, ph.domain.D + pad, 2.0 * ph.h);
}

/// The initial state of one resolution, in cell order, and one evaluation of it.
struct Setup {
  explicit Setup(int N) : c(water_forced(N)), sim(c, c.ensemble.seed), rhs(sim.physics()) {
    p = sim.particles();
    CellGrid grid;  // the ordering of Simulation::reorder
    setup_grid(grid, sim.physics());
    grid.build(p.x.data(), p.y.data(), p.size());
    p.permute(grid.order());
    a_tank = sim.tank().a;
    evaluate(true);
  }
  StageTotals evaluate(bool classify) {
    StageTotals t = rhs.evaluate(p.x.data(), p.y.data(), p.u.data(), p.v.data(), p.rho.data(),
                                 p.m.data(), p.size(), d, classify);
    rhs.add_body_force(a_tank, d, t);
    return t;
  }
  Case c;
  Simulation sim;
  Rhs rhs;
  Particles p;
  Derivatives d;
  double a_tank = 0;
};

Setup& setup(int N) {
  static std::map<int, std::unique_ptr<Setup>> cache;
  auto& s = cache[N];
  if (!s) s = std::make_unique<Setup>(N);
  return *s;
}

void add_counters(benchmark::State& state, const Setup& s) {
  const double nf = static_cast<double>(s.p.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.p.size()));
  state.counters["threads"] = omp_get_max_threads();
  state.counters["particles"] = nf;
  state.counters["ghosts"] = static_cast<double>(s.rhs.ghost_count());
  state.counters["nbr_per_particle"] = static_cast<double>(s.rhs.neighbours().total_pairs()) / nf;
}

void BM_Rhs(benchmark::State& state, bool classify) {
  Setup& s = setup(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    StageTotals t = s.evaluate(classify);
    benchmark::DoNotOptimize(t);
    benchmark::ClobberMemory();
  }
  add_counters(state, s);
}

void BM_Ghosts(benchmark::State& state) {
  Setup& s = setup(static_cast<int>(state.range(0)));
  const Physics& ph = s.sim.physics();
  GhostSet g;
  for (auto _ : state) {
    build_ghosts(s.p.x.data(), s.p.y.data(), s.p.size(), ph.domain, 2.0 * ph.h, ph.no_slip, g);
    benchmark::DoNotOptimize(g.src.data());
    benchmark::ClobberMemory();
  }
  add_counters(state, s);
}

void BM_Neighbours(benchmark::State& state) {
  Setup& s = setup(static_cast<int>(state.range(0)));
  const Physics& ph = s.sim.physics();
  // the points (fluid, then ghosts) of the last evaluation
  const std::vector<double>& x = s.rhs.point_x();
  const std::vector<double>& y = s.rhs.point_y();
  CellGrid grid;
  setup_grid(grid, ph);
  NeighbourList nbr;
  grid.build(x.data(), y.data(), x.size());  // first build: the list capacity grows here
  nbr.build(grid, x.data(), y.data(), s.p.size(), 2.0 * ph.h);
  for (auto _ : state) {
    grid.build(x.data(), y.data(), x.size());
    nbr.build(grid, x.data(), y.data(), s.p.size(), 2.0 * ph.h);
    benchmark::DoNotOptimize(nbr.of(0));
    benchmark::ClobberMemory();
  }
  add_counters(state, s);
}

void BM_Step(benchmark::State& state, bool imex) {
  Case c = water_forced(static_cast<int>(state.range(0)));
  if (imex) {  // ark4 on the smoothed model (docs/numerics.md), implicit shifting (its default)
    c.numerics.integrator = Integrator::ARK4;
    c.numerics.fs_blend_surface = 0.1;
    c.numerics.fs_blend_layer = 0.04;
    c.numerics.shift_cap_knee = 0.8;
  }
  Simulation sim(c, c.ensemble.seed);
  sim.evaluate_fields();
  for (auto _ : state) {
    const double dt = sim.step();
    benchmark::DoNotOptimize(dt);
  }
  const double nf = static_cast<double>(sim.particles().size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(nf));
  state.counters["threads"] = omp_get_max_threads();
  state.counters["particles"] = nf;
  state.counters["ghosts"] = static_cast<double>(sim.rhs().ghost_count());
  state.counters["sim_time"] = sim.time();
}

// A run's checkpointed state (DIR/run.json: case and seed; DIR/checkpoint.bin), continued with
// the integrator `integrator` instead of the case's (the state does not depend on it).
std::unique_ptr<Simulation> from_checkpoint(const std::string& dir, Integrator integrator) {
  std::ifstream in(dir + "/run.json");
  if (!in) throw std::runtime_error(dir + "/run.json: cannot read it");
  const nlohmann::json run = nlohmann::json::parse(in);
  Case c = case_from_json(run.at("case"), dir + "/run.json");
  const auto seed = run.at("seed").get<std::uint64_t>();
  c.time.periods = 1e6;  // not a continuation key: the checkpoint is never past the end
  Simulation saved(c, seed);
  RunCursor cursor;
  std::vector<RunSegment> segments;
  std::string why;
  if (read_checkpoint(dir + "/checkpoint.bin", c, seed, saved, cursor, segments, &why) !=
      CheckpointMatch::Resumed)
    throw std::runtime_error(dir + "/checkpoint.bin: not this run's checkpoint" +
                             (why.empty() ? std::string() : " (" + why + ")"));
  ByteWriter w;
  saved.save_state(w);
  c.numerics.integrator = integrator;
  auto sim = std::make_unique<Simulation>(c, seed);
  ByteReader r(w.bytes());
  sim->load_state(r);
  sim->evaluate_fields();
  return sim;
}

void BM_StepFrom(benchmark::State& state, const std::string& dir, Integrator integrator) {
  std::unique_ptr<Simulation> sim = from_checkpoint(dir, integrator);
  const double t0 = sim->time();
  for (auto _ : state) {
    const double dt = sim->step();
    benchmark::DoNotOptimize(dt);
  }
  const double nf = static_cast<double>(sim->particles().size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(nf));
  state.counters["threads"] = omp_get_max_threads();
  state.counters["particles"] = nf;
  state.counters["ghosts"] = static_cast<double>(sim->rhs().ghost_count());
  state.counters["t_over_T_from"] = t0 / sim->period();
  state.counters["t_over_T_to"] = sim->time() / sim->period();
}

// One operator product of the IMEX schemes' implicit stages (Rhs::apply_delta, the density
// diffusion with its pair coefficients frozen by prepare_delta) on the initial state: an `ark4`
// step makes about 50 of them.
void BM_DeltaProduct(benchmark::State& state, bool shift) {
  Setup& s = setup(static_cast<int>(state.range(0)));
  Rhs rhs(s.sim.physics());
  rhs.set_delta_in_rho(false);
  rhs.set_shift_implicit(shift);
  const std::size_t nf = s.p.size();
  rhs.prepare_delta(s.p.x.data(), s.p.y.data(), s.p.u.data(), s.p.v.data(), s.p.rho.data(),
                    s.p.m.data(), nf);
  std::vector<double> out(nf);
  for (auto _ : state) {
    rhs.apply_delta(s.p.rho.data(), out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  add_counters(state, s);
}

void resolutions(benchmark::internal::Benchmark* b) {
  b->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK_CAPTURE(BM_Rhs, first, true)->Name("Rhs")->Apply(resolutions);
BENCHMARK_CAPTURE(BM_Rhs, later, false)->Name("RhsLater")->Apply(resolutions);
BENCHMARK(BM_Ghosts)->Name("Ghosts")->Apply(resolutions);
BENCHMARK(BM_Neighbours)->Name("Neighbours")->Apply(resolutions);
BENCHMARK_CAPTURE(BM_DeltaProduct, d0, false)->Name("DeltaProduct")->Apply(resolutions);
BENCHMARK_CAPTURE(BM_DeltaProduct, d0s0, true)->Name("DeltaShiftProduct")->Apply(resolutions);
BENCHMARK_CAPTURE(BM_Step, rk4, false)->Name("Step")->Apply(resolutions)->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Step, ark4, true)->Name("StepArk4")->Apply(resolutions)->MinTime(2.0);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  if (const char* dir = std::getenv("SLOSH_BENCH_FROM"); dir && *dir) {
    try {
      from_checkpoint(dir, Integrator::RK4);  // a bad folder fails here, before any timing
    } catch (const std::exception& e) {
      std::cerr << "bench: SLOSH_BENCH_FROM: " << e.what() << "\n";
      return 2;
    }
    for (const auto& [name, integrator] :
         {std::pair{"StepFrom/rk4", Integrator::RK4}, std::pair{"StepFrom/ark4", Integrator::ARK4}})
      benchmark::RegisterBenchmark(name, BM_StepFrom, std::string(dir), integrator)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->MinTime(2.0);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
