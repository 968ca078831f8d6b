#!/usr/bin/python3
"""Monte Carlo sweep helper (docs/deployment.md, "Monte Carlo sweep"); deploy/k8s/sweep.sh drives it.

  sweep.py render --mission ID --mass KG --seed N --domain D -o DIR [--gust KEY=VALUE ...]
      DIR/config.yaml: deploy/config/mission.yaml with drone.payload.mass_kg and plant.wind.* set;
      DIR/job.yaml: deploy/k8s/sweep-mission.yaml filled in (ConfigMap + Job of that mission).
  sweep.py aggregate OUT
      reads OUT/runs/*/ (meta.json, report/, logs/mission.out) and writes OUT/sweep.csv,
      OUT/sweep.md (one row per mission) and OUT/sweep.png.
"""
import argparse
import copy
import csv
import json
import math
import os
import re
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# The gust model of the sweep (issue 8): discrete 1-cosine gusts from 10 s on, every 15 s, 4 s long,
# each scaled by U(0, 1) from the seeded generator, peak 2 m/s, from the south-west (x = y).
GUST_DEFAULTS = {
    "gust_model": "one_cosine",
    "gust_amplitude_mps": 2.0,
    "gust_start_s": 10.0,
    "gust_length_s": 4.0,
    "gust_period_s": 15.0,
    "gust_random_amplitude": True,
    "gust_direction_x": 1.0,
    "gust_direction_y": 1.0,
}


# Several missions share the two cores, so one step or one plan takes longer in wall time than in
# a lone run. With 4 missions at once on 2 cores, a take-off plan took longer than the plant's
# 20 s wait for the step-0 input (sim.startup_timeout_s; its wait for an awaited trajectory reply
# is not extended by sim.busy_timeout_s), and the plant stopped with exit code 11. Wall-time
# timeouts only: the results of a run that completes do not depend on them.
SIM_OVERRIDES = {
    "startup_timeout_s": 180.0,
    "lockstep_timeout_s": 60.0,
}


def scalar(text):
    """A --gust value as YAML reads it (number, bool or string)."""
    return yaml.safe_load(text)


def render(args):
    with open(args.base_config, encoding="utf-8") as f:
        cfg = yaml.safe_load(f)
    cfg.setdefault("drone", {}).setdefault("payload", {})["mass_kg"] = float(args.mass)
    cfg.setdefault("sim", {}).update(SIM_OVERRIDES)
    wind = cfg.setdefault("plant", {}).setdefault("wind", {})
    wind.update(GUST_DEFAULTS)
    for kv in args.gust:
        key, sep, value = kv.partition("=")
        if not sep:
            sys.exit(f"sweep.py: --gust wants KEY=VALUE, got '{kv}'")
        wind[key] = scalar(value)
    wind["gust_seed"] = int(args.seed)
    header = (f"# Sweep mission {args.mission}: {os.path.relpath(args.base_config, ROOT)} with payload {args.mass} kg and\n"
              f"# gust seed {args.seed} (written by deploy/k8s/sweep.py).\n")
    config_text = header + yaml.safe_dump(cfg, sort_keys=False, default_flow_style=False)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "config.yaml"), "w", encoding="utf-8") as f:
        f.write(config_text)

    with open(args.template, encoding="utf-8") as f:
        docs = [d for d in yaml.safe_load_all(f) if d]
    with open(args.profile, encoding="utf-8") as f:
        profile = f.read()
    name = f"ecoflight-sweep-{args.mission}"
    out = []
    for d in docs:
        d = copy.deepcopy(d)
        d["metadata"]["name"] = name
        d["metadata"]["labels"]["ecoflight/mission"] = args.mission
        if d["kind"] == "ConfigMap":
            d["data"] = {"mission.yaml": config_text, "fastdds-udp.xml": profile}
        elif d["kind"] == "Job":
            tpl = d["spec"]["template"]
            tpl["metadata"]["labels"]["ecoflight/mission"] = args.mission
            spec = tpl["spec"]
            for v in spec["volumes"]:
                if "configMap" in v:
                    v["configMap"]["name"] = name
            containers = []
            for c in spec["containers"]:
                c = copy.deepcopy(c)  # no YAML aliases in the output: each container its own lists
                for e in c.get("env", []):
                    if e["name"] == "ECOFLIGHT_DOMAIN_ID":
                        e["value"] = str(args.domain)
                containers.append(c)
            spec["containers"] = containers
        out.append(d)
    with open(os.path.join(args.out, "job.yaml"), "w", encoding="utf-8") as f:
        yaml.safe_dump_all(out, f, sort_keys=False, default_flow_style=False, width=120)


