"""The tables and figure of studies/phototaxis/README.md, from the runs of ``bash
studies/phototaxis/phototaxis.sh``.

For every run directory ``STUDY/<name>-seed<S>/`` (and each ``--compare`` run): its held-out
test (``phototaxis.json``, what ``aquaevo phototaxis DIR --json`` prints: 32 lights drawn with the
run's default held-out seed; computed and saved when missing), its ``analysis.json`` (the
convergence check on the task's own light, written by ``aquaevo sweep``), and its steering,
measured on the episodes of the first ``--steering-lights`` held-out lights (default all), and
for every light the closest its eyes came to it seen from above (in the horizontal plane)
(``aquaevo.measure.phototaxis.steering`` and ``sensor_drive``). Prints markdown; writes the
figure and a JSON of every number printed; with ``--finer`` also the held-out test at dt/2 and
dt/4.
Usage: python studies/phototaxis/phototaxis_summary.py runs/phototaxis [--compare RUN ...]
       [--figure studies/phototaxis/phototaxis.png] [--json studies/phototaxis/summary.json]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from aquaevo.evaluate import record  # noqa: E402
from aquaevo.experiment.rundir import load_elite, saved_settings  # noqa: E402
from aquaevo.measure.convergence import refined  # noqa: E402
from aquaevo.measure.phototaxis import (
    REACHED_M,
    level_reach_limit,
    light_angles,
    phototaxis,
    pitching,
    seen_from_above,
    sensor_drive,
    steering,
    success_by,
)
from aquaevo.task.world import build_world  # noqa: E402

# after the 7 inputs of each actuator (docs/explanation/brains.md)
EYE_INPUTS = {"sin a (left eye)": 0, "sin a (right eye)": 4, "sin b (left eye)": 2,
              "sin b (right eye)": 6}


def held_out(run: Path, settings, genome) -> dict:
    path = run / "phototaxis.json"
    if path.exists():
        return json.loads(path.read_text())
    doc = phototaxis(genome, settings.episode, run_seed=settings.run.seed)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    return doc


def measure(run: Path, n_steering: int) -> dict:
    settings = saved_settings(run)
    episode = settings.episode
    genome, _ = load_elite(run, episode.layout.size)
    doc = held_out(run, settings, genome)
    start = episode.task.start
    analysis = json.loads((run / "analysis.json").read_text()) \
        if (run / "analysis.json").exists() else None
    with (run / "history.csv").open() as f:
        rows = list(csv.DictReader(f))
    world = build_world(episode)
    steer, pitch, inputs = [], [], []
    flat = []  # per light: the closest the eyes' mean came to it in the horizontal plane (m)
    depth = 0.0  # the most the eyes' height changed in any episode (m)
    paths = []  # the eyes' mean every 0.1 s, per light (for the figure of paths)
    for k, r in enumerate(doc["lights"]):
        rec = record(genome, world=world, light=r["position"])
        if rec.diverged:
            flat.append(None)
            paths.append(None)
            continue
        eyes = rec.sensor_pos.mean(axis=1)
        gap = eyes - np.asarray(r["position"])
        flat.append(float(np.hypot(gap[:, 0], gap[:, 2]).min()))
        depth = max(depth, float(np.abs(eyes[:, 1] - eyes[0, 1]).max()))
        paths.append(eyes[::6])
        if k < n_steering:
            steer.append(steering(rec, r["position"]))
            pitch.append(pitching(rec, r["position"]))
            inputs.append(rec.inputs)
    brain = episode.brain
    cpg = episode.layout.kind == "cpg"  # no network: its steering gains are genes
    drive = sensor_drive(genome, episode.layout, np.concatenate(inputs), brain.r_max,
                         brain.omega_max) if inputs and not cpg else None
    gene = {k: np.atleast_1d(v).tolist() for k, v in episode.layout.unpack(genome).items()} \
        if cpg else None
    if cpg:
        gene["frequency_hz"] = brain.omega_max * 0.5 * (np.tanh(gene["g"][0]) + 1) / (2 * np.pi)
    eyes = 7 * episode.creature.n_actuators

    def median(key, of=steer):
        values = [x[key] for x in of if x[key] is not None]
        return float(np.median(values)) if values else None

    def gains(of):
        return [None if not of or any(x["bend_gain_rad"][j] is None for x in of)
                else float(np.median([x["bend_gain_rad"][j] for x in of]))
                for j in range(episode.creature.n_actuators)]

    def change(key):
        if analysis is None or analysis.get(key) is None or analysis.get("fitness") is None:
            return None
        return 100 * (analysis[key] / analysis["fitness"] - 1)
    level = [r for r in doc["lights"] if level_reach_limit(r["position"][1] - start[1])]
    lights = [dict(r, horizontal_closest_m=f) for r, f in zip(doc["lights"], flat, strict=True)]
    return {
        "run": str(run), "creature": episode.creature.kind, "seed": settings.run.seed,
        "generations": len(rows), "evolution_s": float(rows[-1]["elapsed_s"]),
        "success_rate": doc["success_rate"], "reached": sum(r["reached"] for r in doc["lights"]),
        "n_lights": doc["n_lights"], "median_closest_m": doc["median_closest_m"],
        "level_lights": len(level), "level_reached": sum(r["reached"] for r in level),
        "horizontal_reached": sum(map(seen_from_above, lights)),
        "depth_change_m": depth,
        "fitness": None if analysis is None else analysis["fitness"],
        "half_dt_pct": change("fitness_half_dt"),
        "quarter_dt_pct": change("fitness_quarter_dt"),
        "converged": None if analysis is None else analysis["timestep_converged"],
        "turn_gain_deg_s": median("turn_gain_deg_s"),
        "towards_share": median("towards_share"),
        "bend_gain_rad": gains(steer),
        "pitch_gain_deg_s": median("pitch_gain_deg_s", pitch),
        "pitch_towards_share": median("towards_share", pitch),
        "pitch_bend_gain_rad": gains(pitch),
        "actuators": list(episode.creature.actuator_names),
        "drive": None if drive is None
        else {name: drive[:, eyes + j].tolist() for name, j in EYE_INPUTS.items()},
        "cpg": gene,  # the steering CPG's genes per servo (A, B, Ky, Kp, phi) and g
        "lights": lights,
        "start": list(start), "paths": paths,
        "by_azimuth": success_by(doc["lights"], start, "azimuth"),
        "by_elevation": success_by(doc["lights"], start, "elevation"),
    }


def pooled(results: list[dict], which: str, from_above: bool = False) -> list[dict]:
    """Success by azimuth or elevation over the runs' lights (``from_above``: reached seen from
    above, in the horizontal plane)."""
    lights = [r for m in results for r in m["lights"]]
    if from_above:
        lights = [dict(r, reached=seen_from_above(r)) for r in lights]
    return success_by(lights, results[0]["start"], which) if lights else []


def fmt(v, f=".2f"):
    return "-" if v is None else format(v, f)


def tables(groups: dict[str, list[dict]]) -> str:
    out = ["| run | creature | seed | reached (of 32) | success | median closest (m) | "
           "level lights reached | reached from above | depth change (m) | dt/2 (%) | dt/4 (%) | "
           "converged | generations | evolution (min) |", "|" + "---|" * 14]
    for group in groups.values():
        for m in group:
            out.append(f"| {Path(m['run']).name} | {m['creature']} | {m['seed']} | "
                       f"{m['reached']} | {100 * m['success_rate']:.0f} % | "
                       f"{fmt(m['median_closest_m'])} | {m['level_reached']} / "
                       f"{m['level_lights']} | {m['horizontal_reached']} | "
                       f"{m['depth_change_m']:.2f} | "
                       f"{fmt(m['half_dt_pct'], '+.2f')} | "
                       f"{fmt(m['quarter_dt_pct'], '+.2f')} | "
                       f"{'-' if m['converged'] is None else ('yes' if m['converged'] else 'no')}"
                       f" | {m['generations']} | {m['evolution_s'] / 60:.1f} |")
    for which in ("azimuth", "elevation"):
        out += ["", f"| {which} (deg) | " + " | ".join(groups) + " |",
                "|---|" + "---|" * len(groups)]
        cols = {name: pooled(g, which) for name, g in groups.items()}
        above = {name: pooled(g, which, from_above=True) for name, g in groups.items()}
        first = next(iter(cols.values()))
        for i, b in enumerate(first):
            cells = [f"{c[i]['reached']} / {c[i]['n']} ({above[k][i]['reached']} seen from "
                     "above)" for k, c in cols.items()]
            out.append(f"| {b['lo']} to {b['hi']} | " + " | ".join(cells) + " |")
    out += ["", "| run | turn gain (deg/s per sin bearing) | turning towards | bend gain per "
            "joint (rad, front first) | dR/d sin a, left eye (rad/s) | dR/d sin a, right eye "
            "(rad/s) |", "|" + "---|" * 6]
    for group in groups.values():
        for m in group:
            d = m["drive"] or {}

            def drive(name, d=d):
                return ", ".join(f"{v:+.2f}" for v in d[name][0::2]) if name in d else "-"

            share = m["towards_share"]
            out.append(f"| {Path(m['run']).name} | {fmt(m['turn_gain_deg_s'], '+.1f')} | "
                       f"{'-' if share is None else format(100 * share, '.0f') + ' %'} | "
                       + ", ".join(fmt(b, "+.3f") for b in m["bend_gain_rad"]) + " | "
                       + drive("sin a (left eye)") + " | " + drive("sin a (right eye)") + " |")
    out += ["", "| run | pitch gain (deg/s per sin elevation bearing) | pitching towards | "
            "joint angle per sin elevation bearing (rad) | dR/d sin b, left eye (rad/s) | "
            "dR/d sin b, right eye (rad/s) |", "|" + "---|" * 6]
    for group in groups.values():
        for m in group:
            d = m["drive"] or {}

            def drive(name, d=d):
                return ", ".join(f"{v:+.2f}" for v in d[name][0::2]) if name in d else "-"

            share = m["pitch_towards_share"]
            out.append(f"| {Path(m['run']).name} | {fmt(m['pitch_gain_deg_s'], '+.1f')} | "
                       f"{'-' if share is None else format(100 * share, '.0f') + ' %'} | "
                       + ", ".join(f"{a} {fmt(b, '+.3f')}" for a, b in
                                   zip(m["actuators"], m["pitch_bend_gain_rad"], strict=True))
                       + " | " + drive("sin b (left eye)") + " | " + drive("sin b (right eye)")
                       + " |")
    cpg = [m for group in groups.values() for m in group if m.get("cpg")]
    if cpg:  # the steering CPG's genes: its gains are read off the genome
        out += ["", "| run | servo | A (beat) | Ka (beat per u) | B (bend) | Ky (bend per u) | "
                "Kp (bend per v) | phi (rad) | frequency (Hz) |", "|" + "---|" * 9]
        for m in cpg:
            g = m["cpg"]
            hz = g["frequency_hz"]
            for i, name in enumerate(m["actuators"]):
                out.append(f"| {Path(m['run']).name} | {name} | {g['A'][i]:+.2f} | "
                           f"{g['Ka'][i]:+.2f} | {g['B'][i]:+.2f} | {g['Ky'][i]:+.2f} | "
                           f"{g['Kp'][i]:+.2f} | {g['phi'][i]:+.2f} | {hz:.2f} |")
    return "\n".join(out)


def level_share(lo: float, hi: float, distance_m=(2.0, 4.0)) -> float:
    """The share of the light distribution with an elevation in [lo, hi] deg that lies within
    REACHED_M of the start's depth (all a depth-keeping swimmer could reach there)."""
    e = np.radians(np.linspace(lo, hi, 201))
    d = np.linspace(*distance_m, 201)
    return float((np.abs(d[:, None] * np.sin(e[None])) <= REACHED_M).mean())


