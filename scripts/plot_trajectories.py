#!/usr/bin/python3
"""Render Figs. 8, 9 and 10 of the paper from the trajectories ecoflight-plan wrote.

Usage: /usr/bin/python3 scripts/plot_trajectories.py [results_dir] [figures_dir]
Reads docs/results/takeoff_light_tf22.csv (Fig. 8), landing_tf22.csv (Fig. 9) and
landing_fig10_tf*_incentive_{on,off}.csv (Fig. 10); writes PNGs to docs/figures/.
Every number plotted comes from those CSVs (energy = trapezoid of the power_W column).
"""
import csv
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def cumulative_energy_kJ(d):
    t, p = d["t_s"], d["power_W"]
    e, out = 0.0, [0.0]
    for k in range(1, len(t)):
        e += 0.5 * (t[k] - t[k - 1]) * (p[k] + p[k - 1])
        out.append(e / 1000.0)
    return out


def three_panel(d, title, path):
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    e = cumulative_energy_kJ(d)
    ax[0].plot(d["t_s"], e)
    ax[0].set(xlabel="t [s]", ylabel="energy [kJ]", title=f"energy (total {e[-1]:.2f} kJ)")
    for i in range(1, 5):
        ax[1].plot(d["t_s"], d[f"w{i}"], label=f"motor {i}")
    ax[1].set(xlabel="t [s]", ylabel="angular velocity [rad/s]", title="motor speeds")
    ax[1].legend()
    for k in ("x", "y", "z"):
        ax[2].plot(d["t_s"], d[k], label=k)
    ax[2].set(xlabel="t [s]", ylabel="position [m]", title="spatial coordinates")
    ax[2].legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)


def main():
    res = sys.argv[1] if len(sys.argv) > 1 else "docs/results"
    figs = sys.argv[2] if len(sys.argv) > 2 else "docs/figures"
    os.makedirs(figs, exist_ok=True)
    f8 = os.path.join(res, "takeoff_light_tf22.csv")
    if os.path.exists(f8):
        three_panel(load(f8), "Fig. 8 (m = 1.631 kg): take-off, tf = 22 s", os.path.join(figs, "fig8_takeoff.png"))
    f9 = os.path.join(res, "landing_tf22.csv")
    if os.path.exists(f9):
        three_panel(load(f9), "Fig. 9: landing, tf = 22 s, k = 3", os.path.join(figs, "fig9_landing.png"))
    series = {"on": {}, "off": {}}
    for p in glob.glob(os.path.join(res, "landing_fig10_tf*_incentive_*.csv")):
        m = re.search(r"tf([0-9.]+)_incentive_(on|off)", p)
        if m:
            series[m.group(2)][float(m.group(1))] = cumulative_energy_kJ(load(p))[-1]
    if series["on"] or series["off"]:
        fig, ax = plt.subplots(figsize=(6, 4))
        for key, label in (("on", "with landing incentive"), ("off", "without landing incentive")):
            tfs = sorted(series[key])
            ax.plot(tfs, [series[key][t] for t in tfs], "o-", label=label)
        ax.set(xlabel="tf [s]", ylabel="energy [kJ]", title="Fig. 10: landing energy vs tf\n(N = 500, ground contact; tf without a converged solve omitted)")
        ax.legend()
        fig.tight_layout()
        out = os.path.join(figs, "fig10_energy_vs_tf.png")
        fig.savefig(out, dpi=110)
        plt.close(fig)
        print("wrote", out)


if __name__ == "__main__":
    main()
