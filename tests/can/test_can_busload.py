"""tools/can_busload.py: the worst-case frame length formula, the loads it prints for the vessel
files, and that docs/can.md quotes its current output.

The expected numbers are worked out here by hand from the protocol (docs/can.md): per control
period one ThrCmd + one ThrFb per thruster, CtrlHeartbeat 10 Hz, DrvStatus 1 Hz per thruster,
135 bits per 8-byte frame (Davis et al.: 8n + 47 + floor((34 + 8n - 1)/4)).
Run by ctest (test_can_busload) or directly with $HF_PY.
"""
import os
import subprocess
import sys

ROOT = os.environ.get("HF_SOURCE_DIR") or os.path.abspath(
    os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import can_busload  # noqa: E402


def test_frame_bits__worst_case_stuffing_formula():
    # n = 0: 47 + floor(33/4) = 55; n = 8: 47 + 64 + floor(97/4) = 135 (the textbook values)
    assert can_busload.frame_bits(0) == 55
    assert can_busload.frame_bits(8) == 135
    assert can_busload.frame_bits(1) == 47 + 8 + (34 + 8 - 1) // 4 == 65
    # 29-bit identifier: 67 + 8n + floor((54 + 8n - 1)/4): 160 bits for 8 bytes
    assert can_busload.frame_bits(8, extended=True) == 160


def test_loads__for_both_vessels_from_the_vessel_files():
    v = {name: (n, rates) for name, n, rates in can_busload.vessel_rates(
        os.path.join(ROOT, "config", "vessels"), os.path.join(ROOT, "config", "scenarios"))}
    assert v["shuttle_tanker"][0] == 6 and v["rov_ukwial"][0] == 6
    assert sorted(r for r, _ in v["shuttle_tanker"][1]) == [2.0, 10.0]
    assert sorted(r for r, _ in v["rov_ukwial"][1]) == [10.0]
    # tanker at 2 Hz: 6 * 2 * 2 + 10 + 6 = 40 frames/s, 5400 bit/s
    assert can_busload.frames_per_s(6, 2.0) == 40
    assert abs(can_busload.bus_load(6, 2.0, 1_000_000) - 5400 / 1e6) < 1e-12
    # 10 Hz: 136 frames/s = 18360 bit/s = 3.672 % of 500 kbit/s
    assert abs(can_busload.bus_load(6, 10.0, 500_000) - 0.03672) < 1e-12
    # the rate that fills half of 1 Mbit/s: (500000 - 16 * 135) / (12 * 135) = 307.28 Hz
    assert abs(can_busload.max_rate(6, 1_000_000, 0.5) - (500000 - 2160) / 1620) < 1e-9
    assert abs(can_busload.bus_load(6, can_busload.max_rate(6, 500_000, 0.5), 500_000) - 0.5) \
        < 1e-12


def test_docs__quote_the_current_table():
    out = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "can_busload.py")],
                         check=True, capture_output=True, text=True).stdout
    with open(os.path.join(ROOT, "docs", "can.md"), encoding="utf-8") as f:
        doc = f.read()
    tables = [line for line in out.splitlines() if line.startswith("|")]
    assert len(tables) == 2 + 7 + 2 + 2
    missing = [line for line in tables if line not in doc]
    assert not missing, "docs/can.md does not quote tools/can_busload.py's output:\n" + \
        "\n".join(missing)


def test_cli__bad_arguments_are_refused():
    tool = os.path.join(ROOT, "tools", "can_busload.py")
    for args in (["--max-load", "0"], ["--max-load", "1.5"], ["--rate-hz", "-1"]):
        r = subprocess.run([sys.executable, tool] + args, capture_output=True, text=True)
        assert r.returncode == 2, (args, r.returncode)


if __name__ == "__main__":
    try:
        import pytest
        sys.exit(pytest.main([__file__, "-q", "-s", "-p", "no:cacheprovider"]))
    except ImportError:
        for name, fn in sorted(globals().items()):
            if name.startswith("test_") and callable(fn):
                fn()
                print("ok", name)
