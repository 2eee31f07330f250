"""The ``aquaevo`` command line. It only parses, calls and prints."""

from __future__ import annotations

import argparse
import json
import sys


def _validate(args: argparse.Namespace) -> int:
    from aquaevo.experiment.errors import RunError
    from aquaevo.tools.validate import format_table, run_checks, summary

    try:
        water = None
        if args.config:
            from aquaevo.experiment.settings import load_settings

            water = load_settings(args.config).water
        checks = run_checks(water, runs=tuple(args.run or ()))
    except (RunError, ValueError, OSError) as err:
        print(f"aquaevo validate: error: {err}", file=sys.stderr)
        return 2
    doc = summary(checks)
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(format_table(checks))
    return 0 if doc["passed"] else 1


def _bench(args: argparse.Namespace) -> int:
    from aquaevo.tools.bench import format_bench, run_bench

    result = run_bench(threads=args.threads, repeats=args.repeats)
    print(json.dumps(result, indent=2) if args.json else format_bench(result))
    return 0


def _evolve(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from aquaevo.evaluate.backend import Backend
    from aquaevo.experiment.errors import ClusterLost, RunError
    from aquaevo.experiment.run import evolve
    from aquaevo.experiment.rundir import saved_settings
    from aquaevo.experiment.settings import Settings, load_settings, replace_settings
    from aquaevo.optim.base import SECTION

    flags = {"run": {}, "task": {}, "optimizer": {}}
    if args.seed is not None:
        flags["run"]["seed"] = args.seed
    if args.generations is not None:
        flags["run"]["generations"] = args.generations
    if args.optimizer is not None:
        flags["optimizer"]["kind"] = args.optimizer
    if args.steps is not None:
        flags["task"]["steps"] = args.steps

    def with_flags(base):
        """The flags over ``base``; ``--population`` is the chosen optimizer's."""
        changes = dict(flags)
        if args.population is not None:
            section = SECTION[args.optimizer or base.optimizer.kind]
            changes[section] = {"population": args.population}
        return replace_settings(base, **changes)

    def with_creature(base):
        """``--creature`` wins over the config's [creature], whose other keys stay when it names
        the same kind (for an MJCF file: all but its path)."""
        if not args.creature:
            return base
        from dataclasses import replace

        from aquaevo.creature import creature_named

        chosen = creature_named(args.creature)
        if chosen.kind != base.creature.kind:
            return replace(base, creature=chosen)
        if chosen.kind == "mjcf":
            return replace(base, creature=replace(base.creature, path=chosen.path, sha256=None))
        return base

    run_dir = None
    try:
        backend = Backend(args.backend, args.ray_address, args.ray_actors)
        if args.resume:
            run_dir = Path(args.resume)
            if args.out and Path(args.out) != run_dir:
                raise RunError(f"--out {args.out} and --resume {args.resume} name different "
                               "directories")
            asked = None
            if args.config or any(flags.values()) or args.creature or args.population:
                base = load_settings(args.config) if args.config else saved_settings(run_dir)
                asked = with_flags(with_creature(base))
            summary = evolve(asked, run_dir, threads=args.threads, resume=True,
                             progress=not args.quiet, backend=backend)
        else:
            base = load_settings(args.config) if args.config else Settings()
            settings = with_flags(with_creature(base))
            if args.out:
                run_dir = Path(args.out)
            else:
                stamp = time.strftime("%Y%m%d-%H%M%S")
                run_dir = Path("runs") / f"{stamp}-seed{settings.run.seed}"
                k = 2
                while run_dir.exists():
                    run_dir = Path("runs") / f"{stamp}-seed{settings.run.seed}-{k}"
                    k += 1
            summary = evolve(settings, run_dir, threads=args.threads, force=args.force,
                             progress=not args.quiet, backend=backend,
                             warn=lambda line: print(line, file=sys.stderr))
    except ClusterLost as err:
        _exit_now("evolve", err)
    except (RunError, ValueError) as err:
        print(f"aquaevo evolve: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\naquaevo evolve: interrupted; continue with: aquaevo evolve --resume "
              f"{run_dir}", file=sys.stderr)
        return 130
    if summary["already"]:
        print(f"{run_dir} is already finished ({summary['generations']} generations, best "
              f"{summary['best']:.2f}); nothing to do")
    else:
        print(f"finished {summary['generations']} generations ({summary['evaluations']} "
              f"evaluations) in {summary['seconds']:.1f} s: "
              f"best fitness {summary['best']:.2f} (generation {summary['best_generation']}); "
              f"bookkeeping and I/O {100 * summary['bookkeeping_fraction']:.2f} % of the time")
        c = summary["convergence"]
        if summary["replaced"] is not None:
            print(f"the best genome failed the timestep convergence check (at dt/2: "
                  f"{100 * summary['replaced']['change_half_dt']:.2f} %, at dt/4: "
                  f"{100 * summary['replaced']['change_quarter_dt']:.2f} %): the elite is the "
                  f"best of the other candidates that passes, fitness "
                  f"{summary['elite_fitness']:.2f} (both in {run_dir / 'convergence.json'})")
        if c is not None:
            print(f"elite at dt/2: {c['fitness_half_dt']:.2f} ({100 * c['change_half_dt']:.2f} "
                  f"%), at dt/4: {c['fitness_quarter_dt']:.2f} "
                  f"({100 * c['change_quarter_dt']:.2f} %): "
                  + ("converged" if c["passed"] else "NOT converged"))
        if summary["warning"]:
            print(summary["warning"], file=sys.stderr)
        print(f"results: {run_dir}")
    return 0


def _exit_now(command: str, err: Exception) -> None:
    """One error line and exit status 2 at once: after a lost Ray cluster, Ray's own exit
    handlers could wait on it."""
    import os

    print(f"aquaevo {command}: error: {err}", file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(2)


def _sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from aquaevo.evaluate.backend import Backend
    from aquaevo.experiment.errors import ClusterLost, RunError
    from aquaevo.experiment.sweep import parse_seeds, sweep

    def report(line: str) -> None:
        if not args.quiet or "FAILED" in line:
            print(line, file=sys.stderr if "FAILED" in line else sys.stdout, flush=True)

    try:
        backend = Backend(args.backend, args.ray_address, None)
        failed = sweep(args.config or [], parse_seeds(args.seeds), Path(args.out),
                       threads=args.threads, backend=backend, report=report)
    except ClusterLost as err:
        _exit_now("sweep", err)
    except (RunError, ValueError) as err:
        print(f"aquaevo sweep: error: {err}", file=sys.stderr)
        return 2
    if failed:
        print(f"aquaevo sweep: {len(failed)} run(s) failed: {', '.join(failed)}",
              file=sys.stderr)
        return 1
    if not args.quiet:
        print(f"summary: {Path(args.out) / 'summary.csv'}, {Path(args.out) / 'summary.md'}")
    return 0


def _light(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres, got {text!r}")
    return values


def _cell(text: str) -> tuple[int, int]:
    """An argparse type: a map-elites cell I,J (whole numbers >= 0)."""
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 2 or min(values) < 0:
        raise argparse.ArgumentTypeError(f"expected I,J (two whole numbers >= 0: a cell of "
                                         f"archive.csv), got {text!r}")
    return values


def _replay(args: argparse.Namespace) -> int:
    from dataclasses import replace
    from pathlib import Path

    from aquaevo.evaluate import record
    from aquaevo.experiment.errors import RunError
    from aquaevo.experiment.rundir import load_cell, load_elite, load_genome, saved_settings
    from aquaevo.task.world import build_world
    from aquaevo.tools.replay import replay_data, write_replay_html, write_video

    run_dir = Path(args.dir)
    try:
        settings = saved_settings(run_dir).episode
        if args.light is not None:
            settings = replace(settings, task=replace(settings.task, light=args.light))
        size = settings.genome_size
        if args.genome and args.cell:
            raise ValueError("--genome and --cell are exclusive: replay a file's genome or an "
                             "archive cell's elite")
        if args.genome:
            genome, info = load_genome(Path(args.genome), size)
        elif args.cell:
            genome, info = load_cell(run_dir, args.cell, size)
        else:
            genome, info = load_elite(run_dir, size)
        settings, genome = settings.body_of(genome)  # (its body, if the body evolved)
    except (RunError, ValueError) as err:
        print(f"aquaevo replay: error: {err}", file=sys.stderr)
        return 2
    world = build_world(settings)
    rec = record(genome, world=world, water_forces=True)
    title = (f"{run_dir.name}: " + (Path(args.genome).name if args.genome else
             f"elite of cell {args.cell[0]},{args.cell[1]}" if args.cell else
             f"elite of generation {info.get('generation', '?')}"))
    if args.light is not None:
        title += f", light moved to {args.light}"
    print(f"fitness {rec.fitness!r}" + (" (diverged)" if rec.diverged else ""))
    status = 0
    if "fitness" in info and args.light is None:
        same = rec.fitness == info["fitness"]
        print(f"recorded fitness {info['fitness']!r}: "
              + ("identical, bit for bit" if same else "DIFFERENT"))
        status = 0 if same else 1
    page = write_replay_html(run_dir / "replay.html", replay_data(rec, world, title=title))
    print(f"replay: {page}")
    if args.video:
        frames = write_video(run_dir / "elite.mp4", world, genome)
        print(f"video: {run_dir / 'elite.mp4'} ({frames} frames)")
    return status


class _Refused(Exception):
    """A user error already reported on stderr."""


def _run_elite(command: str, run_dir, cell=None):
    """(the run's settings, the elite's episode, its brain genome, its info) of a run directory
    (the episode of the elite's own body where the body evolved; with ``cell``, that archive
    cell's elite), or _Refused."""
    from aquaevo.experiment.errors import RunError
    from aquaevo.experiment.rundir import load_cell, load_elite, saved_settings

    try:
        settings = saved_settings(run_dir)
        size = settings.episode.genome_size
        genome, info = (load_cell(run_dir, cell, size) if cell is not None
                        else load_elite(run_dir, size))
        episode, genome = settings.episode.body_of(genome)
    except (RunError, ValueError) as err:
        print(f"aquaevo {command}: error: {err}", file=sys.stderr)
        raise _Refused from None
    return settings, episode, genome, info


def _report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from aquaevo.evaluate import record
    from aquaevo.task.world import build_world
    from aquaevo.tools.replay import replay_data, write_replay_html
    from aquaevo.tools.report import write_report

    run_dir = Path(args.dir)
    run, episode, genome, info = _run_elite("report", run_dir, args.cell)
    world = build_world(episode)
    rec = record(genome, world=world, water_forces=not (run_dir / "replay.html").exists())
    if not (run_dir / "replay.html").exists():
        write_replay_html(run_dir / "replay.html", replay_data(
            rec, world, title=f"{run_dir.name}: elite of generation {info.get('generation')}"))
    from aquaevo.experiment.settings import optimizer_label

    path = write_report(run_dir, world, rec, genome, info, run_seed=run.run.seed,
                        optimizer=optimizer_label(run),
                        map_elites=run.map_elites if run.optimizer.kind == "map-elites" else None)
    print(f"report: {path}")
    return 0


def _analyze(args: argparse.Namespace) -> int:
    from dataclasses import replace
    from pathlib import Path

    from aquaevo.measure.analysis import analyze, format_analysis

    run, settings, genome, info = _run_elite("analyze", Path(args.dir), args.cell)
    if args.light is not None:
        settings = replace(settings, task=replace(settings.task, light=args.light))
    result = analyze(genome, settings)
    if run.episode.morphology.evolve:  # the elite's own body, decoded
        from aquaevo.creature import creature_to_dict
        from aquaevo.creature.morphology import descriptor_values

        result["body"] = creature_to_dict(settings.creature)
        result["body"]["descriptors"] = descriptor_values(settings.creature)
        if args.cell is not None:
            result["cell"] = list(args.cell)
    print(json.dumps(result, indent=2) if args.json else format_analysis(result))
    return 0


def _phototaxis(args: argparse.Namespace) -> int:
    from pathlib import Path

    from aquaevo.measure.phototaxis import format_phototaxis, phototaxis

    run, settings, genome, _ = _run_elite("phototaxis", Path(args.dir), args.cell)
    doc = phototaxis(genome, settings, run_seed=run.run.seed, n_lights=args.n_lights,
                     seed=args.seed)
    print(json.dumps(doc, indent=2) if args.json else format_phototaxis(doc, settings.task.start))
    return 0


def _export(args: argparse.Namespace) -> int:
    from pathlib import Path

    from aquaevo.creature.export import export_creature

    run, episode, _, _ = _run_elite("export", Path(args.dir), args.cell)
    try:
        path = export_creature(episode.creature, Path(args.out), start=episode.task.start)
    except ValueError as err:
        print(f"aquaevo export: error: {err}", file=sys.stderr)
        return 2
    print(f"body: {path} (aquaevo evolve --creature {path})")
    return 0


def _int_at_least(lo: int):
    """An argparse type: a whole number >= lo."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = lo - 1
        if value < lo:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {lo}, got {text!r}")
        return value

    return parse


_nonnegative_int, _positive_int = _int_at_least(0), _int_at_least(1)


def build_parser() -> argparse.ArgumentParser:
    from aquaevo.optim.base import KINDS

    parser = argparse.ArgumentParser(
        prog="aquaevo",
        description="Artificial creatures that learn to swim in a virtual underwater environment.",
    )
    from aquaevo._native import __version__

    parser.add_argument("--version", action="version", version=f"aquaevo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("validate", help="run closed-form physics checks through MuJoCo")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--run", metavar="DIR", action="append",
                   help="also check this run's elite (fitness within 3 %% at half the timestep, "
                        "joint speeds); repeatable")
    p.add_argument("--config", metavar="FILE.toml",
                   help="check in this config's water (e.g. examples/water.toml): the closed "
                        "forms and every built-in creature's timestep criterion")
    p.set_defaults(func=_validate)
    p = sub.add_parser("bench", help="measure simulation throughput (ratios taken in one run)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="threads for the population batch (default: all cores)")
    p.add_argument("--repeats", type=_positive_int, default=3,
                   help="timed repeats of each measurement; the best is kept (default 3)")
    p.set_defaults(func=_bench)

    p = sub.add_parser("evolve", help="evolve swimmers (the paper's experiment by default)",
                       description="Run the paper's GA (table 2) on the flatfish. Defaults are "
                       "the paper's; a TOML config and the flags override them.")
    p.add_argument("--config", metavar="FILE.toml", help="settings (sections water, physics, "
                   "creature, brain, task, ga, run)")
    p.add_argument("--out", metavar="DIR", help="run directory (default: runs/<time>-seed<S>)")
    p.add_argument("--creature", metavar="NAME", help="flatfish (default), eel, fish, shark, "
                   "ray, or an MJCF creature file ending in .xml; wins over the config's "
                   "[creature]")
    p.add_argument("--seed", type=_nonnegative_int, help="random seed (run.seed, default 0)")
    p.add_argument("--generations", type=_positive_int, help="run.generations (default 500)")
    p.add_argument("--optimizer", choices=KINDS, help="optimizer.kind (default ga, the paper's)")
    p.add_argument("--population", type=_positive_int,
                   help="the chosen optimizer's population (ga.population, default 20; "
                        "cmaes.population, default pycma's 4 + 3 ln n; nevergrad.population, "
                        "default 30)")
    p.add_argument("--steps", type=_positive_int, help="task.steps per episode (default 900)")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="simulation threads (default: all cores; on Ray: per actor, default 1; "
                        "results do not depend on it)")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where populations are simulated: this process (local, default) or "
                        "actors on Ray (changes no result)")
    p.add_argument("--ray-address", metavar="ADDRESS",
                   help="join this Ray cluster (HOST:PORT or auto; default: RAY_ADDRESS, else "
                        "a Ray of the run's own on 127.0.0.1)")
    p.add_argument("--ray-actors", type=_positive_int, metavar="N",
                   help="Ray actors (default: the cluster's free CPUs / --threads)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR")
    p.add_argument("--force", action="store_true",
                   help="start over in an --out directory that already holds a run")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_evolve)

    p = sub.add_parser("sweep", help="every (config, seed) pair a run directory, analysed, "
                                     "with a summary (locally one after another, or on Ray)")
    p.add_argument("--config", metavar="FILE.toml", action="append",
                   help="a run config (repeatable; default: the paper's settings, named "
                        "default); runs go to OUT/<file stem>-seed<S>/")
    p.add_argument("--seeds", required=True, metavar="SPEC", help="e.g. 0-9 or 0,3,7-9")
    p.add_argument("--out", required=True, metavar="DIR", help="the sweep's directory")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: runs one after another; ray: side by side on a Ray cluster")
    p.add_argument("--ray-address", metavar="ADDRESS",
                   help="join this Ray cluster (default: RAY_ADDRESS, else a Ray of the "
                        "sweep's own on 127.0.0.1)")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="simulation threads per run (default: all cores locally, 1 on Ray)")
    p.add_argument("--quiet", action="store_true", help="print only failures")
    p.set_defaults(func=_sweep)

    p = sub.add_parser("replay", help="re-simulate a run's elite: replay.html, optionally an MP4")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--genome", metavar="FILE", help="replay this genome (.npz or .npy) instead")
    p.add_argument("--light", type=_light, metavar="X,Y,Z", help="move the light (m)")
    p.add_argument("--video", action="store_true", help="also write DIR/elite.mp4")
    p.add_argument("--cell", type=_cell, metavar="I,J",
                   help="a map-elites run: replay that cell's elite (archive.csv)")
    p.set_defaults(func=_replay)

    p = sub.add_parser("report", help="figures (fitness, actuators, snapshots, trajectory) and "
                       "DIR/report.html")
    p.add_argument("dir", metavar="DIR", help="a run directory (finished or in progress)")
    p.add_argument("--cell", type=_cell, metavar="I,J",
                   help="a map-elites run: report on that cell's elite (archive.csv)")
    p.set_defaults(func=_report)

    p = sub.add_parser("analyze", help="measure the elite's swimming: distances, speed, "
                       "timestep robustness, the travelling wave")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--light", type=_light, metavar="X,Y,Z",
                   help="measure with the light moved there (m; default: the run's task.light)")
    p.add_argument("--cell", type=_cell, metavar="I,J",
                   help="a map-elites run: measure that cell's elite (archive.csv)")
    p.set_defaults(func=_analyze)

    p = sub.add_parser("phototaxis", help="test the elite on lights it never saw (drawn at 2-4 m "
                       "from the start, any azimuth, +-30 deg elevation)")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--n-lights", type=_positive_int, default=32,
                   help="held-out lights (default 32)")
    p.add_argument("--seed", type=_nonnegative_int, default=None,
                   help="their random seed (default: 2^32 + the run's seed, which no training "
                        "uses)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--cell", type=_cell, metavar="I,J",
                   help="a map-elites run: test that cell's elite (archive.csv)")
    p.set_defaults(func=_phototaxis)

    p = sub.add_parser("export", help="write the elite's body as an MJCF creature file (what "
                       "--creature FILE.xml accepts)")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--cell", type=_cell, metavar="I,J",
                   help="a map-elites run: that cell's elite's body")
    p.add_argument("--out", required=True, metavar="FILE.xml", help="the MJCF file to write")
    p.set_defaults(func=_export)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except _Refused:
        return 2
    except BrokenPipeError:  # e.g. `aquaevo analyze DIR | head`: the reader left, not an error
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
