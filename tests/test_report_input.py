#!/usr/bin/python3
"""Tests of the input checks of reports/make_report.py, run by ctest (CMakeLists.txt,
"report_input" block).

Each report folder is a copy of a small committed report (reports/fixtures, or the thinned
reports/validation/water-forced/N12) in a temporary folder, with its JSON changed; no test
runs a simulation. Bad input must exit 2 with one line on stderr naming the file and the key,
and leave the folder as it was (a report.html written before included); valid input exits 0.

    /usr/bin/python3 -B tests/test_report_input.py [TestClass[.test_method] ...]
"""
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

from testlib import FIXTURES, SOURCE, read_json, scratch_root, write_json

SCRIPT = os.path.join(SOURCE, "reports", "make_report.py")
THINNED = os.path.join(SOURCE, "reports", "validation", "water-forced", "N12")
OLD_PAGE = "<!DOCTYPE html>\n<p>the report made before</p>\n"


def snapshot(folder):
    """{relative path: bytes} of every file under folder."""
    out = {}
    for root, _, files in os.walk(folder):
        for f in files:
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, folder)] = fh.read()
    return out


class ReportCase(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="slosh_test_report_input_", dir=scratch_root())

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def folder(self, source, name=None):
        """A copy of source (a report folder) with a report.html written before."""
        d = os.path.join(self.tmp, name or os.path.basename(source))
        shutil.copytree(source, d)
        for root, _, files in os.walk(d):  # only the JSON: no figures of the committed page
            for f in files:
                if not f.endswith(".json"):
                    os.remove(os.path.join(root, f))
        with open(os.path.join(d, "report.html"), "w", encoding="utf-8") as f:
            f.write(OLD_PAGE)
        return d

    def edit(self, path, change):
        """Rewrites the JSON file at path with change(obj) applied (change edits in place)."""
        obj = read_json(path)
        change(obj)
        write_json(path, obj)

    def make_report(self, *dirs):
        env = dict(os.environ, MPLCONFIGDIR=os.path.join(self.tmp, "mpl"))
        r = subprocess.run(["/usr/bin/python3", "-B", SCRIPT] + list(dirs), capture_output=True,
                           text=True, env=env, timeout=120)
        return r.returncode, r.stdout, r.stderr

    def assertRejected(self, dirs, file, key, *fragments):
        """make_report.py on dirs exits 2 with one stderr line naming file and key (None: no
        key), and every folder is left as it was."""
        before = [snapshot(d) for d in dirs]
        rc, out, err = self.make_report(*dirs)
        self.assertEqual(rc, 2, "stdout: %s\nstderr: %s" % (out, err))
        self.assertEqual(err.count("\n"), 1, "one line expected: %r" % err)
        self.assertTrue(err.startswith("make_report.py: %s: %s" % (
            file, "" if key is None else key + ":")), err)
        for fragment in fragments:
            self.assertIn(fragment, err)
        self.assertEqual(out, "")
        for d, b in zip(dirs, before):
            self.assertEqual(snapshot(d), b, "%s was changed" % d)


