#!/usr/bin/env python3
"""Memory report of firmware/core: worst-case stack per entry point (from GCC's -fcallgraph-info=su
call graphs: the deepest path of static frames; calls into libm/libgcc count as 0 and are named),
the largest frames, and the static RAM / flash of the Cortex-M4F link image (arm-none-eabi-size/nm).

usage: bench_memory.py --build DIR [--build DIR ...] [--image ELF] [--out FILE.md]
"""
import argparse
import glob
import os
import re
import subprocess
import sys

ENTRIES = ["hf_controller_step", "hf_controller_init", "hf_minpower_step", "hf_walsh_step",
           "hf_walsh_step_q31", "hf_thrmap_step", "hf_ekf_step", "hf_guid_step", "hf_pid_step",
           "hf_pid_q_step"]
NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*?\\n[^"]*?(?:\\n(\d+) bytes \((static|dynamic[^)]*)\))?"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def load_graph(build, variant):
    frames, calls = {}, {}
    for ci in glob.glob(os.path.join(build, "firmware", "core", "CMakeFiles", variant + ".dir", "*.ci")):
        text = open(ci).read()
        for name, size, kind in NODE.findall(text):
            if size:
                frames[name] = max(frames.get(name, 0), int(size))
        for src, dst in EDGE.findall(text):
            calls.setdefault(src, set()).add(dst)
    return frames, calls


def short(name):
    return re.sub(r"^.*/firmware/core/", "", name)


def worst(name, frames, calls, memo, stack=()):
    if name in memo:
        return memo[name]
    if name in stack:  # recursion: the core has none; say so loudly if it appears
        return (float("inf"), [name + " (RECURSION)"])
    best = (0, [])
    for callee in calls.get(name, ()):
        d, path = worst(callee, frames, calls, memo, stack + (name,))
        if d > best[0] or not best[1]:
            best = (d, path)
    own = frames.get(name, 0)
    label = f"{short(name)} {own}" if name in frames else short(name) + " (external, 0)"
    memo[name] = (own + best[0], [label] + best[1])
    return memo[name]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", action="append", required=True, help="build dir (with .ci files)")
    ap.add_argument("--image", help="Cortex-M ELF link image for size/nm")
    ap.add_argument("--out")
    a = ap.parse_args()
    lines = ["## firmware/core memory", ""]
    for build in a.build:
        # the core as shipped: float on the Cortex-M4F, double on the host
        for variant in (("hf_core_f32",) if "cortex" in build else ("hf_core_f64",)):
            frames, calls = load_graph(build, variant)
            if not frames:
                continue
            lines += [f"### worst-case stack, {os.path.basename(build.rstrip('/'))} {variant} (bytes)", "",
                      "| entry point | worst-case stack | own frame | deepest path |", "|---|---:|---:|---|"]
            memo = {}
            for e in ENTRIES:
                if e in frames:
                    d, path = worst(e, frames, calls, memo)
                    lines.append(f"| {e} | {d} | {frames[e]} | {' > '.join(path[:6])}{' ...' if len(path) > 6 else ''} |")
            top = sorted(frames.items(), key=lambda kv: -kv[1])[:6]
            lines += ["", "largest frames: " + ", ".join(f"{short(n)} {s}" for n, s in top), ""]
    if a.image and os.path.exists(a.image):
        size = subprocess.run(["arm-none-eabi-size", a.image], capture_output=True, text=True, check=True).stdout
        nm = subprocess.run(["arm-none-eabi-nm", "-S", "--size-sort", "-t", "d", a.image],
                            capture_output=True, text=True, check=True).stdout
        objs = [ln.split() for ln in nm.splitlines()]
        objs = [(o[3], int(o[1])) for o in objs if len(o) == 4 and o[2] in "bBdD" and o[3].startswith("g_")]
        lines += ["### Cortex-M4F link image (float core, MinSizeRel, newlib-nano)", "", "```", size.rstrip(), "```", "",
                  "static state in the image (bytes): " + ", ".join(f"{n} {s}" for n, s in sorted(objs, key=lambda x: -x[1])),
                  "", "The core itself has no .data/.bss: all state is in the caller-owned structs above.", ""]
    text = "\n".join(lines)
    print(text)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
