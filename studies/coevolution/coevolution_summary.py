"""The tables and figure of studies/coevolution/README.md, from the runs of
examples/coevolution.toml.

For every run directory ``STUDY/<name>-seed<S>/``: the best co-evolved body's `aquaevo analyze`
(computed and saved as analysis.json when missing: eq. (4) at dt, dt/2, dt/4, the closest
approach to the light, speed, St, slip), its decoded body (segments, bendings, fins, fineness),
against the fish evolved in examples/water.toml with the paper's GA on the same seed
(``--fish DIR``: DIR/fish-seed<S>/history.csv or DIR/fish-seed<S>-history.csv, e.g.
studies/physical-water: its best at the same number of evaluations); the
archive's coverage (filled cells), and, for every filled cell, the closest its elite's eyes come
to the light (one episode each): how many cells' elites reach it (<= 0.5 m), each of those
checked against the convergence criterion at dt/2 and dt/4, and how many distinct body plans
(segments, bendings, fins; sizes aside) the converged ones are. The figure: each
seed's archive as a heat map, and the bodies of the archive's four corner elites (the filled
cells nearest each corner) at rest, from the side and from above.
Usage: python studies/coevolution/coevolution_summary.py runs/coevolution [--fish runs/swimmers-
       physical]
       [--figure studies/coevolution/coevolution.png] [--json
       studies/coevolution/coevolution.json]
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from aquaevo.creature import creature_to_dict  # noqa: E402
from aquaevo.creature.morphology import descriptor_values, descriptors  # noqa: E402
from aquaevo.evaluate import record  # noqa: E402
from aquaevo.experiment.rundir import (  # noqa: E402
    load_cell,
    load_elite,
    read_archive,
    read_history,
    saved_settings,
)
from aquaevo.measure.analysis import analyze  # noqa: E402
from aquaevo.measure.convergence import timestep_convergence  # noqa: E402
from aquaevo.task.world import build_world  # noqa: E402
from aquaevo.tools.report import DESCRIPTOR_LABELS  # noqa: E402

REACHED_M = 0.5


def fish_at(fish_dir: Path, seed: int, evaluations: float) -> float | None:
    """The best fitness the fish's run (same seed) had after at most ``evaluations`` episodes."""
    for path in (fish_dir / f"fish-seed{seed}" / "history.csv",
                 fish_dir / f"fish-seed{seed}-history.csv"):  # (a run, or a study's copy)
        if path.exists():
            break
    else:
        return None
    h = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    done = h[h[:, 6] <= evaluations]
    return float(done[:, 1].min()) if len(done) else None


def closest(episode, genome) -> float:
    rec = record(genome, world=build_world(episode))
    return float("inf") if rec.diverged else float(rec.light_distance(
        np.array(episode.task.light)).min())


def measure(run: Path, fish_dir: Path | None) -> dict:
    settings = saved_settings(run)
    full = settings.episode
    genome, info = load_elite(run, full.genome_size)
    episode, brain = full.body_of(genome)
    path = run / "analysis.json"
    doc = json.loads(path.read_text()) if path.exists() and \
        path.stat().st_mtime >= (run / "elite.npz").stat().st_mtime else None
    if doc is None:
        doc = analyze(brain, episode)
        doc["body"] = creature_to_dict(episode.creature)
        path.write_text(json.dumps(doc, indent=2) + "\n")
    history = read_history(run)
    evaluations = float(history[-1, 6])
    rows = read_archive(run)
    cells = []
    for r in rows:
        g, _ = load_cell(run, r["cell"], full.genome_size)
        e, b = full.body_of(g)
        cell = {"cell": list(r["cell"]), "fitness": r["fitness"],
                **descriptor_values(e.creature),
                "closest_m": closest(e, b), "segments": len(e.creature.segments),
                "bending": list(e.creature.bending), "caudal": e.creature.has_caudal,
                "pectoral": e.creature.has_pectoral, "springs": list(e.creature.joint_spring)}
        if cell["closest_m"] <= REACHED_M:  # a reported plan: the criterion at dt/2 and dt/4
            c = timestep_convergence(b, e)
            cell.update(half_dt_pct=100 * c["change_half_dt"],
                        quarter_dt_pct=100 * c["change_quarter_dt"], converged=c["passed"])
        cells.append(cell)
    # the best cell whose elite passes the criterion (the run's best may not: a result counts
    # only when it survives a finer timestep), checked in the order of fitness
    best_converged = None
    for c in sorted(cells, key=lambda c: c["fitness"]):
        if "converged" not in c:
            g, _ = load_cell(run, tuple(c["cell"]), full.genome_size)
            e, b = full.body_of(g)
            r = timestep_convergence(b, e)
            c.update(half_dt_pct=100 * r["change_half_dt"],
                     quarter_dt_pct=100 * r["change_quarter_dt"], converged=r["passed"])
        if c["converged"]:
            best_converged = c
            break
    body = episode.creature
    fish = fish_at(fish_dir, settings.run.seed, evaluations) if fish_dir else None

    def change(k):
        return None if doc.get(k) is None else 100 * (doc[k] / doc["fitness"] - 1)

    return {"run": str(run), "seed": settings.run.seed, "generations": len(history),
            "evaluations": evaluations, "minutes": float(history[-1, 5]) / 60,
            "fitness": doc["fitness"], "half_dt_pct": change("fitness_half_dt"),
            "quarter_dt_pct": change("fitness_quarter_dt"),
            "converged": doc["timestep_converged"], "closest_m": doc["min_distance_m"],
            "body_lengths_per_s": doc["body_lengths_per_s"], "strouhal": doc["strouhal"],
            "slip_ratio": doc["slip_ratio"], "fish_fitness": fish,
            "segments": len(body.segments), "bending": list(body.bending),
            "caudal": body.has_caudal, "pectoral": body.has_pectoral,
            "springs": list(body.joint_spring),
            "largest_angle_over_limit": doc["largest_angle_over_limit"],
            "length_m": body.length, "fineness": descriptors(body)[0],
            "bending_share": descriptors(body)[1],
            "best_converged": best_converged,
            "cells_filled": len(rows), "cells_total": int(np.prod(settings.map_elites.cells)),
            "plans_reaching": sum(c["closest_m"] <= REACHED_M for c in cells),
            "plans_reaching_converged": sum(reaching(c) for c in cells),
            "layouts_reaching": len({plan(c) for c in cells if reaching(c)}),
            "cells": cells, "map": settings.map_elites}