class Valid(ReportCase):
    """Valid input still gives a page."""

    def test_fixtures(self):
        dirs = [self.folder(os.path.join(FIXTURES, k)) for k in ("run", "ensemble", "convergence")]
        rc, out, err = self.make_report(*dirs)
        self.assertEqual(rc, 0, err)
        for d in dirs:
            with open(os.path.join(d, "report.html"), encoding="utf-8") as f:
                self.assertNotEqual(f.read(), OLD_PAGE)
            self.assertTrue(os.path.isfile(os.path.join(d, "energy.png")), d)

    def test_members_without_series(self):
        # reports/validation keeps its members' run.json without "series" but with the
        # "series_removed" marker; the ensemble.json has the histories.
        d = self.folder(THINNED)
        self.assertNotIn("series", read_json(os.path.join(d, "members", "0", "run.json")))
        rc, _, err = self.make_report(d)
        self.assertEqual(rc, 0, err)
        self.assertTrue(os.path.isfile(os.path.join(d, "dissipation_ensemble.png")))

    def test_run_without_series_but_marker(self):
        d = self.folder(os.path.join(THINNED, "members", "0"), "run")
        rc, _, err = self.make_report(d)
        self.assertEqual(rc, 0, err)
        with open(os.path.join(d, "report.html"), encoding="utf-8") as f:
            page = f.read()
        self.assertIn("series_removed", page)
        self.assertIn("the series of run.json was removed", page)
        self.assertFalse(os.path.exists(os.path.join(d, "energy.png")))

    def test_nulls_where_the_program_writes_them(self):
        # NaN is written as null: in a series, and as an ensemble without a successful member.
        run = self.folder(os.path.join(FIXTURES, "run"))

        def nan_in_series(o):
            o["series"]["F_y"][3] = None
            o["final"]["share_E_N"] = None
            o["balance"].update(passed=None, max_abs_residual_over_dE=None)  # nothing checked
        self.edit(os.path.join(run, "run.json"), nan_in_series)
        ens = self.folder(os.path.join(FIXTURES, "ensemble"))

        def no_statistics(o):
            for k in ("E_diss_over_dE", "F_y", "y_tank", "W_ext_dyn"):
                o[k] = {"mean": None, "std": None}
            o["final"] = {"E_diss_over_dE": {"mean": None, "std": None}}
            o["dE"] = None
        self.edit(os.path.join(ens, "ensemble.json"), no_statistics)
        rc, _, err = self.make_report(run, ens)
        self.assertEqual(rc, 0, err)


class BadRun(ReportCase):
    def setUp(self):
        super().setUp()
        self.d = self.folder(os.path.join(FIXTURES, "run"))
        self.json = os.path.join(self.d, "run.json")

    def test_unknown_schema(self):
        def change(o):
            o["schema"] = "x/9"
            del o["series"]["E_K"]
        self.edit(self.json, change)
        self.assertRejected([self.d], self.json, "schema", '"x/9"', "slosh-study.run/1")

    def test_later_major_version(self):
        self.edit(self.json, lambda o: o.update(schema="slosh-study.run/2"))
        self.assertRejected([self.d], self.json, "schema", "major version 2")

    def test_missing_schema(self):
        self.edit(self.json, lambda o: o.pop("schema"))
        self.assertRejected([self.d], self.json, "schema", "missing")

    def test_short_series_column(self):
        self.edit(self.json, lambda o: o["series"].update(E_K=o["series"]["E_K"][:3]))
        self.assertRejected([self.d], self.json, "series.E_K", "3 values, t has 121")

    def test_series_removed_without_marker(self):
        self.edit(self.json, lambda o: o.pop("series"))
        self.assertRejected([self.d], self.json, "series", "series_removed")

    def test_series_without_time(self):
        self.edit(self.json, lambda o: [o["series"].pop(k) for k in ("t", "t_over_T")])
        self.assertRejected([self.d], self.json, "series", "neither t nor t_over_T")

    def test_non_finite_number(self):
        self.edit(self.json, lambda o: o["series"]["F_y"].__setitem__(5, float("nan")))
        self.assertRejected([self.d], self.json, r"series.F_y[5]", "nan")

    def test_string_in_series(self):
        self.edit(self.json, lambda o: o["series"]["E_diss"].__setitem__(0, "0.1"))
        self.assertRejected([self.d], self.json, r"series.E_diss[0]", "a string")

    def test_wrong_type(self):
        self.edit(self.json, lambda o: o["balance"].update(passed="yes"))
        self.assertRejected([self.d], self.json, "balance.passed", "true, false or null")

    def test_not_an_object(self):
        write_json(self.json, [1, 2])
        self.assertRejected([self.d], self.json, None, "a JSON object is expected")

    def test_checked_before_any_dir_is_written(self):
        # A good DIR before the bad one is not written either.
        good = self.folder(os.path.join(FIXTURES, "ensemble"))
        self.edit(self.json, lambda o: o["series"].update(F_y=o["series"]["F_y"][1:]))
        self.assertRejected([good, self.d], self.json, "series.F_y", "120 values, t has 121")


