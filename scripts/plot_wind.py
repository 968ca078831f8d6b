#!/usr/bin/python3
"""Issue 12 figure: the airspeed each regulator settled to against the steady along-track wind,
with the EPM model's offline EPGM optimum, and the cruise energy per ground metre each paid
(eq. 28, measured on the plant). Input: the directory scripts/wind_sweep.sh wrote."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(out_dir, png):
    opt = list(csv.DictReader(open(f"{out_dir}/epgm_optimum.csv")))
    rows = [r for r in csv.DictReader(open(f"{out_dir}/wind_sweep.csv")) if r["outcome"] == "landed"]
    steady = [r for r in rows if r["scenario"] != "gusts"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    w = [float(r["tailwind_mps"]) for r in opt]
    a.plot(w, [float(r["epgm_optimum_airspeed_mps"]) for r in opt], "k-", lw=1, label="offline EPGM optimum (EPM model)")
    a.plot(w, [float(r["epm_optimum_airspeed_mps"]) for r in opt], "k--", lw=1, label="EPM optimum (calm air)")
    for obj, style, name in (("epm", "o", "paper's regulator (EPM)"), ("epgm", "s", "wind-aware regulator (EPGM)")):
        pts = sorted((float(r["steady_tailwind_mps"]), float(r["settled_airspeed_mps"])) for r in steady if r["objective"] == obj)
        if pts:
            a.plot(*zip(*pts), style, mfc="none", label=name + ", flown")
    a.set_xlabel("steady along-track wind [m/s] (tailwind > 0)")
    a.set_ylabel("airspeed [m/s]")
    a.set_title("Settled cruise airspeed")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    by = {}
    for r in steady:
        by.setdefault(float(r["steady_tailwind_mps"]), {})[r["objective"]] = float(r["cruise_eq28_Jpgm"])
    ws = sorted(k for k, v in by.items() if "epm" in v and "epgm" in v)
    b.plot(ws, [100.0 * (1.0 - by[k]["epgm"] / by[k]["epm"]) for k in ws], "s-", mfc="none", label="measured (eq. 28 on the plant)")
    b.plot(w, [100.0 * float(r["saving_fraction"]) for r in opt], "k-", lw=1, label="EPM model, offline")
    b.set_xlabel("steady along-track wind [m/s] (tailwind > 0)")
    b.set_ylabel("cruise energy per ground metre saved [%]")
    b.set_title("Wind-aware against the paper's regulator")
    b.grid(alpha=0.3)
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
