"""The ``aquaevo`` command line. It only parses, calls and prints."""

from __future__ import annotations

import argparse
import json
import sys


def _error(command: str, err: Exception) -> None:
    """The one line of a refused command (a message of several lines, e.g. MuJoCo's, joined)."""
    print(f"aquaevo {command}: error: {' '.join(str(err).split())}", file=sys.stderr,
          flush=True)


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
        _error("validate", err)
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


def _overrides(args: argparse.Namespace) -> dict:
    """The run flags given (``aquaevo.experiment.settings.OVERRIDES``)."""
    from aquaevo.experiment.settings import OVERRIDES

    return {k: getattr(args, k) for k in OVERRIDES if getattr(args, k, None) is not None}


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _evolve(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from aquaevo.evaluate.backend import Backend
    from aquaevo.experiment.errors import ClusterLost, RunError
    from aquaevo.experiment.progress import fitness_unit
    from aquaevo.experiment.run import evolve
    from aquaevo.experiment.rundir import saved_settings
    from aquaevo.experiment.settings import Settings, load_settings, with_overrides

    flags = _overrides(args)
    run_dir = None
    try:
        backend = Backend(args.backend, args.ray_address, args.ray_actors)
        if args.resume:
            run_dir = Path(args.resume)
            if args.out and Path(args.out) != run_dir:
                raise RunError(f"--out {args.out} and --resume {args.resume} name different "
                               "directories")
            asked = None
            if args.config or flags:
                base = load_settings(args.config) if args.config else saved_settings(run_dir)
                asked = with_overrides(base, **flags)
            summary = evolve(asked, run_dir, threads=args.threads, resume=True,
                             progress=not args.quiet, backend=backend)
        else:
            base = load_settings(args.config) if args.config else Settings()
            settings = with_overrides(base, **flags)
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
        _error("evolve", err)
        return 2
    except KeyboardInterrupt:
        kept = (f"the generations done are kept in {run_dir}; continue with: aquaevo evolve "
                f"--resume {run_dir}") if run_dir is not None and run_dir.exists() \
            else "nothing was kept"
        print(f"\naquaevo evolve: interrupted; {kept}", file=sys.stderr)
        return 130
    unit = fitness_unit(saved_settings(run_dir).task)
    if summary["already"]:
        print(f"{run_dir} is already finished ({_plural(summary['generations'], 'generation')}, "
              f"best fitness {summary['best']:.2f} {unit}); nothing to do (extend it with "
              f"--resume {run_dir} --generations N)")
    else:
        print(f"finished {_plural(summary['generations'], 'generation')} "
              f"({_plural(summary['evaluations'], 'evaluation')}) in {summary['seconds']:.1f} s: "
              f"best fitness {summary['best']:.2f} {unit}, lower is better (generation "
              f"{summary['best_generation']}); bookkeeping and I/O "
              f"{100 * summary['bookkeeping_fraction']:.2f} % of the time")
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
                  + ("converged" if c["passed"] else "NOT converged") + " (within 3 %)")
        if summary["warning"]:
            print(summary["warning"], file=sys.stderr)
        print(f"results: {run_dir}")
    return 0


