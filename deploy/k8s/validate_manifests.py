#!/usr/bin/python3
"""Offline checks of ecoflight's Kubernetes manifests (no cluster here: `kubectl --dry-run=client`
still asks an API server for the schema).

  validate_manifests.py [--sync] [FILE ...]     default: deploy/k8s/{ecoflight,sweep-mission,report-reader}.yaml

Schema: every document is checked field by field against the models of Debian's python3-kubernetes
(the API types of Kubernetes 1.22 with their OpenAPI field types): unknown fields, wrong types and
missing required fields are errors. Then what the schema cannot say:
  - a Deployment's selector matches its pod template's labels; its pods restart Always;
  - a Job's pods restart Never or OnFailure;
  - names are DNS-1123 (labels for containers and ports);
  - every ConfigMap and PersistentVolumeClaim a pod refers to is in the same file, and every
    volumeMount names a volume of its pod; a Service selects some workload's pods;
  - ecoflight.yaml's ConfigMap ecoflight-config holds exact copies of deploy/config/mission.yaml and
    deploy/containers/fastdds-udp.xml (--sync rewrites those copies from the files instead).
Exit code 0 when all is well, 1 with the findings on stderr, 77 when python3-kubernetes is missing.
"""
import os
import re
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
COPIES = {  # ConfigMap ecoflight-config in ecoflight.yaml: key -> the file it copies
    "mission.yaml": os.path.join(ROOT, "deploy", "config", "mission.yaml"),
    "fastdds-udp.xml": os.path.join(ROOT, "deploy", "containers", "fastdds-udp.xml"),
}
KINDS = {
    ("v1", "ConfigMap"): "V1ConfigMap",
    ("v1", "Secret"): "V1Secret",
    ("v1", "Service"): "V1Service",
    ("v1", "PersistentVolumeClaim"): "V1PersistentVolumeClaim",
    ("v1", "Pod"): "V1Pod",
    ("apps/v1", "Deployment"): "V1Deployment",
    ("batch/v1", "Job"): "V1Job",
}
DNS1123_LABEL = re.compile(r"^[a-z0-9]([-a-z0-9]*[a-z0-9])?$")
DNS1123_SUBDOMAIN = re.compile(r"^[a-z0-9]([-a-z0-9]*[a-z0-9])?(\.[a-z0-9]([-a-z0-9]*[a-z0-9])?)*$")


class Checker:
    def __init__(self, client):
        self.client = client
        self.errors = []

    def error(self, where, msg):
        self.errors.append(f"{where}: {msg}")

    def check(self, value, typ, path):
        """value against an OpenAPI type of the python client ('V1PodSpec', 'list[V1Container]', ...)."""
        if value is None:
            return
        if typ.startswith("list["):
            if not isinstance(value, list):
                return self.error(path, f"expected a list ({typ}), got {type(value).__name__}")
            for i, v in enumerate(value):
                self.check(v, typ[5:-1], f"{path}[{i}]")
        elif typ.startswith("dict("):
            if not isinstance(value, dict):
                return self.error(path, f"expected a map ({typ}), got {type(value).__name__}")
            inner = typ[5:-1].split(",", 1)[1].strip()
            for k, v in value.items():
                self.check(v, inner, f"{path}.{k}")
        elif typ == "str":
            if not isinstance(value, str):
                self.error(path, f"expected a string, got {type(value).__name__} {value!r}")
        elif typ == "int":
            if not isinstance(value, int) or isinstance(value, bool):
                self.error(path, f"expected an integer, got {value!r}")
        elif typ == "float":
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                self.error(path, f"expected a number, got {value!r}")
        elif typ == "bool":
            if not isinstance(value, bool):
                self.error(path, f"expected true/false, got {value!r}")
        elif typ in ("object", "datetime", "date"):
            pass  # IntOrString, Quantity, free-form
        else:
            model = getattr(self.client, typ, None)
            if model is None:
                return self.error(path, f"unknown type {typ}")
            if not isinstance(value, dict):
                return self.error(path, f"expected an object ({typ}), got {type(value).__name__}")
            by_json = {j: a for a, j in model.attribute_map.items()}
            kwargs = {}
            for k, v in value.items():
                if k not in by_json:
                    self.error(path, f"unknown field '{k}' in {typ}")
                    continue
                attr = by_json[k]
                self.check(v, model.openapi_types[attr], f"{path}.{k}")
                kwargs[attr] = v
            try:  # the model's setters reject missing required fields and values outside enums
                model(**kwargs)
            except (ValueError, TypeError) as e:
                self.error(path, f"{typ}: {e}")


