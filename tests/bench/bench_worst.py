#!/usr/bin/env python3
"""Instructions per allocation tick over an adversarial sequence: max, p99.9, mean, worst/mean.

tools/bench gives one figure per case (the mean over its input cycle). The worst tick needs one
count per tick, so this runs `bench_worst --distribution N` under valgrind --tool=callgrind with
--combine-dumps=yes: the program dumps the counters around every allocation (tests/bench/
bench_worst.c), each dump is one "part" with a "totals:" line. The first 64 parts are empty
measured regions (the dump's own overhead), whose median is subtracted from every tick.

Usage: tests/bench/bench_worst.py --prog build/<dir>/tests/bench/bench_worst [--ticks 100000]
       [--budget B] [--out FILE.md]
Exit status 0 when the program ran and every output was within limits.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prog", required=True)
    ap.add_argument("--ticks", type=int, default=100000)
    ap.add_argument("--budget", type=int, default=None,
                    help="minimum-power work budget (0: unbounded; default: HF_MP_WORK_BUDGET)")
    ap.add_argument("--out")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as td:
        cg = os.path.join(td, "cg.out")
        p = subprocess.run(["valgrind", "--tool=callgrind", "--combine-dumps=yes",
                            "--dump-instr=no", "--callgrind-out-file=" + cg, a.prog,
                            "--distribution", str(a.ticks)] +
                           ([] if a.budget is None else [str(a.budget)]),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            sys.stderr.write(p.stderr[-2000:] + p.stdout)
            return 1
        totals = []
        with open(cg) as fh:
            for line in fh:
                if line.startswith("totals:"):
                    totals.append(int(line.split()[1]))
    base = statistics.median(totals[:64])
    ticks = [t - base for t in totals[64:64 + a.ticks]]
    if len(ticks) != a.ticks:
        sys.stderr.write(f"expected {a.ticks} ticks, got {len(ticks)} parts\n")
        return 1
    s = sorted(ticks)
    p999 = s[min(len(s) - 1, int(0.999 * len(s)))]
    mean = sum(s) / len(s)
    worst = s[-1]
    k_worst = ticks.index(worst)
    lines = [
        f"program: {os.path.basename(a.prog)}, {a.ticks} ticks ({p.stdout.strip()})",
        f"measuring overhead subtracted: {base:.0f} Ir per tick",
        "",
        "| Ir per tick | max | p99.9 | p99 | median | mean | worst/mean |",
        "|---|---|---|---|---|---|---|",
        f"| hf_alloc_step | {worst:,.0f} | {p999:,.0f} | {s[int(0.99 * len(s))]:,.0f} | "
        f"{s[len(s) // 2]:,.0f} | {mean:,.0f} | {worst / mean:.1f} |",
        "",
        f"worst tick: index {k_worst}",
    ]
    text = "\n".join(lines)
    print(text)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