def _exit_now(command: str, err: Exception) -> None:
    """One error line and exit status 2 at once: after a lost Ray cluster, Ray's own exit
    handlers could wait on it."""
    import os

    _error(command, err)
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
                       threads=args.threads, backend=backend, report=report,
                       overrides=_overrides(args))
    except ClusterLost as err:
        _exit_now("sweep", err)
    except (RunError, ValueError) as err:
        _error("sweep", err)
        return 2
    if failed:
        print(f"aquaevo sweep: {_plural(len(failed), 'run')} failed: {', '.join(failed)}",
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


class _Refused(Exception):
    """A user error already reported on stderr."""


def _load_run(command: str, run_dir):
    """The run directory's ``aquaevo.api.Run``, or _Refused."""
    from aquaevo.api import Run
    from aquaevo.experiment.errors import RunError

    try:
        return Run(run_dir)
    except (RunError, ValueError) as err:
        _error(command, err)
        raise _Refused from None


def _refusing(command: str, call):
    """``call()``, with a RunError or ValueError reported as one line (then _Refused)."""
    from aquaevo.experiment.errors import RunError

    try:
        return call()
    except (RunError, ValueError) as err:
        _error(command, err)
        raise _Refused from None


def _replay(args: argparse.Namespace) -> int:
    run = _load_run("replay", args.dir)
    r = _refusing("replay", lambda: run.replay(args.out, genome=args.genome, light=args.light,
                                               cell=args.cell, video=args.video,
                                               progress=True))
    print(f"fitness {r.fitness!r}" + (" (diverged)" if r.diverged else ""))
    status = 0
    if r.identical is not None:
        what = (f"over the {len(run.settings.task.lights or ()) or run.settings.task.n_lights} "
                f"lights of its generation, drawn again" if run.settings.task.multi_light
                else "")
        print(f"recorded fitness {r.recorded!r}: " + (
            f"identical, bit for bit{' ' + what if what else ''}" if r.identical
            else "DIFFERENT"))
        status = 0 if r.identical else 1
    print(f"replay: {r.page}")
    if r.video is not None:
        print(f"video: {r.video} ({_plural(r.frames, 'frame')})")
    return status


def _report(args: argparse.Namespace) -> int:
    run = _load_run("report", args.dir)
    path = _refusing("report", lambda: run.report(args.out, cell=args.cell, progress=True))
    print(f"report: {path}")
    return 0


def _run_elite(command: str, run_dir, cell=None):
    """(the run's settings, the elite's episode, its brain genome, its info) of a run directory
    (the episode of the elite's own body where the body evolved; with ``cell``, that archive
    cell's elite), or _Refused."""
    run = _load_run(command, run_dir)
    genome, info = _refusing(command, lambda: run.genome(cell))
    episode, genome = run.settings.episode.body_of(genome)
    return run.settings, episode, genome, info


def _analyze(args: argparse.Namespace) -> int:
    from aquaevo.measure.analysis import format_analysis

    run = _load_run("analyze", args.dir)
    result = _refusing("analyze", lambda: run.analyze(light=args.light, cell=args.cell))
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
        _error("export", err)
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


def _registries() -> dict[str, str]:
    """What the help names, read from the registries it describes (so that it cannot go
    stale): creatures, config sections, optimizers, backends."""
    from dataclasses import fields

    from aquaevo.creature import KINDS
    from aquaevo.evaluate.backend import BACKENDS
    from aquaevo.experiment.settings import Settings
    from aquaevo.optim.base import KINDS as OPTIMIZERS
    from aquaevo.optim.base import SECTION

    named = [k for k in KINDS if k != "mjcf"]
    defaults = Settings()
    sections = dict.fromkeys(SECTION.values())
    populations = "; ".join(
        f"{name}.population, default " + (str(getattr(defaults, name).population)
                                         if getattr(defaults, name).population is not None
                                         else "the library's")
        for name in sections)
    return {"creatures": ", ".join(named), "default_creature": defaults.creature.kind,
            "sections": ", ".join(f.name for f in fields(Settings)),
            "optimizers": ", ".join(OPTIMIZERS), "optimizer": defaults.optimizer.kind,
            "backends": ", ".join(BACKENDS), "generations": str(defaults.run.generations),
            "steps": str(defaults.task.steps), "populations": populations}


def _run_flags(p: argparse.ArgumentParser, r: dict[str, str], *, steps: bool = True) -> None:
    """The flags that change a run's settings (``with_overrides``)."""
    from aquaevo.optim.base import KINDS

    p.add_argument("--creature", metavar="NAME", help=f"the body: {r['creatures']} (default "
                   f"{r['default_creature']}), or an MJCF creature file ending in .xml; wins "
                   "over the config's [creature]")
    p.add_argument("--generations", type=_positive_int,
                   help=f"run.generations (default {r['generations']})")
    p.add_argument("--optimizer", choices=KINDS, metavar="KIND",
                   help=f"optimizer.kind: {r['optimizers']} (default {r['optimizer']})")
    p.add_argument("--population", type=_positive_int,
                   help=f"the chosen optimizer's population ({r['populations']})")
    if steps:
        p.add_argument("--steps", type=_positive_int, help="task.steps: control steps per "
                       f"episode (default {r['steps']})")


def _ray_flags(p: argparse.ArgumentParser, r: dict[str, str], what: str) -> None:
    p.add_argument("--backend", choices=r["backends"].split(", "), default="local",
                   help=f"where {what}: {r['backends']} (default local; changes no result)")
    p.add_argument("--ray-address", metavar="ADDRESS",
                   help="join this Ray cluster (HOST:PORT or auto; default: RAY_ADDRESS, else "
                        "a Ray of the command's own on 127.0.0.1)")


def build_parser() -> argparse.ArgumentParser:
    from aquaevo._native import __version__

    r = _registries()
    parser = argparse.ArgumentParser(
        prog="aquaevo",
        description="Artificial creatures that learn to swim in a virtual underwater "
                    "environment. Fitness (eq. 4 of the paper) is lower-is-better: the eyes' "
                    "distances to the light summed over the episode's control steps, in m.",
    )
    parser.add_argument("--version", action="version", version=f"aquaevo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, summary: str, description: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=summary, description=description)

    p = command("validate", "run closed-form physics checks through MuJoCo",
                "Simulate closed-form water physics through MuJoCo with the plugin and check "
                "that the built-in creatures' gaits converge at half the timestep. Exit 0 "
                "when every check passes, 1 otherwise.")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--run", metavar="DIR", action="append",
                   help="also check this run's elite (fitness within 3 %% at dt/2 and dt/4, "
                        "joint speeds); repeatable")
    p.add_argument("--config", metavar="FILE.toml",
                   help="check in this config's water (e.g. examples/water.toml): the closed "
                        "forms and every built-in creature's timestep criterion")
    p.set_defaults(func=_validate)

    p = command("bench", "measure simulation throughput (ratios taken in one run)",
                "Measure the simulation's throughput (bare engine, the water, MuJoCo's fluid, "
                "closed loop, population batch, Gymnasium's Swimmer-v5) as ratios taken in "
                "one run.")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="threads for the population batch (default: all cores)")
    p.add_argument("--repeats", type=_positive_int, default=3,
                   help="timed repeats of each measurement; the best is kept (default 3)")
    p.set_defaults(func=_bench)

    p = command("evolve", "evolve swimmers (the paper's experiment by default)",
                "Evolve a population into a run directory: by default the paper's GA (table "
                "2) on the flatfish, 500 generations. A TOML config and the flags override "
                "the defaults; --resume continues a run (or, with a larger --generations, "
                "extends a finished one).")
    p.add_argument("--config", metavar="FILE.toml",
                   help=f"settings, any of the sections {r['sections']}")
    p.add_argument("--out", metavar="DIR", help="run directory (default: runs/<time>-seed<S>)")
    p.add_argument("--seed", type=_nonnegative_int, help="random seed (run.seed, default 0)")
    _run_flags(p, r)
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="simulation threads (default: all cores; on Ray: per actor, default 1; "
                        "results do not depend on it)")
    _ray_flags(p, r, "populations are simulated")
    p.add_argument("--ray-actors", type=_positive_int, metavar="N",
                   help="Ray actors (default: the cluster's free CPUs / --threads)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR; with a larger "
                   "--generations, extend it")
    p.add_argument("--force", action="store_true",
                   help="start over in an --out directory that already holds a run")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_evolve)

    p = command("sweep", "every (config, seed) pair a run directory, analysed, with a summary",
                "Make every (config, seed) pair a run directory OUT/<config stem>-seed<S> "
                "(locally one after another, or side by side on Ray), analyse each elite and "
                "write OUT/summary.csv and OUT/summary.md. A finished run is kept, an "
                "unfinished one resumes, one asked for more generations is extended; a run "
                "directory of other settings fails its pair with one line naming the "
                "difference.")
    p.add_argument("--config", metavar="FILE.toml", action="append",
                   help="a run config (repeatable; default: the paper's settings, named "
                        "default); runs go to OUT/<file stem>-seed<S>/")
    p.add_argument("--seeds", required=True, metavar="SPEC", help="e.g. 0-9 or 0,3,7-9")
    p.add_argument("--out", required=True, metavar="DIR", help="the sweep's directory")
    _run_flags(p, r, steps=False)
    _ray_flags(p, r, "the runs go")
    p.add_argument("--threads", type=_positive_int, default=None,
                   help="simulation threads per run (default: all cores locally, 1 on Ray)")
    p.add_argument("--quiet", action="store_true", help="print only failures")
    p.set_defaults(func=_sweep)

    cell_help = "a map-elites run: {} that cell's elite (a cell I,J of archive.csv)"
    p = command("replay", "re-simulate a run's elite: replay.html, optionally an MP4",
                "Re-simulate a run's elite (with a progress bar), check its fitness against "
                "the recorded one (exit 1 when they differ), and write replay.html: the "
                "episode in 3-D, offline in any browser.")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--out", metavar="OUT", help="write replay.html (and elite.mp4) into OUT "
                   "(default: DIR)")
    p.add_argument("--genome", metavar="FILE", help="replay this genome (.npz or .npy) instead")
    p.add_argument("--light", type=_light, metavar="X,Y,Z", help="move the light (m)")
    p.add_argument("--video", action="store_true", help="also write elite.mp4")
    p.add_argument("--cell", type=_cell, metavar="I,J", help=cell_help.format("replay"))
    p.set_defaults(func=_replay)

    p = command("report", "figures and report.html for a run",
                "Write figures (fitness, actuators, snapshots, trajectory, held-out lights) "
                "and report.html for a run, finished or in progress, and replay.html beside "
                "it when missing.")
    p.add_argument("dir", metavar="DIR", help="a run directory (finished or in progress)")
    p.add_argument("--out", metavar="OUT", help="write report.html and figures/ into OUT "
                   "(default: DIR); the page links OUT/replay.html")
    p.add_argument("--cell", type=_cell, metavar="I,J", help=cell_help.format("report on"))
    p.set_defaults(func=_report)

    p = command("analyze", "measure the elite's swimming",
                "Measure a run's elite: fitness against a motionless body's, distances to the "
                "light, speed, the fitness at dt/2 and dt/4 (the convergence criterion), the "
                "travelling wave and the swimming measures (docs: reference/analysis).")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--light", type=_light, metavar="X,Y,Z",
                   help="measure with the light moved there (m; default: the run's task.light)")
    p.add_argument("--cell", type=_cell, metavar="I,J", help=cell_help.format("measure"))
    p.set_defaults(func=_analyze)

    p = command("phototaxis", "test the elite on lights it never saw",
                "Test a run's elite on held-out lights (drawn 2-4 m from the start, any "
                "azimuth, +-30 deg elevation): which it reaches, and how it steers.")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--n-lights", type=_positive_int, default=32,
                   help="held-out lights (default 32)")
    p.add_argument("--seed", type=_nonnegative_int, default=None,
                   help="their random seed (default: 2^32 + the run's seed, which no training "
                        "uses)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--cell", type=_cell, metavar="I,J", help=cell_help.format("test"))
    p.set_defaults(func=_phototaxis)

    p = command("export", "write the elite's body as an MJCF creature file",
                "Write a run's elite's body as an MJCF creature file, what --creature "
                "FILE.xml accepts.")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--cell", type=_cell, metavar="I,J", help=cell_help.format("export"))
    p.add_argument("--out", required=True, metavar="FILE.xml", help="the MJCF file to write")
    p.set_defaults(func=_export)
    return parser


