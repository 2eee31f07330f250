"""``aquaevo report DIR``: the paper's figures for a run, and a page gathering them.

``DIR/figures/``: ``fitness.png`` (best / mean / worst per generation), ``actuators.png`` (fig. 8:
the three oscillator targets, the network's actuator outputs, over steps 0-100), ``snapshots.png``
(fig. 7: the elite every 150 steps from a fixed camera), ``trajectory.png`` (the head's path, top
and side views, with the light); ``DIR/report.html`` with the run's settings and timing, the
timestep convergence check, and a link to ``replay.html``. Works on a run
in progress (it uses the elite so far).
"""

from __future__ import annotations

import html
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aquaevo.evaluate import Recording  # noqa: E402
from aquaevo.experiment.rundir import (  # noqa: E402
    ARCHIVE,
    CONFIG,
    HISTORY,
    atomic_write,
    atomic_write_text,
    read_archive,
    read_history,
)
from aquaevo.measure.convergence import timestep_convergence  # noqa: E402
from aquaevo.task.world import World  # noqa: E402

ACTUATOR_STEPS = 100  # fig. 8 shows steps 0-100
SNAPSHOT_EVERY = 150  # fig. 7: every 150 steps


def save_figure(fig: plt.Figure, path: Path) -> None:
    """The figure as a file of ``path``'s format, written atomically."""
    atomic_write(Path(path), lambda f: fig.savefig(f, format=Path(path).suffix[1:]))


def actuator_series(recording: Recording, steps: int = ACTUATOR_STEPS) -> tuple[np.ndarray,
                                                                                 np.ndarray]:
    """(control steps 0..steps, oscillator targets (steps + 1, n_act) rad/s): what fig. 8 plots."""
    n = min(steps, len(recording.target) - 1)
    return np.arange(n + 1), recording.target[: n + 1]


def snapshot_steps(total_steps: int, every: int = SNAPSHOT_EVERY) -> list[int]:
    return list(range(0, total_steps + 1, every))


