#!/usr/bin/python3
"""Tests of reports/nightly, run by ctest (CMakeLists.txt, "nightly" block).

Nights are built from reports/fixtures (a convergence study and a coupled ensemble); the
full night mode runs against a stand-in slosh-study written here, which copies the
fixtures instead of simulating, so no test runs a simulation.

    /usr/bin/python3 tests/test_nightly.py [TestClass[.test_method] ...]
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

from testlib import FIXTURES, SOURCE, read_json, scratch_root, write_json

NIGHTLY = os.path.join(SOURCE, "reports", "nightly")
CONV, ENS = "water-forced-convergence", "water-coupled-ensemble"


def run_nightly(*args, env=None):
    r = subprocess.run([sys.executable, "-B", NIGHTLY] + list(args), capture_output=True,
                       text=True, env=env, timeout=120)
    return r.returncode, r.stdout, r.stderr


def make_night(path):
    """A night folder from the fixtures: one convergence study and one ensemble."""
    os.makedirs(path)
    shutil.copytree(os.path.join(FIXTURES, "convergence"), os.path.join(path, CONV))
    shutil.copytree(os.path.join(FIXTURES, "ensemble"), os.path.join(path, ENS))
    return path


class NightlyCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slosh_test_nightly_", dir=scratch_root())
        self.old = make_night(os.path.join(self.tmp, "2024-01-01"))
        self.new = make_night(os.path.join(self.tmp, "2024-01-02"))

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def conv_json(self, night):
        return os.path.join(night, CONV, "convergence.json")

    def level(self, conv, N):
        return next(lv for lv in conv["levels"] if lv["N"] == N)

    def set_level_mean(self, night, N, f):
        """Sets the final mean of level N of the convergence study to f(mean, std)."""
        c = read_json(self.conv_json(night))
        fin = self.level(c, N)["final_E_diss_over_dE"]
        fin["mean"] = f(fin["mean"], fin["std"])
        write_json(self.conv_json(night), c)
        return fin["mean"]

    def compare(self):
        return run_nightly("--compare-only", self.old, self.new)


class Compare(NightlyCase):
    def test_unchanged_night_passes(self):
        code, out, err = self.compare()
        self.assertEqual(code, 0, out + err)
        self.assertIn("PASS", out)
        # Something was compared: 3 levels x 4 quantities + 1 ensemble x 4 quantities.
        m = re.search(r"(\d+) quantities of (\d+) studies", out)
        self.assertIsNotNone(m, out)
        self.assertEqual((int(m.group(1)), int(m.group(2))), (16, 2), out)
        self.assertNotRegex(out, r"MOVED|BALANCE|RUN|MISSING")

    def test_injected_regression_is_flagged(self):
        old = self.level(read_json(self.conv_json(self.old)), 20)["final_E_diss_over_dE"]
        new_mean = self.set_level_mean(self.new, 20, lambda m, s: m + 3.5 * s)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        lines = [l for l in out.splitlines() if l.startswith("MOVED")]
        self.assertEqual(len(lines), 1, out)
        line = lines[0]
        for part in (CONV, "N=20", "final E_diss_over_dE", "%.6g" % old["mean"],
                     "3 x std %.3g" % old["std"], "new mean %.6g" % new_mean):
            self.assertIn(part, line)
        self.assertIn("FAIL", out)

    def test_move_within_three_std_passes(self):
        self.set_level_mean(self.new, 20, lambda m, s: m - 2.5 * s)
        code, out, _ = self.compare()
        self.assertEqual(code, 0, out)

    def test_ensemble_mean_and_shares_are_compared(self):
        path = os.path.join(self.new, ENS, "ensemble.json")
        e = read_json(path)
        fin = e["final"]["E_diss_over_dE"]
        fin["mean"] -= 4 * fin["std"]
        write_json(path, e)
        # Both members' E_V share up by a lot: the members' mean moves beyond 3 std.
        for k in (0, 1):
            p = os.path.join(self.new, ENS, "members", str(k), "run.json")
            r = read_json(p)
            r["final"]["share_E_V"] *= 1.5
            write_json(p, r)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        moved = [l for l in out.splitlines() if l.startswith("MOVED")]
        self.assertEqual(len(moved), 2, out)
        self.assertTrue(any(ENS in l and "N=20" in l and "final E_diss_over_dE" in l for l in moved), out)
        self.assertTrue(any(ENS in l and "final share_E_V:" in l for l in moved), out)

    def test_zero_std_uses_the_floor(self):
        # A previous std of 0 (one member): the floor is 0.1 % of the mean (reports/nightly.json).
        c = read_json(self.conv_json(self.old))
        fin = self.level(c, 40)["final_E_diss_over_dE"]
        fin["std"] = 0.0
        write_json(self.conv_json(self.old), c)
        m0 = fin["mean"]
        self.set_level_mean(self.new, 40, lambda m, s: m0 * 1.002)  # 2 floors: passes
        code, out, _ = self.compare()
        self.assertEqual(code, 0, out)
        self.set_level_mean(self.new, 40, lambda m, s: m0 * 1.004)  # 4 floors: fails
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        self.assertRegex(out, r"MOVED .*N=40: final E_diss_over_dE: .*\(floor\)")

    def test_lost_statistics_are_flagged(self):
        self.set_level_mean(self.new, 10, lambda m, s: None)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        self.assertRegex(out, r"MISSING +study %s N=10: final E_diss_over_dE" % CONV)

    def test_study_on_one_side_is_noted_not_failed(self):
        shutil.rmtree(os.path.join(self.old, ENS))
        code, out, _ = self.compare()
        self.assertEqual(code, 0, out)
        self.assertIn("note: study %s: not in the previous night" % ENS, out)


class Balance(NightlyCase):
    def test_failed_balance_is_reported(self):
        p = os.path.join(self.new, CONV, "N40", "members", "1", "run.json")
        r = read_json(p)
        r["status"] = "balance-failed"
        r["balance"].update(passed=False, max_abs_residual_over_dE=0.0021, fail_step=812,
                            fail_time=0.0375)
        write_json(p, r)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        lines = [l for l in out.splitlines() if l.startswith("BALANCE")]
        self.assertEqual(len(lines), 1, out)
        for part in (CONV, "N=40", "members/1", "0.0021", "tolerance 0.001", "step 812"):
            self.assertIn(part, lines[0])
        self.assertNotIn("MOVED", out)  # the means did not change

    def test_failed_balance_flag_alone_is_enough(self):
        p = os.path.join(self.new, ENS, "members", "0", "run.json")
        r = read_json(p)
        r["balance"]["passed"] = False  # status left "ok"
        write_json(p, r)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        self.assertRegex(out, r"BALANCE +study %s N=20: member members/0" % ENS)

    def test_diverged_member_is_reported(self):
        p = os.path.join(self.new, CONV, "N10", "members", "0", "run.json")
        r = read_json(p)
        r.update(status="diverged", message="NaN in rho at step 40, t = 0.002 s, particle 17")
        write_json(p, r)
        code, out, _ = self.compare()
        self.assertEqual(code, 1, out)
        self.assertRegex(out, r"RUN +study %s N=10: member N10/members/0: status diverged: NaN" % CONV)


class BadInput(NightlyCase):
    def one_line(self, err):
        self.assertEqual(err.count("\n"), 1, err)
        self.assertTrue(err.startswith("nightly: error: "), err)

    def test_missing_folder(self):
        code, out, err = run_nightly("--compare-only", self.old, os.path.join(self.tmp, "nope"))
        self.assertEqual(code, 2)
        self.one_line(err)
        self.assertIn("nope: not a directory", err)

    def test_folder_without_studies(self):
        empty = os.path.join(self.tmp, "empty")
        os.makedirs(empty)
        code, _, err = run_nightly("--compare-only", self.old, empty)
        self.assertEqual(code, 2)
        self.one_line(err)
        self.assertIn("no study folder", err)

    def test_malformed_report(self):
        with open(self.conv_json(self.new), "w") as f:
            f.write('{"levels": [\n  {"N": 10,}\n]}\n')
        code, _, err = run_nightly("--compare-only", self.old, self.new)
        self.assertEqual(code, 2)
        self.one_line(err)
        self.assertIn("convergence.json:2: malformed JSON", err)

    def test_bad_suite_files(self):
        suite = os.path.join(self.tmp, "suite.json")
        cases = [
            ({"studies": [{"name": "a", "command": "convergence", "case": "water-forced",
                           "repz": 3}]}, "studies[0] (a): unknown key 'repz'"),
            ({"studies": [{"name": "a", "command": "run", "case": "water-forced"}]},
             "studies[0] (a).command"),
            ({"studies": [{"name": "a", "command": "ensemble", "case": "x", "N": [10, 20]}]},
             "studies[0] (a).N"),
            ({"studies": [{"name": "a/b", "command": "ensemble", "case": "x"}]}, "studies[0].name"),
            ({"sigma": -1, "studies": []}, "sigma: expected a number > 0"),
            ({"studies": []}, "studies: expected a non-empty list"),
        ]
        for obj, expect in cases:
            write_json(suite, obj)
            code, _, err = run_nightly("--compare-only", self.old, self.new, "--suite", suite)
            self.assertEqual(code, 2, (obj, err))
            self.one_line(err)
            self.assertIn(suite, err)
            self.assertIn(expect, err)
        with open(suite, "w") as f:
            f.write('{"studies": [\n}\n')
        code, _, err = run_nightly("--compare-only", self.old, self.new, "--suite", suite)
        self.assertEqual(code, 2)
        self.assertIn("suite.json:2: malformed JSON", err)

    def test_bad_options(self):
        for args, expect in ((["--date", "2024-02-30"], "--date"), (["--threads", "0"], "--threads"),
                             (["--frobnicate"], "unknown option '--frobnicate'"),
                             (["--slosh-study", os.path.join(self.tmp, "none")], "--slosh-study")):
            code, _, err = run_nightly(*args, "--root", self.tmp)
            self.assertEqual(code, 2, (args, err))
            self.one_line(err)
            self.assertIn(expect, err)


# A stand-in for slosh-study: copies the fixtures instead of simulating. Environment:
# FAKE_FIXTURES (reports/fixtures), FAKE_LOG (argv lines appended), FAKE_SCALE (multiplies
# every final mean), FAKE_FAIL (a study folder name that exits 2 without output).
FAKE = r'''#!/usr/bin/python3
import json, os, shutil, sys
a = sys.argv[1:]
with open(os.environ["FAKE_LOG"], "a") as f:
    f.write(" ".join(a) + "\n")
if a[0] == "--version":
    print("slosh-study 0.1.0-fake"); sys.exit(0)
if a[0] == "show":
    if a[1] == "no-such-case":
        print("slosh-study: error: unknown case 'no-such-case'", file=sys.stderr); sys.exit(2)
    print("{}"); sys.exit(0)
if a[0] == "report":
    with open(os.path.join(a[1], "report.html"), "w") as f:
        f.write("<html><body>fake report</body></html>")
    sys.exit(0)
out = a[a.index("--out") + 1]
if os.path.basename(out) == os.environ.get("FAKE_FAIL"):
    print("slosh-study: error: --set numerics.N: out of range", file=sys.stderr); sys.exit(2)
src = os.path.join(os.environ["FAKE_FIXTURES"], a[0])
shutil.copytree(src, out, dirs_exist_ok=True)
scale = float(os.environ.get("FAKE_SCALE", "1"))
for root, _, files in os.walk(out):
    for name in files:
        if name in ("convergence.json", "ensemble.json"):
            p = os.path.join(root, name)
            d = json.load(open(p))
            for fin in [lv["final_E_diss_over_dE"] for lv in d.get("levels", [])] + \
                    [d.get("final", {}).get("E_diss_over_dE", {})]:
                if fin.get("mean") is not None:
                    fin["mean"] *= scale
            json.dump(d, open(p, "w"))
'''


class Index(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slosh_test_nightly_", dir=scratch_root())
        self.root = os.path.join(self.tmp, "root")
        self.fake = os.path.join(self.tmp, "slosh-study")
        with open(self.fake, "w") as f:
            f.write(FAKE)
        os.chmod(self.fake, 0o755)
        self.log = os.path.join(self.tmp, "fake.log")
        self.suite = os.path.join(self.tmp, "suite.json")
        write_json(self.suite, {
            "schema": "slosh-nightly.suite/1", "threads": 1,
            "studies": [
                {"name": CONV, "command": "convergence", "case": "water-forced",
                 "N": [10, 20, 40], "reps": 2, "periods": 0.5, "set": ["ensemble.seed=7"]},
                {"name": ENS, "command": "ensemble", "case": "water-coupled", "N": 20, "reps": 2}]})

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def night(self, date, **env):
        e = dict(os.environ, FAKE_FIXTURES=FIXTURES, FAKE_LOG=self.log)
        e.update(env)
        return run_nightly("--suite", self.suite, "--root", self.root, "--date", date,
                           "--slosh-study", self.fake, env=e)

    def links(self, doc):
        return re.findall(r'href="([^"]+)"', doc)

    def test_nights_index_and_links(self):
        code, out, err = self.night("2024-03-01")
        self.assertEqual(code, 0, out + err)
        self.assertIn("no previous night", out)
        code, out, err = self.night("2024-03-02")
        self.assertEqual(code, 0, out + err)
        self.assertIn("16 quantities compared with 2024-03-01", out)
        # Every final mean 20 % up: far beyond 3 std of the fixtures (about 3 %).
        code, out, err = self.night("2024-03-03", FAKE_SCALE="1.2")
        self.assertEqual(code, 1, out + err)
        self.assertEqual(len([l for l in out.splitlines() if l.startswith("MOVED")]), 4, out)
        # A study that does not run: its report is not linked, the night fails.
        code, out, err = self.night("2024-03-04", FAKE_FAIL=ENS)
        self.assertEqual(code, 1, out + err)
        self.assertRegex(out, r"STUDY +study %s: slosh-study exited 2: .*numerics.N" % ENS)

        # The options reached slosh-study.
        with open(self.log) as f:
            calls = f.read().splitlines()
        conv_calls = [c for c in calls if c.startswith("convergence")]
        self.assertEqual(len(conv_calls), 4)
        self.assertEqual(conv_calls[0],
                         "convergence water-forced --N 10,20,40 --reps 2 --periods 0.5 "
                         "--set ensemble.seed=7 --out %s --threads 1 --quiet"
                         % os.path.join(self.root, "2024-03-01", CONV))
        self.assertIn("show water-coupled", calls)

        rec = read_json(os.path.join(self.root, "2024-03-03", "night.json"))
        self.assertEqual(rec["status"], "fail")
        self.assertEqual(rec["previous"], "2024-03-02")
        self.assertEqual(sorted({p["kind"] for p in rec["problems"]}), ["moved"])
        self.assertEqual(len(rec["comparisons"]), 16)
        # The failed night 2024-03-04 compared with 2024-03-03 (the newest before it).
        self.assertEqual(read_json(os.path.join(self.root, "2024-03-04", "night.json"))["previous"],
                         "2024-03-03")

        with open(os.path.join(self.root, "index.html")) as f:
            doc = f.read()
        self.assertTrue(doc.rstrip().endswith("</html>"))
        rows = re.findall(r"<tr><td>(.*?)</tr>", doc, re.S)
        self.assertEqual(len(rows), 4)
        dates = [re.search(r"\d{4}-\d{2}-\d{2}", r).group(0) for r in rows]
        self.assertEqual(dates, ["2024-03-04", "2024-03-03", "2024-03-02", "2024-03-01"])
        status = [re.search(r'class="(pass|fail|incomplete)"', r).group(1) for r in rows]
        self.assertEqual(status, ["fail", "fail", "pass", "pass"])
        links = self.links(doc)
        for href in links:
            self.assertNotIn("://", href)
            self.assertTrue(os.path.isfile(os.path.join(self.root, href)), href)
        for d in ("2024-03-01", "2024-03-02", "2024-03-03"):
            for s in (CONV, ENS):
                self.assertIn("%s/%s/report.html" % (d, s), links)
        self.assertIn("2024-03-04/%s/report.html" % CONV, links)
        self.assertNotIn("2024-03-04/%s/report.html" % ENS, links)
        self.assertIn("2024-03-04/%s.log" % ENS, links)
        self.assertIn("MOVED", rows[1])

    def test_index_only_lists_unfinished_nights(self):
        self.assertEqual(self.night("2024-03-01")[0], 0)
        # A night whose process died: study folders but no night.json.
        make_night(os.path.join(self.root, "2024-03-05"))
        os.remove(os.path.join(self.root, "2024-03-05", CONV, "N10", "members", "0", "run.json"))
        os.makedirs(os.path.join(self.root, "not-a-night"))
        code, out, err = run_nightly("--index-only", "--root", self.root)
        self.assertEqual(code, 0, err)
        with open(os.path.join(self.root, "index.html")) as f:
            doc = f.read()
        rows = re.findall(r"<tr><td>(.*?)</tr>", doc, re.S)
        self.assertEqual(len(rows), 2)
        self.assertIn("2024-03-05", rows[0])
        self.assertIn('class="incomplete"', rows[0])
        self.assertNotIn("not-a-night", doc)
        for href in self.links(doc):
            self.assertTrue(os.path.isfile(os.path.join(self.root, href)), href)
        self.assertNotIn("2024-03-05/night.json", self.links(doc))
        # The next night skips the unfinished one when looking for the previous night.
        code, out, err = self.night("2024-03-06")
        self.assertEqual(code, 0, out + err)
        self.assertIn("compared with 2024-03-01", out)

    def test_case_file_is_relative_to_the_suite(self):
        s = read_json(self.suite)
        s["studies"] = s["studies"][:1]
        s["studies"][0]["case"] = "cases/tank.json"
        write_json(self.suite, s)
        code, out, err = self.night("2024-03-01")
        self.assertEqual(code, 0, out + err)
        with open(self.log) as f:
            calls = f.read().splitlines()
        case = os.path.join(self.tmp, "cases", "tank.json")
        self.assertIn("show %s --set ensemble.seed=7" % case, calls)
        self.assertTrue(any(c.startswith("convergence %s --N" % case) for c in calls), calls)

    def test_bad_case_stops_before_running(self):
        s = read_json(self.suite)
        s["studies"][1]["case"] = "no-such-case"
        write_json(self.suite, s)
        code, out, err = self.night("2024-03-01")
        self.assertEqual(code, 2, out + err)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertIn("study %s: slosh-study: error: unknown case 'no-such-case'" % ENS, err)
        self.assertFalse(os.path.exists(os.path.join(self.root, "2024-03-01")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
