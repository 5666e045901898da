#!/usr/bin/env python3
"""Write can/holdfast.dbc, the holdfast thruster CAN protocol (docs/can.md), and
can/holdfast_fd.dbc, the same frames carried as CAN FD frames (the `--can-fd` option).

The DBC is the contract (like lcm_types/*.lcm): the C codec (can/hf_can_codec.{h,c}) is checked
against it by tests/can. This script only exists because the DBC repeats three per-thruster frames
16 times; edit the tables below, run it, commit both. tests/can checks that the committed DBC is
what this script writes.

    python3 can/gen_dbc.py            # rewrite can/holdfast.dbc and can/holdfast_fd.dbc
    python3 can/gen_dbc.py --check    # exit 1 if either differs

holdfast_fd.dbc has exactly the messages, identifiers, 8-byte layout, signals, Counter and CRC
of holdfast.dbc; only its attributes differ: BusType "CAN FD", and per message VFrameFormat
StandardCAN_FD (Vector's value 14, which cantools reads as Message.is_fd) and CANFD_BRS 1.
"""
import os
import sys

N_THRUSTERS = 16
ID_HEARTBEAT = 0x080
ID_THR_CMD = 0x100
ID_THR_FB = 0x180
ID_DRV_STATUS = 0x200

E2E_COUNTER = ("Counter", 52, 4, 1, 0, 0, 15, "",
               "E2E rolling counter: +1 mod 16 per frame of this identifier (docs/can.md).", None)
E2E_CRC = ("CRC", 56, 8, 1, 0, 0, 255, "",
           "E2E CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF) over the data ID (the 11-bit "
           "identifier as two bytes, low byte first) then payload bytes 0..6 (docs/can.md).", None)

FAULTS_CM = ("Fault bits: 1 FAILED (out of service, no thrust), 2 POWER_LOST (its supply is lost), "
             "4 ANGLE_STUCK (angle does not follow), 8 SATURATED (command clamped to the drive's "
             "limits), 16 BAD_COMMAND (last command rejected: CRC, counter, range or Invalid set "
             "point; thrust set to 0), 32 NO_COMMAND (command timeout). Same values as "
             "thruster_feedback_t.FAULT_*.")

INV = "Raw all-ones = Invalid (NaN)."

# (name, start, length, scale, offset, min, max, unit, comment, choices or None)
# Intel byte order, unsigned raw. A physical signal with a NaN meaning reserves raw all-ones.
HEARTBEAT = [
    ("EnabledMask", 0, 16, 1, 0, 0, 65535, "",
     "Bit i set: the controller wants thruster i running (thruster_command_t.enabled_mask).", None),
    ("AvailableMask", 16, 16, 1, 0, 0, 65535, "",
     "Bit i set: thruster i is used by the allocation (controller_status_t.available_mask).", None),
    ("CtrlMode", 32, 3, 1, 0, 0, 3, "", "Controller mode (thruster_command_t.MODE_*).",
     {0: "Idle", 1: "DP", 2: "Track", 3: "Manual"}),
    ("Health", 35, 2, 1, 0, 0, 2, "",
     "Controller health: 0 OK, 1 DEGRADED (saturated or underactuated), 2 FAULT (drives go to "
     "their safe state).", {0: "OK", 1: "Degraded", 2: "Fault"}),
    ("NThrusters", 37, 5, 1, 0, 0, 16, "", "Number of thrusters of the vessel, 0..16.", None),
    E2E_COUNTER, E2E_CRC,
]

THR_CMD_MUX = [
    ("ThrustSp", 0, 24, 0.25, -2097152, -2000000, 2000000, "N",
     "Thrust set point along the thruster's positive axis, N, when SpMode = 0 (Thrust). " + INV +
     " Invalid: the drive sets zero thrust and reports BAD_COMMAND.", {16777215: "Invalid"}, 0),
    ("SpeedSp", 0, 24, 0.001, -8388.608, -4000, 4000, "rpm",
     "Shaft speed set point, rev/min, signed, when SpMode = 1 (Speed). " + INV +
     " Invalid: the drive sets zero speed and reports BAD_COMMAND.", {16777215: "Invalid"}, 1),
]
THR_CMD = [
    ("AngleSp", 24, 16, 0.0001, -3.2768, -3.1416, 3.1416, "rad",
     "Azimuth or rudder angle set point, rad, [-pi, pi] (the vessel file narrows it); 0 for "
     "thrusters that do not turn. " + INV + " Invalid: hold the present angle.",
     {65535: "Invalid"}),
    ("Enable", 40, 1, 1, 0, 0, 1, "", "1: run the thruster; 0: stop it (zero thrust).",
     {0: "Stop", 1: "Run"}),
    ("SpMode", 41, 2, 1, 0, 0, 1, "",
     "Multiplexer: what the 24-bit set point is. 0 Thrust (ThrustSp, N), 1 Speed (SpeedSp, rpm); "
     "2, 3 reserved (rejected).", {0: "Thrust", 1: "Speed"}),
    ("CtrlMode", 43, 3, 1, 0, 0, 3, "", "Controller mode (thruster_command_t.MODE_*).",
     {0: "Idle", 1: "DP", 2: "Track", 3: "Manual"}),
    E2E_COUNTER, E2E_CRC,
]

