"""The controller's CAN command frames (firmware/port/hf_can_link.c) against can/holdfast.dbc,
and with CAN FD (hf-controller --can-fd) against can/holdfast_fd.dbc.

hf_can_link_dump (tests/can_port/hf_can_link_dump.c) runs the link on the fake SocketCAN with
pseudo-random thruster commands and writes every frame the link wrote (candump -L lines) and the
command of each tick (JSON lines). Here, independently of the C codec: cantools decodes every
frame from the DBC alone (loaded strict); each ThrCmd must carry its tick's command (SpMode
Speed with rpm when rpm is finite, else Thrust; Invalid where the value is NaN; within half a
step), every Counter must step +1 mod 16 per identifier, and every CRC must match this file's own
CRC-8/SAE-J1850 (checked against the catalogue's check value first). The FD run (the link with
cfg.fd on a fake interface of MTU 72) must write only whole CAN FD frames with FDF and BRS
(candump -L "ID##5..."), every message of holdfast_fd.dbc is an FD message (cantools is_fd), and
the frames must carry the same commands by the same checks.

Run by ctest (test_can_link_dbc) with HF_CAN_LINK_DUMP = the program, HF_SOURCE_DIR = the
repository.
"""
import json
import math
import os
import subprocess
import sys

import cantools
import pytest
from cantools.logreader import Parser

ROOT = os.environ.get("HF_SOURCE_DIR") or os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", ".."))
DBC = {"classic": os.path.join(ROOT, "can", "holdfast.dbc"),
       "fd": os.path.join(ROOT, "can", "holdfast_fd.dbc")}
N_THR = 6
TICKS = 300


sys.path.insert(0, os.path.join(ROOT, "can"))
from e2e_ref import crc8_j1850, frame_crc  # noqa: E402


def test_crc_check_value():
    assert crc8_j1850(b"123456789") == 0x4B


@pytest.fixture(scope="module", params=["classic", "fd"])
def run(request, tmp_path_factory):
    exe = os.environ.get("HF_CAN_LINK_DUMP")
    if not exe:
        pytest.skip("HF_CAN_LINK_DUMP not set (run through ctest)")
    kind = request.param
    d = tmp_path_factory.mktemp("link")
    log, js = d / "candump.log", d / "cmds.jsonl"
    subprocess.run([exe, str(log), str(js), str(TICKS)] + (["fd"] if kind == "fd" else []),
                   check=True)
    with open(log) as f:
        lines = f.read().splitlines()
    # the frame format on the wire: classic "ID#DATA", FD "ID##<flags>DATA" with FDF | BRS
    for line in lines:
        field = line.split()[2]
        if kind == "fd":
            assert "##5" in field and len(field.split("##5")[1]) == 16, line
        else:
            assert "##" not in field, line
    with open(log) as f:
        frames = list(Parser(f))
    assert len(frames) == len(lines)
    with open(js) as f:
        cmds = [json.loads(line) for line in f]
    db = cantools.database.load_file(DBC[kind], strict=True)
    assert all(m.is_fd == (kind == "fd") for m in db.messages)
    print(f"\n{kind}: {len(frames)} frames, {DBC[kind]} loaded strict")
    return db, frames, cmds


def test_the_fd_dbc_is_the_classic_dbc_as_fd_frames():
    a = cantools.database.load_file(DBC["classic"], strict=True)
    b = cantools.database.load_file(DBC["fd"], strict=True)
    assert len(a.messages) == len(b.messages) == 49
    assert b.dbc.attributes["BusType"].value == "CAN FD"
    for ma in a.messages:
        mb = b.get_message_by_frame_id(ma.frame_id)
        assert (mb.name, mb.length, mb.is_extended_frame) == (ma.name, 8, False)
        assert mb.is_fd and not ma.is_fd
        assert mb.dbc.attributes["CANFD_BRS"].value == 1
        key = lambda s: (s.name, s.start, s.length, s.byte_order, s.is_signed, s.scale,  # noqa
                         s.offset, s.minimum, s.maximum, s.unit, s.multiplexer_ids,
                         dict(s.choices or {}))
        assert [key(s) for s in mb.signals] == [key(s) for s in ma.signals]


