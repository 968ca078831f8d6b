#!/usr/bin/env bash
# deploy.k8s_manifests: offline checks of deploy/k8s/*.yaml (no cluster here).
#   1. deploy/k8s/validate_manifests.py: field-by-field against python3-kubernetes' API models,
#      selectors, restart policies, references, and the ConfigMap's copies of the repository's files;
#   2. yamllint (deploy/k8s/.yamllint), when installed;
#   3. `kubectl kustomize deploy/k8s` renders, when kubectl is installed (it needs no cluster);
#   4. kube_play_compat.py turns every Job into a Pod and the discovery Deployment into a Pod
#      named after its Service (what kube-play.sh plays).
# Exit 77 (SKIP) when python3-kubernetes is missing.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
K8S=$ROOT/deploy/k8s
PY=/usr/bin/python3
fail=0

if ! $PY -c 'import kubernetes.client, yaml' 2>/dev/null; then
  echo "SKIP: python3-kubernetes (or python3-yaml) is not installed: apt-get install python3-kubernetes"
  exit 77
fi
$PY "$K8S/validate_manifests.py" "$K8S/ecoflight.yaml" "$K8S/sweep-mission.yaml" "$K8S/report-reader.yaml" || fail=1

if command -v yamllint >/dev/null 2>&1; then
  (cd "$K8S" && yamllint -c .yamllint ecoflight.yaml sweep-mission.yaml report-reader.yaml kustomization.yaml) && echo "yamllint: ok" || fail=1
else
  echo "yamllint: not installed, not run"
fi

if command -v kubectl >/dev/null 2>&1; then
  if out=$(kubectl kustomize "$K8S" 2>&1); then
    n=$(printf '%s\n' "$out" | grep -c '^kind: ')
    echo "kubectl kustomize: $n documents"
    [ "$n" -eq 10 ] || { echo "error: kubectl kustomize rendered $n documents, expected 10"; fail=1; }
  else
    echo "error: kubectl kustomize failed:"; printf '%s\n' "$out" | tail -5; fail=1
  fi
else
  echo "kubectl: not installed, kustomize rendering not checked"
fi

kinds=$($PY "$K8S/kube_play_compat.py" "$K8S/ecoflight.yaml" | $PY -c '
import sys, yaml
print(" ".join(d["kind"] + "/" + d["metadata"]["name"] for d in yaml.safe_load_all(sys.stdin) if d))')
echo "kube play gets: $kinds"
for want in Pod/ecoflight-discovery Deployment/ecoflight-trajectory-optimizer Pod/ecoflight-plant Pod/ecoflight-mission \
            Pod/ecoflight-energy-monitor Pod/ecoflight-cruise-regulator; do
  [[ " $kinds " == *" $want "* ]] || { echo "error: kube_play_compat.py output lacks $want"; fail=1; }
done
[[ " $kinds " == *" Job/"* ]] && { echo "error: a Job is left for podman 4.3"; fail=1; }
# podman rewrites a ConfigMap volume in place for every pod that mounts it (under the running
# containers of the pods before): in what kube play gets, no two workloads mount the same one, and
# each copy holds its original's data.
$PY "$K8S/kube_play_compat.py" "$K8S/ecoflight.yaml" | $PY -c '
import sys, yaml
docs = [d for d in yaml.safe_load_all(sys.stdin) if d]
orig = {d["metadata"]["name"]: d for d in yaml.safe_load_all(open(sys.argv[1])) if d and d["kind"] == "ConfigMap"}
cms = {d["metadata"]["name"]: d for d in docs if d["kind"] == "ConfigMap"}
users, bad = {}, 0
for d in docs:
    if d["kind"] not in ("Pod", "Deployment"):
        continue
    spec = d["spec"] if d["kind"] == "Pod" else d["spec"]["template"]["spec"]
    for v in spec.get("volumes", []):
        if "configMap" in v:
            users.setdefault(v["configMap"]["name"], []).append(d["metadata"]["name"])
for name, pods in sorted(users.items()):
    source = orig.get(name.split(".")[0])
    if len(pods) > 1:
        print(f"error: ConfigMap volume {name} is mounted by {len(pods)} pods: {pods}"); bad = 1
    elif name not in cms or source is None or cms[name]["data"] != source["data"]:
        print(f"error: ConfigMap volume {name} is not a copy of a ConfigMap of the manifest"); bad = 1
if not bad:
    print(f"kube play ConfigMap volumes: {len(users)}, one pod each")
sys.exit(bad)' "$K8S/ecoflight.yaml" || fail=1

[ $fail -eq 0 ] && echo "deploy.k8s_manifests: ok"
exit $fail
