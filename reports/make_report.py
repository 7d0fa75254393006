#!/usr/bin/python3
"""Plots and an HTML page from existing slosh-study JSON reports (no simulation).

Usage: make_report.py DIR [DIR...]

Each DIR is one of (see INTERFACE.md, "Reports"):
  a convergence dir  convergence.json, ensembles under levels[].path (e.g. N50/ensemble.json),
                     each with members/<k>/run.json
  an ensemble dir    ensemble.json and members/*/run.json (paths listed in "members")
  a run dir          run.json
and the report goes into that DIR: report.html beside its PNG figures (8 x 4.5 in at
100 dpi, i.e. 800 x 450 pixels). The page refers to its figures and to the JSON files
by relative paths only, so the folder can be moved or served as it is.

Figures (each one is skipped, with a note on the page, when its data are absent):
  energy.png               energy components E_V, E_V_turb, E_N, E_diss over dE against
                           t/T, with y_tank on a second axis (paper Figs. 4, 7, 9 left);
                           for an ensemble the member mean, for a convergence study the
                           finest level
  dissipation_ensemble.png ensemble mean +- std of E_diss/dE per N (Figs. 7, 9 right)
  force_filtered.png       ensemble-mean F_y per N, low-pass filtered, with the rigid-body force
                           M (g + a_tank) for reference (Fig. 10); a note when the output
                           rate is below twice the acoustic mode c0/(4H) of the liquid column
                           (the series' F_y is the mean over each output interval)
  force_raw.png            the same, unfiltered (linked from the page)
  work.png                 W_ext_dyn/dE against E_diss/dE (Fig. 11)
  tank_position.png        y_tank mean +- std per N, coupled cases only (Fig. 12)
  convergence.png          |phi_N - phi_ext| against N (log-log) with the observed order
                           (without a Richardson value: the differences between successive
                           levels with their standard errors, beside slopes of order 1 and
                           2), and phi against N with the Richardson value and the GCI band
and a table of final values, balance residuals, wall times and throughput. The page opens
with a summary (the result: final values, observed order, Richardson value and GCI; the
energy balance; the cost) and a description of what was simulated, taken from the case in
the reports; every figure has a paragraph on what it shows and how to read it.

F_y filter: the JSON's filtered series are used when present (ensemble.json
"F_y_filtered_mean" or "F_y_filtered": {"mean"}; run.json series "F_y_filtered"); otherwise
F_y is filtered here with a 4th-order Butterworth low-pass at fc = 7.7 f0 (the paper's
50 Hz for f0 = 6.51 Hz), designed and applied exactly as harness/butterworth.cpp does
(bilinear transform with pre-warping, zero-phase forward-backward pass). Series on an
uneven time grid are resampled to uniform spacing first.

Input checks, on every DIR before anything is written (so that bad input leaves an existing
report.html and its figures as they were): each JSON carries its schema, "slosh-study.run/1",
"slosh-study.ensemble/1" or "slosh-study.convergence/1" (a minor version 1.k is read as 1), and
every key this script knows has its type where present (numbers finite, or null where
slosh-study writes null for NaN). A run.json has a series whose columns all have the length of
t (of t_over_T without t), or instead the "series_removed" marker of studies/validation/run
--collect (a run dir's page then skips the time-series figures, with a note; an ensemble has
the histories). An ensemble.json has N, reps, seeds and members (reps of each), the t_over_T
grid, the mean and std (lists on that grid, or null) of E_diss_over_dE, F_y, y_tank and
W_ext_dyn, and final.E_diss_over_dE; its members' run.json are checked too. A convergence.json
has levels, one per entry of its N list, each with N, final_E_diss_over_dE and a path to an
existing ensemble.json of that N (checked with its members), observed_order, richardson.value
and gci.
A failed check exits 2 with one line naming the file and the key, e.g.
  make_report.py: DIR/run.json: series.E_K: 3 values, t has 41

Exit codes: 0 done; 2 bad input (no DIR, a DIR without report JSON, malformed JSON, a failed
input check); 3 matplotlib or numpy cannot be imported by this interpreter.
Run with /usr/bin/python3 (Debian's python3-matplotlib, python3-numpy). MPLCONFIGDIR is
pointed at a temporary folder when unset, so nothing is written to the home directory.
"""

import glob
import html
import json
import math
import os
import shutil
import sys
import tempfile
import warnings

PROG = "make_report.py"
FIG_SIZE = (8.0, 4.5)  # inches
FIG_DPI = 100
FC_OVER_F0 = 7.7  # paper: f_cut = 7.7 f0 = 50 Hz
DEFAULT_F0 = 6.51

np = None  # numpy, imported in main()
plt = None  # matplotlib.pyplot, imported in main()


class InputFailure(Exception):
    """Bad input: exit code 2 with a one-line message."""


# --------------------------------------------------------------------------------------
# Butterworth low-pass, mirroring harness/butterworth.cpp (pure Python: no numpy needed).
# --------------------------------------------------------------------------------------

