#!/usr/bin/python3
"""The jump's figures drawn as the paper draws them, and the numbers it compares.

usage: paper_figures.py <jump output dir> [out prefix]
  reads jump.csv (1 kHz) and jump.metrics.csv, as jump.lua writes them with
  actuators=vsa compliance (the regression run's out/regress/jump_vsa_compliance too);
  writes <prefix>_fig6.png (hip and knee torque, reference and achieved, +-50 ms around
  the touchdown), <prefix>_fig7.png (the six right-leg stiffnesses against the compliance
  stage's K*), and prints the comparison with the paper as a Markdown table.
Uses Debian's python3-matplotlib and python3-numpy (run with /usr/bin/python3).
"""
import csv
import sys

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LEG = ["r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll"]  # hrp2.joints 0-5
WORDS = {"r_hip_yaw": "right hip yaw", "r_hip_roll": "right hip roll", "r_hip_pitch": "right hip pitch",
         "r_knee": "right knee", "r_ankle_pitch": "right ankle pitch", "r_ankle_roll": "right ankle roll"}
PAPER = {"r_hip_pitch": "10 %", "r_knee": "8 %"}  # §V-B, Fig. 6: impact torque error
WINDOW = 0.050  # s either side of the touchdown


def read_trace(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(header)}


def read_metrics(path):
    with open(path, newline="") as f:
        return {r["metric"]: float(r["value"]) for r in csv.DictReader(f)}


def crossing(t, x, level, rising):
    """First time x crosses level (linear interpolation), or nan."""
    above = x >= level if rising else x <= level
    idx = np.flatnonzero(above)
    if idx.size == 0 or idx[0] == 0:
        return float("nan")
    i = idx[0]
    return t[i - 1] + (level - x[i - 1]) / (x[i] - x[i - 1]) * (t[i] - t[i - 1])


def impact_figures(t, ref, out):
    """The paper's error at the peak, the RMS error, and the delay two ways."""
    peak = np.argmax(np.abs(ref))
    peak_error = abs(out[np.argmax(np.abs(out))] - ref[peak]) / abs(ref[peak])
    rms = float(np.sqrt(np.mean((out - ref) ** 2)))
    # cross-correlation lag of the changes (1 ms steps up to 30 ms)
    r, o = ref - ref[0], out - out[0]
    lags = range(0, 31)
    best = min(lags, key=lambda k: np.sum((o[k:] - r[:len(r) - k]) ** 2) / max(1, len(r) - k))
    # between the 50 % crossings of the change from the touchdown value to the peak
    rising = ref[peak] > ref[0]
    level_ref = ref[0] + 0.5 * (ref[peak] - ref[0])
    level_out = out[0] + 0.5 * (ref[peak] - ref[0])
    delay50 = crossing(t, out, level_out, rising) - crossing(t, ref, level_ref, rising)
    return peak_error, rms, best * (t[1] - t[0]), delay50


def stiffness_figures(t, t_land, K, K_ref):
    """Relative error at the touchdown, and the time after it to close 90 % of that error."""
    i = np.searchsorted(t, t_land)
    e0 = (K[i] - K_ref[i]) / K_ref[i]
    after = np.abs(K[i:] - K_ref[i:]) <= 0.1 * abs(K[i] - K_ref[i])
    idx = np.flatnonzero(after)
    return e0, (t[i + idx[0]] - t_land) if idx.size else float("nan")


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder, prefix = argv[1], argv[2] if len(argv) > 2 else argv[1] + "/paper"
    tr = read_trace(folder + "/jump.csv")
    t_land = read_metrics(folder + "/jump.metrics.csv")["t_land"]
    t = tr["time"]
    if "compliance.K[0]" not in tr:
        print("no compliance.K in the trace: run jump.lua with actuators=vsa compliance", file=sys.stderr)
        return 2

    # Fig. 6: +-50 ms around the touchdown, hip pitch and knee
    near = (t >= t_land - WINDOW) & (t <= t_land + WINDOW)
    after = (t >= t_land) & (t <= t_land + WINDOW)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5.2))
    rows = []
    for ax, name in zip(axes, ["r_hip_pitch", "r_knee"]):
        j = LEG.index(name)
        ref, out = tr["sot.tau[%d]" % j], tr["vsa.tau[%d]" % j]
        ax.plot(1e3 * (t[near] - t_land), ref[near], label="reference (whole-body stage)")
        ax.plot(1e3 * (t[near] - t_land), out[near], label="spring torque (VSA)")
        ax.axvline(0.0, color="grey", lw=0.8, ls="--")
        ax.set_ylabel(WORDS[name] + " [N m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        rows.append((name,) + impact_figures(t[after], ref[after], out[after]))
    axes[-1].set_xlabel("time from touchdown [ms]")
    fig.suptitle("Landing: joint torque tracking around the impact (cf. the paper's Fig. 6)")
    fig.tight_layout()
    fig.savefig(prefix + "_fig6.png", dpi=110)

    # Fig. 7: the six right-leg joints, stiffness against K*
    span = (t >= t_land - 0.4) & (t <= t_land + 0.3)
    fig, axes = plt.subplots(3, 2, sharex=True, figsize=(9, 7))
    stiff = []
    for ax, name in zip(axes.T.flat, LEG):
        j = LEG.index(name)
        K, K_ref = tr["vsa.stiffness[%d]" % j], tr["compliance.K[%d]" % j]
        ax.plot(t[span] - t_land, K_ref[span], label="K* (compliance stage)")
        ax.plot(t[span] - t_land, K[span], label="spring stiffness")
        ax.axvline(0.0, color="grey", lw=0.8, ls="--")
        ax.set_title(WORDS[name], fontsize=9)
        ax.set_ylabel("N m/rad")
        ax.grid(alpha=0.3)
        stiff.append((name,) + stiffness_figures(t, t_land, K, K_ref))
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("time from touchdown [s]")
    fig.suptitle("Landing: joint stiffness against the compliance stage's reference (cf. the paper's Fig. 7)")
    fig.tight_layout()
    fig.savefig(prefix + "_fig7.png", dpi=110)

    print("| joint | impact torque error at the peak (paper) | RMS error, 50 ms after touchdown | delay: cross-correlation | delay: 50 % crossings |")
    print("|---|---|---|---|---|")
    for name, peak, rms, lag, d50 in rows:
        print("| %s | %.1f %% (%s) | %.2f N m | %.0f ms | %.1f ms |" % (WORDS[name], 100 * peak, PAPER.get(name, "-"), rms,
                                                                   1e3 * lag, 1e3 * d50))
    print()
    print("| joint | stiffness error at touchdown | time to close 90 % of it |")
    print("|---|---|---|")
    for name, e0, t90 in stiff:
        print("| %s | %+.0f %% | %s |" % (WORDS[name], 100 * e0, "%.0f ms" % (1e3 * t90) if t90 == t90 else "not in 0.3 s"))
    print("wrote %s_fig6.png and %s_fig7.png" % (prefix, prefix))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
