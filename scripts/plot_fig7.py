#!/usr/bin/python3
"""Render paper Fig. 7 (airspeed, model EPM, EPM gradient and airspeed command vs time) from one or
more ecoflight-recorder output directories.

usage: /usr/bin/python3 scripts/plot_fig7.py OUT.png RUN_DIR [RUN_DIR ...]
Each RUN_DIR holds energy_state.csv and airspeed_command.csv (ecoflight-recorder --output-dir).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

OPT_V, OPT_EPM = 11.93, 42.49  # Root downwash optimum (docs/cosimulation.md, NOTES.md)


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out, runs = argv[1], argv[2:]
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for run in runs:
        energy = read(os.path.join(run, "energy_state.csv"))
        cmds = read(os.path.join(run, "airspeed_command.csv"))
        t = [int(r["sim_time_ns"]) * 1e-9 for r in energy]
        v = [float(r["airspeed_mps"]) for r in energy]
        label = f"start {v[0]:.0f} m/s"
        ax[0].plot(t, v, label=label)
        ax[1].plot(t, [float(r["epm_model_Jpm"]) for r in energy], label=label)
        ax[2].plot(t, [float(r["epm_gradient_Jpm_per_mps"]) for r in energy], label=label)
        ax[3].step([int(c["sim_time_ns"]) * 1e-9 for c in cmds], [float(c["airspeed_cmd_mps"]) for c in cmds],
                   where="post", label=label)
    for a, ref in ((ax[0], OPT_V), (ax[1], OPT_EPM), (ax[2], 0.0), (ax[3], OPT_V)):
        a.axhline(ref, color="k", lw=0.7, ls="--")
        a.axvline(4.0, color="grey", lw=0.7, ls=":")
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize=8)
    ax[0].set_ylabel("V_a [m/s]")
    ax[1].set_ylabel("EPM (eq. 2, Root) [J/m]")
    ax[1].set_ylim(40, 90)
    ax[2].set_ylabel("grad EPM (eq. 8) [J/m per m/s]")
    ax[2].set_ylim(-20, 6)
    ax[3].set_ylabel("V_a^cmd (eq. 9) [m/s]")
    ax[3].set_xlabel("simulation time [s] (regulator on at 4 s)")
    fig.suptitle(f"Fig. 7 reproduction: lockstep co-simulation, optimum {OPT_V} m/s / {OPT_EPM} J/m")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    print("wrote", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