# --- aggregation ------------------------------------------------------------------------------------

def read_text(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError:
        return ""


def parse_run(run_dir):
    meta = json.loads(read_text(os.path.join(run_dir, "meta.json")) or "{}")
    row = {
        "mission": meta.get("mission", os.path.basename(run_dir)),
        "payload_kg": meta.get("mass"),
        "gust_seed": meta.get("seed"),
        "domain": meta.get("domain"),
        "outcome": "no report",
        "takeoff_s": math.nan,
        "flight_s": math.nan,
        "energy_eq28_kJ": math.nan,
        "energy_paper_kJ": math.nan,
        "touchdown_error_m": math.nan,
        "vertical_speed_mps": math.nan,
        "horizontal_speed_mps": math.nan,
        "wall_s": meta.get("wall_s", math.nan),
        "exit_codes": meta.get("exit_codes", ""),
    }
    report = read_text(os.path.join(run_dir, "report", "report.md"))
    m = re.search(r"Outcome: \*\*([\w-]+)\*\*", report)
    if m:
        row["outcome"] = m.group(1)
    m = re.search(r"\*\*flight, paper's models\*\*.*\|\s*\*\*([\d.]+) kJ\*\*\s*\|\s*$", report, re.M)
    if m:
        row["energy_paper_kJ"] = float(m.group(1))
    m = re.search(r"^\| flight, eq\. \(28\) only \|.*\|\s*([\d.]+) kJ\s*\|\s*$", report, re.M)
    if m:
        row["energy_eq28_kJ"] = float(m.group(1))
    phases_csv = os.path.join(run_dir, "report", "phases.csv")
    if os.path.exists(phases_csv):
        with open(phases_csv, encoding="utf-8") as f:
            phases = {r["phase"]: r for r in csv.DictReader(f)}
        if "take-off" in phases:
            row["takeoff_s"] = float(phases["take-off"]["end_s"]) - float(phases["take-off"]["start_s"])
        ends = [float(r["end_s"]) for r in phases.values()]
        if ends:
            row["flight_s"] = max(ends)
        if math.isnan(row["energy_eq28_kJ"]):
            row["energy_eq28_kJ"] = sum(float(r["energy_eq28_J"]) for r in phases.values()) / 1e3
    out = read_text(os.path.join(run_dir, "logs", "mission.out"))
    m = re.search(r"^touchdown: ([-\d.e+]+) m from the pad, ([-\d.e+]+) m/s vertical, ([-\d.e+]+) m/s horizontal", out, re.M)
    if m:
        row["touchdown_error_m"], row["vertical_speed_mps"], row["horizontal_speed_mps"] = map(float, m.groups())
    return row


def fmt(v, digits):
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.{digits}f}"
    return "-" if v is None else str(v)


def exit_summary(codes):
    """'discovery-server=0 plant=11 ...' -> 'all 0', or the non-zero ones."""
    pairs = [c.split("=", 1) for c in str(codes).split() if "=" in c]
    if not pairs:
        return "-"
    bad = [f"{k} {v}" for k, v in pairs if v != "0"]
    return "all 0" if not bad else ", ".join(bad)