# flags whose value is a vector of numbers, which may start with a minus sign
VECTOR_FLAGS = ("--light", "--cell")

# what a command interrupted by Ctrl-C kept, and how to continue (evolve says it itself)
_INTERRUPTED = {
    "sweep": "the finished runs are kept, and an unfinished one resumes: run the same command "
             "again to continue",
}


def _joined(argv: list[str]) -> list[str]:
    """``--light -1,0,0`` as ``--light=-1,0,0``: argparse reads a value that starts with a
    minus sign and is not a plain number as a flag."""
    out, i = [], 0
    while i < len(argv):
        value = argv[i + 1] if i + 1 < len(argv) else ""
        if argv[i] in VECTOR_FLAGS and value[:1] == "-" and value[1:2] in set("0123456789."):
            out.append(f"{argv[i]}={value}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    called_with = argv
    argv = _joined(list(sys.argv[1:] if argv is None else argv))
    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except _Refused:
        return 2
    except BrokenPipeError:  # e.g. `aquaevo analyze DIR | head`: the reader left, not an error
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        import signal

        before = signal.signal(signal.SIGINT, signal.SIG_IGN)  # (a second Ctrl-C meanwhile)
        command = next((a for a in argv if not a.startswith("-")), "")
        kept = _INTERRUPTED.get(command, "every file it wrote is whole (each is written "
                                         "beside its name, then renamed), none half-written; "
                                         "run it again to redo it")
        print(f"\naquaevo{' ' + command if command else ''}: interrupted; {kept}",
              file=sys.stderr, flush=True)
        if called_with is not None:  # (called in a process that goes on: as it was)
            signal.signal(signal.SIGINT, before)
        return 130


if __name__ == "__main__":
    sys.exit(main())
