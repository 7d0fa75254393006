#!/usr/bin/python3
"""Tests of studies/validation/run, run by ctest (CMakeLists.txt, "validation" block).

EndToEnd runs the whole study with a tiny size (forced N = 8, 10, coupled N = 10, 2 members,
0.1 periods: 12 runs of at most 330 particles, about 10 s on an idle core) with the real
slosh-study ($SLOSH_STUDY_EXE), checks its outputs and the summary, runs it again and checks
that no member ran again, then collects the reports. BadInput checks that bad options exit 2
with one line on stderr naming the option, before anything is written.

    SLOSH_STUDY_EXE=build/slosh-study /usr/bin/python3 tests/test_validation.py [EndToEnd|BadInput]
"""
import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

from testlib import SOURCE, read_json, scratch_root

SCRIPT = os.path.join(SOURCE, "studies", "validation", "run")
EXE = os.environ.get("SLOSH_STUDY_EXE", os.path.join(SOURCE, "build", "slosh-study"))
TINY = ["--N", "8,10", "--coupled-N", "10", "--reps", "2", "--periods", "0.1", "--threads", "1"]
STUDIES = {"water-forced": "convergence", "oil-forced": "convergence",
           "water-coupled": "ensemble", "oil-coupled": "ensemble"}
FINDINGS = {"water_dissipation_shares", "oil_laminar_share", "water_convergence",
            "oil_convergence", "W_ext_dyn_vs_experiment", "coupled_tank_motion"}
FIGURES = ["finding1-water-shares.png", "finding2-oil-shares.png",
           "finding3-water-convergence.png", "finding4-oil-convergence.png",
           "finding5-work.png", "finding6-coupled-tank.png"]


def run_script(*args, timeout=240):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-B", SCRIPT] + list(args), capture_output=True,
                       text=True, env=env, timeout=timeout)
    return r.returncode, r.stdout, r.stderr


def member_runs(out):
    return sorted(glob.glob(os.path.join(out, "*", "members", "*", "run.json"))
                  + glob.glob(os.path.join(out, "*", "N*", "members", "*", "run.json")))


