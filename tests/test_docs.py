#!/usr/bin/python3
"""Tests of README.md and the manual in docs/, run by ctest (CMakeLists.txt, "docs" block).

Links   every relative link of README.md and docs/*.md names an existing file (and, with
        #anchor, a heading of it), and every repository path they name in code
        (`docs/...`, `harness/...`, ...) exists.
Rules   README.md has at most 250 lines and opens with the two commands; every page of
        docs/ opens with its title and a paragraph of what it covers; no page names a commit
        hash or a "before the fix" history.
Cases   docs/cases.md is exactly what `slosh-study show --schema` prints, and --schema with a
        CASE is bad input (exit 2, one line).
Output  a tiny coupled run (with VTK), a run that fails its balance check and a tiny
        convergence study: every key they write in run.json, ensemble.json and
        convergence.json, every CSV column and every VTK field is in docs/output.md, and
        every key docs/output.md lists is written by one of them. About 10 s.

    SLOSH_STUDY_EXE=build/slosh-study /usr/bin/python3 tests/test_docs.py [Links|Rules|Cases|Output]
"""
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.environ.get("SLOSH_STUDY_EXE", os.path.join(SOURCE, "build", "slosh-study"))
README = os.path.join(SOURCE, "README.md")
PAGES = sorted(glob.glob(os.path.join(SOURCE, "docs", "*.md")))
TOP_FOLDERS = ("docs", "solver", "harness", "studies", "reports", "tests", "bench")
FIRST_COMMANDS = ["./setup.sh && build/slosh-study convergence",
                  "ctest --test-dir build -LE long --output-on-failure"]


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def without_code_blocks(text):
    """The text with fenced code blocks blanked (links there are not links)."""
    return re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip()).lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    seen, out = {}, set()
    for line in without_code_blocks(read(path)).splitlines():
        m = re.match(r"#{1,6}\s+(.*)", line)
        if not m:
            continue
        s = slug(m.group(1))
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else "%s-%d" % (s, n))
    return out


class Links(unittest.TestCase):
    def test_relative_links_exist(self):
        checked = 0
        for page in [README] + PAGES:
            text = without_code_blocks(read(page))
            for target in re.findall(r"\]\(([^)\s]+)\)", text):
                if re.match(r"[a-z]+:", target):
                    continue  # http:, https:, mailto:
                checked += 1
                with self.subTest(page=os.path.relpath(page, SOURCE), target=target):
                    path, _, anchor = target.partition("#")
                    full = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path \
                        else page
                    self.assertTrue(os.path.exists(full), "no such file")
                    self.assertTrue(full.startswith(SOURCE + os.sep), "outside the repository")
                    if anchor and full.endswith(".md"):
                        self.assertIn(anchor, anchors(full), "no such heading")
        self.assertGreater(checked, 10)

    def test_paths_named_in_code_exist(self):
        checked = 0
        for page in [README] + PAGES:
            for span in re.findall(r"`([^`\n]+)`", read(page)):
                for token in span.split():
                    token = token.rstrip(".,;:)")
                    if not re.fullmatch(r"(%s)/[\w./-]*" % "|".join(TOP_FOLDERS), token):
                        continue
                    checked += 1
                    with self.subTest(page=os.path.relpath(page, SOURCE), path=token):
                        self.assertTrue(os.path.exists(os.path.join(SOURCE, token)))
        self.assertGreater(checked, 10)

    def test_readme_names_the_manual(self):
        text = read(README)
        for page in PAGES:
            self.assertIn("docs/" + os.path.basename(page), text)


class Rules(unittest.TestCase):
    def test_readme_is_short_and_opens_with_the_commands(self):
        text = read(README)
        self.assertLessEqual(len(text.splitlines()), 250)
        blocks = re.findall(r"^```\w*\n(.*?)^```", text, flags=re.S | re.M)
        self.assertEqual([b.strip() for b in blocks[:2]], FIRST_COMMANDS)

    def test_pages_open_with_title_and_paragraph(self):
        for page in PAGES:
            with self.subTest(page=os.path.basename(page)):
                lines = read(page).splitlines()
                self.assertRegex(lines[0], r"^# \S")
                self.assertEqual(lines[1], "")
                self.assertRegex(lines[2], r"^[A-Za-z`*]", "a paragraph, not a list or table")

    def test_table_rows_have_the_header_cells(self):
        """A '|' in a cell must be escaped, or GitHub splits the cell (code spans too)."""
        for page in [README] + PAGES:
            header = None
            for number, line in enumerate(without_code_blocks(read(page)).splitlines(), 1):
                if not line.startswith("|"):
                    header = None
                    continue
                cells = len(re.findall(r"(?<!\\)\|", line))
                if header is None:
                    header = cells
                with self.subTest(page=os.path.relpath(page, SOURCE), line=number):
                    self.assertEqual(cells, header, line)

    def test_no_commit_hashes_or_histories(self):
        commit = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
        for page in [README] + PAGES:
            text = read(page)
            with self.subTest(page=os.path.relpath(page, SOURCE)):
                self.assertEqual(commit.findall(text), [])
                self.assertNotIn("before the fix", text.lower())