class Unwritable(ReportCase):
    """A folder the report cannot be written into: one line, exit 2, no traceback."""

    def setUp(self):
        super().setUp()
        self.d = self.folder(os.path.join(FIXTURES, "run"))

    def run_one_line(self, *fragments):
        rc, out, err = self.make_report(self.d)
        self.assertEqual(rc, 2, "stdout: %s\nstderr: %s" % (out, err))
        self.assertEqual(err.count("\n"), 1, "one line expected: %r" % err)
        self.assertNotIn("Traceback", err)
        for fragment in fragments:
            self.assertIn(fragment, err)

    @unittest.skipIf(os.geteuid() == 0, "root writes into a read-only folder")
    def test_read_only_folder(self):
        before = snapshot(self.d)
        os.chmod(self.d, 0o555)
        try:
            self.run_one_line("not writable", self.d)
        finally:
            os.chmod(self.d, 0o755)
        self.assertEqual(snapshot(self.d), before)

    def test_page_path_taken_by_a_folder(self):
        os.remove(os.path.join(self.d, "report.html"))
        os.mkdir(os.path.join(self.d, "report.html"))
        self.run_one_line("cannot write the report", "report.html")


class BadEnsemble(ReportCase):
    def setUp(self):
        super().setUp()
        self.d = self.folder(os.path.join(FIXTURES, "ensemble"))
        self.json = os.path.join(self.d, "ensemble.json")

    def test_history_off_the_grid(self):
        self.edit(self.json, lambda o: o["F_y"].update(std=o["F_y"]["std"][:-1]))
        self.assertRejected([self.d], self.json, "F_y.std", "120 values, t_over_T has 121")

    def test_missing_history(self):
        self.edit(self.json, lambda o: o.pop("W_ext_dyn"))
        self.assertRejected([self.d], self.json, "W_ext_dyn", "missing")

    def test_missing_final(self):
        self.edit(self.json, lambda o: o["final"].pop("E_diss_over_dE"))
        self.assertRejected([self.d], self.json, "final.E_diss_over_dE", "missing")

    def test_members_and_reps(self):
        self.edit(self.json, lambda o: o.update(reps=3))
        self.assertRejected([self.d], self.json, "seeds", "2 entries, reps is 3")

    def test_bad_member(self):
        member = os.path.join(self.d, "members", "1", "run.json")
        self.edit(member, lambda o: o["series"].update(y_tank=o["series"]["y_tank"] + [0.0]))
        self.assertRejected([self.d], member, "series.y_tank", "122 values, t has 121")


class BadConvergence(ReportCase):
    def setUp(self):
        super().setUp()
        self.d = self.folder(os.path.join(FIXTURES, "convergence"))
        self.json = os.path.join(self.d, "convergence.json")

    def test_schema_only(self):
        write_json(self.json, {"schema": "slosh-study.convergence/1"})
        self.assertRejected([self.d], self.json, "levels", "missing")

    def test_missing_level_folder(self):
        shutil.rmtree(os.path.join(self.d, "N20"))
        self.assertRejected([self.d], self.json, "levels[1].path",
                            "N20/ensemble.json does not exist")

    def test_level_of_another_N(self):
        self.edit(os.path.join(self.d, "N40", "ensemble.json"), lambda o: o.update(N=41))
        self.assertRejected([self.d], self.json, "levels[2].N", "N40/ensemble.json has N 41")

    def test_levels_and_N_list(self):
        self.edit(self.json, lambda o: o.update(N=[10, 20]))
        self.assertRejected([self.d], self.json, "levels", "the N list is 10, 20")

    def test_missing_order(self):
        self.edit(self.json, lambda o: o.pop("observed_order"))
        self.assertRejected([self.d], self.json, "observed_order", "missing")

    def test_member_without_series_and_marker(self):
        # A thinned member needs the "series_removed" marker.
        d = self.folder(THINNED, "thinned")
        member = os.path.join(d, "members", "2", "run.json")
        self.edit(member, lambda o: o.pop("series_removed"))
        self.assertRejected([d], member, "series", "series_removed")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:], verbosity=2)