THR_FB = [
    ("ThrustEst", 0, 20, 4, -2097152, -2000000, 2000000, "N",
     "Delivered thrust along the thruster's present axis, N (estimate). " + INV +
     " Invalid: not available.", {1048575: "Invalid"}),
    ("Speed", 20, 14, 0.5, -4096, -4000, 4000, "rpm",
     "Actual shaft speed, rev/min, signed. " + INV + " Invalid: not available.",
     {16383: "Invalid"}),
    ("Angle", 34, 12, 0.0016, -3.2768, -3.1424, 3.1424, "rad",
     "Actual azimuth or rudder angle, rad, [-pi, pi]; 0 for thrusters that do not turn. " + INV +
     " Invalid: not available.", {4095: "Invalid"}),
    ("Faults", 46, 6, 1, 0, 0, 63, "", FAULTS_CM, None),
    E2E_COUNTER, E2E_CRC,
]

DRV_STATUS = [
    ("State", 0, 3, 1, 0, 0, 4, "",
     "Drive state: 0 Off (not powered), 1 Ready (powered, not running), 2 Running (follows the "
     "commands), 3 Tripped (fault, needs a reset), 4 Local (local control: bus commands ignored); "
     "5..7 reserved (rejected).",
     {0: "Off", 1: "Ready", 2: "Running", 3: "Tripped", 4: "Local"}),
    ("DcLinkVoltage", 3, 12, 0.5, 0, 0, 2000, "V",
     "DC-link voltage of the drive, V. " + INV + " Invalid: not available.", {4095: "Invalid"}),
    ("MotorTemp", 15, 8, 1, -40, -40, 200, "degC",
     "Motor winding temperature, degree Celsius. " + INV + " Invalid: not available.",
     {255: "Invalid"}),
    ("Faults", 23, 6, 1, 0, 0, 63, "", FAULTS_CM + " Same bits as in ThrFb.", None),
    ("DriveFaults", 29, 8, 1, 0, 0, 127, "",
     "Drive fault bits: 1 OVERCURRENT, 2 DC_OVERVOLTAGE, 4 DC_UNDERVOLTAGE, 8 OVERTEMP, "
     "16 SENSOR (speed or angle sensor), 32 E2E (command frames rejected since the last status), "
     "64 HEARTBEAT_LOST (controller heartbeat timed out); 128 reserved (refused).", None),
    ("RxErrors", 37, 8, 1, 0, 0, 255, "",
     "Command frames this drive rejected since power-up (CRC, counter, range, length), "
     "saturating at 255.", None),
    E2E_COUNTER, E2E_CRC,
]


def fmt(x):
    """A number as the DBC writes it: integers without a decimal point."""
    if float(x) == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(float(x))


def sg(sig, receiver, mux=""):
    name, start, length, scale, offset, lo, hi, unit = sig[:8]
    m = f" {mux}" if mux else ""
    return (f' SG_ {name}{m} : {start}|{length}@1+ ({fmt(scale)},{fmt(offset)}) '
            f'[{fmt(lo)}|{fmt(hi)}] "{unit}" {receiver}\n')


# Vector's VFrameFormat enumeration (the values tools such as CANdb++ and cantools expect).
VFRAME_FORMATS = ["StandardCAN", "ExtendedCAN", "reserved", "J1939PG"] + ["reserved"] * 10 + \
    ["StandardCAN_FD", "ExtendedCAN_FD"]


