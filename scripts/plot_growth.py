#!/usr/bin/env python3
"""Plots of scripts/bench_growth.sh: optimizer time against N, lockstep throughput against vehicles.

usage: plot_growth.py RESULTS_DIR FIGURES_DIR
"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def finish(fig, ax, xlabel, ylabel, title, path):
    """Labels, grid and legend of one growth plot, then the PNG."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def plot_optimizer(results, figures):
    data = rows(f"{results}/growth_optimizer.csv")
    n = [int(r["nodes"]) for r in data]
    cold = [number(r["solve_time_s"]) for r in data]
    warm = [number(r["warm_solve_time_s"]) for r in data]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.loglog(n, cold, "o-", label="landing, cold (coarse start + N nodes)")
    ax.loglog(n, warm, "s-", label="warm re-solve from t = 1 s")
    # Linear growth through the smallest N that solved.
    first = next(((x, c) for x, c in zip(n, cold) if c), None)
    if first:
        ax.loglog(n, [first[1] * x / first[0] for x in n], ":", color="grey", label=f"linear in N (from N = {first[0]})")
    ax.axhline(0.05, color="tab:red", lw=0.8, ls="--", label="warm target 50 ms")
    ax.axhline(0.3, color="tab:orange", lw=0.8, ls="--", label="cold target 0.3 s")
    for x, c, r in zip(n, cold, data):
        if c:
            ax.annotate(f"{r['iterations']} it", (x, c), textcoords="offset points", xytext=(4, 4), fontsize=7)
    finish(fig, ax, "collocation nodes N", "solve time [s]", "Trajectory optimizer: landing solve time against N",
           f"{figures}/growth_optimizer.png")


def plot_vehicles(results, figures):
    data = rows(f"{results}/growth_vehicles.csv")
    per = defaultdict(lambda: defaultdict(list))  # layout -> vehicles -> steps/s of each plant
    for r in data:
        v = number(r["steps_per_s"])
        if v is not None:
            per[r["layout"]][int(r["vehicles"])].append(v)
    labels = {"shared": "same topics", "prefix": "a topic prefix per vehicle"}
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for layout, colour in (("shared", "tab:blue"), ("prefix", "tab:green")):
        if layout not in per:
            continue
        vs = sorted(per[layout])
        total = [sum(per[layout][v]) for v in vs]
        mean = [sum(per[layout][v]) / len(per[layout][v]) for v in vs]
        ax.plot(vs, total, "o-", color=colour, label=f"{labels[layout]}: all plants together")
        ax.plot(vs, mean, "s--", color=colour, label=f"{labels[layout]}: one plant (mean)")
    allv = sorted({v for layout in per for v in per[layout]})
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(allv, [str(v) for v in allv])
    finish(fig, ax, "vehicles on one domain (each: plant, monitor, regulator)", "lockstep steps/s",
           "Lockstep throughput against the number of vehicles (2 cores)", f"{figures}/growth_vehicles.png")


def main():
    results, figures = sys.argv[1], sys.argv[2]
    if os.path.exists(f"{results}/growth_optimizer.csv"):
        plot_optimizer(results, figures)
    if os.path.exists(f"{results}/growth_vehicles.csv"):
        plot_vehicles(results, figures)


if __name__ == "__main__":
    main()
