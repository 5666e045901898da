#!/usr/bin/env python3
"""Differential test of firmware/port/hf_toml against Python's tomllib on random mutants.

    test_toml_diff.py --dump PATH/hf_toml_dump [--emulator "..."] --src REPO [--n 3000]

Mutants of tests/port/toml/good_values.toml and config/vessels/*.toml (random byte insertions,
deletions, replacements from a TOML-heavy alphabet, and truncations; fixed seed). Properties:
  1. subset: every mutant the C parser accepts, tomllib accepts too, with exactly the same
     (table, array index, key, type, value) entries (NaN = NaN; ints exact; floats bit-exact);
  2. every mutant tomllib refuses, the C parser refuses, with a "file:line: " message;
  3. both outcomes occur often enough for the test to mean something.
Mutants tomllib accepts but the C parser refuses are counted (outside the subset), not failures.
"""
import argparse
import math
import os
import random
import shlex
import subprocess
import sys
import tempfile
import tomllib
import json

ALPHABET = list("[]=\"'#.,\n\t -+e0x_9aNifl\\{}:") + ["\r\n", "inf", "nan", "true", "[[", "]]"]


def mutate(rng, text):
    b = list(text)
    for _ in range(rng.randint(1, 3)):
        if not b:
            break
        pos = rng.randrange(len(b))
        op = rng.randrange(3)
        c = rng.choice(ALPHABET)
        if op == 0:
            b[pos] = c
        elif op == 1:
            b.insert(pos, c)
        else:
            del b[pos]
    s = "".join(b)
    if rng.randrange(10) == 0:
        s = s[: rng.randrange(len(s) + 1)]
    return s


def flatten(d, prefix, aot, out):
    for k, v in d.items():
        name = k if not prefix else prefix + "." + k
        if isinstance(v, dict):
            flatten(v, name, -1, out)
        elif isinstance(v, list) and v and all(isinstance(e, dict) for e in v):
            for i, e in enumerate(v):
                flatten(e, name, i, out)
        else:
            out[(prefix, aot, k)] = v


def same_num(c, py):
    if c == "nan":
        return isinstance(py, float) and math.isnan(py)
    if c in ("inf", "-inf"):
        return isinstance(py, float) and math.isinf(py) and (py > 0) == (c == "inf")
    x = float(c)
    return isinstance(py, (int, float)) and not isinstance(py, bool) and x == py and \
        math.copysign(1.0, x) == math.copysign(1.0, float(py))


def same_value(ctype, cval, py):
    if ctype == "integer":
        return isinstance(py, int) and not isinstance(py, bool) and int(cval) == py
    if ctype == "float":
        return isinstance(py, float) and same_num(cval, py)
    if ctype == "boolean":
        return isinstance(py, bool) and cval == py
    if ctype == "string":
        return isinstance(py, str) and cval == py
    if ctype == "array":
        return isinstance(py, list) and len(py) == len(cval) and \
            all(same_num(c, p) for c, p in zip(cval, py))
    return False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dump", required=True)
    ap.add_argument("--emulator", default="")
    ap.add_argument("--src", required=True)
    ap.add_argument("--n", type=int, default=3000)
    a = ap.parse_args()
    seeds = [os.path.join(a.src, "tests", "port", "toml", "good_values.toml")]
    vdir = os.path.join(a.src, "config", "vessels")
    seeds += [os.path.join(vdir, f) for f in sorted(os.listdir(vdir)) if f.endswith(".toml")]
    texts = [open(p, encoding="utf-8").read() for p in seeds]
    rng = random.Random(20261213)
    with tempfile.TemporaryDirectory(prefix="hf_toml_diff_") as tmp:
        files = []
        for i in range(a.n):
            path = os.path.join(tmp, f"m{i:05d}.toml")
            with open(path, "w", encoding="utf-8", newline="") as f:
                f.write(mutate(rng, texts[i % len(texts)]))
            files.append(path)
        # The originals too: they must be accepted by both.
        files += seeds
        results = []
        for k in range(0, len(files), 500):
            cmd = shlex.split(a.emulator) + [a.dump] + files[k:k + 500]
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
            if p.returncode != 0:
                raise SystemExit(f"hf_toml_dump failed: rc {p.returncode}\n{p.stderr}")
            results += [json.loads(line) for line in p.stdout.splitlines()]
        assert len(results) == len(files), (len(results), len(files))
        n_both, n_neither, n_outside = 0, 0, 0
        fails = []
        for path, r in zip(files, results):
            try:
                with open(path, "rb") as f:
                    py = tomllib.load(f)
                py_ok = True
            except (tomllib.TOMLDecodeError, UnicodeDecodeError):
                py_ok = False
            if r["ok"]:
                if not py_ok:
                    fails.append(f"{path}: C accepts, tomllib refuses")
                    continue
                flat = {}
                flatten(py, "", -1, flat)
                scalars = {k: v for k, v in flat.items()}
                got = {(t, aot, key): (ty, v) for t, aot, key, ty, v in r["entries"]}
                if set(got) != set(scalars):
                    fails.append(f"{path}: keys differ: C-only {set(got) - set(scalars)}, "
                                 f"tomllib-only {set(scalars) - set(got)}")
                    continue
                for k, (ty, v) in got.items():
                    if not same_value(ty, v, scalars[k]):
                        fails.append(f"{path}: {k}: C {ty} {v!r} vs tomllib {scalars[k]!r}")
                        break
                else:
                    n_both += 1
            else:
                if not r["err"].startswith(path + ":"):
                    fails.append(f"{path}: error without file:line: {r['err']!r}")
                if py_ok:
                    n_outside += 1
                else:
                    n_neither += 1
        for s in seeds:
            r = results[files.index(s)]
            if not r["ok"]:
                fails.append(f"{s}: shipped file refused: {r['err']}")
        print(f"mutants {a.n}: accepted by both {n_both}, refused by both {n_neither}, "
              f"valid TOML outside the subset {n_outside}, failures {len(fails)}")
        for f in fails[:20]:
            print("FAIL:", f, file=sys.stderr)
        if fails:
            sys.exit(1)
        if n_both < a.n // 20 or n_neither < a.n // 5:
            print("FAIL: too few mutants in one class to be meaningful", file=sys.stderr)
            sys.exit(1)


if __name__ == "__main__":
    main()
