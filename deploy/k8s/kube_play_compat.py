#!/usr/bin/python3
"""Rewrites ecoflight's Kubernetes manifests into what `podman kube play` 4.3 runs.

podman 4.3 plays Pod, Deployment, ConfigMap, PersistentVolumeClaim and Service documents, but no
Job ("YAML document does not contain any supported kube kind"). Each Job becomes the Pod of its
template, under the Job's name and labels, with the template's restartPolicy (Never): the same
containers, probes, volumes and init containers; only the Job's retry and deadline bookkeeping is
gone, which kube-play.sh replaces (it waits for the containers' exit codes itself).

podman gives no Service a DNS name either: on a network with DNS it resolves pod names. So a
single-replica Deployment that a Service selects becomes a Pod named after the Service (restart
policy Always, as in the Deployment): its clients reach it by the Service's name, as in a cluster.

podman 4.3.1 mounts a Secret volume's files base64-encoded, as the manifest's `data` stands (and
ignores `stringData`), so on this one machine each Secret becomes a ConfigMap of the same name with
the decoded text (the DDS-Security credentials of secure_manifest.py are PEM and S/MIME) and each
secret volume a configMap volume of it (same items and mode). A real cluster gets the Secrets.
(podman 4.3.1 ignores defaultMode: the files are 0644 in the container, not 0400.)

podman writes a ConfigMap volume's files in place (create with truncation, then write) each time
it plays a pod that mounts it, so when several pods mount one ConfigMap, playing a later pod
rewrites the files under the already running containers of the earlier ones, which can read an
empty or partial file (an empty mission.yaml: "the top level must be a mapping"). So every pod
(or Deployment) gets its own copy of each ConfigMap that several of them mount as a volume, named
CONFIGMAP.POD (its own podman volume, written once, before its containers start); envFrom still
reads the original. A real cluster updates ConfigMap volumes atomically and gets the manifests as
they are.

Options:
  --set CONFIGMAP.KEY=VALUE   replace one ConfigMap entry (e.g. ecoflight-env.ECOFLIGHT_DOMAIN_ID=7)
  --set-file CONFIGMAP.KEY=PATH   replace one ConfigMap entry by a file's text (kube-play.sh -c CONFIG)
  --image IMAGE               replace every container image
Reads FILE (or stdin), writes the result to stdout, documents in their order.
"""
import argparse
import base64
import sys
from copy import deepcopy

import yaml


def job_to_pod(job):
    template = job["spec"]["template"]
    meta = {"name": job["metadata"]["name"]}
    labels = dict(job["metadata"].get("labels", {}))
    labels.update(template.get("metadata", {}).get("labels", {}))
    if labels:
        meta["labels"] = labels
    spec = dict(template["spec"])
    spec.setdefault("restartPolicy", "Never")
    return {"apiVersion": "v1", "kind": "Pod", "metadata": meta, "spec": spec}


def deployment_to_pod(dep, name):
    template = dep["spec"]["template"]
    meta = {"name": name}
    labels = dict(template.get("metadata", {}).get("labels", {}))
    if labels:
        meta["labels"] = labels
    spec = dict(template["spec"])
    spec.setdefault("restartPolicy", "Always")
    return {"apiVersion": "v1", "kind": "Pod", "metadata": meta, "spec": spec}


def service_backends(docs):
    """Deployment name -> Service name, for each Service that selects exactly one single-replica Deployment."""
    result = {}
    for svc in docs:
        if svc.get("kind") != "Service":
            continue
        selector = svc.get("spec", {}).get("selector") or {}
        if not selector:
            continue
        chosen = [d for d in docs if d.get("kind") == "Deployment"
                  and selector.items() <= d["spec"]["template"].get("metadata", {}).get("labels", {}).items()]
        if len(chosen) == 1 and chosen[0]["spec"].get("replicas", 1) == 1:
            result[chosen[0]["metadata"]["name"]] = svc["metadata"]["name"]
    return result


def secret_to_configmap(secret):
    data = {k: base64.b64decode(v).decode("utf-8") for k, v in secret.get("data", {}).items()}
    data.update(secret.get("stringData", {}))
    return {"apiVersion": "v1", "kind": "ConfigMap", "metadata": dict(secret["metadata"]), "data": data}


def secret_volumes_to_configmaps(doc):
    for v in pod_spec_of(doc).get("volumes", []):
        if "secret" in v:
            src = v.pop("secret")
            v["configMap"] = {"name": src["secretName"], **{k: src[k] for k in ("items", "defaultMode", "optional") if k in src}}


def pod_spec_of(doc):
    spec = doc.get("spec", {})
    return spec if doc["kind"] == "Pod" else spec.get("template", {}).get("spec", {})


