#!/usr/bin/env bash
# The five figures of issue 7 on this machine, for one Release build (water-forced, every term
# and the energy budget on):
#   (a) acoustic throughput at N = 100, 2 threads   (run.json acoustic_throughput)
#   (b) 2-thread speed-up over 1 thread             (the same run with --threads 1)
#   (c) cost per particle-step at N = 200 / N = 50  (run.json, 2 threads)
#   (d) peak RSS per particle at N = 200            (run.json bytes_per_particle)
#   (e) neighbour search + ghosts share of a step   (bench: 4 x (Ghosts + Neighbours) / Step at
#       N = 100, 2 threads, wall clock; the same from the CPU times of the bench on 1 thread; and, where `perf record` works, the share of the CPU samples of the
#       1-thread run of (b) in build_ghosts, CellGrid::build, NeighbourList::build,
#       Rhs::load_points and Simulation::reorder: 1 thread, so that no OpenMP wait is sampled)
# Every figure is printed with the 1-minute load average before and after its runs: on a shared
# machine the wall-clock figures are only as good as that load is low (the solver's OpenMP
# barriers make a descheduled thread stall the other). (a) also comes as the 1-thread run's
# throughput per CPU second of its process, and (c) as the ratio of the 1-thread bench's CPU
# times of one step per particle: figures the load affects much less.
#
#   bench/measure.sh BUILD_DIR [OUT_DIR]
# Environment: P100 (periods of the N = 100 runs, default 0.05: about a minute on 2 idle
# threads), P50 (0.05), P200 (0.01), BENCH=0 skips the bench (then (e) comes from perf only),
# BENCH_ARGS (extra bench options, e.g. --benchmark_min_time=0.2), PERF=0 skips perf.
set -euo pipefail
build="${1:?usage: bench/measure.sh BUILD_DIR [OUT_DIR]}"
out="${2:-out/measure}"
study="$build/slosh-study"
bench="$build/bench"
[ -x "$study" ] || { echo "measure: no $study" >&2; exit 2; }
mkdir -p "$out"
P100="${P100:-0.05}" P50="${P50:-0.05}" P200="${P200:-0.01}"

load() { cut -d' ' -f1 /proc/loadavg; }
run() {  # run NAME N PERIODS THREADS [wrapper...]
  local name=$1 N=$2 P=$3 threads=$4
  shift 4
  rm -rf "${out:?}/$name"
  echo "measure: $name (N = $N, $P periods, $threads threads, load $(load))" >&2
  local TIMEFORMAT="%R %U %S"  # wall, user and system seconds of the whole command
  { time "$@" "$study" run water-forced --N "$N" --periods "$P" --set "time.output_interval=$P" \
    --threads "$threads" --quiet --out "$out/$name" 2>"$out/$name.stderr"; } 2>"$out/$name.time"
  load >"$out/$name/load_after"
}

perf_ok=0
if [ "${PERF:-1}" != 0 ] && command -v perf >/dev/null &&
  perf record -q -o "$out/perf.probe" -- true >/dev/null 2>&1; then
  perf_ok=1
fi
rm -f "$out/perf.probe"

load_a=$(load)
run a2 100 "$P100" 2
load_b=$(load)
if [ "$perf_ok" = 1 ]; then
  run b1 100 "$P100" 1 perf record -q -F 499 -o "$out/b1.perf.data" --
  perf report -i "$out/b1.perf.data" --no-children --sort dso,symbol --stdio 2>/dev/null |
    grep '%' | grep -v '^#' >"$out/b1.perf.txt" || true
else
  run b1 100 "$P100" 1
fi
load_c50=$(load)
run c50 50 "$P50" 2
load_c200=$(load)
run c200 200 "$P200" 2

if [ "${BENCH:-1}" != 0 ] && [ -x "$bench" ]; then
  for threads in 2 1; do
    load_e=$(load)
    echo "measure: bench ($threads threads, load $load_e)" >&2
    OMP_NUM_THREADS=$threads "$bench" --benchmark_out="$out/bench$threads.json" \
      --benchmark_out_format=json ${BENCH_ARGS:-} >"$out/bench$threads.txt"
    cat "$out/bench$threads.txt"
    echo "$load_e $(load)" >"$out/bench$threads.load"
  done
fi

python3 - "$out" "$load_a" "$load_b" "$load_c50" "$load_c200" <<'EOF'
import json, os, re, sys
out, load_a, load_b, load_c50, load_c200 = sys.argv[1:]
def run(name):
    with open(os.path.join(out, name, "run.json")) as f:
        j = json.load(f)
    with open(os.path.join(out, name, "load_after")) as f:
        j["_load"] = f"{float(f.read()):.2f}"
    if j["status"] != "ok":
        sys.exit(f"measure: run {name} ended with status {j['status']}: {j['message']}")
    with open(os.path.join(out, name + ".time")) as f:
        real, user, system = (float(x) for x in f.read().split()[-3:])
    j["_cpu"] = user + system  # the process's CPU seconds (setup and reports included)
    return j
a2, b1, c50, c200 = run("a2"), run("b1"), run("c50"), run("c200")
def loads(before, j):
    return f"{float(before):.2f} / {j['_load']}"
rows = []
def row(fig, value, target, ok, load, how):
    rows.append((fig, value, target, "yes" if ok else "NO", load, how))

row("(a) acoustic throughput N=100, 2 thr", f"{a2['acoustic_throughput']:.3g}", ">= 1.0e6",
    a2["acoustic_throughput"] >= 1.0e6, loads(load_a, a2),
    f"{a2['particles']} particles, {a2['steps']} steps, {a2['wall_seconds']:.1f} s")
