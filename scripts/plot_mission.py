#!/usr/bin/python3
"""Render the mission report's figures from the files ecoflight-mission writes (--report-dir).

usage: /usr/bin/python3 scripts/plot_mission.py REPORT_DIR [OUT_DIR [PREFIX]]

Reads timeline.csv (every mission tick), takeoff_plan.csv and landing_plan.csv (the flown plans,
their node times from the plan's start), plan_starts.csv and phases.csv; writes into OUT_DIR
(default REPORT_DIR): altitude_airspeed.png, power.png, energy.png and path.png, each name
preceded by PREFIX (default none; scripts/make-figures.sh uses "mission_" for docs/figures/).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"pre-flight": "tab:gray", "take-off": "tab:red", "cruise": "tab:blue", "landing": "tab:green", "landed": "tab:purple",
           "hold": "tab:orange", "aborted": "black"}


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def col(rows, name):
    return [float(r[name]) for r in rows]


def by_phase(rows):
    """Consecutive runs of rows with the same phase (each run also gets the next row, so lines join)."""
    runs, cur = [], []
    for i, r in enumerate(rows):
        if cur and r["phase"] != cur[0]["phase"]:
            runs.append(cur + [r])
            cur = []
        cur.append(r)
    if cur:
        runs.append(cur)
    return runs


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    src = argv[1]
    out = argv[2] if len(argv) > 2 else src
    prefix = argv[3] if len(argv) > 3 else ""
    os.makedirs(out, exist_ok=True)
    ticks = read(os.path.join(src, "timeline.csv"))
    if not ticks:
        print("plot_mission: empty timeline", file=sys.stderr)
        return 1
    starts = {r["plan"]: float(r["start_s"]) for r in read(os.path.join(src, "plan_starts.csv"))}
    plans = {}
    for name in ("takeoff", "landing"):
        path = os.path.join(src, name + "_plan.csv")
        if os.path.exists(path):
            plans[name] = read(path)
    usable = None

    # 1. Altitude and airspeed against distance along the route.
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for run in by_phase(ticks):
        c = COLOURS.get(run[0]["phase"], "k")
        d = col(run, "along_track_m")
        ax[0].plot(d, col(run, "z"), color=c, label=run[0]["phase"])
        ax[1].plot(d, col(run, "airspeed_mps"), color=c)
    ax[0].set_ylabel("altitude z [m]")
    ax[1].set_ylabel("airspeed [m/s]")
    ax[1].set_xlabel("distance along the route [m]")
    handles, labels = ax[0].get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax[0].legend(uniq.values(), uniq.keys(), loc="lower center", ncol=len(uniq))
    ax[0].set_title("Delivery flight: altitude and airspeed (mission ticks)")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, prefix + "altitude_airspeed.png"), dpi=110)
    plt.close(fig)

    # 2. Power against time, coloured by phase.
    fig, ax = plt.subplots(figsize=(9, 4))
    for run in by_phase(ticks):
        ax.plot(col(run, "t_s"), [p / 1000.0 for p in col(run, "power_W")], color=COLOURS.get(run[0]["phase"], "k"), label=run[0]["phase"])
    # The power the EPM model implies in cruise (d/dt of its energy), for comparison.
    cr = [r for r in ticks if r["phase"] == "cruise"]
    if len(cr) > 2:
        tc, ec = col(cr, "t_s"), col(cr, "epm_cruise_energy_J")
        pc = [(ec[i + 1] - ec[i]) / (tc[i + 1] - tc[i]) / 1000.0 for i in range(len(cr) - 1)]
        ax.plot(tc[1:], pc, "--", color="tab:cyan", label="cruise, EPM model (eq. 2): EPM x V")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), ncol=3, loc="center")
    ax.set_xlabel("simulation time [s]")
    ax.set_ylabel("motor power, eq. (28) [kW]")
    ax.set_title("Electrical power of the four motors (eq. 28, plant state at each mission tick)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, prefix + "power.png"), dpi=110)
    plt.close(fig)

    # 3. Usable energy left: eq. (28) throughout, and the paper's models (EPM in cruise).
    t = col(ticks, "t_s")
    e28 = col(ticks, "energy_eq28_J")
    frac = col(ticks, "usable_fraction")
    # usable energy = E / (1 - fraction) for any tick with E > 0
    for e, f_ in zip(e28, frac):
        if e > 0 and abs(1 - f_) > 1e-9:
            usable = e / (1 - f_)
            break
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, [100 * f_ for f_ in frac], color="tab:red", label="eq. (28) throughout")
    if usable:
        # The paper's models: eq. (28) outside the cruise, the EPM model's energy in it.
        models, cruise_eq28 = [], 0.0
        for i, r in enumerate(ticks):
            if i > 0 and ticks[i - 1]["phase"] == "cruise":
                cruise_eq28 += e28[i] - e28[i - 1]
            models.append(e28[i] - cruise_eq28 + float(r["epm_cruise_energy_J"]))
        ax.plot(t, [100 * (1 - m / usable) for m in models], color="tab:blue", label="paper's models (EPM in cruise, eq. 28 elsewhere)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("simulation time [s]")
    ax.set_ylabel("usable energy left [%]")
    ax.set_title("State of charge against the usable energy (Table 1: gamma m_batt S_batt / f)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, prefix + "energy.png"), dpi=110)
    plt.close(fig)

    # 4. x-z path: planned and flown, take-off and landing zoomed, and the whole route.
    fig = plt.figure(figsize=(10, 7))
    gs = fig.add_gridspec(2, 2)
    whole = fig.add_subplot(gs[0, :])
    for run in by_phase(ticks):
        whole.plot(col(run, "x"), col(run, "z"), color=COLOURS.get(run[0]["phase"], "k"), label=run[0]["phase"])
    whole.set_xlabel("x [m]")
    whole.set_ylabel("z [m]")
    whole.set_title("Flown path (mission ticks)")
    whole.grid(alpha=0.3)
    for i, name in enumerate(("takeoff", "landing")):
        a = fig.add_subplot(gs[1, i])
        rows = [r for r in ticks if r["phase"] == ("take-off" if name == "takeoff" else "landing")]
        if name in plans:
            a.plot(col(plans[name], "x"), col(plans[name], "z"), "k--", lw=1.2, label="planned (optimizer)")
        if rows:
            a.plot(col(rows, "x"), col(rows, "z"), color=COLOURS["take-off" if name == "takeoff" else "landing"], lw=1.5, label="flown")
        a.set_title(("Take-off" if name == "takeoff" else "Landing") + " (plan starts at t = %.2f s)" % starts.get(name, 0.0))
        a.set_xlabel("x [m]")
        a.set_ylabel("z [m]")
        a.grid(alpha=0.3)
        a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, prefix + "path.png"), dpi=110)
    plt.close(fig)
    print("plot_mission: wrote %saltitude_airspeed.png, %spower.png, %senergy.png, %spath.png to %s" % (prefix, prefix, prefix, prefix, out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
