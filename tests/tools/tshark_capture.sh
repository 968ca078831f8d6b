#!/usr/bin/env bash
# Wireshark (issue 10 §3, docs/tooling.md): tshark captures a lockstep Fig. 7 cruise on the
# loopback interface, with every service on the UDP-only profile (shared memory is invisible to a
# capture), and its RTPS dissector finds our topics by name from discovery and the DATA
# submessages on them, at least one per recorded sample.
#   usage: tshark_capture.sh SOURCE_DIR BUILD_DIR
# Exit 77 (skipped) when tshark is not installed; .ci/run installs it.
set -euo pipefail
ROOT=$1
BUILD=$2
command -v tshark >/dev/null || { echo "tshark_capture: tshark is not installed (apt-get install tshark): skipped"; exit 77; }

out=$BUILD/tests/tools/runs/tshark-$$
rm -rf "$out"
mkdir -p "$out"
domain=$((100 + $$ % 20))
prefix="tshark$$/"
# RTPS ports of this domain: 7400 + 250 * domain + [0, 250) (discovery and user, multicast and unicast).
lo=$((7400 + 250 * domain))
hi=$((lo + 249))
# -B 64: a 64 MiB kernel buffer (the default 2 MiB can overflow while a loaded machine schedules
# dumpcap late: the lockstep cruise sends some 17,000 packets in 0.6 s here).
# -l -P -T fields -e udp.dstport: each packet's destination port on stdout as it is written, so that
# the end marker below can be waited for (RTPS is not dissected live: that is done on the file).
tshark -i lo -B 64 -f "udp portrange $lo-$hi" -w "$out/run.pcapng" -l -P -T fields -e udp.dstport --disable-protocol rtps \
  > "$out/tshark.out" 2> "$out/tshark.err" &
tpid=$!
cleanup() { kill "$tpid" 2>/dev/null || true; }
trap cleanup EXIT
# Synchronise on tshark itself: it says when the capture is running ("Capturing on", then, from
# dumpcap, "Capture started").
for _ in $(seq 200); do
  grep -q "Capture started" "$out/tshark.err" 2>/dev/null && break
  kill -0 "$tpid" 2>/dev/null || { echo "tshark_capture: tshark exited:"; cat "$out/tshark.err"; exit 1; }
  sleep 0.05
done
grep -q "Capture started" "$out/tshark.err" || { echo "tshark_capture: no capture within 10 s:"; cat "$out/tshark.err"; exit 1; }

ECOFLIGHT_DOMAIN_ID=$domain ECOFLIGHT_TOPIC_PREFIX=$prefix FASTRTPS_DEFAULT_PROFILES_FILE=$ROOT/deploy/containers/fastdds-udp.xml \
  timeout 120 "$ROOT/scripts/cruise.sh" 5 "$out/run" "$BUILD" > "$out/cruise.out" 2>&1 ||
  { echo "tshark_capture: the cruise failed:"; cat "$out/cruise.out"; exit 1; }
# Stop the capture only once it has caught up: packets still in the kernel's buffer when tshark is
# interrupted are lost (under load the cruise's last samples could be). A datagram to the range's
# last port ($hi: no RTPS port of a participant id below 119) is captured after everything the
# cruise sent; tshark prints its port once it has written it.
printf 'ecoflight capture end' > "/dev/udp/127.0.0.1/$hi"
for _ in $(seq 200); do
  grep -qx "$hi" "$out/tshark.out" && break
  sleep 0.05
done
grep -qx "$hi" "$out/tshark.out" || echo "tshark_capture: the end marker was not captured within 10 s; the capture may miss the last packets"
kill -INT "$tpid"
wait "$tpid" || true
trap - EXIT

fail=0
# 1. Topics by name from discovery: the DATA(w) announcements (builtin publications writer, entity 0x000003c2).
tshark -r "$out/run.pcapng" -Y 'rtps.sm.id == 0x15 && rtps.sm.wrEntityId == 0x000003c2' -T fields -e rtps.param.topicName 2>/dev/null |
  tr ',' '\n' | sort -u > "$out/announced_topics.txt"
for t in plant/state energy/state wind/estimate cmd/airspeed status plant/resume/energy_monitor plant/resume/cruise_regulator; do
  grep -qx "${prefix}ecoflight/$t" "$out/announced_topics.txt" || { echo "FAIL: no DATA(w) announcing ${prefix}ecoflight/$t"; fail=1; }
done
# 2. The samples: DATA submessages from user writers (entity kind 0x02, a keyed user writer), each
#    shown with its topic name, which Wireshark takes from the discovery data it dissected.
tshark -r "$out/run.pcapng" -Y 'rtps.sm.id == 0x15 && rtps.sm.wrEntityId.entityKind == 0x02' -T fields -e rtps.param.topicName 2>/dev/null |
  tr ',' '\n' | grep -v '^$' | sort | uniq -c | awk '{print $2, $1}' > "$out/data_per_topic.txt"
count() { awk -v t="${prefix}ecoflight/$1" '$1 == t {print $2}' "$out/data_per_topic.txt"; }
for pair in plant/state:plant_state.csv energy/state:energy_state.csv wind/estimate:wind_estimate.csv cmd/airspeed:airspeed_command.csv; do
  t=${pair%%:*}
  f=${pair#*:}
  n=$(count "$t")
  r=$(($(wc -l < "$out/run/$f") - 1))
  if [ -z "$n" ] || [ "$n" -lt "$r" ]; then
    echo "FAIL: ${prefix}ecoflight/$t: ${n:-0} DATA submessages in the capture, fewer than the $r samples the recorder wrote"
    fail=1
  else
    echo "ok: ${prefix}ecoflight/$t: $n DATA submessages for $r recorded samples"
  fi
done
status=$(count status)
[ -n "$status" ] && [ "$status" -ge 3 ] || { echo "FAIL: ${status:-0} ServiceStatus DATA submessages"; fail=1; }
frames=$(tshark -r "$out/run.pcapng" -Y rtps 2>/dev/null | wc -l)
echo "capture: $frames RTPS frames, $(stat -c %s "$out/run.pcapng") bytes, $(wc -l < "$out/announced_topics.txt") topics announced; $out"
if [ $fail -ne 0 ]; then
  # Enough to tell a capture that lost packets from a run that did not send them.
  echo "--- tshark's stderr (packets captured, any dropped):"
  grep -v "This could be dangerous" "$out/tshark.err" | tail -5
  echo "--- topics announced:"
  cat "$out/announced_topics.txt"
  echo "--- DATA submessages per topic:"
  cat "$out/data_per_topic.txt"
  echo "--- the cruise's output:"
  tail -15 "$out/cruise.out"
fi
exit $fail