def plot_fitness(history: np.ndarray, path: Path, optimizer: str = "ga") -> plt.Figure:
    """Best, mean and worst per generation; a top axis of evaluations (episodes simulated)."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
    g = history[:, 0]
    ax.plot(g, history[:, 3], color="0.6", lw=1, label="worst")
    ax.plot(g, history[:, 2], color="tab:blue", lw=1.2, label="mean")
    ax.plot(g, history[:, 1], color="tab:red", lw=1.6, label="best of the generation")
    ax.set_xlabel("generation")
    ax.set_title(f"optimizer: {optimizer}", fontsize=10)
    evals = history[:, 6]
    if len(g) > 1 and np.all(np.isfinite(evals)) and np.all(np.diff(evals) > 0):
        def line(x, xs, ys):  # piecewise linear, extended past the ends along the end slopes
            x = np.asarray(x, dtype=float)
            lo = ys[0] + (x - xs[0]) * (ys[1] - ys[0]) / (xs[1] - xs[0])
            hi = ys[-1] + (x - xs[-1]) * (ys[-1] - ys[-2]) / (xs[-1] - xs[-2])
            return np.where(x < xs[0], lo, np.where(x > xs[-1], hi, np.interp(x, xs, ys)))

        top = ax.secondary_xaxis("top", functions=(lambda x: line(x, g, evals),
                                                   lambda e: line(e, evals, g)))
        top.set_xlabel("evaluations (episodes simulated)", fontsize=9)
    ax.set_ylabel("fitness, eq. (4) (lower is better)")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    fig.tight_layout()
    save_figure(fig, path)
    return fig


def plot_actuators(recording: Recording, path: Path) -> plt.Figure:
    steps, target = actuator_series(recording)
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
    for i in range(target.shape[1]):
        ax.plot(steps, target[:, i], lw=1.4, label=f"actuator {i + 1}"
                + (" (front)" if i == 0 else " (rear)" if i == target.shape[1] - 1 else ""))
    ax.set_xlabel("step (1/60 s)")
    ax.set_ylabel("oscillator target (actuator output), rad/s")
    ax.set_title("actuator outputs, steps 0-100 (cf. the paper's fig. 8)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    return fig


def plot_trajectory(recording: Recording, light: np.ndarray, path: Path) -> plt.Figure:
    head = recording.body_pos[:, 0]
    fig, (top, side) = plt.subplots(2, 1, figsize=(6.4, 5.2), dpi=110, sharex=True)
    for ax, (j, name) in ((top, (2, "z (m), across")), (side, (1, "y (m), up"))):
        ax.plot(head[:, 0], head[:, j], color="tab:blue", lw=1.2, label="head")
        ax.plot(head[0, 0], head[0, j], "o", color="tab:blue", ms=5, label="start")
        ax.plot(light[0], light[j], "*", color="gold", mec="k", ms=14, label="light")
        ax.set_ylabel(name)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    top.set_title("the head's path: top view (above), side view (below)", fontsize=10)
    top.legend(frameon=False, fontsize=8, loc="best")
    side.set_xlabel("x (m), towards the light")
    fig.tight_layout()
    save_figure(fig, path)
    return fig


def plot_held_out_lights(doc: dict, start, path: Path) -> plt.Figure:
    """The held-out lights of ``aquaevo phototaxis`` around the start, top view: reached
    (filled) and missed (open)."""
    fig, ax = plt.subplots(figsize=(5.2, 5.0), dpi=110)
    start = np.asarray(start, dtype=float)
    for r in doc["lights"]:
        x, _, z = np.asarray(r["position"]) - start
        ax.plot(x, z, "o", ms=8, color="tab:green" if r["reached"] else "none",
                mec="tab:green" if r["reached"] else "tab:red")
    ax.plot(0, 0, ">", color="tab:blue", ms=10, label="start (heading +x)")
    ax.plot([], [], "o", color="tab:green", label="reached (<= 0.5 m)")
    ax.plot([], [], "o", color="none", mec="tab:red", label="missed")
    ax.set_xlabel("x (m), ahead")
    ax.set_ylabel("z (m), right")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    ax.set_title(f"{doc['n_lights']} held-out lights: {100 * doc['success_rate']:.0f} % reached",
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return fig


DESCRIPTOR_LABELS = {"fineness": "fineness ratio: length / largest section's equivalent diameter",
                     "bending_share": "share of the length that bends",
                     "segments": "segments behind the head",
                     "vertical_share": "share of the joints that bend up and down"}


def plot_archive(rows: list[dict], map_elites, path: Path) -> plt.Figure:
    """A map-elites run's archive (archive.csv) as a heat map: each filled cell's elite's
    fitness over the two descriptors' grid (empty cells blank)."""
    ni, nj = map_elites.cells
    grid = np.full((nj, ni), np.nan)
    for r in rows:
        i, j = r["cell"]
        grid[j, i] = r["fitness"]
    (x0, x1), (y0, y1) = map_elites.ranges
    fig, ax = plt.subplots(figsize=(6.0, 4.6), dpi=110)
    im = ax.imshow(grid, origin="lower", extent=(x0, x1, y0, y1), aspect="auto",
                   cmap="viridis_r", interpolation="nearest")
    fig.colorbar(im, ax=ax, label="fitness, eq. (4) (lower is better)")
    xlabel, ylabel = (DESCRIPTOR_LABELS[n] for n in map_elites.descriptors)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"archive: {len(rows)} of {ni * nj} cells filled "
                 f"(aquaevo replay DIR --cell I,J)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return fig