def figure(groups: dict[str, list[dict]], path: Path) -> None:
    runs = [m for g in groups.values() for m in g]
    fig = plt.figure(figsize=(max(8.0, 2.3 * len(runs)), 6.6), dpi=100,
                     layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.05, 1])
    axes = top.subplots(1, len(runs), squeeze=False)[0]
    for ax, m in zip(axes, runs, strict=True):
        start = np.asarray(m["start"])
        for r in m["lights"]:
            x, y, z = np.asarray(r["position"]) - start
            level = level_reach_limit(y)
            color = "tab:green" if r["reached"] else ("tab:orange" if seen_from_above(r)
                                                      else "none")
            ax.plot(z, x, "o" if level else "s", ms=5, color=color,
                    mec="tab:red" if color == "none" else color)
        ax.plot(0, 0, "^", color="tab:blue", ms=7)
        ax.set_aspect("equal")
        ax.set_xlim(-4.3, 4.3)
        ax.set_ylim(-4.3, 4.3)
        ax.set_title(f"{m['creature']} seed {m['seed']}: {m['reached']}/{m['n_lights']}",
                     fontsize=9)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("right (m)", fontsize=8)
    axes[0].set_ylabel("ahead (m)", fontsize=8)
    top.suptitle("held-out lights from above (start: triangle, heading up). Green: reached "
                 f"(<= {REACHED_M} m); orange: reached seen from above only; open: missed.\n"
                 f"Circles: within {REACHED_M} m of the start's depth; squares: farther above or "
                 "below it", fontsize=8)
    for ax, which in zip(bottom.subplots(1, 2), ("azimuth", "elevation"), strict=True):
        width = 0.8 / len(groups)
        for j, (name, group) in enumerate(groups.items()):
            bins = pooled(group, which)
            x = np.arange(len(bins)) + (j - (len(groups) - 1) / 2) * width
            above = pooled(group, which, from_above=True)
            bar = ax.bar(x, [100 * (b["rate"] or 0) for b in above], width, alpha=0.3,
                         label=f"{name}, seen from above")
            ax.bar(x, [100 * (b["rate"] or 0) for b in bins], width, label=name,
                   color=bar.patches[0].get_facecolor()[:3])
        ax.set_xticks(range(len(bins)), [f"{b['lo']}" for b in bins], fontsize=7)
        ax.set_xlabel(f"{which} of the light, bins from (deg)"
                      + (": 0 ahead, 90 right" if which == "azimuth" else ""), fontsize=8)
        ax.set_ylabel("held-out lights reached (%)", fontsize=8)
        ax.set_ylim(0, 140)
        ax.set_yticks(range(0, 101, 20))
        if which == "elevation":  # what a swimmer that keeps its depth can reach at most
            for i, b in enumerate(bins):
                ax.plot([i - 0.45, i + 0.45], [100 * level_share(b["lo"], b["hi"])] * 2, "k-",
                        lw=1.2, label="most a depth-keeping swimmer can reach" if i == 0
                        else None)
        ax.legend(frameon=False, fontsize=6.5, ncol=2, loc="upper center")
    fig.savefig(path)
    paths_figure([g[0] for g in groups.values()], path.with_name(path.stem + "_paths.png"))


