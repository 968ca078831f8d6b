#!/usr/bin/python3
"""Render Figs. 8, 9 and 10 of the paper from the trajectories ecoflight-plan wrote.

Usage: /usr/bin/python3 scripts/plot_trajectories.py [results_dir] [figures_dir]
Reads docs/results/takeoff_light_tf22.csv (Fig. 8); landing_tf22.csv (Fig. 9, the best of the
multi-start), landing_tf22_free_fall_forced.csv and landing_bounds.csv (scripts/fig9_fidelity.sh);
landing_fig10_tf*_incentive_{on,off}.csv and fig10_multistart.csv (Fig. 10, scripts/fig10_sweep.sh);
writes PNGs to docs/figures/. Every number plotted comes from those files (energy = trapezoid of the
power_W column); the paper's numbers are the ones printed in the paper (36.47 kJ, ~16 s, ~2 s of
free fall).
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


PAPER_LANDING_KJ = 36.47
PAPER_ARRIVAL_S = 16.0


def arrival_s(d, x_pad, radius=0.5):
    """First time within `radius` of the pad, interpolated between nodes (as arrival_time_s)."""
    prev = None
    for k in range(len(d["t_s"])):
        dist = ((d["x"][k] - x_pad) ** 2 + d["y"][k] ** 2 + d["z"][k] ** 2) ** 0.5
        if dist <= radius:
            if prev is None:
                return d["t_s"][k]
            a = (prev - radius) / (prev - dist)
            return d["t_s"][k - 1] + a * (d["t_s"][k] - d["t_s"][k - 1])
        prev = dist
    return float("nan")


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def fig9(best, forced, bounds, path):
    x_pad = best["x"][-1]
    b = {(r["mass_kg"], r["drag"], r["tilt"], r["incentive"]): r for r in bounds}
    paper_case = b[("2.57", "body", "euler_box", "on")]
    no_inc = b[("2.57", "body", "euler_box", "off")]
    t_bound = float(paper_case["arrival_bound_s"])
    fig, ax = plt.subplots(2, 2, figsize=(13, 8))
    a = ax[0][0]
    for d, style, name in ((best, "-", "ours (best of the multi-start)"), (forced, "--", "free fall forced (0.3-2.0 s)")):
        a.plot(d["t_s"], d["z"], style, color="C0", label=f"altitude z, {name}")
        a.plot(d["t_s"], [x_pad - x for x in d["x"]], style, color="C1", label=f"distance to go in x, {name}")
    a.axvspan(0, t_bound, color="0.85", label=f"no landing arrives before {t_bound:.2f} s (bound)")
    a.axvline(float(no_inc["arrival_bound_s"]), color="0.4", ls=":", label=f"bound without the incentive {float(no_inc['arrival_bound_s']):.2f} s")
    a.axvline(PAPER_ARRIVAL_S, color="C3", ls="--", label="paper: arrival ~16 s")
    a.axvline(arrival_s(best, x_pad), color="C2", label=f"ours: arrival {arrival_s(best, x_pad):.2f} s")
    a.set(xlabel="t [s]", ylabel="[m]", title="altitude and distance to the pad")
    a.legend(fontsize=7)
    a = ax[0][1]
    for i in range(1, 5):
        a.plot(best["t_s"], best[f"w{i}"], lw=0.8, label=f"motor {i} (ours)")
    mean_forced = [sum(forced[f"w{i}"][k] for i in range(1, 5)) / 4 for k in range(len(forced["t_s"]))]
    a.plot(forced["t_s"], mean_forced, "k--", lw=1, label="mean motor, free fall forced")
    a.axvspan(0.3, 2.0, color="C3", alpha=0.12, label="paper: motors at zero ~2 s")
    a.set(xlabel="t [s]", ylabel="angular velocity [rad/s]", title="motor speeds")
    a.legend(fontsize=7)
    a = ax[1][0]
    eb, ef = cumulative_energy_kJ(best), cumulative_energy_kJ(forced)
    a.plot(best["t_s"], eb, label=f"ours {eb[-1]:.2f} kJ")
    a.plot(forced["t_s"], ef, "--", label=f"free fall forced {ef[-1]:.2f} kJ")
    a.axhline(PAPER_LANDING_KJ, color="C3", ls="--", label=f"paper {PAPER_LANDING_KJ} kJ")
    a.set(xlabel="t [s]", ylabel="energy [kJ]", title="cumulative energy (eq. 28)")
    a.legend(fontsize=8)
    a = ax[1][1]
    a.axis("off")
    rows = [["", "paper", "ours"],
            ["energy", f"{PAPER_LANDING_KJ} kJ", f"{eb[-1]:.2f} kJ"],
            ["arrival (0.5 m)", "~16 s", f"{arrival_s(best, x_pad):.2f} s"],
            ["free fall", "~2 s", f"none (forced: {ef[-1]:.2f} kJ)"]]
    rows += [[f"bound {r['mass_kg']} kg, {r['drag'].replace('_', ' ')}, inc. {r['incentive']}", "-",
              f"arrival >= {float(r['arrival_bound_s']):.2f} s, rest >= {float(r['rest_bound_s']):.2f} s"]
             for r in bounds if r["tilt"] == "euler_box"]
    t = a.table(cellText=rows, loc="center", cellLoc="left", colWidths=[0.42, 0.16, 0.42])
    t.auto_set_font_size(False)
    t.set_fontsize(8)
    t.scale(1, 1.35)
    a.set_title("ours against the paper, and the minimum-time bound (Euler box)")
    fig.suptitle("Fig. 9: landing, tf = 22 s, k = 3, 2.57 kg")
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
    f9f = os.path.join(res, "landing_tf22_free_fall_forced.csv")
    f9b = os.path.join(res, "landing_bounds.csv")
    if all(os.path.exists(f) for f in (f9, f9f, f9b)):
        fig9(load(f9), load(f9f), read_rows(f9b), os.path.join(figs, "fig9_landing.png"))
    series = {"on": {}, "off": {}}
    for p in glob.glob(os.path.join(res, "landing_fig10_tf*_incentive_*.csv")):
        m = re.search(r"tf([0-9.]+)_incentive_(on|off)", p)
        if m:
            series[m.group(2)][float(m.group(1))] = cumulative_energy_kJ(load(p))[-1]
    starts = os.path.join(res, "fig10_multistart.csv")
    if series["on"] or series["off"]:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for key, label, color in (("on", "with landing incentive", "C0"), ("off", "without landing incentive", "C1")):
            tfs = sorted(series[key])
            ax.plot(tfs, [series[key][t] for t in tfs], "o-", color=color, label=label + " (best start)")
        if os.path.exists(starts):
            rows = [r for r in read_rows(starts) if r["candidate"] == "1" and r["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
            for key, color in (("on", "C0"), ("off", "C1")):
                pts = [(float(r["tf_s"]), float(r["energy_J"]) / 1000.0) for r in rows if r["incentive"] == key]
                if pts:
                    ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=14, facecolors="none", edgecolors=color,
                               label=f"every converged start ({key})")
            failed = sorted({float(r["tf_s"]) for r in read_rows(starts)} - set(series["on"]) - set(series["off"]))
            for tf in failed:
                ax.axvline(tf, color="0.7", ls=":", lw=1)
        ax.set(xlabel="tf [s]", ylabel="energy [kJ]",
               title="Fig. 10: landing energy vs tf, multi-start (N = 500, ground contact)\n(dotted: tf where no start converged)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        out = os.path.join(figs, "fig10_energy_vs_tf.png")
        fig.savefig(out, dpi=110)
        plt.close(fig)
        print("wrote", out)


if __name__ == "__main__":
    main()