def aggregate(args):
    runs_dir = os.path.join(args.out, "runs")
    rows = [parse_run(os.path.join(runs_dir, d)) for d in sorted(os.listdir(runs_dir))
            if os.path.isdir(os.path.join(runs_dir, d))]
    rows.sort(key=lambda r: (float(r["payload_kg"] or 0), int(r["gust_seed"] or 0)))
    fields = list(rows[0].keys()) if rows else []
    with open(os.path.join(args.out, "sweep.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()})
    lines = [
        "| payload [kg] | gust seed | outcome | take-off [s] | flight [s] | energy eq. 28 [kJ] | energy, paper's models [kJ] "
        "| touchdown error [m] | vertical speed [m/s] | mission wall time [s] | exit codes |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append("| " + " | ".join([
            fmt(r["payload_kg"], 2), fmt(r["gust_seed"], 0), r["outcome"], fmt(r["takeoff_s"], 2), fmt(r["flight_s"], 2),
            fmt(r["energy_eq28_kJ"], 1), fmt(r["energy_paper_kJ"], 1), fmt(r["touchdown_error_m"], 4),
            fmt(r["vertical_speed_mps"], 3), fmt(r["wall_s"], 1), exit_summary(r["exit_codes"])]) + " |")
    summary = read_text(os.path.join(args.out, "summary.txt")).strip()
    with open(os.path.join(args.out, "sweep.md"), "w", encoding="utf-8") as f:
        f.write("# ecoflight Monte Carlo sweep\n\n")
        if summary:
            f.write(summary + "\n\n")
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(rows, os.path.join(args.out, "sweep.png"))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    masses = sorted({float(r["payload_kg"]) for r in rows})
    seeds = sorted({int(r["gust_seed"]) for r in rows})
    fig, (ax_e, ax_t) = plt.subplots(1, 2, figsize=(11, 4.2))
    width = 0.8 / max(1, len(masses))
    for i, m in enumerate(masses):
        xs, es, labels = [], [], []
        for r in rows:
            if float(r["payload_kg"]) != m:
                continue
            xs.append(seeds.index(int(r["gust_seed"])) + (i - (len(masses) - 1) / 2) * width)
            es.append(r["energy_paper_kJ"])
            labels.append(r["outcome"])
        bars = ax_e.bar(xs, [0 if math.isnan(e) else e for e in es], width, label=f"payload {m:g} kg")
        for b, lab, e in zip(bars, labels, es):
            text = f"{e:.0f}" if lab == "landed" else lab
            ax_e.annotate(text, (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom", fontsize=8)
    ax_e.set_xticks(range(len(seeds)), [str(s) for s in seeds])
    ax_e.set_xlabel("gust seed")
    ax_e.set_ylabel("flight energy, paper's models [kJ]")
    ax_e.set_title("Energy (eq. 28 + EPM in cruise)")
    top = max([1.0] + [r["energy_paper_kJ"] for r in rows if not math.isnan(r["energy_paper_kJ"])])
    ax_e.set_ylim(0, top * 1.25)
    ax_e.legend(loc="upper left", ncol=2)
    markers = "osD^v"
    for i, m in enumerate(masses):
        sel = [r for r in rows if float(r["payload_kg"]) == m]
        ax_t.plot([r["touchdown_error_m"] for r in sel], [r["vertical_speed_mps"] for r in sel], markers[i % len(markers)],
                  label=f"payload {m:g} kg", ms=8, alpha=0.8)
        for r in sel:
            if not math.isnan(r["touchdown_error_m"]):
                ax_t.annotate(f"s{r['gust_seed']}", (r["touchdown_error_m"], r["vertical_speed_mps"]), fontsize=7,
                              xytext=(4, 3), textcoords="offset points")
    ax_t.axvline(0.5, color="grey", ls="--", lw=1)
    ax_t.axhline(0.5, color="grey", ls="--", lw=1)
    ax_t.set_xscale("log")
    ax_t.set_ylim(bottom=0, top=max([0.6] + [r["vertical_speed_mps"] * 1.1 for r in rows if not math.isnan(r["vertical_speed_mps"])]))
    ax_t.set_xlabel("touchdown error from the pad [m] (limit 0.5)")
    ax_t.set_ylabel("vertical speed at touchdown [m/s] (limit 0.5)")
    ax_t.set_title("Touchdown")
    ax_t.legend(loc="lower right")
    fig.suptitle(f"ecoflight sweep: {len(rows)} missions, 1-cosine gusts (2 m/s peak, random amplitude)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render")
    r.add_argument("--mission", required=True)
    r.add_argument("--mass", required=True)
    r.add_argument("--seed", required=True)
    r.add_argument("--domain", required=True, type=int)
    r.add_argument("--gust", action="append", default=[], metavar="KEY=VALUE", help="a plant.wind key (repeatable)")
    r.add_argument("--base-config", default=os.path.join(ROOT, "deploy", "config", "mission.yaml"))
    r.add_argument("--template", default=os.path.join(HERE, "sweep-mission.yaml"))
    r.add_argument("--profile", default=os.path.join(ROOT, "deploy", "containers", "fastdds-udp.xml"))
    r.add_argument("-o", "--out", required=True)
    a = sub.add_parser("aggregate")
    a.add_argument("out")
    args = ap.parse_args()
    render(args) if args.cmd == "render" else aggregate(args)


if __name__ == "__main__":
    main()