def pod_spec_of(doc):
    if doc["kind"] == "Pod":
        return doc.get("spec", {}), doc.get("metadata", {}).get("labels", {})
    tpl = doc.get("spec", {}).get("template", {})
    return tpl.get("spec", {}), tpl.get("metadata", {}).get("labels", {})


def semantic_checks(ck, docs, fname, all_docs):
    """docs: one file's; references may point into any of the files checked together (all_docs)."""
    by_kind = {}
    for d in all_docs:
        by_kind.setdefault(d["kind"], {})[d["metadata"]["name"]] = d
    workloads = [d for d in all_docs if d["kind"] in ("Pod", "Deployment", "Job")]
    for d in docs:
        where = f"{fname}: {d['kind']}/{d['metadata']['name']}"
        if not DNS1123_SUBDOMAIN.match(d["metadata"]["name"]) or len(d["metadata"]["name"]) > 253:
            ck.error(where, "name is not a DNS-1123 subdomain")
        if d["kind"] == "Deployment":
            sel = d["spec"].get("selector", {}).get("matchLabels", {})
            labels = d["spec"]["template"].get("metadata", {}).get("labels", {})
            if not sel or not sel.items() <= labels.items():
                ck.error(where, "spec.selector.matchLabels does not match the pod template's labels")
            if d["spec"]["template"]["spec"].get("restartPolicy", "Always") != "Always":
                ck.error(where, "a Deployment's pods must have restartPolicy Always")
        if d["kind"] == "Job" and d["spec"]["template"]["spec"].get("restartPolicy") not in ("Never", "OnFailure"):
            ck.error(where, "a Job's pods need restartPolicy Never or OnFailure")
        if d["kind"] == "Service":
            sel = d["spec"].get("selector", {})
            if sel and not any(sel.items() <= pod_spec_of(w)[1].items() for w in workloads):
                ck.error(where, f"selector {sel} matches no workload in the file")
        if d["kind"] not in ("Pod", "Deployment", "Job"):
            continue
        spec, _ = pod_spec_of(d)
        volumes = {v["name"]: v for v in spec.get("volumes", [])}
        for v in volumes.values():
            if "configMap" in v and v["configMap"]["name"] not in by_kind.get("ConfigMap", {}):
                ck.error(where, f"volume {v['name']}: no ConfigMap {v['configMap']['name']} in the file")
            if "secret" in v and v["secret"]["secretName"] not in by_kind.get("Secret", {}):
                ck.error(where, f"volume {v['name']}: no Secret {v['secret']['secretName']} in the file")
            if "persistentVolumeClaim" in v and v["persistentVolumeClaim"]["claimName"] not in by_kind.get("PersistentVolumeClaim", {}):
                ck.error(where, f"volume {v['name']}: no PersistentVolumeClaim {v['persistentVolumeClaim']['claimName']}")
        names = set()
        for c in spec.get("initContainers", []) + spec.get("containers", []):
            cw = f"{where} container {c.get('name')}"
            if not DNS1123_LABEL.match(c.get("name", "")) or len(c["name"]) > 63:
                ck.error(cw, "container name is not a DNS-1123 label")
            if c.get("name") in names:
                ck.error(cw, "duplicate container name")
            names.add(c.get("name"))
            for m in c.get("volumeMounts", []):
                if m["name"] not in volumes:
                    ck.error(cw, f"volumeMount {m['name']} names no volume of the pod")
            for e in c.get("envFrom", []):
                ref = e.get("configMapRef", {}).get("name")
                if ref and ref not in by_kind.get("ConfigMap", {}):
                    ck.error(cw, f"envFrom: no ConfigMap {ref} in the file")
            for p in c.get("ports", []):
                if "name" in p and (not DNS1123_LABEL.match(p["name"]) or len(p["name"]) > 15):
                    ck.error(cw, f"port name {p['name']} is not an IANA service name (<= 15 characters)")


