#!/usr/bin/env python3
"""The generated Python holdfast types: each round-trips encode/decode with random content, a
wrong fingerprint is refused, and the fixed capacities match the C firmware's."""
import math
import random
import sys

import holdfast

TYPES = [holdfast.controller_status_t, holdfast.fault_injection_t, holdfast.ground_truth_t,
         holdfast.measurement_t, holdfast.setpoint_t, holdfast.thruster_command_t,
         holdfast.thruster_feedback_t, holdfast.waypoints_t]


def randomise(msg, rng):
    for name in msg.__slots__:
        v = getattr(msg, name)
        typ = msg.__typenames__[msg.__slots__.index(name)]
        def one(t):
            if t == "double":
                return rng.uniform(-1e6, 1e6)
            if t == "int8_t":
                return rng.randint(-128, 127)
            if t == "int32_t":
                return rng.randint(-2**31, 2**31 - 1)
            if t == "int64_t":
                return rng.randint(-2**63, 2**63 - 1)
            raise ValueError(t)
        if isinstance(v, list):
            setattr(msg, name, [one(typ) for _ in v])
        else:
            setattr(msg, name, one(typ))


def main():
    rng = random.Random(7)
    fails = 0
    for T in TYPES:
        assert T.__slots__[0] == "timestamp_us", T
        for _ in range(20):
            a = T()
            randomise(a, rng)
            data = a.encode()
            b = T.decode(data)
            for name in a.__slots__:
                va, vb = getattr(a, name), getattr(b, name)
                if isinstance(va, list):
                    va, vb = list(va), list(vb)  # decode gives tuples
                if va != vb:
                    print(f"{T.__name__}.{name}: {getattr(a, name)} != {getattr(b, name)}")
                    fails += 1
            bad = bytes([data[0] ^ 0x5A]) + data[1:]
            try:
                T.decode(bad)
                print(f"{T.__name__}: wrong fingerprint accepted")
                fails += 1
            except ValueError:
                pass
    assert holdfast.thruster_command_t.MAX_THRUSTERS == 16
    assert len(holdfast.thruster_command_t().thrust_N) == 16
    assert len(holdfast.waypoints_t().north_m) == holdfast.waypoints_t.MAX_WAYPOINTS == 32
    assert math.isfinite(holdfast.measurement_t().heading_rad)
    print(f"{len(TYPES)} types, {fails} failures")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
