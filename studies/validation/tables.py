#!/usr/bin/python3
"""studies/validation/tables.py: the validation study's results as Markdown tables.

Usage: tables.py OUT           the tables, as Markdown, on stdout
       tables.py --html OUT    the study's report page OUT/report.html: the same tables, each
                               finding's figure (OUT/findings/, studies/validation/figures.py)
                               and links to each study's own report (OUT/NAME/report.html)

OUT is a validation study's output folder (studies/validation/run --out), or a folder that
holds its collected copy (reports/validation/). The tables are read from OUT/validation.json
("slosh-validation.summary/1") and, for the differences between levels over time, from the
levels' OUT/NAME/N*/ensemble.json where they are there; they are printed one section per
finding of docs/VALIDATION.md, in the order and with the keys that document names:

  1. water's shares of E_diss per N, beside the paper's (findings.water_dissipation_shares)
  2. the same for oil (findings.oil_laminar_share)
  3. water's final E_diss/dE per N, the differences between levels with their standard
     errors, and the observed orders (findings.water_convergence, studies.water-forced);
     where the levels' ensemble.json are beside the summary (OUT/NAME/N*/), also the
     differences of the ensemble means every half period
  4. the same for oil, with the spread of the means and oil's std/mean over water's
  5. W_ext_dyn/dE against E_diss/dE at the finest level (findings.W_ext_dyn_vs_experiment)
  6. the coupled tank: its motion, and the loss split between liquid and friction
     (findings.coupled_tank_motion)
  and the energy balance of every level (studies.NAME.levels[].max_abs_residual_over_dE).

Numbers are means +- sample standard deviations over the members in the statistics, n of
them. A study that has not run (yet) prints "not yet run". The tables show what the study
gave; the paper's values are there for reference only.

Exit codes: 0 done; 2 bad input (no or malformed validation.json, or one whose entries have
unexpected types), or OUT/report.html cannot be written.
"""

import html
import json
import math
import os
import signal
import sys
import tempfile

PROG = "studies/validation/tables.py"
SUMMARY_SCHEMA = "slosh-validation.summary/1"
STUDIES = ("water-forced", "oil-forced", "water-coupled", "oil-coupled")
# the figure of each section of render(), by its number (studies/validation/figures.py)
FIGURES = {"1": "finding1-water-shares.png", "2": "finding2-oil-shares.png",
           "3": "finding3-water-convergence.png", "4": "finding4-oil-convergence.png",
           "5": "finding5-work.png", "6": "finding6-coupled-tank.png"}


class BadInput(Exception):
    pass


