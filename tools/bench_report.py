#!/usr/bin/env python3
"""Run every case of every bench program and print ONE table (called by tools/bench).

For each case (protocol: tests/bench/README.md):
  check    prog --check NAME                       -> ok / FAIL + note
  ns/call  prog --case NAME --auto --budget-ms B   -> median of 51 batches, CLOCK_MONOTONIC;
           repeated --repeat times (default 3, spread over the run), the lowest median kept
           (other work on the machine only ever adds time)
  Ir/call  valgrind --tool=callgrind prog --case NAME --iters N, at N1 and N2 = 2 N1:
           (Ir(N2) - Ir(N1)) / (N2 - N1); set-up, warm-up and batch overhead cancel.
Both figures are reported net of the program's built-in "<program>.nop" case (the harness's
own per-call overhead: indirect call, input index, one store). A comparison row gives
ratio = case / baseline for both metrics and judges its target on its metric.

Writes <out>/bench.md (the table and the notes), <out>/bench.tsv and <out>/bench.json.
Exit status: 0 when every case ran and every check passed (a MISS is reported, not an
error, unless --strict), 1 otherwise.
"""
import argparse
import concurrent.futures as cf
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def run(cmd, timeout=600):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def list_program(prog):
    rc, out, err = run([prog, "--list"])
    if rc != 0:
        raise RuntimeError(f"{prog} --list failed ({rc}): {err.strip()}")
    cases = []
    for line in out.splitlines():
        f = line.split("\t")
        if f[0] == "case":
            cases.append({"name": f[1], "desc": f[2] if len(f) > 2 else "", "prog": prog,
                          "cmp": []})
        elif f[0] == "cmp":
            c = next(c for c in cases if c["name"] == f[1])
            c["cmp"].append({"baseline": None if f[2] == "-" else f[2], "metric": f[3],
                             "kind": f[4], "value": float(f[5])})
    return cases


def check_case(c):
    rc, out, err = run([c["prog"], "--check", c["name"]])
    m = re.search(r"^check\t[^\t]*\t(ok|FAIL)\t(.*)$", out, re.M)
    if not m:
        return "ERR", (err.strip() or f"exit {rc}")
    return m.group(1), m.group(2)


# Cases slower than LONG_NS per call get few calls (no 64-call warm-up, 3 timed calls); slower
# than NO_CG_NS they are not run under callgrind (about 50x slower than native).
LONG_NS = 2e6
NO_CG_NS = 5e7


def probe_ns(c):
    """One cold call: enough to size the real runs."""
    rc, out, err = run([c["prog"], "--case", c["name"], "--iters", "1", "--warmup", "0",
                        "--batches", "1"])
    m = re.search(r"ns_per_call=([0-9.eE+-]+)", out)
    if rc != 0 or not m:
        raise RuntimeError(f"{c['name']}: {err.strip() or 'exit %d' % rc}")
    return float(m.group(1))


def native_ns(c, budget_ms):
    if c["probe"] > LONG_NS:
        args = ["--iters", "3", "--warmup", "1", "--batches", "3"]
        if c["probe"] > 1e9:
            args = ["--iters", "1", "--warmup", "0", "--batches", "1"]
    else:
        args = ["--auto", "--budget-ms", str(budget_ms)]
    rc, out, err = run([c["prog"], "--case", c["name"]] + args)
    m = re.search(r"ns_per_call=([0-9.eE+-]+)", out)
    if rc != 0 or not m:
        raise RuntimeError(f"{c['name']}: {err.strip() or 'exit %d' % rc}")
    return float(m.group(1))


def callgrind_ir(prog, name, iters, extra, tmpdir):
    fn = os.path.join(tmpdir, f"cg.{name}.{iters}.out")
    rc, out, err = run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + fn,
                        prog, "--case", name, "--iters", str(iters)] + extra, timeout=900)
    if rc != 0:
        raise RuntimeError(f"callgrind {name} --iters {iters}: exit {rc}: {err.strip()[-300:]}")
    with open(fn) as fh:
        for line in fh:
            if line.startswith("summary:") or line.startswith("totals:"):
                return int(line.split()[1])
    raise RuntimeError(f"no totals in {fn}")


