#!/usr/bin/env python3
"""Every topic a service's code opens is in that service's grant of deploy/security/permissions.xml.

A topic added to the code but not to the permissions makes the secured deployment fail at start
(the writer or reader is refused); this catches it without running anything. Direction (publish
or subscribe) is checked at run time by the other security tests.
    permissions_cover_topics.py SOURCE_DIR
"""
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

root = Path(sys.argv[1])
constants = dict(re.findall(r'inline constexpr const char\* (k\w+) = "([^"]+)";',
                            (root / "common/include/ecoflight/dds/participant.hpp").read_text()))
# Which sources open a service's topics, by the identity (certificate CN) the service runs as.
sources = {
    "plant": ["services/plant"],
    "energy_monitor": ["services/energy_monitor"],
    "cruise_regulator": ["services/cruise_regulator"],
    "mission": ["services/mission"],
    "recorder": ["services/recorder"],
    "trajectory_optimizer": ["services/trajectory_optimizer/src/service_main.cpp"],
    "plan-client": ["services/trajectory_optimizer/src/client_main.cpp"],
    "status": ["services/tools/status_main.cpp"],
}
grants = {}
for grant in ET.parse(root / "deploy/security/permissions.xml").getroot().iter("grant"):
    cn = re.search(r"CN=([^,]+)", grant.findtext("subject_name")).group(1)
    grants[cn] = {t.text.lstrip("*") for t in grant.iter("topic")}

missing = []
for cn, paths in sources.items():
    files = []
    for p in paths:
        p = root / p
        files += sorted(p.rglob("*.cpp")) + sorted(p.rglob("*.hpp")) if p.is_dir() else [p]
    used = set()
    for f in files:
        used |= set(re.findall(r"topic::(k\w+)", f.read_text()))
    if not used:
        missing.append(f"{cn}: no topic found in {paths} (the source layout changed?)")
    for k in sorted(used):
        if k not in constants:
            missing.append(f"{cn}: topic constant {k} not found in participant.hpp")
        elif constants[k] not in grants.get(cn, set()):
            missing.append(f"{cn} opens {constants[k]} ({k}) but its grant does not list it")
for m in missing:
    print("permissions:", m)
print(f"permissions: {len(sources)} identities checked, {len(missing)} problem(s)")
sys.exit(1 if missing else 0)