def butterworth_sections(fs_hz, fc_hz, order=4):
    """Second-order sections (b0, b1, b2, a1, a2) of the digital Butterworth low-pass."""
    if not (math.isfinite(fs_hz) and fs_hz > 0):
        raise ValueError("butterworth: sampling frequency must be > 0, got %r" % fs_hz)
    if not (math.isfinite(fc_hz) and 0 < fc_hz < 0.5 * fs_hz):
        raise ValueError("butterworth: cutoff must satisfy 0 < fc < fs/2 = %g, got %g"
                         % (0.5 * fs_hz, fc_hz))
    if not (1 <= order <= 32):
        raise ValueError("butterworth: order must be in [1, 32], got %r" % order)
    K = 2.0 * fs_hz
    Wc = K * math.tan(math.pi * fc_hz / fs_hz)  # pre-warped analog cutoff
    Wc2, K2 = Wc * Wc, K * K
    sections = []
    for k in range(1, order // 2 + 1):
        theta = (2.0 * k - 1.0) * math.pi / (2.0 * order)
        aK = 2.0 * math.sin(theta) * Wc * K
        a0 = K2 + aK + Wc2
        sections.append((Wc2 / a0, 2.0 * Wc2 / a0, Wc2 / a0,
                         (2.0 * Wc2 - 2.0 * K2) / a0, (K2 - aK + Wc2) / a0))
    if order % 2 == 1:
        a0 = K + Wc
        sections.append((Wc / a0, Wc / a0, 0.0, (Wc - K) / a0, 0.0))
    return sections


def butterworth_gain(f_hz, fs_hz, fc_hz, order=4):
    """|H(exp(j 2 pi f / fs))| of the single-pass digital filter."""
    w = 2.0 * math.pi * f_hz / fs_hz
    z1 = complex(math.cos(w), -math.sin(w))
    z2 = z1 * z1
    g = 1.0
    for b0, b1, b2, a1, a2 in butterworth_sections(fs_hz, fc_hz, order):
        g *= abs((b0 + b1 * z1 + b2 * z2) / (1.0 + a1 * z1 + a2 * z2))
    return g


def _cascade_pass(sections, v):
    """One causal pass (transposed direct form II), from the steady state of v[0]."""
    if not v:
        return v
    states = []
    c = v[0]
    for b0, b1, b2, a1, a2 in sections:
        y = (b0 + b1 + b2) / (1.0 + a1 + a2) * c
        states.append([y - b0 * c, b2 * c - a2 * y])
        c = y
    out = []
    for x in v:
        for (b0, b1, b2, a1, a2), s in zip(sections, states):
            y = b0 * x + s[0]
            s[0] = b1 * x - a1 * y + s[1]
            s[1] = b2 * x - a2 * y
            x = y
        out.append(x)
    return out


def butterworth_lowpass(x, fs_hz, fc_hz, order=4, zero_phase=True):
    """Filters the uniformly sampled list x; see harness/butterworth.hpp."""
    sections = butterworth_sections(fs_hz, fc_hz, order)
    x = [float(v) for v in x]
    if not x:
        return []
    if not zero_phase:
        return _cascade_pass(sections, x)
    n = len(x)
    want = max(int(math.ceil(6.0 * fs_hz / fc_hz)), 3 * (2 * len(sections) + 1))
    pad = min(want, n - 1)
    v = [2.0 * x[0] - x[i] for i in range(pad, 0, -1)] + x + \
        [2.0 * x[n - 1] - x[n - 1 - i] for i in range(1, pad + 1)]
    v = _cascade_pass(sections, v)[::-1]
    v = _cascade_pass(sections, v)[::-1]
    return v[pad:pad + n]


# --------------------------------------------------------------------------------------
# Reading the reports
# --------------------------------------------------------------------------------------

_LOADED = {}  # abspath -> parsed JSON: validate_dir() reads each file once, the report reuses it


def load_json(path):
    key = os.path.abspath(path)
    if key not in _LOADED:
        _LOADED[key] = _read_json(path)
    return _LOADED[key]


def _read_json(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise InputFailure("%s:%d: malformed JSON: %s" % (path, e.lineno, e.msg))
    except UnicodeDecodeError as e:
        raise InputFailure("%s: not UTF-8 text: %s" % (path, e))
    except OSError as e:
        raise InputFailure("%s: cannot read: %s" % (path, e.strerror or e))


def get(d, *keys, default=None):
    """Nested lookup tolerant of missing keys, wrong types and nulls."""
    for k in keys:
        if isinstance(d, dict) and k in d:
            d = d[k]
        elif isinstance(d, list) and isinstance(k, int) and -len(d) <= k < len(d):
            d = d[k]
        else:
            return default
    return default if d is None else d


def num(v):
    """A finite-or-nan float, or None for anything that is not a number."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v)


def arr(v):
    """A numeric list as a float array (nulls become nan), or None."""
    if not isinstance(v, list) or not v:
        return None
    out = []
    for e in v:
        f = num(e)
        out.append(float("nan") if f is None else f)
    return np.asarray(out, dtype=float)


def detect_kind(d):
    for kind, name in (("convergence", "convergence.json"), ("ensemble", "ensemble.json"),
                       ("run", "run.json")):
        if os.path.isfile(os.path.join(d, name)):
            return kind
    return None


class Run:
    def __init__(self, path, data, rel):
        self.path = path  # file path
        self.rel = rel  # path relative to the report dir
        self.data = data if isinstance(data, dict) else {}

    def series(self, key):
        return arr(get(self.data, "series", key))

    @property
    def removed(self):
        """The "series_removed" marker of a run.json whose series was left out, else None."""
        m = self.data.get("series_removed")
        return m if get(self.data, "series") is None and isinstance(m, str) else None

    def lacks(self, what):
        """Why a figure of this run is not drawn: `what`, or that the series was removed."""
        return "the series of run.json was removed (see the notes)" if self.removed else what

    def t_over_T(self):
        t = self.series("t_over_T")
        if t is None:
            t_abs, f0 = self.series("t"), case_f0(get(self.data, "case"))
            if t_abs is not None:
                t = t_abs * f0
        return t

    @property
    def dE(self):
        v = num(get(self.data, "dE"))
        return v if v is not None and v != 0 and math.isfinite(v) else None


class Ensemble:
    def __init__(self, path, data, rel_dir, report_dir, notes):
        self.path = path
        self.rel_dir = rel_dir  # the ensemble's dir relative to the report dir ("" = itself)
        self.data = data if isinstance(data, dict) else {}
        self.dir = os.path.dirname(path)
        self.members = []
        for f in member_files(self.dir, get(self.data, "members")):
            if not os.path.isfile(f):
                notes.append("member report %s is missing" % os.path.relpath(f, report_dir))
                continue
            self.members.append(Run(f, load_json(f), os.path.relpath(f, report_dir)))

    @property
    def N(self):
        n = num(get(self.data, "N"))
        if n is None and self.members:
            n = num(get(self.members[0].data, "N"))
        return n

    def stat(self, key):
        """(mean, std) arrays on the ensemble's t_over_T grid, or (None, None)."""
        return arr(get(self.data, key, "mean")), arr(get(self.data, key, "std"))

    def grid(self):
        g = arr(get(self.data, "t_over_T"))
        if g is None and self.members:
            g = self.members[0].t_over_T()
        return g

    @property
    def dE(self):
        v = num(get(self.data, "dE"))
        if v is not None and v != 0 and math.isfinite(v):
            return v
        vals = [m.dE for m in self.members if m.dE is not None]
        return float(np.mean(vals)) if vals else None

    def member_mean(self, key, grid):
        """Mean over the members of series `key` interpolated onto grid, or None."""
        rows = []
        for m in self.members:
            t, y = m.t_over_T(), m.series(key)
            if t is None or y is None or len(t) != len(y) or len(t) < 2:
                continue
            rows.append(np.interp(grid, t, y, left=np.nan, right=np.nan))
        return np.nanmean(np.vstack(rows), axis=0) if rows else None


def case_of(*objs):
    for o in objs:
        c = get(o, "case")
        if isinstance(c, dict):
            return c
    return {}


def case_f0(case):
    f0 = num(get(case, "motion", "f"))
    return f0 if f0 and f0 > 0 and math.isfinite(f0) else DEFAULT_F0


# --------------------------------------------------------------------------------------
# Validating the input: every report JSON of a DIR is checked before anything is written
# --------------------------------------------------------------------------------------
#
# The rules are those of the docstring ("Input checks"); the schemas and types are those
# slosh-study writes (harness/run_report.cpp, ensemble.cpp, convergence_study.cpp: a NaN or
# infinite number is written as null). A key a check does not require may be absent or null.

SCHEMA_FAMILIES = {"run.json": "slosh-study.run", "ensemble.json": "slosh-study.ensemble",
                   "convergence.json": "slosh-study.convergence"}
SCHEMA_MAJORS = (1,)  # the major versions slosh-study has written; "1.k" is read as 1
STAT_KEYS = ("E_diss_over_dE", "F_y", "y_tank", "W_ext_dyn")  # ensemble.json histories


def _what(v):
    """How a JSON value is named in a message."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return repr(v) if not math.isfinite(v) else "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    return "an object"


def _is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


# name -> (test, what is expected)
TYPES = {
    "num": (_is_num, "a finite number"),
    "num?": (lambda v: v is None or _is_num(v), "a finite number or null"),
    "int": (_is_int, "an integer"),
    "int?": (lambda v: v is None or _is_int(v), "an integer or null"),
    "str": (lambda v: isinstance(v, str), "a string"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
    "bool?": (lambda v: v is None or isinstance(v, bool), "true, false or null"),
    "obj": (lambda v: isinstance(v, dict), "an object"),
    "list": (lambda v: isinstance(v, list), "a list"),
}


class Checker:
    """Checks of one JSON file; messages name the file and the key."""

    def __init__(self, path):
        self.path = path

    def fail(self, key, what):
        raise InputFailure("%s: %s: %s" % (self.path, key, what))

    def field(self, d, key, label, kind, required=False):
        """d[key] checked against TYPES[kind]; None when absent (or null and not required)."""
        full = label + key if label else key
        if not isinstance(d, dict) or key not in d or (d[key] is None and not required):
            if required:
                self.fail(full, "missing (%s expected)" % TYPES[kind][1])
            return None
        v = d[key]
        test, expected = TYPES[kind]
        if not test(v):
            self.fail(full, "%s, expected %s" % (_what(v), expected))
        return v

    def fields(self, d, label, spec, required=False):
        for kind, keys in spec.items():
            for k in keys.split():
                self.field(d, k, label, kind, required)

    def num_list(self, v, label, n=None, of="t", nulls=True):
        """A list of finite numbers (and nulls where allowed), of length n when given."""
        if not isinstance(v, list):
            self.fail(label, "%s, expected a list of numbers" % _what(v))
        for i, e in enumerate(v):
            if not (_is_num(e) or (nulls and e is None)):
                self.fail("%s[%d]" % (label, i), "%s, expected %s" % (
                    _what(e), "a finite number or null" if nulls else "a finite number"))
        if n is not None and len(v) != n:
            self.fail(label, "%d values, %s has %d" % (len(v), of, n))
        return v

    def int_list(self, v, label):
        if not isinstance(v, list):
            self.fail(label, "%s, expected a list of integers" % _what(v))
        for i, e in enumerate(v):
            if not _is_int(e):
                self.fail("%s[%d]" % (label, i), "%s, expected an integer" % _what(e))
        return v

    def schema(self, d, name):
        family = SCHEMA_FAMILIES[name]
        want = '"%s/%d"' % (family, SCHEMA_MAJORS[-1])
        if "schema" not in d:
            self.fail("schema", "missing, expected %s" % want)
        s = d["schema"]
        if not isinstance(s, str):
            self.fail("schema", "%s, expected %s" % (_what(s), want))
        fam, _, ver = s.partition("/")
        major = ver.split(".")[0]
        if fam != family or not major.isdigit() or not all(p.isdigit() for p in ver.split(".")):
            self.fail("schema", "%s, expected %s" % (json.dumps(s), want))
        if int(major) not in SCHEMA_MAJORS:
            self.fail("schema", "%s: major version %s is not one this script reads (%s)" % (
                json.dumps(s), major, ", ".join("%s/%d" % (family, m) for m in SCHEMA_MAJORS)))


def _top_object(path):
    d = load_json(path)
    if not isinstance(d, dict):
        raise InputFailure("%s: a JSON object is expected at the top level" % path)
    return d


def _check_order(c, d, key, required):
    o = c.field(d, key, "", "obj", required)
    if o is not None:
        c.field(o, "p", key + ".", "num?", True)
        c.fields(o, key + ".", {"str": "status method"}, True)
        c.fields(o, key + ".", {"str": "reason quantity",
                                "num?": "r21 r32 eps21 eps32 e_a21 e_ext21"})
        if o.get("N_used") is not None:
            c.num_list(o["N_used"], key + ".N_used", nulls=False)


def validate_run(path):
    """A run.json (a run dir's or an ensemble member's)."""
    c, d = Checker(path), _top_object(path)
    c.schema(d, "run.json")
    c.fields(d, "", {"int": "N seed particles steps threads exit_code peak_rss_bytes",
                     "int?": "fail_step",
                     "num?": "dr h t_reached wall_seconds particle_steps_per_second "
                             "acoustic_throughput bytes_per_particle dE T M fail_time",
                     "str": "version status message error case_hash series_removed",
                     "obj": "case balance final time_step", "list": "segments"})
    bal = d.get("balance")
    c.fields(bal, "balance.", {"int": "checked_steps", "int?": "fail_step",
                               "num?": "max_abs_residual_over_dE tolerance fail_time",
                               "bool?": "passed"})  # null: no step was checked
    c.fields(d.get("final"), "final.", {
        "num?": "t_over_T E_diss_over_dE share_E_V share_E_V_turb share_E_N"})
    s = d.get("series")
    if s is None:
        if isinstance(d.get("series_removed"), str):
            return  # thinned by studies/validation/run --collect: the histories are elsewhere
        c.fail("series", "missing (and no \"series_removed\" marker says why)")
    if not isinstance(s, dict):
        c.fail("series", "%s, expected an object of equal-length columns" % _what(s))
    ref = "t" if s.get("t") is not None else "t_over_T" if s.get("t_over_T") is not None else None
    if ref is None:
        c.fail("series", "has neither t nor t_over_T")
    n = len(c.num_list(s[ref], "series." + ref))
    for k, v in s.items():
        if v is not None and k != ref:
            c.num_list(v, "series." + k, n, ref)


def member_files(ens_dir, members):
    """The run.json paths of an ensemble's members (listed, else members/*/run.json)."""
    if isinstance(members, list) and members:
        cand = [os.path.join(ens_dir, p) for p in members if isinstance(p, str)]
    else:
        cand = sorted(glob.glob(os.path.join(ens_dir, "members", "*", "run.json")))
    return [p if p.endswith(".json") else os.path.join(p, "run.json") for p in cand]


def level_file(conv_dir, rel):
    """The ensemble.json of a convergence level whose path is rel (a folder or the file)."""
    p = os.path.join(conv_dir, rel)
    return p if p.endswith(".json") else os.path.join(p, "ensemble.json")


def validate_ensemble(path):
    """An ensemble.json and the members it lists that exist (a missing one is noted on the
    page: slosh-study lists a member whose run.json it could not read)."""
    c, d = Checker(path), _top_object(path)
    c.schema(d, "ensemble.json")
    c.fields(d, "", {"int": "N reps", "list": "seeds members t_over_T", "obj": "final"}, True)
    c.fields(d, "", {"int": "members_in_statistics threads mpi_ranks exit_code",
                     "int?": "particles",
                     "num?": "dE T max_abs_residual_over_dE wall_seconds members_wall_seconds",
                     "str": "version status", "obj": "case F_y_filtered",
                     "list": "notes member_status excluded_members F_y_filtered_mean"})
    reps = d["reps"]
    c.int_list(d["seeds"], "seeds")
    for i, m in enumerate(d["members"]):
        if not isinstance(m, str):
            c.fail("members[%d]" % i, "%s, expected a path" % _what(m))
    for key in ("seeds", "members"):
        if len(d[key]) != reps:
            c.fail(key, "%d entries, reps is %d" % (len(d[key]), reps))
    n = len(c.num_list(d["t_over_T"], "t_over_T", nulls=False))
    for key in STAT_KEYS:
        st = c.field(d, key, "", "obj", True)
        for part in ("mean", "std"):
            if part not in st:
                c.fail("%s.%s" % (key, part), "missing (a list on the t_over_T grid, or null)")
            if st[part] is not None:
                c.num_list(st[part], "%s.%s" % (key, part), n, "t_over_T")
    ff = d.get("F_y_filtered")
    if ff is not None:
        for part in ("mean", "std"):
            if ff.get(part) is not None:
                c.num_list(ff[part], "F_y_filtered." + part, n, "t_over_T")
        c.fields(ff, "F_y_filtered.", {"num?": "fc_hz fs_hz", "int": "order", "bool": "zero_phase"})
    if d.get("F_y_filtered_mean") is not None:
        c.num_list(d["F_y_filtered_mean"], "F_y_filtered_mean", n, "t_over_T")
    fin = c.field(d["final"], "E_diss_over_dE", "final.", "obj", True)
    for part in ("mean", "std"):
        c.field(fin, part, "final.E_diss_over_dE.", "num?", True)
    for f in member_files(os.path.dirname(path), d["members"]):
        if os.path.isfile(f):
            validate_run(f)
    return d


def validate_convergence(path):
    """A convergence.json, its levels' ensemble.json and their members."""
    c, d = Checker(path), _top_object(path)
    c.schema(d, "convergence.json")
    levels = c.field(d, "levels", "", "list", True)
    if not levels:
        c.fail("levels", "empty, one level per N expected")
    Ns = c.int_list(c.field(d, "N", "", "list", True), "N")
    c.fields(d, "", {"int": "reps threads mpi_ranks exit_code", "list": "seeds",
                     "num?": "wall_seconds members_wall_seconds", "str": "version status",
                     "obj": "case"})
    if d.get("seeds") is not None:
        c.int_list(d["seeds"], "seeds")
    _check_order(c, d, "observed_order", True)
    _check_order(c, d, "observed_order_history", False)
    c.field(c.field(d, "richardson", "", "obj", True), "value", "richardson.", "num?", True)
    gci = c.field(d, "gci", "", "obj", True)
    c.fields(gci, "gci.", {"num?": "fine safety_factor"}, True)
    c.field(gci, "coarse", "gci.", "num?")
    out_dir = os.path.dirname(path)
    found = []
    for i, lv in enumerate(levels):
        label = "levels[%d]." % i
        if not isinstance(lv, dict):
            c.fail(label[:-1], "%s, expected an object" % _what(lv))
        N = c.field(lv, "N", label, "int", True)
        rel = c.field(lv, "path", label, "str", True)
        fin = c.field(lv, "final_E_diss_over_dE", label, "obj", True)
        c.fields(fin, label + "final_E_diss_over_dE.", {"num?": "mean std"}, True)
        c.fields(lv, label, {"int?": "members_in_statistics particles", "str": "status",
                             "num?": "max_abs_residual_over_dE members_wall_seconds"})
        f = level_file(out_dir, rel)
        if not os.path.isfile(f):
            c.fail(label + "path", "%s does not exist" % os.path.relpath(f, out_dir))
        e = validate_ensemble(f)
        if e["N"] != N:
            c.fail(label + "N", "%d, but %s has N %d" % (N, os.path.relpath(f, out_dir), e["N"]))
        found.append(N)
    if sorted(found) != sorted(Ns):
        c.fail("levels", "N = %s, but the N list is %s" % (
            ", ".join(map(str, found)), ", ".join(map(str, Ns))))


def validate_dir(d):
    """Checks every report JSON the page of DIR d would read; raises InputFailure."""
    kind = detect_kind(d)
    {"run": validate_run, "ensemble": validate_ensemble,
     "convergence": validate_convergence}[kind](os.path.join(d, kind + ".json"))


# --------------------------------------------------------------------------------------
# Formatting helpers
# --------------------------------------------------------------------------------------

def esc(s):
    return html.escape(str(s), quote=True)


def fmt(v, digits=4):
    if v is None:
        return "&mdash;"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return esc(repr(v))
        return ("%%.%dg" % digits) % v
    if isinstance(v, (list, tuple)):
        return esc(", ".join(str(e) for e in v))
    return esc(v)


def fmt_pm(mean, std, digits=4):
    if num(mean) is None:
        return "&mdash;"
    if num(std) is None:
        return fmt(num(mean), digits)
    return "%s &plusmn; %s" % (fmt(num(mean), digits), fmt(num(std), 2))


def n_label(N):
    return "N = %d" % N if N is not None and float(N).is_integer() else "N = %s" % N


def colors_for(Ns):
    cmap = plt.get_cmap("viridis")
    order = sorted(range(len(Ns)), key=lambda i: (Ns[i] is None, Ns[i] or 0))
    cols = [None] * len(Ns)
    for rank, i in enumerate(order):
        cols[i] = cmap(0.1 + 0.75 * rank / max(1, len(Ns) - 1)) if len(Ns) > 1 else "C0"
    return cols


def matplotlib_ticker():
    import matplotlib.ticker
    return matplotlib.ticker


N_AXIS = "N (particles across the fill height H)"


def t_label(case):
    T = 1.0 / case_f0(case)
    return "t / T   (T = 1/f$_0$ = %.4g s)" % T


def set_tlim(ax, t):
    """x limits from the finite values of t (nulls in a series must not break a figure)."""
    t = t[np.isfinite(t)] if t is not None else t
    if t is not None and len(t) and t.min() < t.max():
        ax.set_xlim(t.min(), t.max())


def new_figure(ncols=1):
    fig, axes = plt.subplots(1, ncols, figsize=FIG_SIZE, dpi=FIG_DPI)
    return fig, axes


def save_figure(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    tmp = os.path.join(out_dir, "." + name + ".tmp.png")
    fig.tight_layout()
    fig.savefig(tmp, dpi=FIG_DPI, format="png")
    plt.close(fig)
    os.replace(tmp, path)
    return name


def uniform_filter(t_seconds, y, fc_hz):
    """Zero-phase low-pass of y(t); resamples an uneven grid. Returns (filtered, fs)."""
    ok = np.isfinite(t_seconds) & np.isfinite(y)
    t, v = t_seconds[ok], y[ok]
    if len(t) < 4:
        raise ValueError("fewer than 4 finite samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError("time not strictly increasing")
    h = float(np.median(dt))
    fs = 1.0 / h
    if not fc_hz < 0.5 * fs:
        raise ValueError("cutoff %.4g Hz is not below the Nyquist frequency %.4g Hz of the "
                         "series" % (fc_hz, 0.5 * fs))
    uneven = np.max(np.abs(dt - h)) > 1e-6 * h
    if uneven:
        m = int(math.floor((t[-1] - t[0]) * fs * (1 + 1e-9))) + 1
        tu = t[0] + np.arange(m) * h
        vu = np.interp(tu, t, v)
        fu = np.asarray(butterworth_lowpass(vu.tolist(), fs, fc_hz, 4, True))
        out = np.interp(t_seconds, tu, fu, left=np.nan, right=np.nan)
    else:
        out = np.full_like(y, np.nan)
        out[ok] = butterworth_lowpass(v.tolist(), fs, fc_hz, 4, True)
    return out, fs


# --------------------------------------------------------------------------------------
# The report of one DIR
# --------------------------------------------------------------------------------------

class Page:
    def __init__(self, out_dir):
        self.out_dir = out_dir
        self.sections = []  # (id, title, html)

    def add(self, sid, title, body):
        self.sections.append((sid, title, body))

    def figure(self, sid, title, fn, caption):
        """Runs fn() -> (png name, extra html) or raises Skip; records figure or note."""
        try:
            name, extra = fn()
            body = ('<figure><img src="%s" alt="%s" width="%d" height="%d">'
                    '<figcaption>%s</figcaption></figure>%s'
                    % (esc(name), esc(title), int(FIG_SIZE[0] * FIG_DPI),
                       int(FIG_SIZE[1] * FIG_DPI), caption, extra))
        except Skip as s:
            body = '<p class="note">Figure not drawn: %s.</p>' % esc(s)
        except Exception as e:  # a report with odd data still gets its other figures
            plt.close("all")
            print("%s: %s: figure '%s' failed: %s: %s" % (PROG, self.out_dir, title,
                                                           type(e).__name__, e), file=sys.stderr)
            body = '<p class="note">Figure not drawn: %s: %s.</p>' % (esc(type(e).__name__), esc(e))
        self.add(sid, title, body)


class Skip(Exception):
    """A figure whose data are absent: noted on the page."""


class Study:
    """What a report shows, whatever the DIR kind: a list of ensembles (levels)."""

    def __init__(self, out_dir, kind, notes):
        self.out_dir = out_dir
        self.kind = kind
        self.notes = notes
        self.top = None  # the top-level JSON
        self.top_name = {"run": "run.json", "ensemble": "ensemble.json",
                         "convergence": "convergence.json"}[kind]
        self.ensembles = []
        self.run = None
        self.conv = None
        top_path = os.path.join(out_dir, self.top_name)
        self.top = _top_object(top_path)
        if kind == "run":
            self.run = Run(top_path, self.top, "run.json")
            if self.run.removed:
                notes.append("run.json has no time series (series_removed: %s): the figures "
                             "drawn from it are skipped" % self.run.removed)
        elif kind == "ensemble":
            self.ensembles.append(Ensemble(top_path, self.top, "", out_dir, notes))
        else:
            self.conv = self.top
            for lv in get(self.top, "levels", default=[]):
                rel = get(lv, "path")
                if not isinstance(rel, str):
                    notes.append("a level without a path in convergence.json")
                    continue
                f = level_file(out_dir, rel)
                if not os.path.isfile(f):
                    notes.append("ensemble report %s is missing" % os.path.relpath(f, out_dir))
                    continue
                self.ensembles.append(Ensemble(f, load_json(f), os.path.relpath(os.path.dirname(f), out_dir),
                                               out_dir, notes))
            self.ensembles.sort(key=lambda e: (e.N is None, e.N or 0))

    @property
    def case(self):
        objs = [self.top] + [e.data for e in self.ensembles]
        for e in self.ensembles:
            objs += [m.data for m in e.members]
        return case_of(*objs)

    def coupled(self):
        return get(self.case, "motion", "law") == "coupled"

    def runs(self):
        if self.run is not None:
            return [self.run]
        return [m for e in self.ensembles for m in e.members]

    def finest(self):
        """The source of the energy figure: (label, t/T, {key: series/dE}, y_tank)."""
        keys = ("E_V", "E_V_turb", "E_N", "E_diss")
        if self.run is not None:
            r, dE = self.run, self.run.dE
            t = r.t_over_T()
            if t is None:
                raise Skip(r.lacks("run.json has no series.t_over_T"))
            if dE is None:
                raise Skip("run.json has no dE")
            comps = {}
            for k in keys:
                s = r.series(k)
                if k == "E_diss" and s is None and r.series("E_diss_over_dE") is not None:
                    comps[k] = r.series("E_diss_over_dE")
                elif s is not None:
                    comps[k] = s / dE
            return "%s, single run" % n_label(r.data.get("N")), t, comps, r.series("y_tank")
        ens = [e for e in self.ensembles if e.members]
        if not ens:
            raise Skip("no member run.json found")
        e = ens[-1]
        grid, dE = e.grid(), e.dE
        if grid is None:
            raise Skip("ensemble.json has no t_over_T grid")
        if dE is None:
            raise Skip("neither ensemble.json nor its members give dE")
        comps = {}
        for k in keys:
            s = e.member_mean(k, grid)
            if s is not None:
                comps[k] = s / dE
        y = e.stat("y_tank")[0]
        if y is None or len(y) != len(grid):
            y = e.member_mean("y_tank", grid)
        return ("%s, mean of %d member runs" % (n_label(e.N), len(e.members)), grid, comps, y)


def fig_energy(study):
    label, t, comps, y = study.finest()
    if not comps:
        raise Skip("no energy series (E_V, E_V_turb, E_N, E_diss)")
    fig, ax = new_figure()
    styles = {"E_V": ("C0", r"$\mathcal{E}_V$ (laminar viscous)"),
              "E_V_turb": ("C1", r"$\mathcal{E}_V^{turb}$ (turbulent viscous)"),
              "E_N": ("C2", r"$\mathcal{E}_N$ (numerical)"),
              "E_diss": ("k", r"$\mathcal{E}_{diss}$ (total)")}
    for k in ("E_V", "E_V_turb", "E_N", "E_diss"):
        if k in comps and len(comps[k]) == len(t):
            c, lab = styles[k]
            ax.plot(t, comps[k], color=c, lw=2.0 if k == "E_diss" else 1.4, label=lab)
    ax.set_ylabel(r"dissipated energy $\mathcal{E} / \Delta E$")
    set_tlim(ax, t)
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if y is not None and len(y) == len(t):
        ax2 = ax.twinx()
        ax2.plot(t, y, color="0.45", ls="--", lw=1.0, label=r"$y_{tank}$")
        ax2.set_ylabel(r"$y_{tank}$ [m]", color="0.35")
        ax2.tick_params(axis="y", colors="0.35")
        h2, l2 = ax2.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
        # Energies and their legend above the (secondary) tank position.
        ax.set_zorder(ax2.get_zorder() + 1)
        ax.patch.set_visible(False)
    ax.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(labels),
              fontsize=8.5, frameon=False, handlelength=1.6, columnspacing=1.2)
    ax.set_xlabel(t_label(study.case))
    fig.suptitle("Dissipated energy by term, %s (%s)" % (study.case.get("name", "?"), label),
                 fontsize=11)
    return save_figure(fig, study.out_dir, "energy.png"), ""


def fig_dissipation(study):
    if study.run is not None:
        raise Skip("a single run has no ensemble statistics (see the energy figure)")
    ens = [(e, e.grid(), *e.stat("E_diss_over_dE")) for e in study.ensembles]
    ens = [x for x in ens if x[1] is not None and x[2] is not None and len(x[2]) == len(x[1])]
    if not ens:
        raise Skip("no E_diss_over_dE mean in ensemble.json")
    fig, ax = new_figure()
    cols = colors_for([e.N for e, *_ in ens])
    for i, ((e, t, m, s), c) in enumerate(zip(ens, cols)):
        reps = get(e.data, "reps", default=len(e.members))
        ax.plot(t, m, color=c, lw=1.6, label="%s (%s members)" % (n_label(e.N), reps))
        if s is not None and len(s) == len(t):
            ax.fill_between(t, m - s, m + s, color=c, alpha=0.15, lw=0)
            every = max(1, len(t) // 20)
            ax.errorbar(t, m, yerr=s, fmt="none", ecolor=c, elinewidth=1.0, capsize=2.5,
                        errorevery=(min(i * max(1, every // len(ens)), every - 1), every))
    ax.set_xlabel(t_label(study.case))
    ax.set_ylabel(r"$\mathcal{E}_{diss} / \Delta E$")
    set_tlim(ax, ens[0][1])
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    ax.set_title("Ensemble mean $\\pm$ std of the dissipated energy, %s"
                 % study.case.get("name", "?"), fontsize=11)
    return save_figure(fig, study.out_dir, "dissipation_ensemble.png"), ""


def force_curves(study):
    """[(N, t/T, raw F_y, filtered F_y or None, source)] and a note on the filter."""
    case = study.case
    f0 = case_f0(case)
    fc = FC_OVER_F0 * f0
    curves, how = [], set()
    if study.run is not None:
        r = study.run
        t, F = r.t_over_T(), r.series("F_y")
        if t is None or F is None or len(t) != len(F):
            raise Skip(r.lacks("run.json has no F_y series"))
        sources = [(num(r.data.get("N")), t, F, r.series("F_y_filtered"))]
    else:
        sources = []
        for e in study.ensembles:
            t, F = e.grid(), e.stat("F_y")[0]
            if t is None or F is None or len(t) != len(F):
                continue
            Ff = arr(get(e.data, "F_y_filtered_mean"))
            if Ff is None:
                Ff = arr(get(e.data, "F_y_filtered", "mean"))
            sources.append((e.N, t, F, Ff))
        if not sources:
            raise Skip("no F_y mean in ensemble.json")
    errors = []
    for N, t, F, Ff in sources:
        if Ff is not None and len(Ff) == len(F):
            curves.append((N, t, F, Ff))
            how.add("json")
            continue
        try:
            filt, fs = uniform_filter(t / f0, F, fc)
            curves.append((N, t, F, filt))
            how.add("python:%.6g" % fs)
        except ValueError as ex:
            curves.append((N, t, F, None))
            errors.append("%s: %s" % (n_label(N), ex))
    parts = []
    if "json" in how:
        filt = [get(e.data, "F_y_filtered") for e in study.ensembles] if study.run is None else []
        fcs = sorted({num(get(f, "fc_hz")) for f in filt} - {None})
        orders = sorted({get(f, "order") for f in filt if isinstance(get(f, "order"), int)})
        parts.append("filtered by slosh-study%s" % (
            "" if not fcs else ": Butterworth low-pass%s, f<sub>c</sub> = %s Hz%s" % (
                "" if not orders else " of order %s" % ", ".join(str(o) for o in orders),
                ", ".join("%.4g" % f for f in fcs),
                ", zero-phase" if all(get(f, "zero_phase") is True for f in filt) else "")))
    fss = sorted(h.split(":")[1] for h in how if h.startswith("python"))
    if fss:
        parts.append("filtered here: 4th-order Butterworth low-pass, f<sub>c</sub> = 7.7 f<sub>0</sub>"
                     " = %.1f Hz, zero-phase (forward-backward, so &minus;6 dB at f<sub>c</sub>),"
                     " f<sub>s</sub> = %s Hz" % (fc, ", ".join("%.4g" % float(x) for x in fss)))
    if errors:
        parts.append("not filtered: " + "; ".join(errors))
    return curves, "; ".join(parts)


def liquid_mass(case, *runs):
    """M [kg/m] from a run report, else rho0 L H from the case (without the menisci)."""
    for r in runs:
        M = num(get(r.data, "M"))
        if M is not None and M > 0 and math.isfinite(M):
            return M
    rho0, L, H = (num(get(case, "fluid", "rho0")), num(get(case, "tank", "L")),
                  num(get(case, "tank", "fill_height")))
    if None in (rho0, L, H):
        return None
    return rho0 * L * H


def rigid_force(study):
    """(t/T, M (g + a_tank)): the wall force that would carry the liquid as a rigid body."""
    g = num(get(study.case, "fluid", "g"))
    g = 9.81 if g is None else g
    if study.run is not None:
        t, a, runs = study.run.t_over_T(), study.run.series("a_tank"), [study.run]
    else:
        ens = [e for e in study.ensembles if e.members]
        if not ens or ens[-1].grid() is None:
            return None
        t = ens[-1].grid()
        a, runs = ens[-1].member_mean("a_tank", t), ens[-1].members
    M = liquid_mass(study.case, *runs)
    if t is None or a is None or len(a) != len(t) or M is None:
        return None
    return t, M * (g + a)


def force_sampling_note(case):
    """How the series' F_y relates to the liquid column's acoustic ringing."""
    f0, dt_T = case_f0(case), num(get(case, "time", "output_interval"))
    c0, H = num(get(case, "fluid", "c0")), num(get(case, "tank", "fill_height"))
    if None in (dt_T, c0, H) or dt_T <= 0 or H <= 0 or c0 <= 0:
        return ""
    fs, fa = f0 / dt_T, c0 / (4.0 * H)
    if fs >= 2.0 * fa:
        return ""
    return ('<p class="note">The series are written every %s T (f<sub>s</sub> = %.4g Hz), less '
            'than twice the frequency of the pressure waves that ring between the floor and the '
            'free surface of the weakly compressible liquid, c<sub>0</sub>/(4H) = %.4g Hz. Each '
            'F<sub>y</sub> value is therefore the mean wall force over its output interval (the '
            'impulse divided by the duration), not an instantaneous sample: that box filter '
            'removes the ringing instead of aliasing it into the band the low-pass filter '
            'keeps.</p>' % (fmt(dt_T), fs, fa))


def _plot_force(study, curves, filtered, name):
    fig, ax = new_figure()
    cols = colors_for([c[0] for c in curves])
    drawn = 0
    for (N, t, F, Ff), c in zip(curves, cols):
        y = Ff if filtered else F
        if y is None:
            continue
        ax.plot(t, y, color=c, lw=1.3 if filtered else 0.9, label=n_label(N))
        drawn += 1
    if not drawn:
        plt.close(fig)
        raise Skip("F_y could not be filtered")
    ref = rigid_force(study)
    if ref is not None:
        ax.plot(ref[0], ref[1], color="0.4", ls="--", lw=1.0,
                label=r"$M\,(g + a_{tank})$ (rigid liquid)")
    ax.set_xlabel(t_label(study.case))
    ax.set_ylabel(r"$F_y$ [N/m]")
    set_tlim(ax, curves[0][1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8.5, framealpha=0.9)
    what = "ensemble mean" if study.run is None else "single run"
    ax.set_title("Vertical wall force on the liquid (%s, %s), %s"
                 % (what, "low-pass filtered" if filtered else "unfiltered",
                    study.case.get("name", "?")), fontsize=11)
    return save_figure(fig, study.out_dir, name)


def fig_force(study):
    curves, note = force_curves(study)
    raw = _plot_force(study, curves, False, "force_raw.png")
    try:
        filt = _plot_force(study, curves, True, "force_filtered.png")
    except Skip:
        return raw, ('<p class="note">%s. The unfiltered force is shown.</p>' % note +
                     force_sampling_note(study.case))
    extra = '<p>%s. Unfiltered: <a href="%s">%s</a>.</p>' % (note, esc(raw), esc(raw))
    return filt, extra + force_sampling_note(study.case)


def fig_work(study):
    fig, ax = new_figure()
    if study.run is not None:
        r, dE = study.run, study.run.dE
        t, W, Ed = r.t_over_T(), r.series("W_ext_dyn"), r.series("E_diss_over_dE")
        if Ed is None and r.series("E_diss") is not None and dE:
            Ed = r.series("E_diss") / dE
        if t is None or W is None or len(W) != len(t) or dE is None:
            plt.close(fig)
            raise Skip(r.lacks("run.json lacks W_ext_dyn, t_over_T or dE"))
        items = [(num(r.data.get("N")), t, W / dE, None, Ed)]
    else:
        items = []
        for e in study.ensembles:
            t, (W, Ws), Ed = e.grid(), e.stat("W_ext_dyn"), e.stat("E_diss_over_dE")[0]
            dE = e.dE
            if t is None or W is None or len(W) != len(t) or dE is None:
                continue
            items.append((e.N, t, W / dE, None if Ws is None else Ws / dE, Ed))
        if not items:
            plt.close(fig)
            raise Skip("no W_ext_dyn mean (or no dE) in the ensemble reports")
    cols = colors_for([it[0] for it in items])
    w_lines, e_lines = [], []
    for (N, t, W, Ws, Ed), c in zip(items, cols):
        w_lines += ax.plot(t, W, color=c, lw=1.6, label=r"$W_{ext}^{dyn}/\Delta E$, %s" % n_label(N))
        if Ws is not None and len(Ws) == len(t):
            ax.fill_between(t, W - Ws, W + Ws, color=c, alpha=0.15, lw=0)
        if Ed is not None and len(Ed) == len(t):
            e_lines += ax.plot(t, Ed, color=c, lw=1.2, ls="--",
                               label=r"$\mathcal{E}_{diss}/\Delta E$, %s" % n_label(N))
    handles = w_lines + e_lines  # W column, then E_diss column
    ax.set_xlabel(t_label(study.case))
    ax.set_ylabel(r"energy / $\Delta E$")
    set_tlim(ax, items[0][1])
    ax.grid(True, alpha=0.3)
    ax.legend(handles, [h.get_label() for h in handles], loc="lower right", fontsize=8,
              ncol=2 if len(items) > 1 and e_lines else 1)
    ax.set_title("Hydrodynamic work and dissipated energy, %s" % study.case.get("name", "?"),
                 fontsize=11)
    return save_figure(fig, study.out_dir, "work.png"), ""


def fig_tank(study):
    if not study.coupled():
        law = get(study.case, "motion", "law")
        raise Skip("the tank position is an output of coupled cases only (%s)"
                   % ('motion.law is "%s"' % law if law else "the report has no case.motion.law"))
    fig, ax = new_figure()
    if study.run is not None:
        t, y = study.run.t_over_T(), study.run.series("y_tank")
        if t is None or y is None or len(y) != len(t):
            plt.close(fig)
            raise Skip(study.run.lacks("run.json has no y_tank series"))
        items = [(num(study.run.data.get("N")), t, y, None)]
    else:
        items = []
        for e in study.ensembles:
            t, (m, s) = e.grid(), e.stat("y_tank")
            if t is not None and m is not None and len(m) == len(t):
                items.append((e.N, t, m, s))
        if not items:
            plt.close(fig)
            raise Skip("no y_tank mean in ensemble.json")
    cols = colors_for([it[0] for it in items])
    for (N, t, m, s), c in zip(items, cols):
        ax.plot(t, m, color=c, lw=1.4, label=n_label(N) + (" mean" if s is not None else ""))
        if s is not None and len(s) == len(t):
            ax.fill_between(t, m - s, m + s, color=c, alpha=0.25, lw=0,
                            label="%s $\\pm$ std" % n_label(N))
    ax.set_xlabel(t_label(study.case))
    ax.set_ylabel(r"$y_{tank}$ [m]")
    set_tlim(ax, items[0][1])
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    ax.set_title("Coupled tank position, %s" % study.case.get("name", "?"), fontsize=11)
    return save_figure(fig, study.out_dir, "tank_position.png"), ""


def fig_convergence(study):
    if study.conv is None:
        raise Skip("not a convergence study")
    c = study.conv
    levels = []
    for lv in get(c, "levels", default=[]):
        N, m, s = num(get(lv, "N")), num(get(lv, "final_E_diss_over_dE", "mean")), \
            num(get(lv, "final_E_diss_over_dE", "std"))
        n = num(get(lv, "members_in_statistics"))
        if N is not None and N > 0 and m is not None and math.isfinite(m):
            levels.append((N, m, s if s is not None else float("nan"),
                           n if n is not None else float("nan")))
    if not levels:
        raise Skip("convergence.json has no level with a final E_diss_over_dE mean")
    levels.sort()
    Ns = np.array([l[0] for l in levels])
    ph = np.array([l[1] for l in levels])
    sd = np.array([l[2] for l in levels])
    nm = np.array([l[3] for l in levels])  # members in the statistics
    p = num(get(c, "observed_order", "p"))
    method = get(c, "observed_order", "method", default="?")
    status = get(c, "observed_order", "status", default="?")
    ext = num(get(c, "richardson", "value"))
    gci = num(get(c, "gci", "fine"))
    fig, (ax1, ax2) = new_figure(2)
    # Left: |phi_N - phi_ext| (log-log), slope -p through the finest level.
    if ext is not None and math.isfinite(ext):
        err = np.abs(ph - ext)
        good = err > 0
        ax1.loglog(Ns[good], err[good], "o-", color="C0", label=r"$|\varphi_N - \varphi_{ext}|$")
        if p is not None and good.any():
            i = np.nonzero(good)[0][-1]
            Nref = np.array([Ns[0], Ns[-1]]) if len(Ns) > 1 else np.array([Ns[0] / 2, Ns[0]])
            ax1.loglog(Nref, err[i] * (Nref / Ns[i]) ** (-p), "k--", lw=1,
                       label="slope $-p$, p = %.3g" % p)
        ax1.set_ylabel(r"error $|\varphi_N - \varphi_{ext}|$")
        # Label the 2 and 5 minor ticks: the levels often span less than a decade.
        tk = matplotlib_ticker()
        ax1.yaxis.set_minor_locator(tk.LogLocator(base=10, subs=(2.0, 5.0)))
        ax1.yaxis.set_minor_formatter(tk.FuncFormatter(lambda v, _: "%g" % v))
        ax1.yaxis.set_major_formatter(tk.FuncFormatter(lambda v, _: "%g" % v))
        ax1.legend(fontsize=8, loc="lower left")
    elif len(Ns) >= 2 and (np.abs(np.diff(ph)) > 0).any():
        # No extrapolated value: the differences between successive levels, which an order
        # needs to shrink, with the standard error of each difference from the members' spread
        # where the level says how many members it has
        d = np.abs(np.diff(ph))
        se = np.sqrt(sd[1:] ** 2 / nm[1:] + sd[:-1] ** 2 / nm[:-1])
        ok = d > 0
        has_se = bool(np.isfinite(se[ok]).any())
        ax1.errorbar(Ns[1:][ok], d[ok], yerr=np.where(np.isfinite(se[ok]), se[ok], 0), fmt="o-",
                     color="C0", capsize=3,
                     label=r"$|\varphi_N - \varphi_{coarser}|$" +
                     (r" ($\pm$ its standard error)" if has_se else ""))
        i = np.nonzero(ok)[0][0]
        Nref = np.array([Ns[0], Ns[-1]])
        for q, ls in ((1.0, ":"), (2.0, "--")):
            ax1.plot(Nref, d[i] * (Nref / Ns[1 + i]) ** (-q), "k" + ls, lw=1,
                     label="order %g" % q)
        ax1.set_xscale("log")
        ax1.set_yscale("log")
        ax1.set_ylabel("difference between successive levels")
        tk = matplotlib_ticker()
        ax1.yaxis.set_minor_formatter(tk.FuncFormatter(lambda v, _: "%g" % v))
        ax1.yaxis.set_major_formatter(tk.FuncFormatter(lambda v, _: "%g" % v))
        ax1.legend(fontsize=8, loc="lower left")
    else:
        ax1.text(0.5, 0.5, "no Richardson value\n(status: %s)" % status, ha="center",
                 va="center", transform=ax1.transAxes, fontsize=10)
        ax1.set_xscale("log")
    ax1.set_xlabel(N_AXIS)
    ax1.set_xticks(Ns)
    ax1.set_xticklabels(["%g" % n for n in Ns])
    ax1.xaxis.set_minor_formatter(matplotlib_ticker().NullFormatter())
    ax1.set_title("observed order p = %.3g (%s)" % (p, status) if p is not None else
                  "no observed order (%s)" % status, fontsize=9.5)
    ax1.grid(True, which="both", alpha=0.3)
    # Right: phi with std per level, phi_ext and the GCI band of the finest level.
    ax2.errorbar(Ns, ph, yerr=np.where(np.isfinite(sd), sd, 0), fmt="o-", color="C0",
                 capsize=3, label=r"$\varphi_N$ (mean $\pm$ std)")
    ax2.set_xscale("log")
    if ext is not None and math.isfinite(ext):
        ax2.axhline(ext, color="C3", ls="--", lw=1, label=r"Richardson $\varphi_{ext}$ = %.4g" % ext)
    if gci is not None and math.isfinite(gci):
        f1 = ph[-1]
        sf = num(get(c, "gci", "safety_factor"))
        ax2.axhspan(f1 - abs(f1) * gci, f1 + abs(f1) * gci, color="C2", alpha=0.2,
                    label="GCI$_{fine}$ = %.3g %%%s" % (100 * gci, "" if sf is None else
                                                       ", $F_s$ = %.3g" % sf))
    ax2.set_xlabel(N_AXIS)
    ax2.set_ylabel(r"$\varphi$ = final $\mathcal{E}_{diss}/\Delta E$")
    ax2.set_xticks(Ns)
    ax2.set_xticklabels(["%g" % n for n in Ns])
    ax2.xaxis.set_minor_formatter(matplotlib_ticker().NullFormatter())
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=8, loc="best")
    ax2.set_title("final dissipated energy per level", fontsize=9.5)
    fig.suptitle("Convergence of the final $\\mathcal{E}_{diss}/\\Delta E$ with N, %s (%s)"
                 % (study.case.get("name", "?"), method), fontsize=11)
    return save_figure(fig, study.out_dir, "convergence.png"), ""


# --------------------------------------------------------------------------------------
# Tables and the page
# --------------------------------------------------------------------------------------

def run_table(study):
    runs = study.runs()
    if not runs:
        return '<p class="note">No run reports found.</p>'
    head = ("report", "N", "seed", "particles", "steps", "threads", "wall [s]",
            "particle steps/s", "acoustic throughput", "final E<sub>diss</sub>/&Delta;E",
            "share E<sub>V</sub>", "share E<sub>V,turb</sub>", "share E<sub>N</sub>",
            "max |R|/&Delta;E", "tolerance", "checked steps", "balance")
    rows = []
    for r in runs:
        d = r.data
        passed = get(d, "balance", "passed")
        cls = "" if passed is None else (' class="pass"' if passed else ' class="fail"')
        cells = [
            '<a href="%s">%s</a>' % (esc(r.rel), esc(r.rel)),
            fmt(get(d, "N")), fmt(get(d, "seed")), fmt(get(d, "particles")), fmt(get(d, "steps")),
            fmt(get(d, "threads")), fmt(num(get(d, "wall_seconds")), 4),
            fmt(num(get(d, "particle_steps_per_second")), 3),
            fmt(num(get(d, "acoustic_throughput")), 3),
            fmt(num(get(d, "final", "E_diss_over_dE")), 4),
            fmt(num(get(d, "final", "share_E_V")), 3),
            fmt(num(get(d, "final", "share_E_V_turb")), 3),
            fmt(num(get(d, "final", "share_E_N")), 3),
            fmt(num(get(d, "balance", "max_abs_residual_over_dE")), 3),
            fmt(num(get(d, "balance", "tolerance")), 3),
            fmt(get(d, "balance", "checked_steps")),
            "<span%s>%s</span>" % (cls, "&mdash;" if passed is None else
                                   ("passed" if passed else "FAILED")),
        ]
        rows.append("<tr>" + "".join("<td>%s</td>" % c for c in cells) + "</tr>")
    return ('<div class="scroll"><table><thead><tr>%s</tr></thead><tbody>%s</tbody></table></div>'
            % ("".join("<th>%s</th>" % h for h in head), "".join(rows)))


def ensemble_table(study):
    if not study.ensembles:
        return ""
    rows = []
    for e in study.ensembles:
        d = e.data
        walls = [num(get(m.data, "wall_seconds")) for m in e.members]
        walls = [w for w in walls if w is not None]
        link = os.path.join(e.rel_dir, "ensemble.json") if e.rel_dir else "ensemble.json"
        seeds = get(d, "seeds")
        cells = ['<a href="%s">%s</a>' % (esc(link), esc(link)), fmt(e.N), fmt(get(d, "reps")),
                 fmt(seeds if isinstance(seeds, list) else None),
                 fmt_pm(get(d, "final", "E_diss_over_dE", "mean"),
                        get(d, "final", "E_diss_over_dE", "std")),
                 fmt(num(get(d, "members_wall_seconds")) if num(get(d, "members_wall_seconds"))
                     is not None else (sum(walls) if walls else None), 4)]
        rows.append("<tr>" + "".join("<td>%s</td>" % c for c in cells) + "</tr>")
    head = ("ensemble", "N", "members", "seeds",
            "final E<sub>diss</sub>/&Delta;E (mean &plusmn; std)", "members' wall time [s]")
    return ('<table><thead><tr>%s</tr></thead><tbody>%s</tbody></table>'
            % ("".join("<th>%s</th>" % h for h in head), "".join(rows)))


def convergence_table(study):
    c = study.conv
    if c is None:
        return ""
    rows = []

    def order_rows(key, label):
        o = get(c, key)
        if not isinstance(o, dict):
            rows.append((label, '<span class="note">absent</span>'))
            return
        rows.append((label, "p = %s &middot; status: %s &middot; method: %s%s%s" % (
            fmt(num(o.get("p")), 4), fmt(o.get("status")), fmt(o.get("method")),
            " &middot; quantity: %s" % fmt(o["quantity"]) if o.get("quantity") else "",
            " &middot; %s" % esc(o["reason"]) if o.get("reason") else "")))

    order_rows("observed_order", "observed order")
    order_rows("observed_order_history", "observed order (history)")
    rows.append(("Richardson extrapolation", fmt(num(get(c, "richardson", "value")), 6)))
    g = num(get(c, "gci", "fine"))
    rows.append(("GCI<sub>fine</sub>", "%s (safety factor %s)" % (
        "&mdash;" if g is None else "%.4g %%" % (100 * g), fmt(num(get(c, "gci", "safety_factor")), 3))))
    rows.append(("N", fmt(get(c, "N"))))
    return "<table>%s</table>" % "".join(
        "<tr><th>%s</th><td>%s</td></tr>" % (k, v) for k, v in rows)


CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 1em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
.scroll { overflow-x: auto; }
.note { color: #8a6d00; }
.warn { background: #fff3cd; border: 1px solid #e0c060; padding: 0.5em; }
.pass { color: #17792a; font-weight: bold; } .fail { color: #b00020; font-weight: bold; }
figure { margin: 0.5em 0; } figcaption { font-size: 0.9em; color: #444; }
img { max-width: 100%; height: auto; border: 1px solid #ddd; }
nav a { margin-right: 1em; }
.sub { color: #555; margin-top: -0.6em; }
section > p { max-width: 820px; line-height: 1.4; }
"""


KIND_TITLE = {"convergence": "convergence study", "ensemble": "ensemble of seeded runs",
              "run": "single run"}


def q(v, unit="", digits=4):
    """A case value with its unit, or None when absent."""
    x = num(v)
    return None if x is None else "%s%s" % (fmt(x, digits), unit)


def describe_case(study):
    """What was simulated, in a paragraph or two (every value from the reports)."""
    case, kind = study.case, study.kind
    name = esc(case.get("name", "?"))
    Ns = [e.N for e in study.ensembles if e.N is not None]
    if study.run is not None and num(get(study.run.data, "N")) is not None:
        Ns = [num(get(study.run.data, "N"))]
    n_text = ", ".join("%g" % n for n in Ns) if Ns else "?"
    periods = q(get(case, "time", "periods"))
    f0 = case_f0(case)
    parts = []
    reps = get(study.top, "reps")
    if kind == "convergence":
        parts.append("This page reports a <b>convergence study</b> made with slosh-study: the case "
                     "<b>%s</b> simulated at the resolutions N = %s (particles across the fill "
                     "height), each as an ensemble of %s runs." % (name, n_text, fmt(reps)))
    elif kind == "ensemble":
        parts.append("This page reports an <b>ensemble</b> made with slosh-study: %s runs of the "
                     "case <b>%s</b> at the resolution N = %s (particles across the fill height)."
                     % (fmt(reps), name, n_text))
    else:
        parts.append("This page reports a <b>single run</b> of slosh-study: the case <b>%s</b> at "
                     "the resolution N = %s (particles across the fill height)." % (name, n_text))
    if kind != "run":
        noise = num(get(case, "ensemble", "noise"))
        parts.append("The runs of an ensemble differ only in a seeded random perturbation of the "
                     "initial particle positions%s; their spread is the error bar of the mean."
                     % ("" if noise is None else " (uniform, &plusmn;%s &Delta;r)" % fmt(noise, 3)))
    parts.append("Each run covers %s periods T = 1/f<sub>0</sub> = %s s with the &delta;-LES-SPH "
                 "model of Marrone, Colagrossi et al., &ldquo;Prediction of energy dissipation in "
                 "violent sloshing flows simulated by SPH&rdquo;, to whose figures the references "
                 "below point." % (periods or "?", fmt(1.0 / f0, 4)))
    first = " ".join(parts)

    tank = []
    L, D, H = (q(get(case, "tank", k), " m") for k in ("L", "D", "fill_height"))
    fluid = get(case, "fluid") if isinstance(get(case, "fluid"), dict) else {}
    rho0, mu = q(fluid.get("rho0"), " kg/m&sup3;"), q(fluid.get("mu"), " Pa&nbsp;s")
    props = (["&rho;<sub>0</sub> = " + rho0] if rho0 else []) + (["&mu; = " + mu] if mu else []) + \
        (["%s walls" % esc(fluid["wall"])] if isinstance(fluid.get("wall"), str) else [])
    tank.append("The tank%s holds %s%s%s." % (
        " (%s long, %s high)" % (L or "?", D or "?") if L or D else "",
        esc(fluid.get("name") or "liquid"), " (%s)" % ", ".join(props) if props else "",
        " to the fill height H = %s" % H if H else ""))
    m = get(case, "motion") if isinstance(get(case, "motion"), dict) else {}
    law = m.get("law")
    if law == "damped-cosine":
        A, sig = num(m.get("A")), num(m.get("sigma"))
        peak = "" if A is None else "; peak acceleration A(2&pi;f<sub>0</sub>)&sup2; = %.3g g" % (
            A * (2 * math.pi * f0) ** 2 / 9.81)
        tank.append("It is heaved vertically, y<sub>tank</sub> = &minus;A e<sup>&minus;&sigma;t</sup>"
                    " cos(2&pi;f<sub>0</sub>t) with A = %s, f<sub>0</sub> = %s Hz, &sigma; = %s 1/s%s."
                    % (q(A, " m") or "?", fmt(f0), fmt(sig), peak))
    elif law == "coupled":
        tank.append("It rides on a spring&ndash;mass&ndash;damper (mass m<sub>s</sub> = %s, stiffness "
                    "K = %s, dry friction B<sub>0</sub> = %s, damping B<sub>1</sub> = %s), released "
                    "from y<sub>0</sub> = %s and moved by the force of the sloshing liquid "
                    "(paper eq. 10): the tank position is a result." % (
                        q(m.get("m_s"), " kg") or "?", q(m.get("K"), " N/m") or "?",
                        q(m.get("B0"), " N") or "?", q(m.get("B1"), " N&nbsp;s/m") or "?",
                        q(m.get("y0"), " m") or "?"))
    elif law == "file":
        tank.append("It follows the recorded motion of %s." % esc(m.get("file", "a file")))
    dE = None
    for obj in [study.top] + [e.data for e in study.ensembles] + [r.data for r in study.runs()]:
        dE = num(get(obj, "dE"))
        if dE:
            break
    tank.append("Energies are per metre of tank depth (2D) and are divided by &Delta;E = "
                "&rho;<sub>0</sub> L H g &middot; 2A%s, the potential energy of the liquid lifted "
                "through the whole stroke 2A. A dissipated energy &#8496;<sub>x</sub> = &minus;&int; "
                "P<sub>x</sub> dt is positive when the term x removes mechanical energy."
                % ("" if not dE else " = %s J/m" % fmt(dE, 4)))
    return "<p>%s</p><p>%s</p>" % (first, " ".join(tank))


def balance_summary(study):
    runs = study.runs()
    if not runs:
        return ""
    failed = [r for r in runs if get(r.data, "balance", "passed") is False]
    res = [num(get(r.data, "balance", "max_abs_residual_over_dE")) for r in runs]
    res = [x for x in res if x is not None and math.isfinite(x)]
    tols = sorted({num(get(r.data, "balance", "tolerance")) for r in runs} - {None})
    worst = "" if not res else " (largest |R|/&Delta;E = %s%s)" % (
        fmt(max(res), 3), "" if not tols else " against the tolerance %s" % fmt(tols[-1], 3))
    if failed:
        return ('<p class="warn">Energy balance: <span class="fail">%d of %d runs FAILED</span> '
                'the check R = [E<sub>M</sub> + E<sub>C</sub>](t) &minus; [E<sub>M</sub> + '
                'E<sub>C</sub>](0) &minus; E<sub>ext</sub> + &#8496;<sub>diss</sub> within the '
                'tolerance after every time step%s: %s.</p>'
                % (len(failed), len(runs), worst, ", ".join(esc(r.rel) for r in failed)))
    known = [r for r in runs if get(r.data, "balance", "passed") is True]
    if not known:
        return ""
    return ('<p>Energy balance: <span class="pass">%s passed</span> the check of the residual '
            'R = [E<sub>M</sub> + E<sub>C</sub>](t) &minus; [E<sub>M</sub> + E<sub>C</sub>](0) '
            '&minus; E<sub>ext</sub> + &#8496;<sub>diss</sub> after every time step%s.</p>'
            % ("the run" if len(runs) == 1 else "both runs" if len(known) == len(runs) == 2 else
               "all %d runs" % len(runs) if len(known) == len(runs) else
               "%d of %d runs (the others have no balance record)" % (len(known), len(runs)),
               worst))


def key_results(study):
    """The result in a few sentences, first on the page."""
    out = []
    if study.kind == "convergence":
        c = study.conv
        levels = []
        for lv in get(c, "levels", default=[]):
            N = num(get(lv, "N"))
            m, sd = num(get(lv, "final_E_diss_over_dE", "mean")), num(get(lv, "final_E_diss_over_dE", "std"))
            levels.append((N, m, sd, get(lv, "members_in_statistics")))
        rows = "".join("<tr><td>%s</td><td>%s</td><td>%s</td></tr>" % (
            fmt(N), fmt_pm(m, sd), fmt(k)) for N, m, sd, k in levels)
        out.append("<table><thead><tr><th>N</th><th>final &#8496;<sub>diss</sub>/&Delta;E "
                   "(mean &plusmn; std)</th><th>members in the statistics</th></tr></thead>"
                   "<tbody>%s</tbody></table>" % rows)
        good = [(N, m) for N, m, _, _ in levels if N is not None and m is not None]
        text = []
        if len(good) >= 2:
            text.append("The final dissipated energy &#8496;<sub>diss</sub>/&Delta;E goes from %s "
                        "at N = %s to %s at N = %s." % (fmt(good[0][1]), fmt(good[0][0]),
                                                         fmt(good[-1][1]), fmt(good[-1][0])))
        o = get(c, "observed_order") if isinstance(get(c, "observed_order"), dict) else {}
        p, ext, gci = num(o.get("p")), num(get(c, "richardson", "value")), num(get(c, "gci", "fine"))
        if p is not None:
            text.append("Its observed order of convergence is <b>p = %s</b> (%s; Celik et al. 2008 "
                        "on the three finest levels)%s%s." % (
                            fmt(p, 3), esc(o.get("status", "?")),
                            "" if ext is None else ", the Richardson-extrapolated value "
                            "<b>&phi;<sub>ext</sub> = %s</b>" % fmt(ext),
                            "" if gci is None else " and the grid convergence index of the finest "
                            "level <b>GCI = %.3g %%</b> (safety factor %s): the finest value is "
                            "expected within &plusmn;%.3g %% of the converged one"
                            % (100 * gci, fmt(num(get(c, "gci", "safety_factor")), 3), 100 * gci)))
            if p > 3 or p < 0.5:
                text.append('<span class="note">An order this far from the first to second order '
                            'usual for SPH suggests the levels are not yet in the asymptotic range: '
                            'take the extrapolated value and the GCI as indicative only.</span>')
        else:
            text.append("No order of convergence could be observed: %s%s." % (
                esc(o.get("status", "no result")),
                " (%s)" % esc(o.get("reason")) if o.get("reason") else ""))
        h = get(c, "observed_order_history")
        if isinstance(h, dict) and num(h.get("p")) is not None:
            text.append("The whole history &#8496;<sub>diss</sub>/&Delta;E(t/T) converges with "
                        "order %s (%s)." % (fmt(num(h.get("p")), 3), esc(h.get("status", "?"))))
        out.append("<p>%s</p>" % " ".join(text))
    elif study.kind == "ensemble":
        e = study.ensembles[0] if study.ensembles else None
        d = e.data if e else {}
        out.append("<p>Final dissipated energy &#8496;<sub>diss</sub>/&Delta;E = <b>%s</b> "
                   "(mean &plusmn; std over %s members in the statistics) at N = %s.</p>" % (
                       fmt_pm(get(d, "final", "E_diss_over_dE", "mean"),
                              get(d, "final", "E_diss_over_dE", "std")),
                       fmt(get(d, "members_in_statistics", default=len(e.members) if e else None)),
                       fmt(e.N if e else None)))
    else:
        d = study.run.data
        out.append("<p>Final dissipated energy &#8496;<sub>diss</sub>/&Delta;E = <b>%s</b>; its "
                   "shares: laminar viscous %s, turbulent viscous %s, numerical %s.</p>" % (
                       fmt(num(get(d, "final", "E_diss_over_dE"))),
                       fmt(num(get(d, "final", "share_E_V")), 3),
                       fmt(num(get(d, "final", "share_E_V_turb")), 3),
                       fmt(num(get(d, "final", "share_E_N")), 3)))
    out.append(balance_summary(study))
    walls = [num(get(r.data, "wall_seconds")) for r in study.runs()]
    walls = [w for w in walls if w is not None]
    if walls:
        out.append("<p>Cost: %d run%s, %s s of wall time in all (the longest %s s).</p>"
                   % (len(walls), "" if len(walls) == 1 else "s", fmt(sum(walls), 4), fmt(max(walls), 4)))
    return "".join(out)


CAPTIONS = {
    "energy": (
        "How the dissipated energy splits between the terms of the model, for %(source)s: "
        "&#8496;<sub>V</sub> laminar viscous (the liquid's viscosity &mu;), "
        "&#8496;<sub>V</sub><sup>turb</sup> turbulent viscous (the LES eddy viscosity), "
        "&#8496;<sub>N</sub> numerical (density diffusion, particle shifting and the corrections "
        "for tensile instability and wall crossings: devices of the scheme that a real liquid does "
        "not have) and their sum &#8496;<sub>diss</sub> (black), all over &Delta;E. The dashed grey "
        "line, on the right axis, is the tank's vertical position y<sub>tank</sub> in metres. Where "
        "&#8496;<sub>N</sub> dominates, the dissipation is numerical rather than physical; its share "
        "should shrink as N grows (cf. the paper's Figs. 4, 7 and 9, left)."),
    "dissipation": (
        "The total dissipated energy &#8496;<sub>diss</sub>/&Delta;E against time, one curve per "
        "resolution N: the mean over the ensemble's members, with a band and error bars of "
        "&plusmn; one standard deviation over the members (the spread the seeded initial "
        "perturbation causes). Curves that approach each other as N grows show convergence; the "
        "band shows how far a single run can be from the mean (cf. Figs. 7 and 9, right)."),
    "force": (
        "The vertical force F<sub>y</sub> of the walls on the liquid, in N per metre of depth (for "
        "an ensemble the mean per N), low-pass filtered to remove the acoustic noise of the weakly "
        "compressible liquid. The dashed grey line is M (g + a<sub>tank</sub>), the force that would "
        "carry the liquid along as a rigid body (M: the liquid's mass per metre, a<sub>tank</sub>: "
        "the tank's acceleration); the difference is the sloshing force, largest at the impacts on "
        "the floor and the roof (cf. Fig. 10)."),
    "work": (
        "Solid: W<sub>ext</sub><sup>dyn</sup>/&Delta;E, with W<sub>ext</sub><sup>dyn</sup> = &int; "
        "v<sub>tank</sub> [F<sub>y</sub> &minus; M (g + a<sub>tank</sub>)] dt the work of the "
        "sloshing part of the wall force (paper eq. 9), which a force sensor on a real tank "
        "measures; dashed: &#8496;<sub>diss</sub>/&Delta;E from the energy budget. They differ by "
        "the change of the liquid's mechanical energy relative to the tank plus v<sub>tank</sub> "
        "&Sigma; m v (tank speed times the liquid's momentum relative to the tank), so during the "
        "motion W<sub>ext</sub><sup>dyn</sup> can exceed &#8496;<sub>diss</sub> or be negative; "
        "once the liquid has settled they agree (cf. Fig. 11)."),
    "tank": (
        "Coupled cases only: the tank's vertical position y<sub>tank</sub> in metres, mean per N "
        "with a band of &plusmn; one standard deviation over the members. The tank on its spring is "
        "moved by the liquid, so how fast its oscillation decays shows how much energy the sloshing "
        "removes (cf. Fig. 12)."),
    "convergence": (
        "Left: the distance of each level's final &#8496;<sub>diss</sub>/&Delta;E from the "
        "Richardson-extrapolated value &phi;<sub>ext</sub>, log&ndash;log, with a dashed line of "
        "slope &minus;p, the observed order. Right: the level means with error bars of &plusmn; one "
        "standard deviation over the members, &phi;<sub>ext</sub> (red, dashed) and the band "
        "&phi;<sub>N</sub> (1 &plusmn; GCI) around the finest level (green): the grid convergence "
        "index (Roache) is the estimated relative error of the finest value."),
}


def write_report(out_dir):
    notes = []
    kind = detect_kind(out_dir)
    study = Study(out_dir, kind, notes)
    page = Page(out_dir)
    case = study.case
    info = [("report", '<a href="%s">%s</a> (%s)' % (esc(study.top_name), esc(study.top_name),
                                                     fmt(get(study.top, "schema", default="no schema")))),
            ("case", fmt(case.get("name"))), ("fluid", fmt(get(case, "fluid", "name"))),
            ("motion law", fmt(get(case, "motion", "law"))),
            ("f<sub>0</sub> [Hz]", fmt(num(get(case, "motion", "f")))),
            ("simulated periods", fmt(num(get(case, "time", "periods")))),
            ("output interval [T]", fmt(num(get(case, "time", "output_interval")))),
            ("program version", fmt(get(study.top, "version")))]
    if study.kind != "run":
        info.append(("levels" if study.kind == "convergence" else "N",
                     fmt([("%g" % e.N) if e.N is not None else "?" for e in study.ensembles])))
    warn = []
    for obj, label in [(study.top, study.top_name)] + [(r.data, r.rel) for r in study.runs()]:
        st = get(obj, "status")
        if isinstance(st, str) and st not in ("ok", "success", "passed"):
            msg = get(obj, "error") or get(obj, "message") or ""
            warn.append("%s: status %s%s" % (esc(label), esc(st), (": " + esc(msg)) if msg else ""))
    summary = key_results(study)
    if warn:
        summary = '<div class="warn">%s</div>' % "<br>".join(warn) + summary
    page.add("summary", "Summary", summary)
    page.add("study", "The study", describe_case(study) + "<table>%s</table>" % "".join(
        "<tr><th>%s</th><td>%s</td></tr>" % kv for kv in info))

    try:
        source = esc(study.finest()[0])
    except Skip:
        source = "the study"
    page.figure("energy", "Energy components", lambda: fig_energy(study),
                CAPTIONS["energy"] % {"source": source})
    page.figure("dissipation", "Ensemble dissipation", lambda: fig_dissipation(study),
                CAPTIONS["dissipation"])
    page.figure("force", "Vertical force", lambda: fig_force(study), CAPTIONS["force"])
    page.figure("work", "Hydrodynamic work", lambda: fig_work(study), CAPTIONS["work"])
    page.figure("tank", "Tank position", lambda: fig_tank(study), CAPTIONS["tank"])
    if study.kind == "convergence":
        page.figure("convergence", "Convergence", lambda: fig_convergence(study),
                    CAPTIONS["convergence"])
        page.add("order", "Observed order, Richardson value, GCI",
                 "<p>The observed order p solves the relation of Celik et al. (2008, J. Fluids Eng. "
                 "130, 078001) between the final ensemble means of the three finest levels, for any "
                 "refinement ratio; the history order solves it for the RMS differences between "
                 "the mean &#8496;<sub>diss</sub>/&Delta;E histories of consecutive levels. A "
                 "status other than monotone (oscillatory, divergent, round-off) gives no order; "
                 "the reason says why.</p>" + convergence_table(study))
    if study.ensembles:
        page.add("ensembles", "Ensembles", ensemble_table(study))
    page.add("runs", "Runs: final values, energy balance, cost",
             "<p>One row per run: its report, seed, size and cost (particle-steps per wall second; "
             "acoustic throughput = particles &times; simulated time &times; c<sub>0</sub>/h per "
             "wall second), the final &#8496;<sub>diss</sub>/&Delta;E with the shares of "
             "&#8496;<sub>V</sub>, &#8496;<sub>V</sub><sup>turb</sup> and &#8496;<sub>N</sub> in it, "
             "and the energy balance: the largest |R|/&Delta;E of the residual over every checked "
             "time step against the tolerance.</p>" + run_table(study))
    if notes:
        page.add("notes", "Notes", "<ul>%s</ul>" % "".join("<li>%s</li>" % esc(n) for n in notes))

    title = "%s: %s" % (case.get("name", os.path.basename(os.path.abspath(out_dir))),
                        KIND_TITLE.get(study.kind, study.kind))
    nav = "".join('<a href="#%s">%s</a>' % (sid, esc(t)) for sid, t, _ in page.sections)
    body = "".join('<section id="%s"><h2>%s</h2>%s</section>\n' % (sid, esc(t), b)
                   for sid, t, b in page.sections)
    doc = ('<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
           '<title>%s</title>\n<style>%s</style>\n</head>\n<body>\n<h1>%s</h1>\n'
           '<p class="sub">Energy dissipation of liquid sloshing in a heaved tank, &delta;-LES-SPH '
           '(slosh-study report)</p>\n<nav>%s</nav>\n%s'
           '<p class="note">Written by reports/make_report.py from the JSON reports in this folder.</p>\n'
           '</body>\n</html>\n' % (esc("slosh: " + title), CSS, esc(title), nav, body))
    tmp = os.path.join(out_dir, ".report.html.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(doc)
    os.replace(tmp, os.path.join(out_dir, "report.html"))
    return os.path.join(out_dir, "report.html")


def main(argv):
    args = argv[1:]
    if any(a in ("-h", "--help") for a in args):
        print(__doc__.strip())
        return 0
    if not args:
        print("%s: usage: make_report.py DIR [DIR...]" % PROG, file=sys.stderr)
        return 2
    for d in args:
        if not os.path.isdir(d):
            print("%s: %s: not a directory" % (PROG, d), file=sys.stderr)
            return 2
        if detect_kind(d) is None:
            print("%s: %s: no report JSON (convergence.json, ensemble.json or run.json)" % (PROG, d),
                  file=sys.stderr)
            return 2
        if not os.access(d, os.W_OK | os.X_OK):
            print("%s: %s: not writable (report.html and the figures go there)" % (PROG, d),
                  file=sys.stderr)
            return 2
    try:
        for d in args:  # every DIR's input, before the first file is written
            validate_dir(d)
    except InputFailure as e:
        print("%s: %s" % (PROG, e), file=sys.stderr)
        return 2

    def body():
        try:
            with warnings.catch_warnings():
                # the statistics of a study whose members all failed are empty: the page says so
                warnings.filterwarnings("ignore", message="Mean of empty slice")
                for d in args:
                    print(write_report(d))
        except InputFailure as e:
            print("%s: %s" % (PROG, e), file=sys.stderr)
            return 2
        except OSError as e:  # e.g. the folder became read-only, or the disk is full
            print("%s: cannot write the report: %s" % (PROG, e), file=sys.stderr)
            return 2
        return 0

    return run_with_matplotlib(body, PROG)


def run_with_matplotlib(body, prog):
    """body() with numpy and matplotlib.pyplot (Agg backend) imported into this module's np
    and plt, and MPLCONFIGDIR pointed at a temporary folder when unset (so that nothing is
    written to the home directory); its exit code, or 3 when they cannot be imported."""
    global np, plt
    mpl_tmp = None
    if not os.environ.get("MPLCONFIGDIR"):
        mpl_tmp = tempfile.mkdtemp(prefix="slosh-mpl-")
        os.environ["MPLCONFIGDIR"] = mpl_tmp
    try:
        try:
            import numpy
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot
        except ImportError as e:
            print("%s: matplotlib and numpy are required (Debian: apt-get install python3-matplotlib "
                  "python3-numpy; run with /usr/bin/python3): %s" % (prog, e), file=sys.stderr)
            return 3
        np, plt = numpy, matplotlib.pyplot
        return body()
    finally:
        if mpl_tmp:
            shutil.rmtree(mpl_tmp, ignore_errors=True)

if __name__ == "__main__":
    sys.exit(main(sys.argv))
