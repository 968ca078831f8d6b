#!/usr/bin/env bash
# The secured Kubernetes manifest (deploy/k8s/secure_manifest.py) from credentials made by
# deploy/security/make-pki.sh: it passes deploy/k8s/validate_manifests.py; every workload pod mounts
# the Secrets of exactly the identities its containers run as (its service's, and "status" for the
# readiness probes / the plant's init container), mode 0400; no Discovery Server is left; the
# Secrets hold the credential files byte for byte. What kube_play_compat.py makes of it for podman
# kube play: no Secret left; every pod mounts, at the same paths, ConfigMap copies of its identities
# of its own (no other pod mounts them) holding the files' text. Exit 77 (SKIP) without python3-kubernetes.
# usage: k8s_secure_manifest.sh SOURCE_DIR WORK_DIR
set -uo pipefail
SRC=$1
WORK=$2/k8s-$$
PY=/usr/bin/python3
$PY -c 'import kubernetes.client, yaml' 2>/dev/null || { echo "SKIP: python3-kubernetes is not installed"; exit 77; }
rm -rf "$WORK"
mkdir -p "$WORK"
"$SRC/deploy/security/make-pki.sh" "$WORK/pki" > /dev/null || { echo "FAIL: make-pki.sh"; exit 1; }
"$SRC/deploy/k8s/secure_manifest.py" "$WORK/pki" > "$WORK/secure.yaml" || { echo "FAIL: secure_manifest.py"; exit 1; }
fail=0
$PY "$SRC/deploy/k8s/validate_manifests.py" "$WORK/secure.yaml" || fail=1
/usr/bin/python3 "$SRC/deploy/k8s/kube_play_compat.py" "$WORK/secure.yaml" > "$WORK/play.yaml" || { echo "FAIL: kube_play_compat.py"; exit 1; }
$PY - "$WORK/secure.yaml" "$WORK/pki" "$WORK/play.yaml" <<'PYEOF' || fail=1
import base64, os, sys, yaml
docs = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d]
pki = sys.argv[2]
want = {  # workload -> the identities its pod may hold
    "ecoflight-plant": {"plant", "status"}, "ecoflight-energy-monitor": {"energy_monitor", "status"},
    "ecoflight-cruise-regulator": {"cruise_regulator", "status"}, "ecoflight-mission": {"mission", "status"},
    "ecoflight-trajectory-optimizer": {"trajectory_optimizer", "status"},
}
errors = []
secrets = {d["metadata"]["name"]: d for d in docs if d["kind"] == "Secret"}
for d in docs:
    if d["metadata"].get("labels", {}).get("app.kubernetes.io/component") == "discovery-server":
        errors.append(f"{d['kind']}/{d['metadata']['name']}: the Discovery Server is still there")
    if d["kind"] == "ConfigMap" and d["metadata"]["name"] == "ecoflight-env":
        if "ROS_DISCOVERY_SERVER" in d["data"] or d["data"].get("ECOFLIGHT_SECURITY_DIR") != "/var/lib/ecoflight/security":
            errors.append("ecoflight-env: ROS_DISCOVERY_SERVER left or ECOFLIGHT_SECURITY_DIR not set")
    if d["kind"] not in ("Deployment", "Job"):
        continue
    name = d["metadata"]["name"]
    vols = [v for v in d["spec"]["template"]["spec"].get("volumes", []) if "secret" in v]
    got = {v["secret"]["secretName"].removeprefix("ecoflight-security-").replace("-", "_").replace("plan_client", "plan-client") for v in vols}
    if got != want.get(name):
        errors.append(f"{name}: mounts the identities {sorted(got)}, expected {sorted(want.get(name, set()))}")
    for v in vols:
        if v["secret"].get("defaultMode") != 0o400:
            errors.append(f"{name}: Secret {v['secret']['secretName']} not mode 0400")
for ident in set().union(*want.values()):
    s = secrets.get("ecoflight-security-" + ident.replace("_", "-"))
    if s is None:
        errors.append(f"no Secret for {ident}")
        continue
    for leaf, b64 in s["data"].items():
        if base64.b64decode(b64) != open(os.path.join(pki, ident, leaf), "rb").read():
            errors.append(f"Secret of {ident}: {leaf} is not the file's content")
    if len(s["data"]) != 6:
        errors.append(f"Secret of {ident}: {len(s['data'])} files, expected 6")

def workloads(path):
    out = {}
    for d in yaml.safe_load_all(open(path)):
        if d and d["kind"] in ("Pod", "Deployment", "Job"):
            out[d["metadata"]["name"]] = d["spec"] if d["kind"] == "Pod" else d["spec"]["template"]["spec"]
    return out
def mounts(spec):  # mount path -> volume name, every container
    return {m["mountPath"]: m["name"] for c in spec.get("initContainers", []) + spec["containers"] for m in c.get("volumeMounts", [])}
# What kube play gets (kube_play_compat.py): ConfigMap copies of the Secrets, one pod each.
secure, play = workloads(sys.argv[1]), workloads(sys.argv[3])
played = [d for d in yaml.safe_load_all(open(sys.argv[3])) if d]
cms = {d["metadata"]["name"]: d for d in played if d["kind"] == "ConfigMap"}
errors += [f"Secret {d['metadata']['name']} left for kube play" for d in played if d["kind"] == "Secret"]
owner = {}
for name, spec in secure.items():
    pspec = play.get(name)
    if pspec is None:
        errors.append(f"{name}: not in kube play's file"); continue
    if mounts(spec) != mounts(pspec):
        errors.append(f"{name}: mounts changed"); continue
    vols = {v["name"]: v for v in pspec["volumes"]}
    for v in spec["volumes"]:
        if "secret" not in v:
            continue
        cm = vols[v["name"]].get("configMap", {}).get("name")
        ident = v["secret"]["secretName"].removeprefix("ecoflight-security-").replace("-", "_")
        if cm in owner:
            errors.append(f"{name}: {cm} is mounted by {owner[cm]} too")
        owner[cm] = name
        data = cms.get(cm, {}).get("data", {})
        for leaf in os.listdir(os.path.join(pki, ident)):
            if data.get(leaf) != open(os.path.join(pki, ident, leaf), newline="").read():  # S/MIME: CRLF
                errors.append(f"{name}: {leaf} of {ident} is not in {cm} as the file's text")
for e in errors:
    print("FAIL: " + e)
print(f"secured manifest: {len(secrets)} Secrets; for kube play {len(owner)} credential volumes, one pod each; {len(errors)} problems")
sys.exit(1 if errors else 0)
PYEOF
[ $fail -eq 0 ] && rm -rf "$WORK"
exit $fail