def number(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
        else None


def get(d, *keys):
    for k in keys:
        if isinstance(d, dict):
            d = d.get(k)
        elif isinstance(d, list) and isinstance(k, int) and -len(d) <= k < len(d):
            d = d[k]
        else:
            return None
    return d


def g(v, digits=3):
    v = number(v)
    return "–" if v is None else "%.*g" % (digits, v)


def pm(s, digits=3):
    """mean +- std of a {"mean", "std"} entry."""
    m, sd = number(get(s, "mean")), number(get(s, "std"))
    if m is None:
        return "–"
    return g(m, digits) if sd is None else "%s ± %s" % (g(m, digits), g(sd, 2))


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def levels(summary, name):
    return [l for l in get(summary, "studies", name, "levels") or [] if isinstance(l, dict)]


def shares_section(summary, name, paper):
    lv = levels(summary, name)
    if not lv:
        return "not yet run"
    rows = []
    # (label, key, where, the paper's key: its E_N is E_delta + E_shift)
    for label, key, where, pkey in (
            ("E_V_turb", "share_E_V_turb", "final_shares", "share_E_V_turb"),
            ("E_N, slosh's (E_delta + E_shift + E_tic + E_hyd + E_wall)", "share_E_N",
             "final_shares", None),
            ("E_delta + E_shift (the paper's E_N)", "share_E_delta_plus_E_shift",
             "final_shares_of_E_N_terms", "share_E_N"),
            ("E_V", "share_E_V", "final_shares", "share_E_V"),
            ("E_delta", "share_E_delta", "final_shares_of_E_N_terms", None),
            ("E_shift", "share_E_shift", "final_shares_of_E_N_terms", None),
            ("E_tic", "share_E_tic", "final_shares_of_E_N_terms", None)):
        p = number(paper.get(pkey)) if pkey else None
        rows.append([label] + [pm(get(l, where, key)) for l in lv] + [g(p) if p else ""])
    n = sorted({number(get(l, "final_shares", "share_E_V", "n")) for l in lv} - {None})
    head = ["share of E_diss"] + ["N = %s" % l.get("N", "?") for l in lv] + [
        "the paper (N = %s, %s T)" % (paper.get("N", "?"), paper.get("t_over_T", "?"))]
    return ("t/T = %s, n = %s members per level\n\n" % (
        g(get(lv[-1], "t_over_T_end")), "/".join("%g" % x for x in n) or "?") + table(head, rows))


def level_history(out, level):
    """(t/T, ensemble-mean E_diss/dE) of a level of the summary, from its ensemble.json
    beside it (OUT/path/ensemble.json), or None where it is not there. figures.py draws the
    same histories."""
    path = level.get("path") if isinstance(level, dict) else None
    e = read_json(os.path.join(out, path, "ensemble.json")) if isinstance(path, str) else None
    t, m = get(e, "t_over_T"), get(e, "E_diss_over_dE", "mean")
    if isinstance(t, list) and isinstance(m, list) and len(t) == len(m) and t:
        return t, m
    return None


def history_table(out, lv):
    """The differences of the ensemble-mean E_diss/dE between successive levels every half
    period, from the levels' ensemble.json (None where they are not there)."""
    hist = [level_history(out, l) for l in lv]
    if None in hist:
        return None
    end = min(h[0][-1] for h in hist)
    xs = [0.5 * k for k in range(2, int(2 * end + 1e-9) + 1)]
    if not xs:
        return None

    def at(h, x):  # the value at the grid point nearest to t/T = x
        t, m = h
        i = min(range(len(t)), key=lambda k: abs(t[k] - x))
        return number(m[i])

    # the differences between successive levels at each x, then the ratio of each two
    diffs = [[difference(at(hb, x), at(ha, x)) for x in xs] for ha, hb in zip(hist, hist[1:])]
    Ns = [l.get("N", "?") for l in lv]
    rows = [["N = %s − %s" % (Ns[i + 1], Ns[i])] + [g(d) for d in row]
            for i, row in enumerate(diffs)]
    for i, (lo, hi) in enumerate(zip(diffs, diffs[1:])):
        rows.append(["ratio (N = %s − %s) / (%s − %s)" % (Ns[i + 2], Ns[i + 1], Ns[i + 1], Ns[i])]
                    + ["–" if q is None else "%.2f" % q
                       for q in (ratio(d2, d1) for d1, d2 in zip(lo, hi))])
    return table(["E_diss/ΔE, ensemble means"] + ["t/T = %g" % x for x in xs], rows)


def difference(a, b):
    return a - b if a is not None and b is not None else None


def read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def convergence_section(summary, name, finding, out=None):
    lv = [l for l in levels(summary, name) if number(get(l, "final_E_diss_over_dE", "mean"))
          is not None]
    if not lv:
        return "not yet run"
    rows = []
    for l in lv:
        e = l["final_E_diss_over_dE"]
        n = number(e.get("n"))
        rows.append(["N = %s" % l.get("N", "?"), "%s (n = %s)" % (pm(e), "?" if n is None else "%g" % n),
                     g(ratio(get(e, "std"), get(e, "mean"))),
                     pm(get(l, "final_W_ext_dyn_over_dE")),
                     g(get(l, "max_abs_residual_over_dE"), 2)])
    text = [table(["level", "final E_diss/ΔE, mean ± std", "std / mean",
                   "final W_ext_dyn/ΔE", "max \\|R\\|/ΔE"], rows), ""]
    for a, b in zip(lv, lv[1:]):
        ea, eb = a["final_E_diss_over_dE"], b["final_E_diss_over_dE"]
        d = eb["mean"] - ea["mean"]
        se = None
        na, nb = number(ea.get("n")), number(eb.get("n"))
        if all(number(x) is not None for x in (ea.get("std"), eb.get("std"))) and na and nb:
            se = math.sqrt(ea["std"] ** 2 / na + eb["std"] ** 2 / nb)
        text.append("- N = %s − %s: %s%s (the difference of the means%s)"
                    % (b.get("N", "?"), a.get("N", "?"), g(d),
                       " ± %s" % g(se, 2) if se is not None else "",
                       ", ± its standard error" if se is not None else ""))
    for key, what in (("observed_order", "final E_diss/ΔE"),
                      ("observed_order_history", "E_diss/ΔE(t/T)")):
        o = get(summary, "studies", name, key) or {}
        p = number(o.get("p"))
        text.append("- observed order of the %s (`%s`): %s, status %s%s"
                    % (what, key, g(p) if p is not None else "none", o.get("status", "?"),
                       " (%s)" % o["reason"] if o.get("reason") else ""))
    if isinstance(finding, dict):
        if number(finding.get("relative_spread_of_means")) is not None:
            text.append("- spread of the level means, (max − min)/mean: %s"
                        % g(finding["relative_spread_of_means"]))
        so = finding.get("std_over_mean_oil_over_water")
        if isinstance(so, dict) and so:
            text.append("- std/mean of oil over water's, per N: %s"
                        % ", ".join("N = %s: %s" % (k, g(v)) for k, v in so.items()))
        if number(finding.get("std_finest_over_coarsest")) is not None:
            text.append("- std of the finest level over the coarsest's: %s"
                        % g(finding["std_finest_over_coarsest"]))
    h = history_table(out, lv) if out and len(lv) >= 2 else None
    if h:
        text += ["", "The differences of the ensemble means every half period (a ratio below "
                 "1 means that the differences shrink with N there):", "", h]
    return "\n".join(text)


def ratio(a, b):
    a, b = number(a), number(b)
    return a / b if a is not None and b else None


def work_section(finding):
    rows = []
    for fluid in ("water", "oil"):
        f = get(finding, fluid)
        if isinstance(f, dict):
            rows.append([fluid, f.get("N", "?"), g(f.get("t_over_T")),
                         pm(f.get("W_ext_dyn_over_dE")), pm(f.get("E_diss_over_dE")),
                         g(f.get("W_ext_dyn_over_E_diss"))])
        else:
            rows.append([fluid, "not yet run", "", "", "", ""])
    return ("The paper's 6 % / 16 % are differences against the experiment, which is not "
            "available (`comparable`: false).\n\n"
            + table(["liquid", "N", "t/T", "final W_ext_dyn/ΔE", "final E_diss/ΔE",
                     "W_ext_dyn / E_diss"], rows))


def coupled_section(finding):
    rows = []
    for fluid in ("water", "oil"):
        f = get(finding, fluid)
        if not isinstance(f, dict):
            rows.append([fluid] + ["not yet run"] + [""] * 9)
            continue
        t = f.get("tank") or {}
        n = number(get(f, "E_diss_over_dE", "n"))
        rows.append([fluid, f.get("N", "?"), "%s (n = %s)" % (pm(f.get("E_diss_over_dE")),
                                                              "?" if n is None else "%g" % n),
                     pm(f.get("E_friction_over_dE")), pm(f.get("liquid_share_of_dissipation")),
                     g(t.get("frequency_hz"), 4), g(t.get("rigid_liquid_frequency_hz"), 4),
                     g(t.get("amplitude_last_period_over_A")), g(t.get("y_std_end_over_A"), 2),
                     g(t.get("y_std_max_over_A"), 2), g(f.get("t_over_T"))])
    below = get(finding, "water_amplitude_below_oil")
    # per whole period: the mean y_tank's half peak-to-peak and the largest std, / A
    periods = []
    for fluid in ("water", "oil"):
        t = get(finding, fluid, "tank")
        t = t if isinstance(t, dict) else {}
        for key, label, digits in (("half_peak_to_peak_per_period_over_A",
                                    "half peak-to-peak of the mean y_tank / A", 3),
                                   ("y_std_max_per_period_over_A",
                                    "largest std of y_tank / A", 2)):
            v = t.get(key)
            if isinstance(v, list) and v:
                periods.append([fluid, label] + [g(x, digits) for x in v])
    width = max((len(r) for r in periods), default=0)
    extra = ""
    if periods:
        extra += "\n\n" + table(["liquid", "per period"] + [str(k) for k in range(1, width - 1)],
                                 [r + [""] * (width - len(r)) for r in periods])
    amp = []
    for fluid in ("water", "oil"):
        a = get(finding, fluid, "tank", "members_half_peak_to_peak_last_period_over_A")
        if isinstance(a, dict) and number(a.get("mean")) is not None:
            amp.append("%s %s (n = %s)" % (fluid, pm(a), a.get("n")))
    if amp:
        extra += ("\n\n- the members' half peak-to-peak of y_tank in the last period / A: "
                  + "; ".join(amp))
    e0 = []
    for fluid in ("water", "oil"):
        f = get(finding, fluid)
        if isinstance(f, dict) and number(get(f, "E_diss_over_E_tank0", "mean")) is not None:
            e0.append("%s E_diss %s, E_friction %s" % (fluid, pm(f.get("E_diss_over_E_tank0")),
                                                       pm(f.get("E_friction_over_E_tank0"))))
    if e0:
        extra += "\n- the losses at the end over the tank's energy at t = 0: " + "; ".join(e0)
    for key in ("water_minus_oil_last_period_amplitude", "water_minus_oil_E_diss_over_E_tank0"):
        w = get(finding, key)
        if isinstance(w, dict) and number(w.get("difference")) is not None:
            extra += ("\n- water minus oil (`%s`): %s ± %s (standard error), Welch t = %s, "
                      "df = %s, two-sided p = %s"
                      % (key, g(w.get("difference")), g(w.get("standard_error")), g(w.get("t")),
                         g(w.get("df")), g(w.get("p_two_sided"))))
    return (table(["liquid", "N", "final E_diss/ΔE", "final E_friction/ΔE",
                   "liquid's share of the loss", "tank frequency [Hz]",
                   "rigid-liquid frequency [Hz]", "amplitude, last period / A",
                   "y std at the end / A", "largest y std / A", "t/T"], rows)
            + "\n\n- water's tank below oil's in the last period (`water_amplitude_below_oil`): %s"
            % ("not yet known" if below is None else str(below).lower()) + extra)


def balance_section(summary):
    rows = []
    for name in STUDIES:
        for l in levels(summary, name):
            rows.append([name, l.get("N"), "%s of %s" % (l.get("members_in_statistics", "?"),
                                                          l.get("members", "?")),
                         l.get("status", "?"), g(get(l, "max_abs_residual_over_dE"), 2)])
    problems = get(summary, "problems") or []
    return (table(["study", "N", "members in the statistics", "status", "max \\|R\\|/ΔE"],
                  rows) if rows else "not yet run") + (
        "\n\nProblems: " + "; ".join(" ".join(str(p).split()) for p in problems) if problems else
        "\n\nProblems: none")


def render(summary, out=None):
    F = summary.get("findings")
    if not isinstance(F, dict):
        raise BadInput("no \"findings\"")
    size = summary.get("size") or {}
    lines = ["# The validation study's results",
           "",
           "From validation.json, written %s by slosh-study %s; preset %s: forced N = %s, "
           "coupled N = %s, %s members, %s periods; complete: %s."
           % (summary.get("written", "?"), summary.get("slosh_study_version", "?"),
              summary.get("preset", "?"), size.get("forced_N", "?"), size.get("coupled_N", "?"),
              size.get("reps", "?"), size.get("periods", "?"),
              str(summary.get("complete")).lower())]
    sections = [
        ("1. Water: the shares of E_diss",
         shares_section(summary, "water-forced", get(F, "water_dissipation_shares", "paper") or {})),
        ("2. Oil: the shares of E_diss",
         shares_section(summary, "oil-forced", dict(get(F, "oil_laminar_share", "paper") or {}))),
        ("3. Water: the means against N",
         convergence_section(summary, "water-forced", F.get("water_convergence"), out)),
        ("4. Oil: the means against N",
         convergence_section(summary, "oil-forced", F.get("oil_convergence"), out)),
        ("5. W_ext_dyn and E_diss", work_section(F.get("W_ext_dyn_vs_experiment"))),
        ("6. The coupled tank", coupled_section(F.get("coupled_tank_motion"))),
        ("The energy balance of every level", balance_section(summary)),
    ]
    for title, body in sections:
        lines += ["", "## " + title, "", body]
    return "\n".join(lines) + "\n"


def inline(text):
    """One line of render()'s Markdown as HTML: escapes, `code` and **bold**."""
    out, code = [], False
    for k, part in enumerate(text.replace("\\|", "|").split("`")):
        part = html.escape(part)
        if k % 2:
            out.append("<code>%s</code>" % part)
        else:
            bits = part.split("**")
            out.append("".join("<b>%s</b>" % b if j % 2 else b for j, b in enumerate(bits)))
    return "".join(out)


def to_html(markdown, out):
    """render()'s Markdown (headings, paragraphs, lists, pipe tables) as the report page, with
    each finding's figure after its heading where OUT/findings/ has it."""
    body, table_rows, items = [], [], []

    def flush():
        if table_rows:
            head, rows = table_rows[0], table_rows[2:]
            body.append("<table>\n<tr>%s</tr>\n%s\n</table>" % (
                "".join("<th>%s</th>" % inline(c) for c in head),
                "\n".join("<tr>%s</tr>" % "".join("<td>%s</td>" % inline(c) for c in r)
                          for r in rows)))
            table_rows.clear()
        if items:
            body.append("<ul>\n%s\n</ul>" % "\n".join("<li>%s</li>" % inline(i) for i in items))
            items.clear()

    def cells(line):
        return [c.strip() for c in line.strip().strip("|").replace("\\|", "\x00").split("|")]

    for line in markdown.splitlines():
        if line.startswith("|"):
            if items:
                flush()
            table_rows.append([c.replace("\x00", "\\|") for c in cells(line)])
            continue
        if line.startswith("- "):
            if table_rows:
                flush()
            items.append(line[2:])
            continue
        flush()
        if line.startswith("# "):
            body.append("<h1>%s</h1>" % inline(line[2:]))
        elif line.startswith("## "):
            title = line[3:]
            body.append("<h2>%s</h2>" % inline(title))
            fig = FIGURES.get(title.split(".")[0])
            if fig and os.path.isfile(os.path.join(out, "findings", fig)):
                body.append('<p><img src="findings/%s" alt="%s"></p>' % (fig, html.escape(title)))
        elif line.strip():
            body.append("<p>%s</p>" % inline(line))
    flush()
    links = ['<a href="%s/report.html">%s</a>' % (n, n) for n in STUDIES
             if os.path.isfile(os.path.join(out, n, "report.html"))]
    if links:
        body.insert(2, "<p>Each study's own report: %s.</p>" % ", ".join(links))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<title>slosh: the validation study</title>\n<style>\n"
            "body { font-family: sans-serif; max-width: 70em; margin: 2em auto; "
            "padding: 0 1em; color: #222; }\n"
            "table { border-collapse: collapse; margin: 0.5em 0 1em; }\n"
            "th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; }\n"
            "th { background: #eee; }\nimg { max-width: 100%%; }\n"
            "code { background: #f4f4f4; }\n</style>\n</head>\n<body>\n%s\n</body>\n</html>\n"
            % "\n".join(body))