def plot_snapshots(world: World, genome: np.ndarray, path: Path) -> list[int]:
    """Fig. 7: the episode from the fixed ``overview`` camera every 150 steps; returns the steps."""
    from aquaevo.tools.replay.video import render_frames

    steps = snapshot_steps(world.settings.task.steps)
    frames = dict(render_frames(world, genome, camera="overview", steps=steps, width=480,
                                height=360))
    cols = 4
    rows = -(-len(steps) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.5 * rows), dpi=100)
    for ax in np.ravel(axes):
        ax.axis("off")
    for ax, t in zip(np.ravel(axes), steps, strict=False):
        ax.imshow(frames[t])
        ax.set_title(f"step {t} ({t / 60:.1f} s)", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return steps


def write_report(run_dir: Path, world: World, recording: Recording, genome: np.ndarray,
                 elite_info: dict, *, run_seed: int, optimizer: str = "ga",
                 map_elites=None, out: Path | None = None) -> Path:
    """``report.html`` and its figures in ``out`` (default: the run directory), each file
    written atomically; the page links ``out/replay.html``. ``run_seed`` (the run's seed) picks
    the held-out lights; ``optimizer`` names the run's (e.g. ``sep-cmaes``); ``map_elites`` (its
    settings, for a map-elites run): the archive's heat map too."""
    import os

    out = Path(run_dir if out is None else out)
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    history = read_history(run_dir)
    for fig in (plot_fitness(history, figures / "fitness.png", optimizer),
                plot_actuators(recording, figures / "actuators.png"),
                plot_trajectory(recording, np.array(world.settings.task.light),
                                figures / "trajectory.png")):
        plt.close(fig)
    plot_snapshots(world, genome, figures / "snapshots.png")
    archive = None
    if map_elites is not None and (run_dir / ARCHIVE).exists():
        archive = read_archive(run_dir)
        plt.close(plot_archive(archive, map_elites, figures / "archive.png"))
    from aquaevo.measure.phototaxis import phototaxis

    held_out = phototaxis(genome, world.settings, run_seed=run_seed)
    plt.close(plot_held_out_lights(held_out, world.settings.task.start,
                                   figures / "phototaxis.png"))

    light = np.array(world.settings.task.light)
    dist = recording.light_distance(light)
    conv = timestep_convergence(genome, world.settings)
    generations = int(history[-1, 0]) + 1 if len(history) else 0
    total = world.settings  # episode settings
    config_text = (run_dir / CONFIG).read_text()
    elapsed = float(history[-1, 5]) if len(history) else 0.0
    summary = [
        ("creature", f"{total.creature.kind}: {total.creature.n_actuators} servos, "
                     f"{len(total.creature.sensor_names)} eyes, {total.creature.length:.2f} m"),
        ("optimizer", optimizer),
        ("generations done", f"{generations}" + (
            f" ({int(history[-1, 6])} evaluations: episodes simulated)"
            if len(history) and np.isfinite(history[-1, 6]) else "")),
        ("elapsed", f"{elapsed:.1f} s"),
        ("elite fitness", f"{elite_info['fitness']:.2f} " + (
            f"(cell {elite_info['cell'][0]},{elite_info['cell'][1]})" if "cell" in elite_info
            else f"(generation {elite_info.get('generation')})")),
        ("replayed fitness", f"{recording.fitness:.2f}"),
        ("closest approach to the light", f"{dist.min():.3f} m"),
        ("final distance to the light", f"{dist[-1]:.3f} m"),
        ("timestep convergence", (
            f"{'passed' if conv['passed'] else 'FAILED'}: fitness at dt/2 "
            f"{conv['fitness_half_dt']:.2f} ({100 * conv['change_half_dt']:.2f} %), at dt/4 "
            f"{conv['fitness_quarter_dt']:.2f} ({100 * conv['change_quarter_dt']:.2f} %); "
            f"allowed {100 * conv['tolerance']:.0f} % of f(dt)")),
        ("held-out lights", f"{100 * held_out['success_rate']:.0f} % of {held_out['n_lights']} "
                            f"reached (seed {held_out['seed']}; median closest "
                            f"{held_out['median_closest_m']:.2f} m; aquaevo phototaxis)"),
        ("episode", f"{total.task.steps} steps of {total.physics.control_dt:.4f} s, "
                    f"{total.physics.substeps} physics substeps, {total.water.drag} drag"),
    ]
    rows = "\n".join(
        f"<tr><th>{html.escape(k)}</th><td"
        + (f' id="convergence" class="{"pass" if conv["passed"] else "fail"}"'
           if k == "timestep convergence" else "") + f">{html.escape(v)}</td></tr>"
        for k, v in summary)
    figs = "\n".join(
        f'<figure><img src="figures/{name}.png" alt="{name}"><figcaption>{cap}</figcaption>'
        "</figure>" for name, cap in (
            ("fitness", "best, mean and worst fitness per generation"),
            ("actuators", "the elite's actuator outputs (oscillator targets), steps 0-100 "
             "(fig. 8)"),
            ("snapshots", "the elite every 150 steps, fixed camera (fig. 7)"),
            ("trajectory", "the head's path, top and side views"),
            ("phototaxis", "lights never trained on, around the start (aquaevo phototaxis): "
             "reached and missed"),
            *([("archive", "the map of body plans: each cell's elite's fitness")]
              if archive is not None else [])))
    history_href = Path(os.path.relpath(run_dir / HISTORY, out)).as_posix()
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>aquaevo report: {html.escape(run_dir.name)}</title>
<style>body{{font:14px system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#123}}
table{{border-collapse:collapse}}th,td{{text-align:left;padding:3px 12px 3px 0}}
figure{{display:inline-block;margin:0 1em 1em 0;vertical-align:top}}img{{max-width:100%}}
figcaption{{font-size:12px;color:#456}}td.pass{{color:#175}}td.fail{{color:#b21;font-weight:bold}}pre{{background:#f3f5f7;padding:1em;overflow:auto}}</style>
</head><body>
<h1>aquaevo run {html.escape(run_dir.name)}</h1>
<p><a href="replay.html">watch the elite swim (replay.html)</a>
{'&middot; <a href="elite.mp4">elite.mp4</a>' if (out / 'elite.mp4').exists() else ''}</p>
<table>{rows}</table>
{figs}
<h2>settings</h2><pre>{html.escape(config_text)}</pre>
<p>history: <a href="{html.escape(history_href)}">{HISTORY}</a></p>
</body></html>
"""
    return atomic_write_text(out / "report.html", page)