def paths_figure(runs: list[dict], path: Path) -> None:
    """The paths of the eyes from above, one panel per run, towards each of its held-out lights
    (a path and its light share a colour; filled: reached)."""
    fig, axes = plt.subplots(1, len(runs), figsize=(3.3 * len(runs), 3.6), dpi=100,
                             squeeze=False, layout="constrained")
    colors = plt.get_cmap("hsv")
    for ax, m in zip(axes[0], runs, strict=True):
        start = np.asarray(m["start"])
        for r, p in zip(m["lights"], m["paths"], strict=True):
            if p is None:  # diverged
                continue
            az = light_angles(r["position"], start)[0]
            c = colors((az + 180) / 360)
            ax.plot(p[:, 2] - start[2], p[:, 0] - start[0], "-", color=c, lw=0.8)
            x, _, z = np.asarray(r["position"]) - start
            ax.plot(z, x, "o", ms=5, color=c if r["reached"] else "none", mec=c)
        ax.plot(0, 0, "^", color="k", ms=7)
        ax.set_aspect("equal")
        ax.set_xlim(-4.3, 4.3)
        ax.set_ylim(-4.3, 4.3)
        ax.set_xlabel("right (m)", fontsize=8)
        ax.set_ylabel("ahead (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_title(f"{m['creature']} seed {m['seed']} ({Path(m['run']).parent.name}): "
                     f"{m['reached']}/{m['n_lights']}", fontsize=8)
    fig.suptitle("the eyes' paths from above, 15 s towards each held-out light (same colour; "
                 "filled: reached)", fontsize=8)
    fig.savefig(path)