def reaching(c: dict) -> bool:
    """A cell whose elite reaches the light and passes the criterion at dt/2 and dt/4."""
    return c["closest_m"] <= REACHED_M and c["converged"]


def plan(c: dict) -> tuple:
    """A body plan, sizes aside: the segments' number and bendings and the fins."""
    return (c["segments"], tuple(c["bending"]), c["caudal"], c["pectoral"])


def bendings(m: dict) -> str:
    """Each joint's bending, front first (l, v), a sprung one (joint_spring) marked ~."""
    springs = m.get("springs") or [0.0] * len(m["bending"])
    return "/".join(b[0] + ("~" if f > 0 else "") for b, f in zip(m["bending"], springs,
                                                                strict=True))


def fmt(v, f=".2f"):
    return "-" if v is None else format(v, f)


def table(results: list[dict]) -> str:
    out = ["| seed | best fitness | dt/2 (%) | dt/4 (%) | converged | best converged cell: "
           "fitness (dt/2, dt/4 %) | the fish at as many "
           "evaluations | the best converged beats the fish | closest (m) | U (L/s) | St | "
           "slip | body | "
           "fineness | cells filled | cells whose elite reaches the light (converged) | "
           "distinct plans among them | evaluations | minutes |",
           "|" + "---|" * 19]
    for m in results:
        bc = m["best_converged"]
        beats = None if m["fish_fitness"] is None or bc is None else \
            bc["fitness"] < m["fish_fitness"]
        conv = "none" if bc is None else (
            f"{bc['fitness']:.1f} at {bc['cell'][0]},{bc['cell'][1]} "
            f"({bc['half_dt_pct']:.2f}, {bc['quarter_dt_pct']:.2f})")
        body = (f"{m['segments']} segments ({bendings(m)})"
                + (", caudal" if m["caudal"] else "") + (", pectorals" if m["pectoral"] else "")
                + f", {m['length_m']:.2f} m")
        out.append(f"| {m['seed']} | {m['fitness']:.1f} | {fmt(m['half_dt_pct'], '+.2f')} | "
                   f"{fmt(m['quarter_dt_pct'], '+.2f')} | {'yes' if m['converged'] else 'no'} | "
                   f"{conv} | "
                   f"{fmt(m['fish_fitness'], '.1f')} | "
                   f"{'-' if beats is None else ('yes' if beats else 'no')} | "
                   f"{m['closest_m']:.2f} | {fmt(m['body_lengths_per_s'], '.3f')} | "
                   f"{fmt(m['strouhal'])} | {fmt(m['slip_ratio'])} | {body} | "
                   f"{m['fineness']:.1f} | {m['cells_filled']} / {m['cells_total']} | "
                   f"{m['plans_reaching']} ({m['plans_reaching_converged']}) | "
                   f"{m['layouts_reaching']} | {m['evaluations']:.0f} | {m['minutes']:.1f} |")
    return "\n".join(out)


def corner_cells(cells: list[dict], ni: int, nj: int) -> list[dict]:
    out = []
    for ci, cj in ((0, 0), (ni - 1, 0), (0, nj - 1), (ni - 1, nj - 1)):
        best = min(cells, key=lambda c: (c["cell"][0] - ci) ** 2 + (c["cell"][1] - cj) ** 2)
        if best not in out:
            out.append(best)
    return out


