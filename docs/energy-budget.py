#!/usr/bin/python3
"""Draws docs/energy-budget.png, the README's figure, from a run.json.

    /usr/bin/python3 docs/energy-budget.py [RUN_JSON [PNG]]

Defaults: reports/runs/water-forced-N50-5T/run.json (water-forced, N = 50, 5 periods, seed 1;
its README says how it was run) and docs/energy-budget.png beside this script. Top: the work
of the tank motion E_ext and where it went (the dissipated energies by term) over t/T, in units
of dE; bottom: the balance residual R / dE that the run checked after every step, against the
tolerance.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RUN = os.path.join(os.path.dirname(HERE), "reports", "runs", "water-forced-N50-5T", "run.json")


def main(argv):
    run_path = argv[1] if len(argv) > 1 else RUN
    png = argv[2] if len(argv) > 2 else os.path.join(HERE, "energy-budget.png")
    with open(run_path, encoding="utf-8") as f:
        run = json.load(f)
    s, dE = run["series"], run["dE"]
    t = s["t_over_T"]

    def rel(name):
        return [x / dE for x in s[name]]

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 4.6), dpi=90, sharex=True,
                                      gridspec_kw={"height_ratios": [3, 1]})
    top.plot(t, rel("E_ext"), color="black", lw=1.6, label="E_ext (work of the tank motion)")
    top.plot(t, rel("E_diss"), color="tab:red", lw=1.6, label="E_diss = E_V + E_V_turb + E_N")
    top.plot(t, rel("E_V_turb"), color="tab:orange", lw=1.1, label="E_V_turb (turbulent viscosity)")
    top.plot(t, rel("E_N"), color="tab:blue", lw=1.1, label="E_N (numerical, net)")
    top.plot(t, rel("E_delta"), color="tab:blue", lw=0.8, ls="--", label="E_delta (in E_N)")
    top.plot(t, rel("E_shift"), color="tab:cyan", lw=0.8, ls=":", label="E_shift (in E_N)")
    top.plot(t, rel("E_V"), color="tab:green", lw=1.1, label="E_V (laminar viscosity)")
    top.set_ylabel("energy / ΔE")
    top.grid(alpha=0.3)
    top.legend(fontsize=7.5, loc="upper left", ncol=2, frameon=False)
    case = run["case"]
    top.set_title("%s, N = %d, seed %d: the energy budget (%d steps, every one checked)"
                  % (case["name"], run["N"], run["seed"], run["balance"]["checked_steps"]),
                  fontsize=9.5)
    bottom.plot(t, rel("residual"), color="tab:purple", lw=0.9, label="residual R")
    tol = run["balance"]["tolerance"]
    for sign in (1, -1):
        bottom.axhline(sign * tol, color="gray", lw=0.8, ls="--")
    bottom.set_ylim(-1.3 * tol, 1.3 * tol)
    bottom.set_ylabel("R / ΔE")
    bottom.set_xlabel("t / T")
    bottom.grid(alpha=0.3)
    bottom.text(t[-1], tol, "tolerance ", ha="right", va="bottom", fontsize=7.5, color="gray")
    fig.tight_layout()
    fig.savefig(png, format="png")
    print(png)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
