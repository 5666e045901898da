#!/usr/bin/env python3
"""A scripted stand-in for hf-controller, for tests/plant_app/test_plant_app.py (lockstep).

usage: fake_controller.py LCM_URL REPORT_FILE

Answers every HF_MEAS with an HF_CMD of the same seq (200 kN ahead on thruster index 5),
except: seq 2 is preceded by a command with the wrong thruster count; seq 5 gets no answer in
time (it is sent, late, just before the answer to seq 6); at seq 3 it injects a fault over
HF_FAULT (thruster index 1 fails) and an invalid one (unknown action); at seq 7 it drops
the position sensor out over HF_FAULT; its answer to seq 8 has NaN for thruster index 0. It checks what it
receives and writes key=value lines to REPORT_FILE when it sees the last measurement (seq 10)
or after 20 s without traffic. Prints "ready" once subscribed.
"""
import math
import select
import sys
import time

import lcm

import holdfast

LAST_SEQ = 10
PERIOD_US = 500000


def main():
    url, report = sys.argv[1], sys.argv[2]
    lc = lcm.LCM(url)
    st = {"setpoint_before_first_meas": 0, "sim_time_ok": 1, "setpoint_heading_ok": 0,
          "feedback_failed_thr1": 0, "measurements": 0, "done": False, "setpoints": 0,
          "pos_fresh": 0, "heading_fresh": 0, "pos_valid_until": -1, "pos_nan_after_dropout": 1}

    def command(seq, n=6, nan_thr0=False):
        c = holdfast.thruster_command_t()
        c.timestamp_us = int(time.time() * 1e6)
        c.seq = seq
        c.meas_sim_time_us = seq * PERIOD_US
        c.n_thrusters = n
        c.mode = holdfast.thruster_command_t.MODE_DP
        c.thrust_N = [0.0] * 16
        c.thrust_N[5] = 200e3
        c.rpm = [math.nan] * 16
        if nan_thr0:
            c.thrust_N[0] = math.nan  # and rpm NaN: a bad set point the plant must refuse
        c.angle_rad = [0.0] * 16
        c.enabled_mask = (1 << n) - 1
        lc.publish("HF_CMD", c.encode())

    def fault(action, mask, sensor=holdfast.fault_injection_t.SENSOR_NONE):
        f = holdfast.fault_injection_t()
        f.timestamp_us = int(time.time() * 1e6)
        f.at_sim_time_us = 0
        f.action = action
        f.thruster_mask = mask
        f.power_group = -1
        f.sensor = sensor
        f.value = math.nan
        lc.publish("HF_FAULT", f.encode())

    def on_setpoint(_ch, data):
        sp = holdfast.setpoint_t.decode(data)
        st["setpoints"] += 1
        if st["measurements"] == 0:
            st["setpoint_before_first_meas"] = 1
        if sp.mode == holdfast.setpoint_t.MODE_DP and abs(abs(sp.heading_rad) - math.pi) < 1e-9:
            st["setpoint_heading_ok"] = 1

    def on_feedback(_ch, data):
        fb = holdfast.thruster_feedback_t.decode(data)
        if fb.fault_flags[1] & holdfast.thruster_feedback_t.FAULT_FAILED:
            st["feedback_failed_thr1"] = 1

    def on_meas(_ch, data):
        m = holdfast.measurement_t.decode(data)
        st["measurements"] += 1
        if m.sim_time_us != m.seq * PERIOD_US:
            st["sim_time_ok"] = 0
        st["pos_fresh"] += bool(m.fresh & holdfast.measurement_t.VALID_POS)
        if m.valid & holdfast.measurement_t.VALID_POS:
            st["pos_valid_until"] = m.seq
        elif not (math.isnan(m.pos_ned_m[0]) and math.isnan(m.pos_ned_m[1])):
            st["pos_nan_after_dropout"] = 0
        if m.seq == 7:
            fault(holdfast.fault_injection_t.ACTION_SENSOR_DROPOUT, 0,
                  holdfast.fault_injection_t.SENSOR_POS)
        st["heading_fresh"] += bool(m.fresh & holdfast.measurement_t.VALID_HEADING)
        if m.seq == 2:
            command(m.seq, n=5)  # wrong size: must be ignored and counted
        if m.seq == 3:
            fault(holdfast.fault_injection_t.ACTION_FAIL, 0b10)
            fault(99, 0b1)  # unknown action: must be rejected
        if m.seq == 5:
            return  # no answer in time
        if m.seq == 6:
            command(5)  # late
        command(m.seq, nan_thr0=m.seq == 8)
        if m.seq >= LAST_SEQ:
            st["done"] = True

    lc.subscribe("HF_MEAS", on_meas)
    lc.subscribe("HF_SETPOINT", on_setpoint)
    lc.subscribe("HF_THR_FB", on_feedback)
    print("ready", flush=True)
    last = time.monotonic()
    while not st["done"] and time.monotonic() - last < 20.0:
        r, _, _ = select.select([lc.fileno()], [], [], 0.5)
        if r:
            lc.handle()
            last = time.monotonic()
    # a little longer for the last feedback / nothing else expected
    with open(report, "w") as f:
        for k, v in st.items():
            f.write(f"{k}={int(v)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
