#!/usr/bin/env python3
"""LCM between the build machine and the vehicle computer's binaries over UDP multicast.

The cross-compiled hf_cross_lcm_echo (aarch64, run under qemu-user) subscribes to HF_MEAS on
udpm://239.255.76.67:7667?ttl=0; this script (host Python, host liblcm) publishes the reference
measurement_t messages of gen_cross_ref.py on HF_MEAS and checks that
  - the aarch64 side decoded every field exactly (it prints them, doubles as bit patterns), and
  - what it re-encoded and published back on HF_CROSS_ECHO is byte-for-byte the host's encoding.

Network: everything runs inside `unshare -n` (a new network namespace with only loopback, given
the multicast route), so no packet can leave the machine; the URL also has ttl=0. Where a
network namespace cannot be created (no CAP_SYS_ADMIN, no user namespaces) the test is skipped
(exit 77) with the reason.

usage: test_cross_udpm.py --echo HF_CROSS_LCM_ECHO [--emulator "qemu-aarch64-static -L /"]
       (PYTHONPATH must hold the generated holdfast types)
"""
import argparse
import os
import queue
import shlex
import subprocess
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
URL = "udpm://239.255.76.67:7667?ttl=0"
NETNS_SETUP = "ip link set lo up && ip link set lo multicast on && ip route add 239.0.0.0/8 dev lo"
SKIP = 77
# Bounds for a broken setup only (nothing is measured against them): publishing rounds of
# 200 ms, and the wait for the echo program's "ready".
MAX_ROUNDS = 100
READY_WAIT_S = 120


def in_netns():
    """Run this script again inside a private network namespace; None when already inside."""
    if os.environ.get("HF_IN_NETNS") == "1":
        return None
    probe = subprocess.run(["unshare", "-n", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        print("SKIP: cannot create a private network namespace (unshare -n: "
              f"{probe.stderr.strip() or 'exit %d' % probe.returncode}); this test sends UDP "
              "multicast only inside one")
        return SKIP
    env = dict(os.environ, HF_IN_NETNS="1")
    inner = NETNS_SETUP + " && exec " + " ".join(shlex.quote(a) for a in [sys.executable] + sys.argv)
    return subprocess.run(["unshare", "-n", "sh", "-c", inner], env=env, timeout=600).returncode


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--echo", required=True)
    ap.add_argument("--emulator", default="")
    args = ap.parse_args()

    rc = in_netns()
    if rc is not None:
        return rc

    if not os.path.isfile(args.echo):
        print(f"FAIL echo program {args.echo} does not exist (build it first)")
        return 1
    import lcm
    sys.path.insert(0, HERE)
    import gen_cross_ref as ref

    msgs = ref.messages()
    enc = ref.encoded()
    fails = 0

    def check(cond, what):
        nonlocal fails
        print(("ok   " if cond else "FAIL ") + what)
        fails += 0 if cond else 1
        return cond

    lc = lcm.LCM(URL)
    echoes = []
    lc.subscribe("HF_CROSS_ECHO", lambda chan, data: echoes.append(bytes(data)))

    argv = shlex.split(args.emulator) + [args.echo, URL, str(len(msgs))]
    print("$ " + " ".join(argv))
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = queue.Queue()

    def reader():
        for l in proc.stdout:
            lines.put(l.rstrip("\n"))
        lines.put(None)  # end of output: the program exited

    threading.Thread(target=reader, daemon=True).start()
    out = []
    try:
        first = lines.get(timeout=READY_WAIT_S)
    except queue.Empty:
        first = None
    out.append(first)
    check(first == "ready", f"echo program subscribed (first line {first!r})")

    rounds = 0
    while first == "ready" and proc.poll() is None and rounds < MAX_ROUNDS:
        rounds += 1
        for e in enc:
            lc.publish("HF_MEAS", e)
        for _ in range(4):  # collect echoes, 4 x 50 ms
            lc.handle_timeout(50)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    for _ in range(10):  # echoes of the last message still in flight
        if len(set(echoes)) >= len(enc):
            break
        lc.handle_timeout(100)
    while not lines.empty():
        l = lines.get()
        if l is not None:
            out.append(l)
    err = proc.stderr.read()
    for l in out[1:] + err.splitlines():
        print("  | " + str(l))
    check(proc.returncode == 0, f"echo program exit {proc.returncode} (0 = all {len(msgs)} received)")
    print(f"publishing rounds needed: {rounds}; echoes received: {len(echoes)}; "
          f"message size {len(enc[0])} bytes")

    got = {}
    for l in out[1:]:
        if l.startswith("meas "):
            kv = dict(p.split("=", 1) for p in l.split()[1:])
            got.setdefault(int(kv["seq"]), []).append(kv)
    for m in msgs:
        seen = got.get(m.seq, [])
        if not check(len(seen) == 1, f"seq {m.seq}: decoded once on the vehicle computer"):
            continue
        kv = seen[0]
        want_d = ",".join("%016x" % b for b in ref.double_bits(m))
        check(int(kv["t"]) == m.timestamp_us and int(kv["sim"]) == m.sim_time_us,
              f"seq {m.seq}: timestamp_us {m.timestamp_us}, sim_time_us {m.sim_time_us} exact")
        check(kv["d"] == want_d, f"seq {m.seq}: all 9 doubles bit-exact (NaN, -0.0, subnormal)")
        check(int(kv["valid"]) == m.valid and int(kv["fresh"]) == m.fresh,
              f"seq {m.seq}: valid {m.valid}, fresh {m.fresh}")
    for m, e in zip(msgs, enc):
        check(e in echoes, f"seq {m.seq}: aarch64 re-encoding received back byte-for-byte")
    check(all(x in enc for x in echoes), "no echo differs from a reference encoding")
    print("PASS" if fails == 0 else f"{fails} check(s) failed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