def iters_for(ns, target_ms):
    """N1 for callgrind: a multiple of 64 (input tables have 64 or fewer entries, power of two),
    so that N2 - N1 covers whole table cycles; N2 = 2 N1 runs about target_ms natively."""
    n2 = max(128, min(1 << 17, int(target_ms * 1e6 / max(ns, 0.5))))
    n1 = max(64, (n2 // 2) // 64 * 64)
    return n1, 2 * n1


def fmt_num(x, digits=3):
    if x is None:
        return "-"
    if x == 0:
        return "0"
    if abs(x) >= 100:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def fmt_ratio(r):
    """case / baseline; below 1 also as 1/x, so "20x faster" reads directly."""
    if r is None:
        return "-"
    if r < 1.0 and r > 0.0:
        return f"{r:.3g} (1/{1.0 / r:.3g})"
    return f"{r:.3g}"


def target_text(cmp):
    k, v, met = cmp["kind"], cmp["value"], ("Ir" if cmp["metric"] == "ir" else "ns")
    if k == "ratio_max":
        return f"{met} <= {v:g}x"
    if k == "speedup_min":
        return f"{met}: >= {v:g}x faster"
    if k == "abs_max":
        return f"{met} <= {v:g}"
    return "-"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--programs", required=True, help="programs.txt from the bench build")
    ap.add_argument("--out", required=True, help="output directory (bench.md, .tsv, .json)")
    ap.add_argument("--only", default="", help="regex: run only the matching cases (and the "
                    "baselines they compare against)")
    ap.add_argument("--budget-ms", type=float, default=100.0, help="native timing per case")
    ap.add_argument("--repeat", type=int, default=3, help="native timing runs per case")
    ap.add_argument("--cg-ms", type=float, default=8.0,
                    help="native time of the longer callgrind run per case")
    ap.add_argument("--jobs", type=int, default=max(1, os.cpu_count() or 1))
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument("--strict", action="store_true", help="exit 1 on any MISS too")
    a = ap.parse_args()

    t_start = time.time()
    progs = [p.strip() for p in open(a.programs) if p.strip()]
    cases, errors = [], []
    # Run private copies: a rebuild of the same tree during the run must not swap a binary mid-run.
    snap = tempfile.mkdtemp(prefix="hf-bench-bin-")
    for k, p in enumerate(progs):
        if not os.access(p, os.X_OK):
            errors.append(f"{p}: not built")
            continue
        dst = os.path.join(snap, os.path.basename(p))
        shutil.copy2(p, dst)
        progs[k] = p = dst
        try:
            cases += list_program(p)
        except Exception as e:  # noqa: BLE001 - report and go on with the other programs
            errors.append(str(e))
    by_name = {}
    for c in cases:
        if c["name"] in by_name:
            errors.append(f"duplicate case name {c['name']} ({by_name[c['name']]['prog']} and "
                          f"{c['prog']})")
        by_name[c["name"]] = c
    nop_of = {c["prog"]: c for c in cases if c["name"].endswith(".nop")}

    if a.only:
        rx = re.compile(a.only)
        keep = {c["name"] for c in cases if rx.search(c["name"])}
        keep |= {x["baseline"] for n in list(keep) for x in by_name[n]["cmp"] if x["baseline"]}
        keep |= {nop_of[by_name[n]["prog"]]["name"] for n in list(keep) if n in by_name}
        cases = [c for c in cases if c["name"] in keep]

    # 1. checks (fast), 2. native timing, serially so that runs do not disturb each other;
    # the repeats go round all cases so that a burst of load spoils at most one of them.
    for c in cases:
        c["check"], c["note"] = check_case(c)
        c["ns_runs"] = []
        try:
            c["probe"] = probe_ns(c)
        except Exception as e:  # noqa: BLE001
            c["ns_failed"] = True
            errors.append(str(e))
    for rep in range(max(1, a.repeat)):
        for c in cases:
            if c.get("ns_failed") or (rep > 0 and c["probe"] > LONG_NS):
                continue
            try:
                c["ns_runs"].append(native_ns(c, a.budget_ms))
            except Exception as e:  # noqa: BLE001
                c["ns_failed"] = True
                errors.append(str(e))
        print(f"  [native] round {rep + 1}/{a.repeat} done", file=sys.stderr, flush=True)
    for c in cases:
        c["ns_raw"] = min(c["ns_runs"]) if c["ns_runs"] and not c.get("ns_failed") else None
        print(f"  [native] {c['name']:<36} {fmt_num(c['ns_raw'])} ns  check {c['check']}",
              file=sys.stderr, flush=True)

    # 3. callgrind, in parallel (instruction counts do not depend on load).
    if not a.no_callgrind:
        with tempfile.TemporaryDirectory(prefix="hf-bench-") as td, \
                cf.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            futs = {}
            for c in cases:
                if c["ns_raw"] is None:
                    continue
                extra = []
                if c["ns_raw"] > NO_CG_NS:
                    c["note"] += f" [no callgrind: {c['ns_raw'] * 1e-6:.0f} ms per call]"
                    continue
                if c["ns_raw"] > LONG_NS:
                    n1, n2, extra = 1, 2, ["--warmup", "1", "--batches", "1"]
                else:
                    n1, n2 = iters_for(c["ns_raw"], a.cg_ms)
                c["cg_iters"] = (n1, n2)
                for n in (n1, n2):
                    futs[ex.submit(callgrind_ir, c["prog"], c["name"], n, extra, td)] = (c, n)
            irs = {}
            for fut in cf.as_completed(futs):
                c, n = futs[fut]
                try:
                    irs[(c["name"], n)] = fut.result()
                except Exception as e:  # noqa: BLE001
                    errors.append(str(e))
            for c in cases:
                if "cg_iters" in c and all((c["name"], n) in irs for n in c["cg_iters"]):
                    n1, n2 = c["cg_iters"]
                    c["ir_raw"] = (irs[(c["name"], n2)] - irs[(c["name"], n1)]) / (n2 - n1)
        print(f"  [callgrind] done", file=sys.stderr, flush=True)

    # Net figures: minus the program's harness overhead.
    for c in cases:
        nop = nop_of.get(c["prog"])
        for key in ("ir", "ns"):
            raw = c.get(key + "_raw")
            if raw is None:
                c[key] = None
            elif c is nop or nop is None or nop.get(key + "_raw") is None:
                c[key] = raw
            else:
                c[key] = max(raw - nop[key + "_raw"], 0.0)

    rows, n_pass, n_miss = [], 0, 0
    for c in cases:
        cmps = c["cmp"] or [{"baseline": None, "metric": "ir", "kind": "none", "value": 0.0}]
        for x in cmps:
            b = by_name.get(x["baseline"]) if x["baseline"] else None
            r_ir = r_ns = None
            if b is not None:
                if c.get("ir") is not None and b.get("ir"):
                    r_ir = c["ir"] / b["ir"]
                if c.get("ns") is not None and b.get("ns"):
                    r_ns = c["ns"] / b["ns"]
            res = "-"
            if x["kind"] != "none":
                r = r_ir if x["metric"] == "ir" else r_ns
                own = c.get(x["metric"])
                if x["kind"] == "ratio_max" and r is not None:
                    ok = r <= x["value"]
                elif x["kind"] == "speedup_min" and r is not None:
                    ok = r > 0 and 1.0 / r >= x["value"]
                elif x["kind"] == "abs_max" and own is not None:
                    ok = own <= x["value"]
                else:
                    ok = None
                res = "ERR" if ok is None or c["check"] != "ok" else ("PASS" if ok else "MISS")
                n_pass += res == "PASS"
                n_miss += res != "PASS"
            if x["baseline"] and b is None:
                errors.append(f"{c['name']}: baseline {x['baseline']} not found")
            rows.append({
                "case": c["name"], "ir": c.get("ir"), "ns": c.get("ns"),
                "baseline": x["baseline"] or "-",
                "ratio_ir": r_ir, "ratio_ns": r_ns,
                "speedup_ns": (1.0 / r_ns) if r_ns else None,
                "target": target_text(x), "result": res, "check": c["check"]})

    hdr = ["case", "Ir/call", "ns/call", "baseline", "Ir ratio", "ns ratio", "target", "result",
           "check"]
    table = [hdr]
    for r in rows:
        table.append([r["case"], fmt_num(r["ir"]), fmt_num(r["ns"]), r["baseline"],
                      fmt_ratio(r["ratio_ir"]), fmt_ratio(r["ratio_ns"]), r["target"], r["result"],
                      r["check"]])
    widths = [max(len(t[i]) for t in table) for i in range(len(hdr))]
    lines = ["| " + " | ".join(t[i].ljust(widths[i]) for i in range(len(hdr))) + " |"
             for t in table]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")

    notes = [f"- `{c['name']}`: {c['desc']}. Check {c['check']}: {c['note']}" for c in cases]
    host = os.uname()
    summary = (f"{n_pass} PASS, {n_miss} MISS/ERR of {n_pass + n_miss} targets; "
               f"{len(cases)} cases; {time.time() - t_start:.0f} s on {host.nodename} "
               f"({host.machine}, {os.cpu_count()} CPUs)")
    legend = ("Ir/call: instructions per call from callgrind, (Ir(N2) - Ir(N1)) / (N2 - N1); "
              f"ns/call: median of 51 batches, CLOCK_MONOTONIC, lowest of {a.repeat} runs, "
              "Release build. Both net of the "
              "program's `.nop` row (harness overhead). Ratios are case / baseline; "
              "\"faster\" targets need baseline / case >= x on their metric.")
    text = "\n".join(lines)
    print(text)
    print()
    print(summary)
    for c in cases:
        if c["check"] != "ok":
            print(f"CHECK {c['check']}: {c['name']}: {c['note']}")
    for e in errors:
        print("ERROR: " + e)

    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "bench.md"), "w") as fh:
        fh.write("# holdfast benchmarks\n\n" + text + "\n\n" + summary + "\n\n" + legend +
                 "\n\n## Cases and checks\n\n" + "\n".join(notes) + "\n")
        for e in errors:
            fh.write(f"\nERROR: {e}\n")
    with open(os.path.join(a.out, "bench.tsv"), "w") as fh:
        keys = ["case", "ir", "ns", "baseline", "ratio_ir", "ratio_ns", "speedup_ns", "target",
                "result", "check"]
        fh.write("\t".join(keys) + "\n")
        for r in rows:
            fh.write("\t".join("" if r[k] is None else str(r[k]) for k in keys) + "\n")
    with open(os.path.join(a.out, "bench.json"), "w") as fh:
        json.dump({"rows": rows, "cases": [{k: c.get(k) for k in (
            "name", "prog", "desc", "check", "note", "ir", "ns", "ir_raw", "ns_raw", "ns_runs",
            "cg_iters")}
            for c in cases], "errors": errors, "summary": summary}, fh, indent=1)
    print(f"\nwritten: {os.path.join(a.out, 'bench.md')} (+ bench.tsv, bench.json)")

    shutil.rmtree(snap, ignore_errors=True)
    bad = errors or any(c["check"] != "ok" for c in cases)
    return 1 if bad or (a.strict and n_miss) else 0


if __name__ == "__main__":
    sys.exit(main())