# load-robust companion of (a): the 1-thread run per CPU second of its process (a descheduled
# process accrues no CPU time; setup and report writing are in it, so it is a lower bound)
cpu_at = b1["particles"] * b1["t_reached"] * b1["case"]["fluid"]["c0"] / b1["h"] / b1["_cpu"]
rows.append(("    (1 thr, per CPU second)", f"{cpu_at:.3g}", "", "", loads(load_b, b1),
             f"{b1['_cpu']:.1f} CPU s, {b1['wall_seconds']:.1f} s wall"))
speedup = b1["wall_seconds"] / a2["wall_seconds"]
row("(b) speed-up 2 thr / 1 thr, N=100", f"{speedup:.2f}", ">= 1.8", speedup >= 1.8,
    loads(load_b, b1), f"{b1['wall_seconds']:.1f} s / {a2['wall_seconds']:.1f} s")
cost50 = 1.0 / c50["particle_steps_per_second"]
cost200 = 1.0 / c200["particle_steps_per_second"]
ratio = cost200 / cost50
row("(c) cost/particle-step N=200 / N=50", f"{ratio:.2f}", "<= 1.2", ratio <= 1.2,
    f"{loads(load_c50, c50)}; {loads(load_c200, c200)}",
    f"{cost200 * 1e6:.2f} / {cost50 * 1e6:.2f} us (2 thr)")
def bench(threads):
    path = os.path.join(out, f"bench{threads}.json")
    if not os.path.exists(path):
        return None, None
    with open(path) as f:
        bj = json.load(f)
    key = "real_time" if threads > 1 else "cpu_time"  # 1 thread: the CPU time is the work
    t = {re.sub(r"/(min_time:[^/]*|real_time)", "", b["name"]): b[key] for b in bj["benchmarks"]}
    with open(os.path.join(out, f"bench{threads}.load")) as f:
        before, after = f.read().split()
    return t, f"{float(before):.2f} / {float(after):.2f}"
t2, bload2 = bench(2)
t1, bload1 = bench(1)
if t1:
    # load-robust companion of (c): CPU time of one step per particle, 1 thread
    c1 = (t1["Step/200"] / c200["particles"]) / (t1["Step/50"] / c50["particles"])
    rows.append(("    (bench Step, 1 thr, CPU time)", f"{c1:.2f}", "", "", bload1,
                 f"{t1['Step/200'] / c200['particles'] * 1e3:.2f} / "
                 f"{t1['Step/50'] / c50['particles'] * 1e3:.2f} us"))
bpp = c200["bytes_per_particle"]
row("(d) peak RSS / particle, N=200", f"{bpp:.0f} B", "<= 1024 B", bpp <= 1024,
    c200["_load"], f"{c200['peak_rss_bytes'] / 2**20:.1f} MiB, {c200['particles']} particles")
for t, bload, label in ((t2, bload2, "2 thr, wall"), (t1, bload1, "1 thr, CPU time")):
    if not t:
        continue
    for N in (100, 50, 200):
        gn = t[f"Ghosts/{N}"] + t[f"Neighbours/{N}"]
        frac = 4 * gn / t[f"Step/{N}"]
        how = f"bench {label}: 4 x {gn:.2f} ms / {t[f'Step/{N}']:.1f} ms"
        if N == 100 and t is t2:
            # a run searches about once per 10 steps (Verlet lists) and filters at every stage:
            # this is the share a search at every stage would take (the perf row: the real one)
            row("(e) search + ghosts at 4 stages / step, N=100", f"{frac:.1%}", "<= 15%",
                frac <= 0.15, bload, how)
        else:
            rows.append((f"    (N={N})", f"{frac:.1%}", "", "", bload, how))
perf_txt = os.path.join(out, "b1.perf.txt")
if os.path.exists(perf_txt) and os.path.getsize(perf_txt) > 0:
    share, total = {}, 0.0
    pat = re.compile(r"^\s*([\d.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*?)\s*$")
    with open(perf_txt) as f:
        for line in f:
            m = pat.match(line)
            if not m:
                continue
            pct, dso = float(m.group(1)), m.group(2)
            sym = m.group(3).split()[0] if m.group(3) else ""
            if sym.startswith("0x"):
                sym = dso  # no symbols (libgomp, the kernel): count by library
            total += pct
            share[sym] = share.get(sym, 0.0) + pct
    nbr = sum(v for k, v in share.items()
              if any(s in k for s in ("build_ghosts", "CellGrid::build", "CellGrid::cell_of",
                                      "NeighbourList::build", "NeighbourList::filter", "Rhs::load_points",
                                      "Simulation::reorder", "Particles::permute")))
    rows.append(("    (perf, run (b), 1 thr)", f"{nbr / 100:.1%}", "", "", b1["_load"],
                 "share of the CPU samples"))
    top = sorted(share.items(), key=lambda kv: -kv[1])[:8]
    print("perf, run (b): " + ", ".join(f"{k} {v:.1f}%" for k, v in top))

hdr = ("figure", "value", "target", "met", "load (before / after)", "detail")
w = [max(len(str(r[k])) for r in rows + [hdr]) for k in range(5)]
print()
print("  ".join(h.ljust(w[k]) if k < 5 else h for k, h in enumerate(hdr)))
for r in rows:
    print("  ".join(str(c).ljust(w[k]) if k < 5 else str(c) for k, c in enumerate(r)))
EOF
