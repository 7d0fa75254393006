#!/usr/bin/python3
"""studies/validation/figures.py: one figure per finding of the validation study.

Usage: figures.py OUT

OUT is a validation study's output folder (studies/validation/run --out). The figures are
drawn from OUT/validation.json ("slosh-validation.summary/1", its "findings") and, for the
coupled tank, from OUT/water-coupled/ensemble.json and OUT/oil-coupled/ensemble.json. They go
into OUT/findings/ (8 x 4.5 in at 100 dpi), one per finding of docs/VALIDATION.md:

  finding1-water-shares.png   water: the shares of E_V, E_V_turb and E_N of E_diss per N
                              (ensemble mean +- std), the paper's N = 400 values as lines
  finding2-oil-shares.png     the same for oil
  finding3-water-convergence.png  water: final E_diss/dE (mean +- std) against N, and the
                              std against N; the observed order in the title; below, from
                              the levels' ensemble.json (OUT/NAME/N*/), the differences of
                              the ensemble means between successive levels against t/T
  finding4-oil-convergence.png    the same for oil
  finding5-work.png           W_ext_dyn/dE against E_diss/dE at the finest level, water and oil
  finding6-coupled-tank.png   y_tank/A (mean +- std) against t/T, water and oil, with each
                              liquid's share of the system's loss in the legend; beside it
                              the members' half peak-to-peak of y_tank per period (mean +-
                              std over the members)

A figure whose data are absent (a study not run yet) is skipped and named on stdout, and a
figure of that name left from an earlier call is removed, so that OUT/findings/ holds only
figures of this summary. The figures show what the study gave; the paper's values are drawn
for reference only.

Exit codes: 0 done (also when figures were skipped); 2 bad input (no or malformed
validation.json); 3 matplotlib (3.4 or later: Debian 12 has 3.6) or numpy cannot be imported
(Debian's python3-matplotlib, python3-numpy; run with /usr/bin/python3). MPLCONFIGDIR is pointed at a temporary folder
when unset, so nothing is written to the home directory.
"""

import importlib.util
import json
import os
import sys
import textwrap

PROG = "studies/validation/figures.py"
SUMMARY_SCHEMA = "slosh-validation.summary/1"
SHARES = (("share_E_V", "E_V (laminar)"), ("share_E_V_turb", "E_V_turb (turbulent)"),
          ("share_E_N", "E_N (numerical)"))

plt = None  # matplotlib.pyplot, imported in main()


def wrapped(title):
    """A title broken into lines that fit the figure's width at font size 9."""
    return "\n".join(textwrap.wrap(title, 105))