def private_configmap_volumes(docs):
    """Each Pod/Deployment mounts its own copy (CONFIGMAP.POD) of every ConfigMap volume that more than
    one of them mounts. The copies take their original's place in the document order; the original
    stays if envFrom/env reads it."""
    configmaps = {d["metadata"]["name"]: d for d in docs if d.get("kind") == "ConfigMap"}
    workloads = [d for d in docs if d.get("kind") in ("Pod", "Deployment")]
    mounted_by = {}  # ConfigMap name -> how many workloads mount it
    for d in workloads:
        for name in {v["configMap"].get("name") for v in pod_spec_of(d).get("volumes", []) if "configMap" in v}:
            mounted_by[name] = mounted_by.get(name, 0) + 1
    copies = {}  # original name -> [copy documents]
    for d in workloads:
        for v in pod_spec_of(d).get("volumes", []):
            cm = v.get("configMap")
            if not cm or cm.get("name") not in configmaps or mounted_by[cm["name"]] < 2:
                continue  # absent and optional (podman skips it), or one pod's own: as it is
            original = configmaps[cm["name"]]
            name = f"{cm['name']}.{d['metadata']['name']}"
            copy = deepcopy(original)  # no shared nodes: safe_dump would write them as YAML aliases
            copy["metadata"]["name"] = name
            copies.setdefault(cm["name"], []).append(copy)
            cm["name"] = name
    env_refs = set()  # ConfigMaps read by envFrom or env valueFrom: kept as they are
    for d in docs:
        if d.get("kind") in ("Pod", "Deployment"):
            spec = pod_spec_of(d)
            for c in spec.get("initContainers", []) + spec.get("containers", []):
                env_refs |= {e["configMapRef"]["name"] for e in c.get("envFrom", []) if "configMapRef" in e}
                env_refs |= {e["valueFrom"]["configMapKeyRef"]["name"] for e in c.get("env", [])
                             if "configMapKeyRef" in e.get("valueFrom", {})}
    out = []
    for d in docs:
        name = d["metadata"]["name"] if d.get("kind") == "ConfigMap" else None
        if name not in copies or name in env_refs:
            out.append(d)  # the original, unless only copies of it are mounted now
        out += copies.get(name, [])
    return out


def set_image(doc, image):
    pod_spec = pod_spec_of(doc)
    for key in ("initContainers", "containers"):
        for c in pod_spec.get(key, []):
            c["image"] = image


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", nargs="?", default="-")
    ap.add_argument("--set", action="append", default=[], metavar="CONFIGMAP.KEY=VALUE")
    ap.add_argument("--set-file", action="append", default=[], metavar="CONFIGMAP.KEY=PATH")
    ap.add_argument("--image")
    args = ap.parse_args()
    text = sys.stdin.read() if args.file == "-" else open(args.file, encoding="utf-8").read()
    docs = [d for d in yaml.safe_load_all(text) if d]

    overrides = {}
    for s, from_file in [(s, False) for s in args.set] + [(s, True) for s in args.set_file]:
        name_key, sep, value = s.partition("=")
        name, dot, key = name_key.partition(".")
        if not sep or not dot or not name or not key:
            ap.error(f"--set/--set-file want CONFIGMAP.KEY=VALUE, got '{s}'")
        if from_file:
            with open(value, encoding="utf-8") as f:
                value = f.read()
        overrides.setdefault(name, {})[key] = value

    backends = service_backends(docs)
    out = []
    for d in docs:
        if d.get("kind") == "Job":
            d = job_to_pod(d)
        elif d.get("kind") == "Deployment" and d["metadata"]["name"] in backends:
            d = deployment_to_pod(d, backends[d["metadata"]["name"]])
        if d.get("kind") == "ConfigMap" and d["metadata"]["name"] in overrides:
            data = d.setdefault("data", {})
            for key, value in overrides.pop(d["metadata"]["name"]).items():
                if key not in data:
                    sys.exit(f"kube_play_compat: ConfigMap {d['metadata']['name']} has no key {key}")
                data[key] = value
        if d.get("kind") == "Secret":
            d = secret_to_configmap(d)
        if d.get("kind") in ("Pod", "Deployment"):
            secret_volumes_to_configmaps(d)
        if args.image and d.get("kind") in ("Pod", "Deployment"):
            set_image(d, args.image)
        out.append(d)
    if overrides:
        sys.exit(f"kube_play_compat: no ConfigMap named {', '.join(overrides)}")
    out = private_configmap_volumes(out)
    yaml.safe_dump_all(out, sys.stdout, sort_keys=False, default_flow_style=False, width=120)


if __name__ == "__main__":
    main()
