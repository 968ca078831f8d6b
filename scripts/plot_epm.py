#!/usr/bin/python3
"""Render the paper's Figs. 3 and 4 from ecoflight-epm's CSV.

usage: build/services/ecoflight-epm --from 0.25 --to 25 --step 0.25 > epm.csv 2> optima.txt
       /usr/bin/python3 scripts/plot_epm.py epm.csv docs/figures optima.txt
(scripts/make-figures.sh does both.)
"""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def read_optima(path):
    """Parses ecoflight-epm's stderr lines 'optimum root airspeed_mps=.. epm_Jpm=.. range_m=..'."""
    optima = {}
    for line in Path(path).read_text().splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0] == "optimum":
            optima[parts[1]] = {k: float(v) for k, v in (p.split("=") for p in parts[2:])}
    return optima


def main(csv_path, out_dir, optima_path):
    d = read(csv_path)
    opt = read_optima(optima_path)["root"]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    v = d["airspeed_mps"]

    # Fig. 3: EPM for the three downwash methods.
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, label, style in [("epm_root_Jpm", "Root $w_R$", "-"), ("epm_hover_Jpm", "Hover $w_H$", "--"),
                              ("epm_glauert_Jpm", "Glauert $w_G$", ":")]:
        ax.plot(v, d[key], style, lw=2, label=label)
    vo, eo = opt["airspeed_mps"], opt["epm_Jpm"]
    ax.plot([vo], [eo], "ko")
    ax.annotate(f"Root minimum\n{vo:.2f} m/s, {eo:.2f} J/m", (vo, eo), (vo + 3, eo + 60),
                arrowprops=dict(arrowstyle="->"))
    ax.set_ylim(0, 300)
    ax.set_xlim(0, max(v))
    ax.set_xlabel("airspeed $V_a$ [m/s]")
    ax.set_ylabel("EPM [J/m]")
    ax.set_title("Fig. 3: energy per metre by downwash approximation (eq. 2)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig3_epm_downwash.png", dpi=120)

    # Fig. 4: range (left) and EPM (right) vs airspeed, Root downwash.
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(v, [r / 1000 for r in d["range_root_m"]], lw=2)
    vr, rr = vo, opt["range_m"] / 1000
    a1.plot([vr], [rr], "ko")
    a1.annotate(f"{vr:.2f} m/s, {rr:.2f} km", (vr, rr), (vr + 2, rr - 1.2),
                arrowprops=dict(arrowstyle="->"))
    a1.set_ylim(0, 6.4)
    a1.axhline(5.67, color="gray", ls="--", lw=1)
    a1.text(0.5, 5.8, "route cruise 5.67 km", color="gray")
    a1.set_xlabel("airspeed [m/s]")
    a1.set_ylabel("range [km]")
    a1.set_title("range (usable energy / EPM)")
    a2.plot(v, d["epm_root_Jpm"], lw=2)
    a2.plot([vo], [eo], "ko")
    a2.set_ylim(0, 300)
    a2.set_xlabel("airspeed [m/s]")
    a2.set_ylabel("EPM [J/m]")
    a2.set_title("EPM, Root downwash")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.set_xlim(0, max(v))
    fig.suptitle("Fig. 4: cruise range and EPM vs airspeed (Tables 1-3)")
    fig.tight_layout()
    fig.savefig(out / "fig4_range_epm.png", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2], sys.argv[3])