def load_module(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


HERE = os.path.dirname(os.path.abspath(__file__))
# reports/make_report.py: its figure size, saving and matplotlib set-up
make_report = load_module("make_report", os.path.join(os.path.dirname(os.path.dirname(HERE)),
                                                      "reports", "make_report.py"))
# tables.py (standard library only): the levels' histories, read as the tables read them
tables = load_module("validation_tables", os.path.join(HERE, "tables.py"))


class BadInput(Exception):
    """exit 2 with a one-line message"""


def say(msg):
    print(msg, flush=True)


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x == x


def save(fig, out_dir, name):
    os.makedirs(out_dir, exist_ok=True)
    return make_report.save_figure(fig, out_dir, name)


def shares_figure(finding, fluid, out_dir, name):
    """Shares of E_diss per N (mean +- std over the members), with the paper's values."""
    per_level = finding.get("per_level") if isinstance(finding, dict) else None
    if not isinstance(per_level, dict) or not per_level:
        # oil's finding keeps only the finest level's shares
        shares = finding.get("shares") if isinstance(finding, dict) else None
        if isinstance(shares, dict) and number(finding.get("N")):
            per_level = {str(finding["N"]): shares}
        else:
            return None
    Ns = sorted(int(n) for n in per_level)
    fig, ax = plt.subplots(figsize=make_report.FIG_SIZE, dpi=make_report.FIG_DPI)
    width = 0.8 / len(SHARES)
    drawn = False
    paper = finding.get("paper") or {}
    for q, (key, label) in enumerate(SHARES):
        xs, ms, ss = [], [], []
        for i, N in enumerate(Ns):
            s = per_level[str(N)].get(key) if isinstance(per_level[str(N)], dict) else None
            if isinstance(s, dict) and number(s.get("mean")):
                xs.append(i + (q - 1) * width)
                ms.append(s["mean"])
                ss.append(s.get("std") if number(s.get("std")) else 0.0)
        if xs:
            bars = ax.bar(xs, ms, width, yerr=ss, capsize=3, label=label)
            # the mean on each bar: E_V's share is too small to read off the axis
            ax.bar_label(bars, labels=["%.3g" % v for v in ms], fontsize=7, padding=2)
            drawn = True
            if number(paper.get(key)):
                ax.axhline(paper[key], color=bars.patches[0].get_facecolor(), ls="--", lw=1)
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xticks(range(len(Ns)))
    ax.set_xticklabels(["N = %d" % N for N in Ns])
    ax.set_ylabel("share of E_diss at the end")
    t = finding.get("t_over_T")
    ax.set_title(wrapped("%s: shares of the dissipated energy%s (dashed: the paper, N = %s, "
                         "t/T = %s)" % (fluid, " at t/T = %g" % t if number(t) else "",
                                        paper.get("N", "?"), paper.get("t_over_T", "?"))),
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return save(fig, out_dir, name)


def level_histories(out, summary, study):
    """(N, t/T, ensemble-mean E_diss/dE) of every level of a study, from the levels'
    ensemble.json beside the summary; [] where they are not there."""
    levels = ((summary.get("studies") or {}).get(study) or {}).get("levels") or []
    rows = []
    for l in levels:
        h = tables.level_history(out, l)
        if h is not None:
            rows.append((l.get("N"),) + h)
    return sorted(rows, key=lambda r: r[0])


def convergence_figure(finding, fluid, out_dir, name, histories=()):
    """Final E_diss/dE (mean +- std) against N, and the std against N; with the levels'
    histories, below them the differences of the ensemble means between successive levels
    against t/T (an order shows as differences that shrink with N)."""
    levels = finding.get("levels") if isinstance(finding, dict) else None
    rows = [l for l in (levels or []) if isinstance(l, dict) and number(l.get("N"))
            and number(l.get("mean"))]
    if not rows:
        return None
    rows.sort(key=lambda l: l["N"])
    N = [l["N"] for l in rows]
    m = [l["mean"] for l in rows]
    s = [l["std"] if number(l.get("std")) else 0.0 for l in rows]
    pairs = list(zip(histories, histories[1:]))
    if len(pairs) >= 1:
        w, h = make_report.FIG_SIZE
        fig = plt.figure(figsize=(w, h * 1.6), dpi=make_report.FIG_DPI)
        grid = fig.add_gridspec(2, 2, height_ratios=(1, 0.8))
        a1, a2 = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
        a3 = fig.add_subplot(grid[1, :])
        for (Na, ta, ma), (Nb, tb, mb) in pairs:
            # on the coarser level's grid points that the finer one also has
            vb = dict(zip(tb, mb))
            xs = [t for t, v in zip(ta, ma) if number(v) and number(vb.get(t))]
            ys = [vb[t] - v for t, v in zip(ta, ma) if number(v) and number(vb.get(t))]
            a3.plot(xs, ys, label="N = %s − %s" % (Nb, Na))
        a3.axhline(0.0, color="grey", lw=0.8)
        a3.set_xlabel("t/T")
        a3.set_ylabel("difference of the\nensemble-mean E_diss/ΔE")
        a3.legend(fontsize=8)
        a3.grid(alpha=0.3)
    else:
        fig, (a1, a2) = plt.subplots(1, 2, figsize=make_report.FIG_SIZE,
                                     dpi=make_report.FIG_DPI)
    a1.errorbar(N, m, yerr=s, marker="o", capsize=3)
    a1.set_xlabel("N (particles across the fill height)")
    a1.set_ylabel("final E_diss/ΔE (mean ± std)")
    a1.grid(alpha=0.3)
    a2.plot(N, s, marker="s")
    a2.set_xlabel("N")
    a2.set_ylabel("std of the final E_diss/ΔE")
    a2.grid(alpha=0.3)
    order = finding.get("observed_order") or {}
    p = order.get("p")
    what = ("observed order p = %.3g (%s)" % (p, order.get("status", "")) if number(p)
            else "no observed order (%s)" % (order.get("reason") or order.get("status") or "?"))
    fig.suptitle(wrapped("%s: ensemble mean and spread against N; %s" % (fluid, what)), fontsize=9)
    return save(fig, out_dir, name)


def work_figure(finding, out_dir, name):
    """W_ext_dyn/dE against E_diss/dE at the finest level, water and oil."""
    if not isinstance(finding, dict):
        return None
    fig, ax = plt.subplots(figsize=make_report.FIG_SIZE, dpi=make_report.FIG_DPI)
    drawn = False
    for fluid in ("water", "oil"):
        f = finding.get(fluid)
        if not isinstance(f, dict):
            continue
        w, e = f.get("W_ext_dyn_over_dE") or {}, f.get("E_diss_over_dE") or {}
        if number(w.get("mean")) and number(e.get("mean")):
            ax.errorbar([e["mean"]], [w["mean"]], xerr=[e.get("std") or 0.0],
                        yerr=[w.get("std") or 0.0], marker="o", capsize=3,
                        label="%s, N = %s" % (fluid, f.get("N", "?")))
            drawn = True
    if not drawn:
        plt.close(fig)
        return None
    lo, hi = ax.get_xlim()
    ax.plot([lo, hi], [lo, hi], color="grey", lw=0.8, ls=":", label="W_ext_dyn = E_diss")
    ax.set_xlabel("final E_diss/ΔE (mean ± std)")
    ax.set_ylabel("final W_ext_dyn/ΔE (mean ± std)")
    ax.set_title(wrapped("Dynamic work of the tank motion against the dissipated energy "
                         "(no experimental data: not comparable with the paper's 6 % / 16 %)"),
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, out_dir, name)


def tank_figure(out, out_dir, name, finding=None):
    """y_tank/A (mean +- std) against t/T for the coupled water and oil ensembles; the legend
    gives each liquid's share of the system's loss (E_diss / (E_diss + E_friction)) where the
    summary's finding has it. Beside it, from the finding, the members' half peak-to-peak of
    y_tank in each period, mean +- std over the members: the decay that the two liquids
    compare on, with the spread that decides whether they differ."""
    fig, (ax, ap) = plt.subplots(1, 2, figsize=make_report.FIG_SIZE, dpi=make_report.FIG_DPI,
                                 gridspec_kw={"width_ratios": [2, 1]})
    drawn = periods_drawn = False
    for j, fluid in enumerate(("water", "oil")):
        # right: the members' half peak-to-peak of y_tank per period (mean +- std over them)
        f = finding.get(fluid) if isinstance(finding, dict) else None
        tank = f.get("tank") if isinstance(f, dict) else None
        per = tank.get("members_half_peak_to_peak_per_period_over_A") \
            if isinstance(tank, dict) else None
        if isinstance(per, list):
            pts = [(k + 1 + 0.08 * (j - 0.5), q.get("mean"), q.get("std") or 0.0)
                   for k, q in enumerate(per) if isinstance(q, dict) and number(q.get("mean"))
                   and number(q.get("std") or 0.0) is not None]
            if pts:
                ap.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[p[2] for p in pts],
                            marker="o", ms=3, capsize=3, ls="-", color="C%d" % j,
                            label="%s, n = %s" % (fluid, per[-1].get("n", "?")))
                periods_drawn = max(periods_drawn, len(per))
        e = read_json(os.path.join(out, fluid + "-coupled", "ensemble.json"))
        if not isinstance(e, dict):
            continue
        t, y = e.get("t_over_T"), e.get("y_tank")
        A = ((e.get("case") or {}).get("motion") or {}).get("A")
        if not (isinstance(t, list) and isinstance(y, dict) and isinstance(y.get("mean"), list)
                and len(y["mean"]) == len(t) and number(A) and A != 0):
            continue
        pairs = [(ti, yi, si) for ti, yi, si in
                 zip(t, y["mean"], y.get("std") or [0.0] * len(t))
                 if number(ti) and number(yi) and number(si)]
        if not pairs:
            continue
        ts = [p[0] for p in pairs]
        ms = [p[1] / A for p in pairs]
        ss = [p[2] / A for p in pairs]
        share = f.get("liquid_share_of_dissipation") if isinstance(f, dict) else None
        extra = ""
        if isinstance(share, dict) and number(share.get("mean")):
            extra = "; the liquid's share of the loss %.3g" % share["mean"]
            if number(share.get("std")):
                extra += " ± %.2g" % share["std"]
        line, = ax.plot(ts, ms, color="C%d" % j, label="%s, N = %s, %s members%s" %
                        (fluid, e.get("N", "?"), e.get("members_in_statistics", "?"), extra))
        ax.fill_between(ts, [a - b for a, b in zip(ms, ss)], [a + b for a, b in zip(ms, ss)],
                        color=line.get_color(), alpha=0.25, lw=0)
        drawn = True
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("t/T")
    ax.set_ylabel("y_tank / A (mean ± std)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    if periods_drawn:
        ap.set_xticks(range(1, periods_drawn + 1))
        ap.set_xlabel("period")
        ap.set_ylabel("members' half peak-to-peak of y_tank / A")
        ap.legend(fontsize=7)
        ap.grid(alpha=0.3)
    else:
        ap.set_axis_off()
    fig.suptitle("Coupled tank: position of the tank, water against oil (paper Fig. 12)",
                 fontsize=9)
    return save(fig, out_dir, name)


def draw(out):
    summary = read_json(os.path.join(out, "validation.json"))
    if not isinstance(summary, dict) or summary.get("schema") != SUMMARY_SCHEMA:
        raise BadInput("%s: no %s validation.json" % (out, SUMMARY_SCHEMA))
    f = summary.get("findings")
    if not isinstance(f, dict):
        raise BadInput("%s/validation.json: no \"findings\"" % out)
    out_dir = os.path.join(out, "findings")
    made, skipped = [], []
    for name, make in (
            ("finding1-water-shares.png",
             lambda n: shares_figure(f.get("water_dissipation_shares"), "water", out_dir, n)),
            ("finding2-oil-shares.png",
             lambda n: shares_figure(f.get("oil_laminar_share"), "oil", out_dir, n)),
            ("finding3-water-convergence.png",
             lambda n: convergence_figure(f.get("water_convergence"), "water", out_dir, n,
                                          level_histories(out, summary, "water-forced"))),
            ("finding4-oil-convergence.png",
             lambda n: convergence_figure(f.get("oil_convergence"), "oil", out_dir, n,
                                          level_histories(out, summary, "oil-forced"))),
            ("finding5-work.png", lambda n: work_figure(f.get("W_ext_dyn_vs_experiment"),
                                                        out_dir, n)),
            ("finding6-coupled-tank.png",
             lambda n: tank_figure(out, out_dir, n, f.get("coupled_tank_motion")))):
        (made if make(name) else skipped).append(name)
    for n in made:
        say("figure: %s" % os.path.join(out_dir, n))
    for n in skipped:
        stale = os.path.join(out_dir, n)
        if os.path.isfile(stale):
            os.remove(stale)  # drawn from an earlier summary: not this one's
        say("figure skipped (its data are absent): %s" % n)
    return made, skipped


def main(argv):
    if len(argv) != 2 or argv[1].startswith("-"):
        sys.stderr.write("%s: usage: figures.py OUT (a validation study's output folder)\n" % PROG)
        return 2

    def body():
        global plt
        plt = make_report.plt
        try:
            draw(argv[1])
        except BadInput as e:
            sys.stderr.write("%s: %s\n" % (PROG, e))
            return 2
        return 0

    return make_report.run_with_matplotlib(body, PROG)

if __name__ == "__main__":
    sys.exit(main(sys.argv))