class Cases(unittest.TestCase):
    def test_cases_md_is_the_generated_text(self):
        r = subprocess.run([EXE, "show", "--schema"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(read(os.path.join(SOURCE, "docs", "cases.md")), r.stdout,
                         "docs/cases.md is stale: slosh-study show --schema > docs/cases.md")

    def test_schema_with_a_case_is_bad_input(self):
        for args in (["water-forced"], ["--set", "numerics.N=20"]):
            r = subprocess.run([EXE, "show", "--schema"] + args, capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("--schema", r.stderr)
            self.assertEqual(r.stdout, "")


def documented(section):
    """Backticked first cells of the tables under '## section' of docs/output.md."""
    text = read(os.path.join(SOURCE, "docs", "output.md"))
    m = re.search(r"^## %s\n(.*?)(?=^## |\Z)" % re.escape(section), text, flags=re.S | re.M)
    if not m:
        raise AssertionError("docs/output.md has no section '## %s'" % section)
    return set(re.findall(r"^\| `([^`]+)` \|", m.group(1), flags=re.M))


def key_paths(obj, prefix="", leaves=("case", "series")):
    """Every key path of a report: objects are entered, arrays of objects as 'key[]'."""
    out = set()
    for k, v in obj.items():
        path = prefix + k
        out.add(path)
        if path in leaves:
            continue
        if isinstance(v, dict):
            out |= key_paths(v, path + ".", leaves)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for x in v:
                out |= key_paths(x, path + "[].", leaves)
    return out


def leaf_paths(paths):
    return {p for p in paths if not any(q.startswith((p + ".", p + "[].")) for q in paths)}


class Output(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        scratch = os.environ.get("SLOSH_TEST_TMP")
        if scratch:
            os.makedirs(scratch, exist_ok=True)
        cls.tmp = tempfile.mkdtemp(prefix="slosh_test_docs_", dir=scratch or None)
        tiny = ["--N", "6", "--periods", "0.04", "--threads", "1", "--quiet"]

        def study(*args):
            return subprocess.run([EXE] + list(args), capture_output=True, text=True,
                                  timeout=240).returncode

        cls.codes = {
            "coupled": study("run", "water-coupled", *tiny, "--vtk-every", "0.02",
                             "--out", os.path.join(cls.tmp, "coupled")),
            "failed": study("run", "water-forced", *tiny, "--set", "balance.tolerance=1e-300",
                            "--out", os.path.join(cls.tmp, "failed")),
            "convergence": study("convergence", "water-forced", "--N", "6,7,8", "--reps", "2",
                                 *tiny[2:], "--out", os.path.join(cls.tmp, "conv")),
        }
        cls.runs = [os.path.join(cls.tmp, "coupled", "run.json"),
                    os.path.join(cls.tmp, "failed", "run.json")] + \
            glob.glob(os.path.join(cls.tmp, "conv", "N*", "members", "*", "run.json"))
        cls.ensembles = glob.glob(os.path.join(cls.tmp, "conv", "N*", "ensemble.json"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_the_runs_ran(self):
        self.assertEqual(self.codes, {"coupled": 0, "failed": 3, "convergence": 0})
        self.assertEqual(len(self.runs), 2 + 6)
        self.assertEqual(len(self.ensembles), 3)

    def check(self, section, reports):
        docs = documented(section)
        written = set()
        for path in reports:
            written |= key_paths(json.loads(read(path)))
        self.assertEqual(sorted(leaf_paths(written) - docs), [],
                         "written but not in docs/output.md, '## %s'" % section)
        self.assertEqual(sorted(docs - written), [],
                         "in docs/output.md, '## %s', but not written" % section)

    def test_run_json(self):
        self.check("run.json", self.runs)

    def test_ensemble_json(self):
        self.check("ensemble.json", self.ensembles)

    def test_convergence_json(self):
        self.check("convergence.json", [os.path.join(self.tmp, "conv", "convergence.json")])

    def test_series_columns(self):
        docs = documented("series.csv")
        header = set()
        for path in self.runs:
            run = json.loads(read(path))
            csv = read(os.path.join(os.path.dirname(path), "series.csv")).splitlines()[0]
            self.assertEqual(set(csv.split(",")), set(run["series"]))
            header |= set(csv.split(","))
        self.assertEqual(sorted(header - docs), [])
        self.assertEqual(sorted(docs - header), [])

    def test_tank_motion_and_vtk(self):
        run_dir = os.path.join(self.tmp, "coupled")
        csv = read(os.path.join(run_dir, "tank_motion.csv")).splitlines()[0]
        self.assertEqual(set(csv.split(",")), documented("tank_motion.csv"))
        vtu = sorted(glob.glob(os.path.join(run_dir, "vtk", "*.vtu")))
        self.assertEqual(len(vtu), 3)  # t = 0, 0.02 T, 0.04 T
        self.assertTrue(os.path.isfile(os.path.join(run_dir, "vtk", "run.pvd")))
        point_data = re.search(r"<PointData>(.*?)</PointData>", read(vtu[0]), flags=re.S)
        fields = set(re.findall(r'Name="([^"]+)"', point_data.group(1)))
        self.assertGreater(len(fields), 5)
        self.assertEqual(sorted(fields ^ documented("VTK snapshots")), [])


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:], verbosity=2)
