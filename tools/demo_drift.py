#!/usr/bin/env python3
"""Plot an open-loop drift run of hf-plant (ground-truth CSV): track of the control point and the
environment loads over time.  usage: demo_drift.py CSV OUT.png TITLE"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    path, out, title = sys.argv[1], sys.argv[2], sys.argv[3]
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    col = {k: [float(r[k]) for r in rows] for k in rows[0].keys()}
    t = col["t_s"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.6))
    a1.plot(col["cp_y_m"], col["cp_x_m"], lw=1.2, label="control point")
    a1.plot(col["y_m"], col["x_m"], lw=0.8, ls="--", label="body origin")
    a1.set_xlabel("east [m]")
    a1.set_ylabel("north [m]")
    a1.set_aspect("equal", adjustable="datalim")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title("track (no controller)")
    for key, lab in (("X_wind_N", "wind X"), ("X_current_N", "current X"), ("X_wave2_N", "2nd-order wave X"),
                     ("Y_current_N", "current Y"), ("Y_wave2_N", "2nd-order wave Y")):
        if key in col:
            a2.plot(t, [v / 1e3 for v in col[key]], lw=0.8, label=lab)
    a2.set_xlabel("time [s]")
    a2.set_ylabel("body-frame load [kN]")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    a2.set_title("environment loads")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    d = max(((x - col["cp_x_m"][0]) ** 2 + (y - col["cp_y_m"][0]) ** 2) ** 0.5
            for x, y in zip(col["cp_x_m"], col["cp_y_m"]))
    print(f"{title}: {len(rows)} samples over {t[-1]:.0f} s, control point drifted {d:.1f} m at most")


if __name__ == "__main__":
    main()