def test_every_frame_decodes_strict_with_counter_and_crc(run):
    db, frames, cmds = run
    assert len(cmds) == TICKS
    assert len(frames) == sum(c["frames"] for c in cmds) == TICKS * (N_THR + 1)
    last = {}
    for fr in frames:
        data = bytes(fr.data)
        assert len(data) == 8
        assert data[7] == frame_crc(fr.frame_id, data)
        msg = db.get_message_by_frame_id(fr.frame_id)
        sig = msg.decode(data, decode_choices=False)
        if fr.frame_id in last:
            assert sig["Counter"] == (last[fr.frame_id] + 1) % 16
        last[fr.frame_id] = sig["Counter"]
    assert set(last) == {0x080} | {0x100 + i for i in range(N_THR)}


def test_command_frames_carry_the_ticks_command(run):
    db, frames, cmds = run
    it = iter(frames)
    n_speed = n_thrust = n_invalid = n_hold = 0
    worst = {"rpm": 0.0, "N": 0.0, "rad": 0.0}
    for c in cmds:
        hb = next(it)
        assert hb.frame_id == 0x080  # 10 Hz ticks: a heartbeat every tick, first
        h = db.get_message_by_frame_id(0x080).decode(bytes(hb.data), decode_choices=False)
        assert h["EnabledMask"] == c["enabled_mask"]
        assert h["AvailableMask"] == c["available_mask"]
        assert h["NThrusters"] == N_THR
        assert h["CtrlMode"] == c["mode"]
        a = c["available_mask"]
        assert h["Health"] == (0 if a == 0x3F else 1 if a else 2)
        for i in range(N_THR):
            fr = next(it)
            assert fr.frame_id == 0x100 + i
            msg = db.get_message_by_frame_id(fr.frame_id)
            data = bytes(fr.data)
            raw = msg.decode(data, decode_choices=False, scaling=False)
            val = msg.decode(data, decode_choices=False)
            assert raw["Enable"] == (c["enabled_mask"] >> i) & 1
            assert raw["CtrlMode"] == c["mode"]
            rpm, thrust, ang = c["rpm"][i], c["thrust_N"][i], c["angle_rad"][i]
            if rpm is not None:
                assert raw["SpMode"] == 1
                e = abs(val["SpeedSp"] - rpm)
                worst["rpm"] = max(worst["rpm"], e)
                assert e <= 0.0005 + 1e-6 * abs(rpm)  # half a 0.001 rpm step (+ float)
                n_speed += 1
            else:
                assert raw["SpMode"] == 0
                if thrust is None:
                    assert raw["ThrustSp"] == 0xFFFFFF  # Invalid
                    n_invalid += 1
                else:
                    e = abs(val["ThrustSp"] - thrust)
                    worst["N"] = max(worst["N"], e)
                    assert e <= 0.125 + 0.125  # half a 0.25 N step (+ float)
                    n_thrust += 1
            if ang is None:
                assert raw["AngleSp"] == 0xFFFF  # Invalid: hold
                n_hold += 1
            else:
                e = abs(val["AngleSp"] - ang)
                worst["rad"] = max(worst["rad"], e)
                assert e <= 0.5e-4 + 1e-6
    # the all-stop at the end: nothing enabled, speed 0
    assert cmds[-1]["enabled_mask"] == 0
    assert n_speed > 900 and n_thrust > 400 and n_invalid > 100 and n_hold > 200
    print(f"\nlink frames decoded by cantools: {n_speed} speed, {n_thrust} thrust, {n_invalid} "
          f"Invalid, {n_hold} angle hold; worst {worst['rpm']:.2g} rpm, {worst['N']:.3g} N, "
          f"{worst['rad']:.2g} rad")
