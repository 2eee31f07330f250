"""Summarise the reproduction study: a table per run, medians and spreads, and the figures of
studies/reproduction/README.md. Usage: python studies/reproduction/study_summary.py runs/study
[--figures studies/reproduction]"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aquaevo.evaluate import record  # noqa: E402
from aquaevo.experiment.rundir import load_elite, read_history, saved_settings  # noqa: E402
from aquaevo.task.world import build_world  # noqa: E402
from aquaevo.tools.report import actuator_series  # noqa: E402


def targets(a: dict) -> dict:
    """The issue's five targets for one run."""
    f, m = a["fitness"], a["motionless_fitness"]
    return {
        "reach_0.5m": a["min_distance_m"] <= 0.5,
        "end_1m": a["final_distance_m"] <= 1.0,
        "half_motionless": f is not None and f <= 0.5 * m,
        "timestep_3pct": a["timestep_converged"],  # dt/2 and dt/4 within 3 % of f(dt)
        "head_to_tail": a["wave"]["direction"] == "head_to_tail",
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    parser.add_argument("--figures", type=Path, default=Path("studies/reproduction"))
    args = parser.parse_args()
    args.figures.mkdir(parents=True, exist_ok=True)
    runs = sorted(p for p in args.study.glob("*-seed*") if (p / "analysis.json").exists())
    rows = []
    for run in runs:
        a = json.loads((run / "analysis.json").read_text())
        drag, seed = run.name.split("-seed")
        rows.append((drag, int(seed), a, targets(a), read_history(run)))
    print("convergence (f at dt, dt/2, dt/4):")
    for drag, seed, a, _, _ in rows:
        print(f"  {drag} seed {seed}: {a['fitness']:.2f}, {a['fitness_half_dt']:.2f}, "
              f"{a['fitness_quarter_dt']:.2f}: "
              + ("converged" if a["timestep_converged"] else "NOT converged"))
    print("| reading | seed | fitness | motionless | ratio | at dt/2 | at dt/4 | closest (m) | "
          "final (m) | speed (m/s) | angle/limit | rear/front | wave | f (Hz) | lags (rad) | "
          "targets met |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    def _num(x) -> str:  # (null: the measure does not apply, e.g. one wave servo)
        return "-" if x is None else f"{x:.2f}"

    for drag, seed, a, t, _ in rows:
        w = a["wave"]
        lags = ", ".join("-" if v is None else f"{v:+.2f}" for v in w["phase_lag_rad"])
        change = (a["fitness_half_dt"] - a["fitness"]) / a["fitness"]
        change4 = (a["fitness_quarter_dt"] - a["fitness"]) / a["fitness"]
        print(f"| {drag} | {seed} | {a['fitness']:.0f} | {a['motionless_fitness']:.0f} | "
              f"{a['fitness'] / a['motionless_fitness']:.3f} | {100 * change:+.2f} % | "
              f"{100 * change4:+.2f} % | "
              f"{a['min_distance_m']:.2f} | {a['final_distance_m']:.2f} | "
              f"{a['speed_to_light_mps']:.3f} | {a['largest_angle_over_limit']:.3f} | "
              f"{_num(a['rear_to_front_activity'])} | "
              f"{w['direction']} | {w['frequency_hz']:.2f} | {lags} | {sum(t.values())}/5 |")
    for drag in sorted({r[0] for r in rows}):
        sel = [r for r in rows if r[0] == drag]
        print(f"\n{drag}: {len(sel)} seeds")
        for key in ("fitness", "min_distance_m", "final_distance_m", "speed_to_light_mps",
                    "largest_angle_over_limit", "rear_to_front_activity"):
            v = np.array([r[2][key] for r in sel], dtype=float)
            print(f"  {key}: median {np.median(v):.3f}, range {v.min():.3f} - {v.max():.3f}")
        freq = np.array([r[2]["wave"]["frequency_hz"] for r in sel])
        print(f"  frequency_hz: median {np.median(freq):.2f}, range {freq.min():.2f} - "
              f"{freq.max():.2f}")
        for key in sel[0][3]:
            print(f"  target {key}: {sum(r[3][key] for r in sel)}/{len(sel)}")
        print(f"  all five targets: {sum(all(r[3].values()) for r in sel)}/{len(sel)}")
        print(f"  wall time per run: median {np.median([r[4][-1, 5] for r in sel]):.0f} s")

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), dpi=100, sharey=True)
    for ax, drag in zip(axes, ("pressure", "projected"), strict=True):
        for d, seed, _, _, h in rows:
            if d == drag:
                ax.plot(h[:, 0], h[:, 1], lw=1.2, label=f"seed {seed}")
        ax.axhline(rows[0][2]["motionless_fitness"], color="0.5", ls="--", lw=1,
                   label="motionless")
        ax.set_title(f"{drag} drag: best fitness", fontsize=10)
        ax.set_xlabel("generation")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fitness, eq. (4)")
    axes[0].legend(frameon=False, fontsize=7)
    fig.tight_layout()
    fig.savefig(args.figures / "study_fitness.png")
    plt.close(fig)

    best = min((r for r in rows if r[0] == "pressure"), key=lambda r: r[2]["fitness"])
    run = args.study / f"pressure-seed{best[1]}"
    settings = saved_settings(run).episode
    genome, _ = load_elite(run, settings.layout.size)
    rec = record(genome, world=build_world(settings))
    steps, cmd = actuator_series(rec)
    fig, ax = plt.subplots(figsize=(6, 3), dpi=100)
    for i in range(cmd.shape[1]):
        ax.plot(steps, cmd[:, i], lw=1.3, label=f"actuator {i + 1}")
    ax.set_xlabel("step (1/60 s)")
    ax.set_ylabel("oscillator target (actuator output), rad/s")
    ax.set_title(f"pressure seed {best[1]} elite: actuator outputs, steps 0-100", fontsize=10)
    ax.legend(frameon=False, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.figures / "study_actuators.png")
    plt.close(fig)
    print(f"\nfigures: {args.figures / 'study_fitness.png'}, "
          f"{args.figures / 'study_actuators.png'}")


if __name__ == "__main__":
    main()
