# Each sole's lateral centre of pressure against its edges during the largest push each
# stage held in the push sweep (scripts/wholebody/push_sweep.lua, docs/hqp.md sec. 6.8), from
# the simulator's foot wrenches, with the share of the weight each sole carries:
#   /usr/bin/python3 scripts/wholebody/push_sweep_plot.py out.png "label=dir" ...
# (dir: a run's directory, <out>/<stage>/<force>, holding balance.csv and contacts.csv)
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

runs = [a.split("=", 1) for a in sys.argv[2:]]
fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs) + 0.6), sharex=True, squeeze=False)
for ax, (label, path) in zip(axes[:, 0], runs):
    rows = list(csv.DictReader(open(path + "/balance.csv")))
    t0 = int(rows[0]["tick"])
    t = [(int(r["tick"]) - t0) * 1e-4 for r in rows]
    share = ax.twinx()
    for k, (name, color) in enumerate([("r_sole", "tab:blue"), ("l_sole", "tab:red")]):
        ts, py, fz = [], [], []
        for ti, r in zip(t, rows):
            f = float(r[f"robot.foot_wrenches[{6*k+2}]"])
            fz.append(f)
            if f < 1.0: continue
            ts.append(ti)
            py.append(1e3 * float(r[f"robot.foot_wrenches[{6*k+3}]"]) / f)  # n_x / f_z about the sole frame
        ax.plot(ts, py, color=color, label=f"{name} CoP y")
        share.plot(t, fz, color=color, ls=":", lw=0.8, label=f"{name} f_z")
    for e in (68, -68):
        ax.axhline(e, color="k", ls="--", lw=0.8)
    ax.axvspan(0.3, 0.4, color="orange", alpha=0.2, label="push")
    ax.set_xlim(0.2, 1.2)
    ax.set_ylim(-90, 90)
    ax.set_ylabel("CoP y in the sole [mm]")
    share.set_ylim(0, 700)
    share.set_ylabel("f_z [N] (dotted)")
    ax.set_title(label, fontsize=9)
    ax.legend(fontsize=7, loc="lower left", ncol=3)
axes[-1, 0].set_xlabel("time after the switch to the VSAs [s]")
fig.suptitle("Largest sideways 0.1 s push held without stepping: each sole's CoP against its edges (+-68 mm)",
             fontsize=10)
fig.tight_layout()
fig.savefig(sys.argv[1], dpi=90)