def dbc_text(fd):
    """The DBC: classic CAN (fd False) or the same frames as CAN FD frames (fd True)."""
    out = []
    cms = []
    vals = []
    bas = []
    out.append('VERSION "holdfast-can 1"\n\n\nNS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n'
               '\tBA_DEF_DEF_\n\nBS_:\n\nBU_: Controller Drive\n\n')
    msgs = [(ID_HEARTBEAT, "CtrlHeartbeat", "Controller", "Drive", HEARTBEAT, None, 100,
             "Controller heartbeat, controller -> all drives, 10 Hz. A drive that misses it for "
             "0.5 s goes to its safe state (zero thrust, hold angle) and sets HEARTBEAT_LOST.")]
    for i in range(N_THRUSTERS):
        msgs.append((ID_THR_CMD + i, f"ThrCmd{i:02d}", "Controller", "Drive", THR_CMD, THR_CMD_MUX,
                     100, f"Command to thruster index {i} (vessel file order), every control "
                     "period. The drive times out after 3 periods without a valid command: zero "
                     "thrust, hold angle, NO_COMMAND."))
    for i in range(N_THRUSTERS):
        msgs.append((ID_THR_FB + i, f"ThrFb{i:02d}", "Drive", "Controller", THR_FB, None, 100,
                     f"Feedback of thruster index {i}, every control period (after each "
                     "command)."))
    for i in range(N_THRUSTERS):
        msgs.append((ID_DRV_STATUS + i, f"DrvStatus{i:02d}", "Drive", "Controller", DRV_STATUS,
                     None, 1000, f"Drive status of thruster index {i}, 1 Hz."))
    for can_id, name, tx, rx, sigs, mux, cycle, cm in msgs:
        out.append(f"BO_ {can_id} {name}: 8 {tx}\n")
        if mux:
            for s in mux:
                out.append(sg(s, rx, f"m{s[10]}"))
        for s in sigs:
            out.append(sg(s, rx, "M" if mux and s[0] == "SpMode" else ""))
        out.append("\n")
        cms.append(f'CM_ BO_ {can_id} "{cm}";\n')
        bas.append(f'BA_ "GenMsgCycleTime" BO_ {can_id} {cycle};\n')
        for s in (mux or []) + sigs:
            cms.append(f'CM_ SG_ {can_id} {s[0]} "{s[8]}";\n')
            if s[9]:
                ch = " ".join(f'{k} "{v}"' for k, v in sorted(s[9].items(), reverse=True))
                vals.append(f"VAL_ {can_id} {s[0]} {ch} ;\n")
    bus = ("CAN FD (option --can-fd): the frames of holdfast.dbc, same identifiers, 8-byte "
           "layout, Counter and CRC, sent as CAN FD frames with bit-rate switch"
           if fd else "Classic CAN")
    out.append('\nCM_ "holdfast thruster CAN protocol (docs/can.md). ' + bus + ', 11-bit '
               'identifiers, 8-byte frames, Intel byte order. Every frame carries a 4-bit rolling '
               'Counter (bits 52..55) and a CRC-8/SAE-J1850 (byte 7) over the data ID and bytes '
               '0..6. Physical signals with a NaN meaning reserve raw all-ones as Invalid.";\n')
    out.extend(cms)
    if fd:
        out.append('BA_DEF_ "BusType" STRING ;\n')
        out.append('BA_DEF_ BO_ "VFrameFormat" ENUM ' +
                   ",".join(f'"{v}"' for v in VFRAME_FORMATS) + ';\n')
        out.append('BA_DEF_ BO_ "CANFD_BRS" ENUM "0","1";\n')
    out.append('BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;\n')
    if fd:
        out.append('BA_DEF_DEF_ "BusType" "CAN FD";\n')
        out.append('BA_DEF_DEF_ "VFrameFormat" "StandardCAN_FD";\n')
        out.append('BA_DEF_DEF_ "CANFD_BRS" "1";\n')
    out.append('BA_DEF_DEF_ "GenMsgCycleTime" 0;\n')
    if fd:
        out.append('BA_ "BusType" "CAN FD";\n')
    out.extend(bas)
    if fd:
        fdf = VFRAME_FORMATS.index("StandardCAN_FD")
        for can_id, *_ in msgs:
            out.append(f'BA_ "VFrameFormat" BO_ {can_id} {fdf};\n')
            out.append(f'BA_ "CANFD_BRS" BO_ {can_id} 1;\n')
    out.extend(vals)
    return "".join(out), len(msgs)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    rc = 0
    for name, fd in (("holdfast.dbc", False), ("holdfast_fd.dbc", True)):
        path = os.path.join(here, name)
        text, n = dbc_text(fd)
        if "--check" in sys.argv[1:]:
            try:
                with open(path, encoding="ascii") as f:
                    same = f.read() == text
            except OSError:
                same = False
            if not same:
                print(f"{path} differs from what can/gen_dbc.py writes; run it and commit")
                rc = 1
            else:
                print(f"{path}: up to date")
            continue
        with open(path, "w", encoding="ascii") as f:
            f.write(text)
        print(f"wrote {path}: {n} messages")
    return rc


if __name__ == "__main__":
    sys.exit(main())