def finer(run: Path) -> str:
    """The held-out test of ``run`` again at dt/2 and dt/4 (the same lights): one table row."""
    settings = saved_settings(run)
    genome, _ = load_elite(run, settings.episode.layout.size)
    cells = []
    for factor in (1, 2, 4):
        doc = phototaxis(genome, refined(settings.episode, factor), run_seed=settings.run.seed) \
            if factor > 1 else held_out(run, settings, genome)
        cells.append(f"{sum(r['reached'] for r in doc['lights'])} / {doc['n_lights']}, "
                     f"{fmt(doc['median_closest_m'])}")
    return f"| {run.parent.name}/{run.name} | " + " | ".join(cells) + " |"


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    parser.add_argument("--compare", type=Path, nargs="*", default=[],
                        help="other runs (e.g. the flatfish's), a group of their own")
    parser.add_argument("--steering-lights", type=int, default=32)
    parser.add_argument("--figure", type=Path)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--finer", action="store_true",
                        help="also the held-out test at dt/2 and dt/4 (6 times the simulation)")
    args = parser.parse_args()
    runs = sorted((p for p in args.study.glob("*-seed*") if (p / "elite.npz").exists()),
                  key=lambda p: int(p.name.rsplit("-seed", 1)[1]))
    groups: dict[str, list[dict]] = {}
    for run in [*runs, *args.compare]:
        m = measure(run, args.steering_lights)
        key = f"{m['creature']} ({run.parent.name})"
        groups.setdefault(key, []).append(m)
    if not groups:
        parser.error(f"no run directory with an elite.npz in {args.study} or --compare")
    print(tables(groups))
    if args.finer:
        print("\n| run | reached, median closest (m): dt | dt/2 | dt/4 |\n|---|---|---|---|")
        for run in [*runs, *args.compare]:
            print(finer(run), flush=True)
    if args.figure:
        figure(groups, args.figure)
    if args.json:
        slim = {k: [{x: v for x, v in m.items() if x not in ("lights", "paths")} | {
            "lights": [dict(r, **dict(zip(("azimuth_deg", "elevation_deg", "distance_m"),
                                          light_angles(r["position"], m["start"]),
                                          strict=True))) for r in m["lights"]]}
            for m in g] for k, g in groups.items()}
        args.json.write_text(json.dumps(slim, indent=1) + "\n")


if __name__ == "__main__":
    main()