class EndToEnd(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="slosh_test_validation_", dir=scratch_root())
        cls.out = os.path.join(cls.tmp, "study")
        cls.first = run_script("--slosh-study", EXE, "--out", cls.out, *TINY)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_1_study_outputs_and_summary(self):
        code, out, err = self.first
        self.assertEqual(code, 0, "stdout:\n%s\nstderr:\n%s" % (out, err))
        self.assertIn("Estimated cost", out)
        self.assertLess(out.index("Estimated cost"), out.index("== water-forced"),
                        "the estimate comes before the first run")
        for name, kind in STUDIES.items():
            d = os.path.join(self.out, name)
            top = read_json(os.path.join(d, kind + ".json"))
            self.assertEqual(top["status"], "ok", name)
            self.assertTrue(os.path.isfile(os.path.join(d, "report.html")), name)
            self.assertTrue(glob.glob(os.path.join(d, "*.png")), name + ": no PNG figure")
            self.assertTrue(os.path.isfile(os.path.join(self.out, name + ".log")), name)
            if kind == "convergence":
                self.assertEqual(top["N"], [8, 10])
                for N in (8, 10):
                    self.assertTrue(os.path.isfile(os.path.join(d, "N%d" % N, "ensemble.json")))
            else:
                self.assertEqual(top["N"], 10)
        runs = member_runs(self.out)
        self.assertEqual(len(runs), 2 * 2 * 2 + 2 * 2, runs)
        for p in runs:
            r = read_json(p)
            self.assertEqual(r["status"], "ok", p)
            self.assertAlmostEqual(r["final"]["t_over_T"], 0.1, places=9)
            self.assertEqual(r["threads"], 1)

        s = read_json(os.path.join(self.out, "validation.json"))
        self.assertEqual(s["schema"], "slosh-validation.summary/1")
        self.assertTrue(s["complete"])
        self.assertEqual(s["problems"], [])
        self.assertEqual(s["size"], {"forced_N": [8, 10], "coupled_N": 10, "reps": 2,
                                     "periods": 0.1, "seed": None})
        self.assertEqual(s["sets"], [])
        self.assertEqual(set(s["studies"]), set(STUDIES))
        for name, st in s["studies"].items():
            self.assertTrue(st["done"], name)
            self.assertEqual(st["status"], "ok", name)
            for lv in st["levels"]:
                self.assertEqual(lv["members_in_statistics"], 2)
                self.assertIsNotNone(lv["final_E_diss_over_dE"]["mean"])
                for q in ("share_E_V", "share_E_V_turb", "share_E_N"):
                    self.assertEqual(lv["final_shares"][q]["n"], 2)
        # the summary's numbers are the reports' numbers
        conv = read_json(os.path.join(self.out, "water-forced", "convergence.json"))
        lv10 = next(l for l in s["studies"]["water-forced"]["levels"] if l["N"] == 10)
        self.assertEqual(lv10["final_E_diss_over_dE"]["mean"],
                         next(l for l in conv["levels"] if l["N"] == 10)["final_E_diss_over_dE"]["mean"])
        shares = [read_json(os.path.join(self.out, "water-forced", "N10", "members", str(k),
                                         "run.json"))["final"]["share_E_V_turb"] for k in (0, 1)]
        self.assertAlmostEqual(lv10["final_shares"]["share_E_V_turb"]["mean"], sum(shares) / 2,
                               places=14)
        self.assertEqual(s["findings"]["water_dissipation_shares"]["N"], 10)  # the finest level
        self.assertEqual(set(s["findings"]), FINDINGS)
        self.assertEqual(s["findings"]["water_convergence"]["observed_order"]["status"],
                         "insufficient")  # two levels: no order, and it says so
        self.assertFalse(s["findings"]["W_ext_dyn_vs_experiment"]["comparable"])
        tank = s["studies"]["water-coupled"]["levels"][0]["tank"]
        self.assertAlmostEqual(tank["rigid_liquid_frequency_hz"], 6.510, places=3)
        # 0.1 periods: no whole period, so no per-period amplitude and no comparison
        self.assertEqual(tank["half_peak_to_peak_per_period_over_A"], [])
        self.assertEqual(tank["members_half_peak_to_peak_last_period_over_A"]["n"], 0)
        self.assertEqual(tank["members_half_peak_to_peak_per_period_over_A"], [])
        self.assertIsNone(s["findings"]["coupled_tank_motion"]["water_minus_oil_last_period_amplitude"])
        # the coupled system's loss split between the liquid and the friction, from the
        # members' last series rows
        for fluid in ("water", "oil"):
            f = s["findings"]["coupled_tank_motion"][fluid]
            share, fric = [], []
            for k in (0, 1):
                r = read_json(os.path.join(self.out, fluid + "-coupled", "members", str(k),
                                           "run.json"))
                d, fr = r["series"]["E_diss"][-1], r["series"]["E_friction"][-1]
                self.assertGreater(fr, 0.0, "the Coulomb friction works from the start")
                share.append(d / (d + fr))
                fric.append(fr / r["dE"])
            self.assertEqual(f["liquid_share_of_dissipation"]["n"], 2)
            self.assertAlmostEqual(f["liquid_share_of_dissipation"]["mean"], sum(share) / 2,
                                   places=12)
            self.assertAlmostEqual(f["E_friction_over_dE"]["mean"], sum(fric) / 2, places=12)
            # the same losses over the tank's energy at the release (the same for both liquids)
            e0 = [read_json(os.path.join(self.out, fluid + "-coupled", "members", str(k),
                                         "run.json"))["series"] for k in (0, 1)]
            liq = [r["E_diss"][-1] / (r["E_tank_spring"][0] + r["E_tank_K"][0]) for r in e0]
            self.assertEqual(e0[0]["E_tank_spring"][0], e0[1]["E_tank_spring"][0])
            self.assertAlmostEqual(f["E_diss_over_E_tank0"]["mean"], sum(liq) / 2, places=12)
            self.assertEqual(f["E_friction_over_E_tank0"]["n"], 2)
        # the study's report page: every finding, its figure, the studies' reports
        with open(os.path.join(self.out, "report.html"), encoding="utf-8") as f:
            page = f.read()
        for k, name in enumerate(FIGURES, 1):
            self.assertIn("<h2>%d. " % k, page)
            self.assertIn('<img src="findings/%s"' % name, page)
        for name in STUDIES:
            self.assertIn('<a href="%s/report.html">' % name, page)
        self.assertIn("<table>", page)
        self.assertEqual([l for l in page.splitlines() if l.startswith("|")], [],
                         "a Markdown table left unconverted")
        # one figure per finding, each a PNG that was drawn (not an empty file)
        for name in FIGURES:
            png = os.path.join(self.out, "findings", name)
            self.assertTrue(os.path.isfile(png), png)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", png)
            self.assertGreater(os.path.getsize(png), 10000, png)

    def test_2_second_invocation_resumes(self):
        runs = member_runs(self.out)
        before = {p: os.stat(p).st_mtime_ns for p in runs}
        code, out, err = run_script("--slosh-study", EXE, "--out", self.out, *TINY)
        self.assertEqual(code, 0, "stdout:\n%s\nstderr:\n%s" % (out, err))
        self.assertIn("total to run: 0 particle-steps", out)
        after = {p: os.stat(p).st_mtime_ns for p in member_runs(self.out)}
        self.assertEqual(after, before, "a member ran again")
        for name, kind in STUDIES.items():
            d = os.path.join(self.out, name)
            ens = ([os.path.join(d, "N%d" % N, "ensemble.json") for N in (8, 10)]
                   if kind == "convergence" else [os.path.join(d, "ensemble.json")])
            for e in ens:
                self.assertTrue(all(m["reused"] for m in read_json(e)["member_status"]), e)
        self.assertTrue(read_json(os.path.join(self.out, "validation.json"))["complete"])

    def test_3_dry_run_with_mpi_prints_the_commands(self):
        fresh = os.path.join(self.tmp, "dry")
        code, out, err = run_script("--slosh-study", EXE, "--out", fresh, "--mpi", "2",
                                    "--dry-run", *TINY)
        self.assertEqual(code, 0, err)
        cmds = [l for l in out.splitlines() if l.startswith("$ ")]
        self.assertEqual(len(cmds), 8, out)
        sim = [c for c in cmds if " report " not in c]
        self.assertEqual(len(sim), 4)
        for c in sim:
            self.assertIn("mpirun -np 2", c)
            self.assertIn("--reps 2", c)
        self.assertIn("Estimated cost", out)
        self.assertFalse(os.path.exists(fresh), "a dry run wrote something")
        # the existing study: the dry run counts its members as done
        code, out, _ = run_script("--slosh-study", EXE, "--out", self.out, "--dry-run", *TINY)
        self.assertEqual(code, 0)
        self.assertIn("total to run: 0 particle-steps", out)
        # one more member per level: only those are left to run
        code, out, _ = run_script("--slosh-study", EXE, "--out", self.out, "--dry-run",
                                  *(TINY[:5] + ["3"] + TINY[6:]))
        self.assertEqual(code, 0)
        self.assertEqual(out.count("1 of 3"), 6, out)

    def test_4_collect(self):
        src = os.path.join(self.tmp, "collect-src")
        shutil.copytree(self.out, src)
        # one member with a large series: --collect leaves the series out
        big = os.path.join(src, "water-forced", "N10", "members", "0", "run.json")
        r = read_json(big)
        r["series"]["padding"] = [0.125] * 20000
        with open(big, "w", encoding="utf-8") as f:
            json.dump(r, f)
        dest = os.path.join(self.tmp, "collected")
        os.makedirs(dest)
        with open(os.path.join(dest, "README.md"), "w") as f:
            f.write("kept\n")
        code, out, err = run_script("--collect", src, "--dest", dest)
        self.assertEqual(code, 0, err)
        self.assertTrue(os.path.isfile(os.path.join(dest, "README.md")))
        self.assertTrue(os.path.isfile(os.path.join(dest, "validation.json")))
        self.assertTrue(os.path.isfile(os.path.join(dest, "report.html")))
        for name, kind in STUDIES.items():
            self.assertTrue(os.path.isfile(os.path.join(dest, name, kind + ".json")))
            self.assertTrue(os.path.isfile(os.path.join(dest, name, "report.html")))
            self.assertTrue(glob.glob(os.path.join(dest, name, "*.png")))
        self.assertEqual(sorted(os.listdir(os.path.join(dest, "findings"))), sorted(FIGURES))
        self.assertEqual(glob.glob(os.path.join(dest, "**", "*.csv"), recursive=True), [])
        cut = read_json(os.path.join(dest, "water-forced", "N10", "members", "0", "run.json"))
        self.assertNotIn("series", cut)
        self.assertIn("series_removed", cut)
        self.assertEqual(cut["final"], r["final"])
        kept = read_json(os.path.join(dest, "water-forced", "N10", "members", "1", "run.json"))
        self.assertIn("series", kept)  # small files are copied whole


    def test_5_status_reads_the_members_and_their_checkpoints(self):
        src = os.path.join(self.tmp, "status")
        shutil.copytree(self.out, src)
        n10 = os.path.join(src, "water-forced", "N10", "members")
        n8 = os.path.join(src, "water-forced", "N8", "members")
        coupled = os.path.join(src, "oil-coupled", "members")
        # stopped at its end: the run.json gone, the final checkpoint kept (nothing left)
        os.remove(os.path.join(n10, "1", "run.json"))
        ck = os.path.join(n10, "1", "checkpoint.bin")
        self.assertTrue(os.path.isfile(ck), "a member keeps its final checkpoint")
        # a damaged checkpoint: slosh-study would stop with exit 2 (bad input) until it is
        # deleted; the member counts whole
        os.remove(os.path.join(n8, "0", "run.json"))
        with open(os.path.join(n8, "0", "checkpoint.bin"), "r+b") as f:
            f.truncate(60)
        # no checkpoint at all
        os.remove(os.path.join(coupled, "0", "run.json"))
        os.remove(os.path.join(coupled, "0", "checkpoint.bin"))
        before = sorted(os.path.join(r, f) for r, _, fs in os.walk(src) for f in fs)
        code, out, err = run_script("--slosh-study", EXE, "--out", src, "--status", *TINY)
        self.assertEqual(code, 0, err)
        self.assertNotIn("$ ", out, "--status prints no commands")
        self.assertRegex(out, r"N = 10: 1 of 2 done; member 1 checkpointed at t/T = 0\.1 \(step \d+")
        self.assertRegex(out, r"N = 8: 1 of 2 done; member 0: its checkpoint is not usable "
                              r"\(.*\): slosh-study stops with exit 2 until it is deleted")
        self.assertIn("member 0: no checkpoint", out)
        rows = {tuple(l.split()[:2]): l for l in out.splitlines()
                if l.startswith("  ") and len(l.split()) > 7 and l.split()[1].isdigit()}
        self.assertRegex(rows[("water-forced", "10")], r"1 of 2\s+0\s+0\.00\s+\(1 part-done\)")
        self.assertNotRegex(rows[("water-forced", "8")], r"1 of 2\s+0\s")
        self.assertNotRegex(rows[("oil-coupled", "10")], r"1 of 2\s+0\s")
        after = sorted(os.path.join(r, f) for r, _, fs in os.walk(src) for f in fs)
        self.assertEqual(after, before, "--status wrote something")
        # a shorter run: the checkpoint at t/T = 0.1 is past its end, so the member runs
        # afresh (slosh-study's PastEnd) and counts whole
        short = TINY[:7] + ["0.05"] + TINY[8:]
        code, out, err = run_script("--slosh-study", EXE, "--out", src, "--status", *short)
        self.assertEqual(code, 0, err)
        self.assertIn("member 1: its checkpoint is at t/T = 0.1, past this run's end: it runs "
                      "afresh", out)
        # a longer run: every finished member extends from its final checkpoint at t/T = 0.1,
        # half of it is left, and --status says how long that takes at the member's pace
        longer = TINY[:7] + ["0.2"] + TINY[8:]
        code, out, err = run_script("--slosh-study", EXE, "--out", src, "--status", *longer)
        self.assertEqual(code, 0, err)
        self.assertRegex(out, r"N = 10: 0 of 2 done; member 0 checkpointed at t/T = 0\.1 "
                              r"\(step \d+, \d+ s of wall time, about \d+ s to go at its "
                              r"pace so far\)")

    def test_checkpoint_format_is_the_solvers(self):
        """The script's CHECKPOINT_FORMAT is kFormat of harness/checkpoint.cpp."""
        with open(os.path.join(SOURCE, "harness", "checkpoint.cpp"), encoding="utf-8") as f:
            cpp = re.search(r"kFormat = (\d+);", f.read())
        with open(SCRIPT, encoding="utf-8") as f:
            py = re.search(r"^CHECKPOINT_FORMAT = (\d+)", f.read(), re.M)
        self.assertIsNotNone(cpp)
        self.assertIsNotNone(py)
        self.assertEqual(cpp.group(1), py.group(1))


    def test_6_tables_print_the_summarys_numbers(self):
        script = os.path.join(SOURCE, "studies", "validation", "tables.py")
        r = subprocess.run([sys.executable, "-B", script, self.out], capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        out = r.stdout
        s = read_json(os.path.join(self.out, "validation.json"))
        for title in ("## 1. Water", "## 2. Oil", "## 3. Water", "## 4. Oil", "## 5. ",
                      "## 6. The coupled tank", "## The energy balance"):
            self.assertIn(title, out)
        self.assertNotIn("not yet run", out, "every study of the tiny size ran")
        lv10 = next(l for l in s["studies"]["water-forced"]["levels"] if l["N"] == 10)
        e = lv10["final_E_diss_over_dE"]
        self.assertIn("| N = 10 | %.3g ± %.2g (n = 2) |" % (e["mean"], e["std"]), out)
        sh = lv10["final_shares"]["share_E_V_turb"]
        self.assertRegex(out, r"\| E_V_turb \| [^\n]*\| %s ± %s \| 0\.67 \|"
                         % (re.escape("%.3g" % sh["mean"]), re.escape("%.2g" % sh["std"])))
        w = s["findings"]["coupled_tank_motion"]["water"]["liquid_share_of_dissipation"]
        self.assertIn("%.3g ± %.2g" % (w["mean"], w["std"]), out)
        # every table row has its header's number of cells
        for block in out.split("\n\n"):
            rows = [l for l in block.splitlines() if l.startswith("|")]
            if rows:
                cells = {l.replace("\\|", "").count("|") for l in rows}
                self.assertEqual(len(cells), 1, block)


    def test_7_a_level_without_members_scales_the_measured_dt_of_its_neighbour(self):
        src = os.path.join(self.tmp, "scaled")
        shutil.copytree(self.out, src)
        shutil.rmtree(os.path.join(src, "water-forced", "N10"))
        dts = []
        for k in (0, 1):
            r = read_json(os.path.join(src, "water-forced", "N8", "members", str(k), "run.json"))
            dts.append(r["t_reached"] / r["steps"])
        with open(SCRIPT, encoding="utf-8") as f:
            e = float(re.search(r"^RELAX_DT_EXPONENT = ([0-9.]+)", f.read(), re.M).group(1))
        want = sum(dts) / 2 * (8 / 10) ** e  # the case files' numerics: ark4, shift_relax
        code, out, err = run_script("--slosh-study", EXE, "--out", src, "--dry-run", *TINY)
        self.assertEqual(code, 0, err)
        row = next(l for l in out.splitlines() if l.split()[:2] == ["water-forced", "10"])
        self.assertEqual(row.split()[4], "%.3g" % want, row)
        self.assertIn("2 of 2", row)


TABLES = os.path.join(SOURCE, "studies", "validation", "tables.py")


def tables_of(folder, summary):
    """Writes summary as folder/validation.json and runs tables.py on the folder."""
    with open(os.path.join(folder, "validation.json"), "w") as f:
        json.dump(summary, f)
    return subprocess.run([sys.executable, "-B", TABLES, folder], capture_output=True,
                          text=True, timeout=60)


class Tables(unittest.TestCase):
    def test_differences_every_half_period_from_the_levels_ensembles(self):
        """tables.py on a made-up summary of three levels whose histories are known: the
        differences of the means and their ratio every half period."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_tables_", dir=scratch_root())
        try:
            t = [0.25 * k for k in range(9)]  # 0 .. 2 T
            hist = {12: [0.0 * x for x in t], 25: [1.0 * x for x in t], 50: [1.5 * x for x in t]}
            levels = []
            for N, m in hist.items():
                d = os.path.join(tmp, "water-forced", "N%d" % N)
                os.makedirs(d)
                with open(os.path.join(d, "ensemble.json"), "w") as f:
                    json.dump({"t_over_T": t, "E_diss_over_dE": {"mean": m, "std": [0.0] * 9}}, f)
                levels.append({"N": N, "path": "water-forced/N%d" % N, "members": 4,
                               "members_in_statistics": 4, "status": "ok",
                               "final_E_diss_over_dE": {"mean": m[-1], "std": 0.1, "n": 4}})
            r = tables_of(tmp, {"schema": "slosh-validation.summary/1", "findings": {},
                                "studies": {"water-forced": {"levels": levels}}})
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("| E_diss/ΔE, ensemble means | t/T = 1 | t/T = 1.5 | t/T = 2 |", r.stdout)
            self.assertIn("| N = 25 − 12 | 1 | 1.5 | 2 |", r.stdout)
            self.assertIn("| N = 50 − 25 | 0.5 | 0.75 | 1 |", r.stdout)
            self.assertIn("| ratio (N = 50 − 25) / (25 − 12) | 0.50 | 0.50 | 0.50 |", r.stdout)
            # final differences with their standard errors, sqrt(2 * 0.1^2 / 4)
            self.assertIn("- N = 50 − 25: 1 ± 0.071", r.stdout)
            self.assertIn("## 2. Oil: the shares of E_diss\n\nnot yet run", r.stdout)
            # the same as the report page, without figures (none drawn here)
            r = subprocess.run([sys.executable, "-B", TABLES, "--html", tmp],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertEqual(r.stdout.strip(), os.path.join(tmp, "report.html"))
            with open(os.path.join(tmp, "report.html"), encoding="utf-8") as f:
                page = f.read()
            self.assertIn("<tr><td>N = 25 − 12</td><td>1</td><td>1.5</td><td>2</td></tr>", page)
            self.assertIn("<h2>2. Oil: the shares of E_diss</h2>\n<p>not yet run</p>", page)
            self.assertNotIn("<img", page)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


    def test_odd_entries_give_a_table_or_one_line_never_a_traceback(self):
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_tables_", dir=scratch_root())
        try:
            script = os.path.join(SOURCE, "studies", "validation", "tables.py")
            level = {"N": 25, "path": 7, "members": "4", "members_in_statistics": None,
                     "final_E_diss_over_dE": {"mean": 1.0, "std": "x", "n": "4"},
                     "final_shares": {"share_E_V": {"mean": None, "std": 0.1, "n": "4"}}}
            odd = [
                {"studies": {"water-forced": {"levels": [level, dict(level, N=50)]}}},
                {"studies": {"water-forced": {"levels": [{"final_E_diss_over_dE": {"mean": 2}}]}}},
                {"studies": {"water-forced": {"levels": "none"}}, "problems": ["a\nb"]},
                {"studies": [], "findings": {"coupled_tank_motion": {"water": {"tank": 3}}}},
                {"findings": {"water_convergence": {"std_over_mean_oil_over_water": [1]}}},
            ]
            for k, extra in enumerate(odd):
                d = os.path.join(tmp, str(k))
                os.makedirs(d)
                summary = {"schema": "slosh-validation.summary/1", "findings": {}}
                summary.update(extra)
                with open(os.path.join(d, "validation.json"), "w") as f:
                    json.dump(summary, f)
                for args in ([d], ["--html", d]):
                    with self.subTest(summary=k, args=args[0]):
                        r = subprocess.run([sys.executable, "-B", script] + args,
                                           capture_output=True, text=True, timeout=60)
                        self.assertIn(r.returncode, (0, 2), r.stderr)
                        self.assertNotIn("Traceback", r.stderr)
                        if r.returncode == 2:
                            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            # the page gets the mode of a file made with the umask, not mkstemp's 0600
            umask = os.umask(0)
            os.umask(umask)
            page = os.path.join(tmp, "0", "report.html")
            self.assertTrue(os.path.exists(page))
            self.assertEqual(os.stat(page).st_mode & 0o777, 0o666 & ~umask)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def load_study_script():
    """studies/validation/run as a module (it has no .py suffix), for its analysis functions."""
    import importlib.machinery
    import importlib.util
    loader = importlib.machinery.SourceFileLoader("validation_run", SCRIPT)
    spec = importlib.util.spec_from_loader("validation_run", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


class Analysis(unittest.TestCase):
    """The coupled tank's analysis on series whose answers are known in closed form."""

    @classmethod
    def setUpClass(cls):
        cls.m = load_study_script()

    def test_per_period_half_peak_to_peak_of_a_stepped_cosine(self):
        # a_k cos(2 pi t) in period k, sampled 40 times a period up to 3.5 T: the whole
        # periods give a_1, a_2, a_3 exactly (the grid holds each extreme); the half period
        # after 3 T is left out
        a = [1.0, 0.8, 0.5, 0.3]
        grid = [k / 40.0 for k in range(141)]
        y = [a[min(int(t), 3)] * math.cos(2 * math.pi * t) for t in grid]
        pp = self.m.per_period(grid, y, self.m.half_peak_to_peak)
        self.assertEqual(len(pp), 3)
        # (the boundary t = k belongs to both periods; there y = a_(k+1), within period
        # k's range)
        for k in range(3):
            self.assertAlmostEqual(pp[k], a[k], places=12)
        self.assertEqual(self.m.per_period(grid, [None] * len(grid), max), [])
        self.assertEqual(self.m.per_period(grid[:20], y[:20], max), [])  # half a period
        # a damaged member's series (not lists, strings in them): nothing, never an exception
        self.assertEqual(self.m.per_period(5, y, max), [])
        self.assertEqual(self.m.per_period(grid, {"y": 1}, max), [])
        self.assertEqual(len(self.m.per_period(grid, ["x"] + y[1:], max)), 3)

    def test_step_profiles_of_completed_members(self):
        """The estimate charges a member stopped part-way the steps that completed members
        took from its t/T on: the first period takes fewer steps than the later ones."""
        a = self.m.step_profile([0.0, 0.5, 1.0, 2.0], [0, 40, 100, 300])
        b = self.m.step_profile([0.0, 1.0, 2.0], [0, 120, 340])
        self.assertEqual(a, [(0.0, 0.0), (0.5, 40.0), (1.0, 100.0), (2.0, 300.0)])
        self.assertAlmostEqual(self.m.profile_steps([a], 0.25), 20.0, places=12)
        self.assertAlmostEqual(self.m.profile_steps([a], 1.5), 200.0, places=12)
        self.assertAlmostEqual(self.m.profile_steps([a, b], 2.0), 320.0, places=12)
        # past the end (a longer --periods): at the last period's rate, 200 steps per period
        self.assertAlmostEqual(self.m.profile_steps([a], 3.0), 500.0, places=12)
        # a profile shorter than a period extrapolates at its mean rate
        c = self.m.step_profile([0.0, 0.5], [0, 30])
        self.assertAlmostEqual(self.m.profile_steps([c], 1.0), 60.0, places=12)
        # what a damaged series gives: no profile (the estimate then takes the mean dt)
        for t, n in (([0, 1], "x"), (5, [1, 2]), ([0, 1, 0.5], [0, 1, 2]), ([0, 1], [5, 2]),
                     ([0.0], [0]), ([0, None], [0, 5])):
            with self.subTest(t=t, n=n):
                self.assertIsNone(self.m.step_profile(t, n))
        self.assertIsNone(self.m.profile_steps([], 1.0))

    def test_student_t_p_values_against_tables(self):
        # two-sided 5 % and 1 % points of Student's t (any statistics table)
        for t, df, p in ((12.706, 1, 0.05), (2.447, 6, 0.05), (3.707, 6, 0.01),
                         (2.228, 10, 0.05), (1.960, 1e7, 0.05)):
            with self.subTest(t=t, df=df):
                self.assertAlmostEqual(self.m.student_t_two_sided_p(t, df), p, delta=2e-4)
        self.assertAlmostEqual(self.m.student_t_two_sided_p(0.0, 3), 1.0, places=12)
        self.assertIsNone(self.m.student_t_two_sided_p(1.0, 0))

    def test_welch_comparison(self):
        w = self.m.welch({"mean": 0.67, "std": 0.012, "n": 4}, {"mean": 0.69, "std": 0.006, "n": 4})
        se = math.sqrt(0.012 ** 2 / 4 + 0.006 ** 2 / 4)
        self.assertAlmostEqual(w["difference"], -0.02, places=12)
        self.assertAlmostEqual(w["standard_error"], se, places=12)
        self.assertAlmostEqual(w["t"], -0.02 / se, places=12)
        # Welch-Satterthwaite: (va + vb)^2 / (va^2 / 3 + vb^2 / 3)
        va, vb = 0.012 ** 2 / 4, 0.006 ** 2 / 4
        self.assertAlmostEqual(w["df"], (va + vb) ** 2 / (va * va / 3 + vb * vb / 3), places=9)
        self.assertLess(w["p_two_sided"], 0.05)
        self.assertIsNone(self.m.welch({"mean": 1, "std": 0.1, "n": 1}, {"mean": 1, "std": 0.1, "n": 4}))
        self.assertIsNone(self.m.welch({"mean": 1, "std": 0, "n": 3}, {"mean": 2, "std": 0, "n": 3}))
        self.assertIsNone(self.m.welch(None, {"mean": 1, "std": 0.1, "n": 4}))

    def test_coupled_figure_of_odd_findings_is_drawn_without_a_traceback(self):
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_figures_", dir=scratch_root())
        try:
            t = [k / 20.0 for k in range(41)]
            ens = {"N": 10, "members_in_statistics": 2, "t_over_T": t,
                   "case": {"motion": {"A": 0.057}},
                   "y_tank": {"mean": [-0.057 * math.cos(2 * math.pi * x) for x in t],
                              "std": [0.001] * len(t)}}
            for fluid in ("water", "oil"):
                os.makedirs(os.path.join(tmp, fluid + "-coupled"))
                with open(os.path.join(tmp, fluid + "-coupled", "ensemble.json"), "w") as f:
                    json.dump(ens, f)
            good = {"mean": 0.9, "std": 0.01, "n": 2}
            script = os.path.join(SOURCE, "studies", "validation", "figures.py")
            for odd in ({"water": 3, "oil": {"tank": 5}},
                        {"water": {"tank": {"members_half_peak_to_peak_per_period_over_A":
                                            [1, {"mean": "x"}, {"mean": 0.5, "std": None}]}}},
                        {"water": {"tank": {"members_half_peak_to_peak_per_period_over_A":
                                            [good, good]}}}, []):
                with self.subTest(finding=odd):
                    with open(os.path.join(tmp, "validation.json"), "w") as f:
                        json.dump({"schema": "slosh-validation.summary/1",
                                   "findings": {"coupled_tank_motion": odd}}, f)
                    r = subprocess.run([sys.executable, "-B", script, tmp], capture_output=True,
                                       text=True, timeout=120)
                    self.assertEqual(r.returncode, 0, r.stderr)
                    self.assertNotIn("Traceback", r.stderr)
                    self.assertTrue(os.path.isfile(os.path.join(tmp, "findings",
                                                                "finding6-coupled-tank.png")))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_tables_print_the_periods_and_the_comparison(self):
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_tables_", dir=scratch_root())
        try:
            amp = {"water": {"mean": 0.67, "std": 0.012, "n": 4},
                   "oil": {"mean": 0.69, "std": 0.006, "n": 4}}
            finding = {fluid: {"N": 50, "t_over_T": 2.0, "tank": {
                "half_peak_to_peak_per_period_over_A": [0.98, amp[fluid]["mean"]],
                "y_std_max_per_period_over_A": [0.001, 0.02],
                "members_half_peak_to_peak_last_period_over_A": amp[fluid]}}
                for fluid in ("water", "oil")}
            finding["water_minus_oil_last_period_amplitude"] = self.m.welch(amp["water"], amp["oil"])
            finding["water"]["E_diss_over_E_tank0"] = {"mean": 0.2, "std": 0.01, "n": 4}
            finding["water"]["E_friction_over_E_tank0"] = {"mean": 0.39, "std": 0.001, "n": 4}
            r = tables_of(tmp, {"schema": "slosh-validation.summary/1",
                                "findings": {"coupled_tank_motion": finding}})
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("| water | half peak-to-peak of the mean y_tank / A | 0.98 | 0.67 |", r.stdout)
            self.assertIn("| oil | largest std of y_tank / A | 0.001 | 0.02 |", r.stdout)
            self.assertIn("last period / A: water 0.67 ± 0.012 (n = 4); oil 0.69 ± 0.006 (n = 4)",
                          r.stdout)
            self.assertRegex(r.stdout, r"water minus oil .*: -0.02 ± 0.00671 \(standard error\), "
                                       r"Welch t = -2.98, df = 4.41, two-sided p = 0.036")
            self.assertIn("- the losses at the end over the tank's energy at t = 0: water "
                          "E_diss 0.2 ± 0.01, E_friction 0.39 ± 0.001\n", r.stdout)
            self.assertNotIn("water_minus_oil_E_diss_over_E_tank0", r.stdout)  # no oil: none
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


class BadInput(unittest.TestCase):
    CASES = [
        (["--bogus"], "--bogus"),
        (["--reps", "0"], "--reps"),
        (["--reps", "two"], "--reps"),
        (["--N", "8,x"], "--N"),
        (["--N", "8,8"], "--N"),
        (["--N", "2"], "--N"),
        (["--coupled-N", "3000"], "--coupled-N"),
        (["--periods", "-1"], "--periods"),
        (["--periods", "nan"], "--periods"),
        (["--preset", "huge"], "--preset"),
        (["--preset", "paper", "--with-100"], "--with-100"),
        (["--only", "water"], "--only"),
        (["--mpi", "0"], "--mpi"),
        (["--mpirun-args", "-v"], "--mpirun-args"),
        (["--threads"], "--threads"),
        (["--seed", "-3"], "--seed"),
        (["--slosh-study", "/nonexistent/slosh-study"], "--slosh-study"),
        (["--collect", "/nonexistent/study"], "--collect"),
        (["--dest", "/tmp/x"], "--dest"),
        (["--dt-mean", "-1"], "--dt-mean"),
        (["--dt-later", "0"], "--dt-later"),
        (["--rate", "fast"], "--rate"),
        (["stray"], "stray"),
        (["--set", "numerics.N=30"], "numerics.N"),
        (["--set", "time.periods=3"], "time.periods"),
        (["--set", "numerics.integrator"], "--set"),
        (["--set", "numerics.foo=1"], "numerics.foo"),
        (["--set", "numerics.integrator=ark9"], "--set"),
        (["--set"], "--set"),
        (["--status"], "--status"),
        (["--status", "--dry-run"], "--status"),
    ]

    def test_bad_options_exit_2_with_one_line(self):
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_bad_", dir=scratch_root())
        try:
            out = os.path.join(tmp, "never")
            for args, option in self.CASES:
                with self.subTest(args=args):
                    extra = []
                    if not ({"--collect", "--dest"} & set(args)):
                        extra = ["--out", out]
                        if "--slosh-study" not in args:
                            extra += ["--slosh-study", EXE]
                    code, stdout, err = run_script(*(args + extra))
                    self.assertEqual(code, 2, "args %s: stdout %r stderr %r" % (args, stdout, err))
                    lines = err.strip().splitlines()
                    self.assertEqual(len(lines), 1, err)
                    self.assertIn(option, lines[0])
                    self.assertFalse(os.path.exists(out), "bad input wrote %s" % out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_out_must_be_a_folder(self):
        """--out naming a file, or empty: exit 2 with one line, even with --dry-run (which
        writes nothing), and the file is left as it was."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_out_", dir=scratch_root())
        try:
            path = os.path.join(tmp, "a-file")
            with open(path, "w") as f:
                f.write("keep me\n")
            for out in (path, ""):
                with self.subTest(out=out):
                    code, stdout, err = run_script("--dry-run", "--slosh-study", EXE,
                                                   "--out", out)
                    self.assertEqual(code, 2, "stdout %r stderr %r" % (stdout, err))
                    lines = err.strip().splitlines()
                    self.assertEqual(len(lines), 1, err)
                    self.assertIn("--out", lines[0])
            with open(path) as f:
                self.assertEqual(f.read(), "keep me\n")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_figures_and_tables_refuse_a_folder_without_a_summary(self):
        """figures.py and tables.py: no argument, a folder without validation.json, a
        malformed one or another schema: exit 2, one line on stderr, nothing written."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_fig_", dir=scratch_root())
        try:
            bad = os.path.join(tmp, "bad")
            other = os.path.join(tmp, "other")
            for d, text in ((bad, "{\"schema\": \"slosh-validation.summary/1\", \"findings\": ["),
                            (other, "{\"schema\": \"something-else/1\"}")):
                os.makedirs(d)
                with open(os.path.join(d, "validation.json"), "w") as f:
                    f.write(text)
            for name, usage, malformed in (("figures.py", "usage", "validation.json"),
                                           ("tables.py", "argument", "not JSON")):
                script = os.path.join(SOURCE, "studies", "validation", name)
                for args, what in (([], usage), ([tmp], "validation.json"),
                                   ([bad], malformed), ([other], "validation.json")):
                    with self.subTest(script=name, args=args):
                        r = subprocess.run(["/usr/bin/python3", script] + args,
                                           capture_output=True, text=True, timeout=120)
                        self.assertEqual(r.returncode, 2, r.stderr)
                        lines = r.stderr.strip().splitlines()
                        self.assertEqual(len(lines), 1, r.stderr)
                        self.assertIn(what, lines[0])
            self.assertEqual(sorted(os.listdir(tmp)), ["bad", "other"])
            for d in (bad, other):
                self.assertEqual(os.listdir(d), ["validation.json"])
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_estimate_takes_the_first_period_and_the_later_ones_at_their_own_dt(self):
        """steps per member = T / dt1 + (periods - 1) T / dt2 at N = 50 (dt scaled by
        (50/N)^e elsewhere): with dt2 = dt1 / 4, 3 periods cost 9 first periods, and
        half a period half of one."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_est_", dir=scratch_root())
        try:
            def steps(periods):
                code, out, err = run_script(
                    "--slosh-study", EXE, "--out", os.path.join(tmp, "never"), "--dry-run",
                    "--N", "25,50", "--coupled-N", "50", "--reps", "1", "--periods",
                    str(periods), "--dt-mean", "1e-5", "--dt-later", "2.5e-6")
                self.assertEqual(code, 0, err)
                rows = [l.split() for l in out.splitlines()
                        if l.strip().startswith("water-forced ") and l.split()[1] == "50"]
                self.assertEqual(len(rows), 1, out)
                return float(rows[0][3])
            one = steps(1)
            T = 1.0 / 6.51  # water-forced, f = 6.51 Hz
            self.assertAlmostEqual(one, T / 1e-5, delta=0.01 * one)
            self.assertAlmostEqual(steps(3), 9.0 * one, delta=0.01 * 9.0 * one)  # 3 digits printed
            self.assertAlmostEqual(steps(0.5), 0.5 * one, delta=0.01 * one)
            self.assertFalse(os.path.exists(os.path.join(tmp, "never")))
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_set_reaches_every_study_and_the_estimate_takes_the_integrators_model(self):
        """--set is passed on to every slosh-study call; the estimate takes the dt model of
        each level's integrator (printed in its header): the case files' IMEX integrator with
        a relaxed shifting velocity, the plain IMEX one, RK4, unless --dt-mean is given."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_set_", dir=scratch_root())
        try:
            out = os.path.join(tmp, "never")
            size = ["--N", "25,50", "--coupled-N", "50", "--reps", "1", "--periods", "1"]
            T = 1.0 / 6.51  # water-forced, f = 6.51 Hz

            def dry(*extra):
                code, stdout, err = run_script("--slosh-study", EXE, "--out", out, "--dry-run",
                                               *(size + list(extra)))
                self.assertEqual(code, 0, err)
                rows = [l.split() for l in stdout.splitlines()
                        if l.strip().startswith("water-forced ") and l.split()[1] == "50"]
                self.assertEqual(len(rows), 1, stdout)
                head = [l for l in stdout.splitlines() if l.startswith("Estimated cost")][0]
                return stdout, float(rows[0][3]), head

            def first_dt(head):
                return float(head.split("dt at N = 50 ")[1].split(" s")[0])

            relax_out, relax_steps, head = dry()
            self.assertNotIn("--set", "".join(l for l in relax_out.splitlines()
                                              if l.startswith("$ ")))
            self.assertIn("ark4 with shift_relax: rate", head)
            self.assertAlmostEqual(relax_steps, T / first_dt(head), delta=0.01 * relax_steps)
            sets = ["--set", "numerics.shift_relax=0", "--set", "numerics.fs_blend_layer=0.04"]
            imex_out, imex_steps, head = dry(*sets)
            commands = [l for l in imex_out.splitlines()
                        if l.startswith("$ ") and " report " not in l]
            self.assertEqual(len(commands), len(STUDIES), imex_out)
            for line in commands:
                self.assertIn(" --set numerics.shift_relax=0 --set numerics.fs_blend_layer=0.04",
                              line)
            self.assertIn("ark4: rate", head)
            self.assertAlmostEqual(imex_steps, T / first_dt(head), delta=0.01 * imex_steps)
            self.assertNotAlmostEqual(imex_steps, relax_steps, delta=0.05 * relax_steps)
            _, rk4_steps, head = dry(*(sets + ["--set", "numerics.integrator=rk4"]))
            self.assertIn("rk4: rate", head)
            self.assertAlmostEqual(rk4_steps, T / first_dt(head), delta=0.01 * rk4_steps)
            self.assertNotAlmostEqual(imex_steps, rk4_steps, delta=0.1 * rk4_steps)
            _, given, _ = dry(*(sets + ["--dt-mean", "1e-5"]))
            self.assertAlmostEqual(given, T / 1e-5, delta=0.01 * given)
            self.assertFalse(os.path.exists(out), "a dry run wrote %s" % out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_paper_preset_is_slosh_studys(self):
        """--preset paper takes its size from slosh-study's own paper preset (--dry-run) and
        runs the studies as `slosh-study ... --preset paper`, adding only the options given."""
        tmp = tempfile.mkdtemp(prefix="slosh_test_validation_paper_", dir=scratch_root())
        try:
            out = os.path.join(tmp, "never")
            r = subprocess.run([EXE, "convergence", "--preset", "paper", "--dry-run"],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            paper = json.loads(r.stdout)
            code, stdout, err = run_script("--preset", "paper", "--dry-run", "--out", out,
                                           "--slosh-study", EXE)
            self.assertEqual(code, 0, err)
            commands = [l for l in stdout.splitlines() if l.startswith("$ ") and " report " not in l]
            self.assertEqual(len(commands), len(STUDIES), stdout)
            for line in commands:
                self.assertIn(" --preset paper ", line + " ")
                self.assertNotIn(" --reps ", line)
                self.assertNotIn(" --periods ", line)
            rows = [l.split() for l in stdout.splitlines() if l.strip().startswith("water-forced ")]
            self.assertEqual([int(r[1]) for r in rows], paper["N"], stdout)
            self.assertIn(" --no-report", [l for l in commands if " convergence " in l][0])
            # an option given is passed on beside the preset
            code, stdout, err = run_script("--preset", "paper", "--reps", "2", "--dry-run",
                                           "--out", out, "--slosh-study", EXE)
            self.assertEqual(code, 0, err)
            self.assertIn("--preset paper --reps 2 ", stdout)
            self.assertFalse(os.path.exists(out), "a dry run wrote %s" % out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:], verbosity=2)
