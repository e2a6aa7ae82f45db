"""The benchmark figure: error of the outlet composition curves against wall time, log-log, from
the tables the other benchmarks wrote (issue #7 item 1).

- mesh ladder (`segregation_mesh.csv`): 1x, 2x, 4x (8x) of the paper mesh, error against the
  finest mesh of the ladder (the finest itself has no error and is left out);
- time-step settings (`time_step.csv`): default, smaller Courant numbers and the paper mode
  (fixed 1e-3 s), error against a finer mesh, so the point shows what the step setting adds to
  the mesh error at its cost;
- momentum closure (`flow_ladder.csv`, dashed lines, labels "M kx setting"): meshes and step settings (paper
  mode, the 1e-3 s cap, Courant-limited at 0.5 and 0.25), error against the scene's finest
  momentum run (which itself has no error and is left out), over the intervals before both
  runs' end of discharge: the momentum flow ends in a trickle whose few crumbs' weight
  fractions would otherwise dominate the norm (6.2: 4x against 8x 4.7e-2 over the whole
  window, 1.7e-2 over the discharge).
Writes results/benchmarks/error_vs_time.png.

    .venv/bin/python benchmarks/error_vs_time.py
"""

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
TABLES = REPO / "results" / "benchmarks"
OUT = TABLES / "error_vs_time.png"
LABELS = {"flat_binary_6_2": "6.2 flat binary", "conical_ternary_6_3": "6.3 conical ternary"}
MOMENTUM_SCENE = {"flat_binary_6_2": "6.2", "conical_ternary_6_3": "6.3"}
MOMENTUM_MARKERS = {"paper": "P", "default": "D", "courant": "o", "cfl 0.25": "v"}


def read(name):
    path = TABLES / name
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    fig, ax = plt.subplots(figsize=(7.6, 5.4))
    colours = {"flat_binary_6_2": "tab:blue", "conical_ternary_6_3": "tab:orange"}
    for scene, colour in colours.items():
        mesh = [r for r in read("segregation_mesh.csv")
                if r["scene"] == scene and float(r["outlet_l2_error_vs_finest"]) > 0]
        if mesh:
            ax.loglog([float(r["wall_time_median_s"]) for r in mesh],
                      [float(r["outlet_l2_error_vs_finest"]) for r in mesh], "o-", color=colour,
                      label=f"{LABELS[scene]}: mesh 1x, 2x, 4x")
            for r in mesh:
                ax.annotate(f"{r['refinement']}x", (float(r["wall_time_median_s"]),
                            float(r["outlet_l2_error_vs_finest"])), textcoords="offset points",
                            xytext=(4, 4), fontsize=8, color=colour)
        steps = [r for r in read("time_step.csv") if r["scene"] == scene]
        for r in steps:
            marker = "*" if r["setting"] == "paper mode" else "s"
            ax.loglog(float(r["wall_time_median_s"]), float(r["outlet_l2_error_vs_finer_mesh"]),
                      marker, color=colour, mfc="none", ms=9 if marker == "*" else 6)
            ax.annotate(r["setting"], (float(r["wall_time_median_s"]),
                        float(r["outlet_l2_error_vs_finer_mesh"])), textcoords="offset points",
                        xytext=(4, -10), fontsize=7, color=colour)
        momentum = [r for r in read("flow_ladder.csv")
                    if r["scene"] == MOMENTUM_SCENE[scene] and r["outlet_l2_vs_finest_discharging"]]
        for setting, marker in MOMENTUM_MARKERS.items():
            pts = sorted((int(r["refinement"]), float(r["wall_time_s"]),
                          float(r["outlet_l2_vs_finest_discharging"])) for r in momentum
                         if r["setting"] == setting)
            if not pts:
                continue
            ax.loglog([p[1] for p in pts], [p[2] for p in pts], marker + "--", color=colour,
                      ms=6, lw=0.8)
            for k, wall, err in pts:
                ax.annotate(f"M {k}x {setting}", (wall, err), textcoords="offset points",
                            xytext=(4, 2), fontsize=6, color=colour)
    ax.plot([], [], "s", color="grey", mfc="none", label="paper mesh, step settings (open)")
    for setting, marker in MOMENTUM_MARKERS.items():
        ax.plot([], [], marker + "--", color="grey", label=f"momentum closure, {setting}")
    ax.plot([], [], "*", color="grey", mfc="none", ms=9, label="paper mode: fixed 1e-3 s step")
    ax.set_xlabel("wall time of the full discharge with segregation (s, compiled)")
    ax.set_ylabel("L2 error of outlet weight fractions (-)")
    ax.set_title("Error against run time: kinematic (solid) and momentum (dashed, M) closures")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    tmp = OUT.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=130)
    tmp.replace(OUT)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