def body_image(run: Path, cell, width=360, height=180) -> np.ndarray:
    """The cell's elite at rest, from its left side (top half) and from above (bottom half),
    the camera framing the body's length."""
    import mujoco

    settings = saved_settings(run)
    g, _ = load_cell(run, tuple(cell), settings.episode.genome_size)
    episode, _ = settings.episode.body_of(g)
    world = build_world(episode)
    model, data = world.model, mujoco.MjData(world.model)
    model.vis.map.znear = 0.05 / model.stat.extent  # (a fraction of the pool's extent)
    mujoco.mj_forward(model, data)
    bodies = [i for i in range(model.nbody) if model.body_rootid[i] == model.body_rootid[1]]
    lo = np.min([data.xpos[i] for i in bodies], axis=0)
    hi = np.max([data.xpos[i] for i in bodies], axis=0)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = (lo + hi) / 2
    camera.distance = 1.1 * max(float(np.max(hi - lo)), 0.3) + 0.3
    views = []
    with mujoco.Renderer(model, height, width) as renderer:
        # the world is y-up; the free camera turns about z: at elevation -90 it looks down -z (the
        # body from its side, y up in the image), at azimuth -90 and elevation 0 down -y (above)
        for azimuth, elevation in ((90.0, -89.9), (-90.0, 0.0)):
            camera.azimuth, camera.elevation = azimuth, elevation
            renderer.update_scene(data, camera=camera)
            views.append(renderer.render().copy())
    return np.concatenate(views, axis=0)


def figure(results: list[dict], path: Path) -> None:
    n = len(results)
    fig, axes = plt.subplots(2, n, figsize=(5.2 * n, 8.0), dpi=100, squeeze=False,
                             layout="constrained")
    for k, m in enumerate(results):
        ni, nj = m["map"].cells
        grid = np.full((nj, ni), np.nan)
        for c in m["cells"]:
            grid[c["cell"][1], c["cell"][0]] = c["fitness"]
        (x0, x1), (y0, y1) = m["map"].ranges
        names = m["map"].descriptors
        ax = axes[0, k]
        im = ax.imshow(grid, origin="lower", extent=(x0, x1, y0, y1), aspect="auto",
                       cmap="viridis_r")
        for c in m["cells"]:
            if c["closest_m"] <= REACHED_M:  # converged: a star; not converged: a circle
                x = x0 + (c["cell"][0] + 0.5) * (x1 - x0) / ni
                y = y0 + (c["cell"][1] + 0.5) * (y1 - y0) / nj
                ax.plot(x, y, "w*" if c["converged"] else "wo", ms=6, mfc="w" if c["converged"]
                        else "none")
        fig.colorbar(im, ax=ax, label="eq. (4)")
        ax.set_title(f"seed {m['seed']}: {m['cells_filled']} cells; {m['plans_reaching']} reach "
                     f"the light, {m['plans_reaching_converged']} converged (stars; circles: "
                     "not converged)", fontsize=8)
        ax.set_xlabel(DESCRIPTOR_LABELS[names[0]], fontsize=8)
        ax.set_ylabel(DESCRIPTOR_LABELS[names[1]], fontsize=8)
        corners = corner_cells(m["cells"], ni, nj)
        tiles = [body_image(Path(m["run"]), c["cell"]) for c in corners]
        tiles += [np.full((360, 360, 3), 255, np.uint8)] * (4 - len(tiles))
        mosaic = np.concatenate([np.concatenate(tiles[:2], axis=1),
                                 np.concatenate(tiles[2:], axis=1)], axis=0)
        axes[1, k].imshow(mosaic)
        axes[1, k].axis("off")
        axes[1, k].set_title("the corners' elites at rest (side, above):\n" + "; ".join(
            f"cell {c['cell'][0]},{c['cell'][1]} ({c[names[0]]:.2f}, {c[names[1]]:.2f})"
            for c in corners), fontsize=7)
    fig.savefig(path)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    parser.add_argument("--fish", type=Path, default=Path("runs/swimmers-physical"))
    parser.add_argument("--figure", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    runs = sorted((p for p in args.study.glob("*-seed*") if (p / "archive.csv").exists()),
                  key=lambda p: int(p.name.rsplit("-seed", 1)[1]))
    if not runs:
        parser.error(f"no map-elites run directory (with archive.csv) in {args.study}")
    results = [measure(r, args.fish if args.fish.exists() else None) for r in runs]
    print(table(results))
    if args.figure:
        figure(results, args.figure)
    if args.json:
        slim = [{k: v for k, v in m.items() if k != "map"} for m in results]
        args.json.write_text(json.dumps(slim, indent=1) + "\n")


if __name__ == "__main__":
    main()