def block_of(text, key, indent):
    """(start, end) of the lines of a block scalar `<indent>key: |` in text."""
    lines = text.splitlines(True)
    head = " " * indent + key + ": |"
    for i, line in enumerate(lines):
        if line.rstrip("\n") == head:
            j = i + 1
            while j < len(lines) and (lines[j].startswith(" " * (indent + 2)) or not lines[j].strip()):
                j += 1
            while j > i + 1 and not lines[j - 1].strip():
                j -= 1
            start = sum(len(x) for x in lines[: i + 1])
            return start, sum(len(x) for x in lines[:j])
    return None


def sync_copies(path):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    for key, src in COPIES.items():
        span = block_of(text, key, 2)
        if span is None:
            sys.exit(f"{path}: no '  {key}: |' block")
        with open(src, encoding="utf-8") as f:
            body = "".join(("    " + l if l.strip() else l) for l in f.read().splitlines(True))
        text = text[: span[0]] + body + text[span[1]:]
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"{path}: ConfigMap ecoflight-config now copies {', '.join(COPIES.values())}")


def main():
    args = [a for a in sys.argv[1:] if a != "--sync"]
    files = args or [os.path.join(HERE, f) for f in ("ecoflight.yaml", "sweep-mission.yaml", "report-reader.yaml")]
    if "--sync" in sys.argv[1:]:
        sync_copies(os.path.join(HERE, "ecoflight.yaml"))
    try:
        import kubernetes.client as client
    except ImportError:
        print("validate_manifests: SKIP: python3-kubernetes is not installed (apt-get install python3-kubernetes)")
        return 77
    ck = Checker(client)
    per_file = {}
    for fname in files:
        with open(fname, encoding="utf-8") as f:
            per_file[fname] = [d for d in yaml.safe_load_all(f) if d]
    all_docs = [d for docs in per_file.values() for d in docs]
    for fname, docs in per_file.items():
        rel = os.path.relpath(fname, ROOT)
        for i, d in enumerate(docs):
            key = (d.get("apiVersion"), d.get("kind"))
            if key not in KINDS:
                ck.error(f"{rel}: document {i}", f"unexpected apiVersion/kind {key}")
                continue
            ck.check(d, KINDS[key], f"{rel}: {d['kind']}/{d.get('metadata', {}).get('name')}")
        semantic_checks(ck, docs, rel, all_docs)
        if os.path.basename(fname) == "ecoflight.yaml":
            cm = next((d for d in docs if d.get("kind") == "ConfigMap" and d["metadata"]["name"] == "ecoflight-config"), None)
            for key, src in COPIES.items():
                with open(src, encoding="utf-8") as f:
                    want = f.read()
                if cm is None or cm.get("data", {}).get(key) != want:
                    ck.error(f"{rel}: ConfigMap/ecoflight-config", f"data['{key}'] is not a copy of {os.path.relpath(src, ROOT)} "
                             f"(run deploy/k8s/validate_manifests.py --sync)")
        print(f"{rel}: {len(docs)} documents: " + ", ".join(f"{d['kind']}/{d['metadata']['name']}" for d in docs))
    for e in ck.errors:
        print("error: " + e, file=sys.stderr)
    print(f"validate_manifests: {len(ck.errors)} problems")
    return 1 if ck.errors else 0


if __name__ == "__main__":
    sys.exit(main())
