#!/usr/bin/python3
"""Overlay a regression run's signals on their golden, with the difference.

usage: plot_compare.py golden_trace.csv run_trace.csv out.png title signal [signal ...]
  golden_trace.csv: tests/regress/golden/<name>/trace.csv (tick, per signal its value and,
  with a time warp, its tube's lo and hi); run_trace.csv: the tracer's CSV of the run.
One row of two panels per signal: golden (with its tube) and now; now - golden.
Uses Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DT = 1e-4  # the base tick [s]; the scenarios all run at 10 kHz


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]

    def number(x):
        try:
            return float(x)
        except ValueError:
            return math.nan

    return {name: [number(r[i]) for r in body if i < len(r)] for i, name in enumerate(header)}


def main(argv):
    if len(argv) < 6:
        print(__doc__, file=sys.stderr)
        return 2
    golden, run = read(argv[1]), read(argv[2])
    out, title, signals = argv[3], argv[4], argv[5:]
    run_at = {}
    for name in signals:
        if name in run:
            run_at[name] = dict(zip(run["tick"], run[name]))
    fig, axes = plt.subplots(len(signals), 2, figsize=(12, 2.2 * len(signals)), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 2]})
    ticks = golden["tick"]
    t = [k * DT for k in ticks]
    for row, name in enumerate(signals):
        left, right = axes[row]
        g = golden.get(name)
        if g is None:
            left.set_title(name + ": not in the golden", fontsize=8)
            continue
        if name + ":lo" in golden:
            left.fill_between(t, golden[name + ":lo"], golden[name + ":hi"], color="0.85", label="golden tube")
        left.plot(t, g, color="k", lw=1.0, label="golden")
        now = [run_at.get(name, {}).get(k, math.nan) for k in ticks]
        left.plot(t, now, color="tab:red", lw=0.8, ls="--", label="now")
        left.set_ylabel(name, fontsize=7)
        left.tick_params(labelsize=7)
        right.plot(t, [a - b for a, b in zip(now, g)], color="tab:red", lw=0.8)
        right.axhline(0, color="0.6", lw=0.5)
        right.set_ylabel("now - golden", fontsize=7)
        right.tick_params(labelsize=7)
        if row == 0:
            left.legend(fontsize=7, loc="best")
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
