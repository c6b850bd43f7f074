#!/usr/bin/python3
"""The jump's figures drawn as the paper draws them, and the numbers it compares.

usage: paper_figures.py <jump output dir> [out prefix]
  reads jump.csv (1 kHz) and jump.metrics.csv, as jump.lua writes them with
  actuators=vsa compliance (the regression run's out/regress/jump_vsa_compliance too);
  writes <prefix>_fig6.png (hip and knee torque, reference and achieved, +-50 ms around
  the touchdown), <prefix>_fig7.png (the six right-leg stiffnesses against the compliance
  stage's K*), and prints jump.lua's figures beside the paper's as a Markdown table.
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


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    folder, prefix = argv[1], argv[2] if len(argv) > 2 else argv[1] + "/paper"
    tr = read_trace(folder + "/jump.csv")
    metrics = read_metrics(folder + "/jump.metrics.csv")
    t_land = metrics["t_land"]
    t = tr["time"]
    if "compliance.K[0]" not in tr:
        print("no compliance.K in the trace: run jump.lua with actuators=vsa compliance", file=sys.stderr)
        return 2

    # Fig. 6: +-50 ms around the touchdown, hip pitch and knee
    near = (t >= t_land - WINDOW) & (t <= t_land + WINDOW)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5.2))
    for ax, name in zip(axes, ["r_hip_pitch", "r_knee"]):
        j = LEG.index(name)
        ref, out = tr["sot.tau[%d]" % j], tr["vsa.tau[%d]" % j]
        ax.plot(1e3 * (t[near] - t_land), ref[near], label="reference (whole-body stage)")
        ax.plot(1e3 * (t[near] - t_land), out[near], label="spring torque (VSA)")
        ax.axvline(0.0, color="grey", lw=0.8, ls="--")
        ax.set_ylabel(WORDS[name] + " [N m]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time from touchdown [ms]")
    fig.suptitle("Landing: joint torque tracking around the impact (cf. the paper's Fig. 6)")
    fig.tight_layout()
    fig.savefig(prefix + "_fig6.png", dpi=110)

    # Fig. 7: the six right-leg joints, stiffness against K*
    span = (t >= t_land - 0.4) & (t <= t_land + 0.3)
    fig, axes = plt.subplots(3, 2, sharex=True, figsize=(9, 7))
    for ax, name in zip(axes.T.flat, LEG):
        j = LEG.index(name)
        K, K_ref = tr["vsa.stiffness[%d]" % j], tr["compliance.K[%d]" % j]
        ax.plot(t[span] - t_land, K_ref[span], label="K* (compliance stage)")
        ax.plot(t[span] - t_land, K[span], label="spring stiffness")
        ax.axvline(0.0, color="grey", lw=0.8, ls="--")
        ax.set_title(WORDS[name], fontsize=9)
        ax.set_ylabel("N m/rad")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1, :]:
        ax.set_xlabel("time from touchdown [s]")
    fig.suptitle("Landing: joint stiffness against the compliance stage's reference (cf. the paper's Fig. 7)")
    fig.tight_layout()
    fig.savefig(prefix + "_fig7.png", dpi=110)

    # the comparison, from jump.lua's own figures (jump.metrics.csv)
    print("| joint | impact torque error at the peak (paper) | RMS error, 50 ms after touchdown | delay: cross-correlation | delay: 50 % crossings |")
    print("|---|---|---|---|---|")
    for name in ["r_hip_pitch", "r_knee"]:
        ref, out = metrics["impact_ref_" + name], metrics["impact_out_" + name]
        print("| %s | %.1f %% (%s) | %.2f N m | %.0f ms | %.1f ms |" % (
            WORDS[name], 100 * abs(out - ref) / abs(ref), PAPER.get(name, "-"), metrics["impact_rms_" + name],
            1e3 * metrics["impact_delay_" + name], 1e3 * metrics["impact_delay50_" + name]))
    print()
    print("| joint | stiffness error at touchdown | time to close 90 % of it |")
    print("|---|---|---|")
    for name in LEG:
        t90 = metrics["K_time90_" + name]
        print("| %s | %+.0f %% | %s |" % (WORDS[name], metrics["K_error_touchdown_" + name],
                                         "%.0f ms" % (1e3 * t90) if t90 >= 0 else "not within the run"))
    print("wrote %s_fig6.png and %s_fig7.png" % (prefix, prefix))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
