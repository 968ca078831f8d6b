#!/usr/bin/python3
"""The DDS-Security variant of ecoflight.yaml (docs/security.md, "Kubernetes").

  secure_manifest.py PKI_DIR [MANIFEST] > ecoflight-secure.yaml     MANIFEST default: deploy/k8s/ecoflight.yaml

PKI_DIR is what deploy/security/make-pki.sh made. The output is MANIFEST with
  - one Secret per identity, ecoflight-security-<identity> (its six files: identity_ca.pem, cert.pem,
    key.pem, permissions_ca.pem, governance.p7s, permissions.p7s), generated here and never committed;
  - in every pod, only the Secrets of the identities its containers run as (the service's own; the
    readiness probes and the plant's init container run ecoflight-status, identity "status"),
    mounted read-only (mode 0400) at /var/lib/ecoflight/security/<identity> (not under /etc/ecoflight:
    that is the ConfigMap's read-only volume, where podman cannot make the mount points), and
    ECOFLIGHT_SECURITY_DIR=/var/lib/ecoflight/security in ecoflight-env;
  - no Discovery Server: fast-discovery-server has no DDS-Security identity here, and a secured
    participant refuses an unauthenticated server, so its Deployment and Service are dropped and
    ROS_DISCOVERY_SERVER is removed (Fast DDS' multicast discovery; the CNI must carry multicast).
The result passes validate_manifests.py. Exit 0, 2 bad usage, 1 a missing credential file.
"""
import base64
import copy
import os
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
FILES = ("identity_ca.pem", "cert.pem", "key.pem", "permissions_ca.pem", "governance.p7s", "permissions.p7s")
MOUNT = "/var/lib/ecoflight/security"
# The identity a container runs as, from its command's program (the participant name without "ecoflight-").
PROGRAMS = {
    "ecoflight-plant": "plant",
    "ecoflight-energy-monitor": "energy_monitor",
    "ecoflight-cruise-regulator": "cruise_regulator",
    "ecoflight-mission": "mission",
    "ecoflight-trajectory-optimizer": "trajectory_optimizer",
    "ecoflight-recorder": "recorder",
    "ecoflight-status": "status",
}


def secret_name(identity):
    return "ecoflight-security-" + identity.replace("_", "-")


def identities_of(container):
    ids = []
    cmd = container.get("command", [])
    if cmd and cmd[0] in PROGRAMS:
        ids.append(PROGRAMS[cmd[0]])
    for probe in ("readinessProbe", "livenessProbe", "startupProbe"):
        pcmd = container.get(probe, {}).get("exec", {}).get("command", [])
        if pcmd and pcmd[0] in PROGRAMS:
            ids.append(PROGRAMS[pcmd[0]])
    return ids


def main():
    if len(sys.argv) not in (2, 3) or sys.argv[1] in ("-h", "--help"):
        print(__doc__, file=sys.stderr)
        return 2
    pki = sys.argv[1]
    manifest = sys.argv[2] if len(sys.argv) == 3 else os.path.join(HERE, "ecoflight.yaml")
    with open(manifest, encoding="utf-8") as f:
        docs = [d for d in yaml.safe_load_all(f) if d]
    out, used = [], []
    for d in docs:
        d = copy.deepcopy(d)
        comp = d.get("metadata", {}).get("labels", {}).get("app.kubernetes.io/component")
        if comp == "discovery-server":
            continue
        if d["kind"] == "ConfigMap" and d["metadata"]["name"] == "ecoflight-env":
            d["data"].pop("ROS_DISCOVERY_SERVER", None)
            d["data"]["ECOFLIGHT_SECURITY_DIR"] = MOUNT
        if d["kind"] in ("Deployment", "Job"):
            spec = d["spec"]["template"]["spec"]
            pod_ids = []
            for c in spec.get("initContainers", []) + spec.get("containers", []):
                ids = identities_of(c)
                for i in ids:
                    c.setdefault("volumeMounts", []).append(
                        {"name": "security-" + i.replace("_", "-"), "mountPath": f"{MOUNT}/{i}", "readOnly": True})
                pod_ids += [i for i in ids if i not in pod_ids]
            for i in pod_ids:
                spec.setdefault("volumes", []).append(
                    {"name": "security-" + i.replace("_", "-"),
                     # optional stated: podman 4.3.1's kube play dereferences it unchecked (a nil-pointer panic)
                     "secret": {"secretName": secret_name(i), "defaultMode": 0o400, "optional": False}})
                if i not in used:
                    used.append(i)
        out.append(d)
    secrets = []
    for i in used:
        data = {}
        for leaf in FILES:
            path = os.path.join(pki, i, leaf)
            if not os.path.isfile(path):
                print(f"secure_manifest.py: no {path} (run deploy/security/make-pki.sh {pki})", file=sys.stderr)
                return 1
            with open(path, "rb") as f:
                data[leaf] = base64.b64encode(f.read()).decode("ascii")
        secrets.append({"apiVersion": "v1", "kind": "Secret", "type": "Opaque",
                        "metadata": {"name": secret_name(i), "labels": {"app.kubernetes.io/part-of": "ecoflight",
                                                                          "app.kubernetes.io/component": "dds-security"}},
                        "data": data})
    sys.stdout.write("# Generated by deploy/k8s/secure_manifest.py from " + os.path.basename(manifest) +
                     ": DDS-Security credentials inside; do not commit.\n")
    yaml.safe_dump_all(secrets + out, sys.stdout, sort_keys=False, width=120)
    return 0


if __name__ == "__main__":
    sys.exit(main())
