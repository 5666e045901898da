#!/usr/bin/env python3
"""The deployment stage for the vehicle computer is self-contained.

`cmake --install BUILD --prefix STAGE` (a temporary directory) must give what
docs/vehicle-computer.md tells the user to copy to the board:
  bin/hf-controller     an executable for the target whose only RUNPATH is $ORIGIN/../lib
  lib/liblcm.so.1       the target's liblcm (same ELF machine as hf-controller)
  bin/lcm-logger        the wheel's logger, for the same machine
  share/holdfast/vessels/*.toml   every vessel file of config/vessels
and the staged hf-controller must start from the stage alone: it is run (through the
emulator in a cross build) with LD_LIBRARY_PATH removed, so liblcm can only come from
STAGE/lib through $ORIGIN (the build tree's RUNPATH to the wheel is gone after install).

usage: test_cross_install.py --build DIR --cmake CMAKE --src SRC --expect-controller 0|1
                             [--emulator "qemu-aarch64-static -L /"]
exit 77 (skipped) when the build has no hf-controller (LCM not found).
"""
import argparse
import glob
import os
import shlex
import struct
import subprocess
import sys
import tempfile

SKIP = 77


def elf_info(path):
    """(e_machine, RUNPATH string or None) of a 64-bit little-endian ELF file."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        return None, None
    machine = struct.unpack_from("<H", data, 18)[0]
    shoff, = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", data, 0x3A)
    secs = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    dyn = [s for s in secs if s[1] == 6]  # SHT_DYNAMIC
    if not dyn:
        return machine, None
    _, _, _, _, off, size, link, _, _, _ = dyn[0]
    strtab_off = secs[link][4]
    runpath = None
    for i in range(0, size, 16):
        tag, val = struct.unpack_from("<qQ", data, off + i)
        if tag in (15, 29):  # DT_RPATH, DT_RUNPATH
            end = data.index(b"\0", strtab_off + val)
            runpath = data[strtab_off + val:end].decode()
        if tag == 0:
            break
    return machine, runpath


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--cmake", required=True)
    ap.add_argument("--src", required=True)
    ap.add_argument("--expect-controller", choices=("0", "1"), required=True)
    ap.add_argument("--emulator", default="")
    a = ap.parse_args()
    if a.expect_controller == "0":
        print("SKIP: this build has no hf-controller target (LCM not found)")
        return SKIP

    fails = 0

    def check(cond, what):
        nonlocal fails
        print(("ok   " if cond else "FAIL ") + what)
        fails += 0 if cond else 1
        return cond

    with tempfile.TemporaryDirectory() as stage:
        p = subprocess.run([a.cmake, "--install", a.build, "--prefix", stage],
                           capture_output=True, text=True)
        print(p.stdout + p.stderr)
        if not check(p.returncode == 0, "cmake --install into a temporary stage"):
            return 1
        ctl = os.path.join(stage, "bin", "hf-controller")
        lib = os.path.join(stage, "lib", "liblcm.so.1")
        logger = os.path.join(stage, "bin", "lcm-logger")
        for f in (ctl, lib, logger):
            check(os.path.isfile(f), f"staged {os.path.relpath(f, stage)}")
        if fails:
            return 1
        m_ctl, rp_ctl = elf_info(ctl)
        m_lib, _ = elf_info(lib)
        m_log, _ = elf_info(logger)
        print(f"ELF machine: hf-controller {m_ctl}, liblcm.so.1 {m_lib}, lcm-logger {m_log}"
              " (183 = aarch64, 62 = x86-64)")
        check(m_ctl is not None and m_ctl == m_lib == m_log, "one machine for all three")
        check(rp_ctl == "$ORIGIN/../lib", f"hf-controller RUNPATH is $ORIGIN/../lib (got {rp_ctl!r})")
        want = sorted(os.path.basename(f) for f in glob.glob(os.path.join(a.src, "config/vessels/*.toml")))
        got = sorted(os.listdir(os.path.join(stage, "share/holdfast/vessels")))
        check(want and got == want, f"vessel files staged: {', '.join(got)}")

        env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
        p = subprocess.run(shlex.split(a.emulator) + [ctl, "--help"], capture_output=True,
                           text=True, env=env, cwd=stage, timeout=120)
        check(p.returncode == 0 and "usage: hf-controller" in p.stdout,
              f"staged hf-controller --help runs from the stage alone (exit {p.returncode}"
              f"{', ' + p.stderr.strip() if p.stderr.strip() else ''})")
    print("PASS" if fails == 0 else f"{fails} check(s) failed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
