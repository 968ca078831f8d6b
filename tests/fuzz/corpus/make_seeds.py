#!/usr/bin/env python3
"""Writes the hand-made binary seeds of tests/fuzz/corpus/ (run from anywhere; the YAML and text
seeds are committed as they are). The encoders mirror fuzz::Bytes in tests/fuzz/fuzz_support.hpp:
number() reads a selector byte (mod 12) and, for the typical-value cases, one more byte."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def typical(delta=0):           # typical + delta/64
    return bytes([9, delta & 0xFF])


NAN, INF, NINF, HUGE = bytes([0]), bytes([1]), bytes([2]), bytes([4, 1])


def raw_double(v):
    return bytes([3]) + struct.pack("<d", v)


def u32(v):
    return struct.pack("<I", v)


def u64(v):
    return struct.pack("<Q", v)


def integer_typical():          # integer(): typical + 0
    return bytes([5, 0])


def request(req_id, x0=None, xf=None, sizes=(0, 0, 0), tf=None, nodes=6, incentive=1, mass=None):
    out = u32(1) + integer_typical() + u64(7) + u64(req_id)
    out += bytes(sizes)
    for i in range(16):
        out += (x0 or {}).get(i, typical())
    for i in range(16):
        out += (xf or {}).get(i, typical())
    out += bytes([1] * 16)      # xf_free: (1 & 7) != 0, all fixed
    out += tf if tf is not None else typical()
    out += bytes([1]) + u32(nodes) if nodes < 2**32 and nodes <= 40 else bytes([0]) + u32(nodes)
    out += bytes([incentive])
    out += bytes([0])           # incentive k: the configured one
    out += typical() * 3        # destination
    out += bytes([1]) + mass if mass is not None else bytes([0])
    return out


def write(target, name, data):
    d = os.path.join(HERE, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


write("fuzz_trajectory_request", "landing_n6_solved", request(1))
write("fuzz_trajectory_request", "landing_n40", request(2, nodes=40))
write("fuzz_trajectory_request", "x0_nan", request(3, x0={2: NAN}))
write("fuzz_trajectory_request", "xf_inf", request(4, xf={0: INF}))
write("fuzz_trajectory_request", "tf_negative_inf", request(5, tf=NINF))
write("fuzz_trajectory_request", "nodes_2pow32_minus_1", request(6, nodes=2**32 - 1))
write("fuzz_trajectory_request", "short_arrays", request(7, sizes=(241, 255, 240)))
write("fuzz_trajectory_request", "motor_speed_huge", request(8, x0={12: HUGE}))
write("fuzz_trajectory_request", "mass_below_battery", request(9, mass=raw_double(0.1)))
write("fuzz_trajectory_request", "mass_huge", request(10, mass=raw_double(1e300)))


def steps(k):                   # op 5: k steps (1 + byte % 50)
    return bytes([5, k - 1])


def mode(m, phase=2, alt=typical(), heading=typical(), airspeed=typical(), traj_id=0, tx=NAN, ty=NAN):
    return bytes([m, phase]) + alt + heading + airspeed + bytes([traj_id]) + integer_typical() + tx + ty


def reference(req_id, nodes, bad=None, bad_state=None):
    out = bytes([4, req_id]) + integer_typical() + bytes([nodes, 1])
    for i in range(nodes):
        out += bad if i == nodes // 2 and bad else typical()   # time 0.1 + 0
        if i == nodes // 2 and bad_state:                       # state entry 2 (z) edited
            out += bytes([0, 2]) + bad_state + bytes([1])
        else:
            out += bytes([1, 1])                                # no state/control edit
    return out


write("fuzz_plant_commands", "cruise_steps", steps(50) * 4)
write("fuzz_plant_commands", "airspeed_nan_inf_negative",
      bytes([0]) + NAN + steps(10) + bytes([0]) + INF + steps(10) + bytes([0]) + raw_double(-3.0) + steps(30))
write("fuzz_plant_commands", "airspeed_huge", bytes([0]) + HUGE + steps(50) * 3)
write("fuzz_plant_commands", "mode_hold_far_target", bytes([1]) + mode(0, 0, tx=HUGE, ty=raw_double(-1e6)) + steps(50) * 3)
write("fuzz_plant_commands", "mode_nan_altitude", bytes([1]) + mode(1, 2, alt=NAN) + steps(20))
write("fuzz_plant_commands", "reference_then_track", reference(2, 30) + bytes([1]) + mode(2, 3, traj_id=2) + steps(50) * 3)
write("fuzz_plant_commands", "reference_nan_time", reference(1, 10, bad=NAN) + bytes([1]) + mode(2, 3, traj_id=1) + steps(20))
write("fuzz_plant_commands", "reference_nan_state",
      reference(1, 10, bad_state=NAN) + bytes([1]) + mode(2, 3, traj_id=1) + steps(20))
write("fuzz_plant_commands", "reference_unsorted", reference(3, 10, bad=raw_double(-5.0)) + steps(5))
write("fuzz_plant_commands", "motor_inf_then_motor_mode", bytes([3]) + INF + typical() * 3 + bytes([1]) + mode(3) + steps(50))
write("fuzz_plant_commands", "queued_reordered_repeated",
      bytes([2, 40, 1]) + mode(0) + bytes([2, 10, 1]) + mode(5, 3) + bytes([2, 0xF0, 2]) + mode(1) + steps(50) + steps(50))
write("fuzz_plant_commands", "cruise_heading_huge", bytes([1]) + mode(1, 2, heading=HUGE) + steps(20))
write("fuzz_plant_commands", "land_then_idle", bytes([1]) + mode(5, 3) + steps(50) * 6)