def write_page(out, text):
    """OUT/report.html, written atomically (a temporary file renamed over it)."""
    path = os.path.join(out, "report.html")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=".report.html.", dir=out)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as a file the page's reader opens (mkstemp: 0600)
        os.replace(tmp, path)
    except OSError as e:
        if tmp and os.path.exists(tmp):
            os.remove(tmp)
        raise BadInput("%s: cannot be written (%s)" % (path, e.strerror or e))
    return path


def main(argv):
    try:
        page = len(argv) == 3 and argv[1] == "--html"
        if page:
            argv = [argv[0], argv[2]]
        elif "--html" in argv[1:]:
            raise BadInput("--html: expected the study's output folder after it (see --help)")
        if len(argv) != 2 or argv[1] in ("-h", "--help"):
            if len(argv) == 2:
                print(__doc__.strip())
                return 0
            raise BadInput("expected one argument, the study's output folder, or --html and "
                           "the folder (see --help)")
        path = os.path.join(argv[1], "validation.json")
        try:
            with open(path, encoding="utf-8") as f:
                summary = json.load(f)
        except OSError as e:
            raise BadInput("%s: cannot be read (%s)" % (path, e.strerror or e))
        except ValueError as e:
            raise BadInput("%s: not JSON (%s)" % (path, e))
        if not isinstance(summary, dict) or summary.get("schema") != SUMMARY_SCHEMA:
            raise BadInput("%s: not a %s file" % (path, SUMMARY_SCHEMA))
        try:
            text = render(summary, argv[1])
        except BadInput as e:
            raise BadInput("%s: %s" % (path, e))
        except (TypeError, KeyError, ValueError, AttributeError, IndexError) as e:
            raise BadInput("%s: an entry of an unexpected type or shape (%s: %s)"
                           % (path, type(e).__name__, e))
        if page:
            print(write_page(argv[1], to_html(text, argv[1])))
        else:
            sys.stdout.write(text)
        return 0
    except BadInput as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 2


if __name__ == "__main__":
    # output piped into head & co.: end quietly when the reader closes the pipe
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    sys.exit(main(sys.argv))
