"""A run of the experiment in a run directory (``aquaevo evolve``): the generation loop,
crash-safe and resumable. The files it writes: ``aquaevo.experiment.rundir``.

After a SIGKILL at any moment the run resumes from the newest intact checkpoint: the history is
rewritten from it and the lost generation recomputed, identically (evaluation is deterministic).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from aquaevo.creature.base import servo_stability
from aquaevo.evaluate.backend import Backend, make_evaluator
from aquaevo.evaluate.ray import RayError, RayLost
from aquaevo.experiment.checkpoint import (
    CHECKPOINT,
    PREVIOUS,
    Checkpoint,
    checkpoint_every,
    newest_checkpoint,
    save_checkpoint,
)
from aquaevo.experiment.errors import ClusterLost, RunError
from aquaevo.experiment.progress import Progress, fitness_unit
from aquaevo.experiment.rundir import (
    COLUMNS,
    CONVERGENCE,
    HISTORY,
    LOG,
    RunLog,
    csv_line,
    discard_new,
    first_missing,
    history_row,
    prepare_new,
    refuse_existing,
    rewrite_generations,
    saved_settings,
    settings_difference,
    write_archive,
    write_convergence,
    write_elite,
    write_history,
)
from aquaevo.experiment.settings import Settings, optimizer_label
from aquaevo.measure.convergence import convergence_warning, timestep_convergence
from aquaevo.optim.factory import make_optimizer
from aquaevo.task.lights import TrainingLights
from aquaevo.task.world import build_world


def evolve(settings: Settings | None, run_dir: str | Path, *, threads: int | None = None,
           resume: bool = False, force: bool = False, progress: bool = True,
           warn=None, backend: Backend | None = None) -> dict:
    """Run (or resume) the experiment in ``run_dir``; returns a summary. With ``resume``,
    ``settings`` may be None (the run's own) or must equal the run's. ``backend`` (default
    local) and ``threads`` (on Ray: per actor, default 1) change no result. The creature's warnings
    (``creature_warnings``) go to run.log and, before the first generation, to ``warn``."""
    run_dir = Path(run_dir)
    if resume:
        saved = saved_settings(run_dir)
        if settings is not None and settings != saved:
            saved = extended(run_dir, saved, settings)
        settings = saved
        return _evolve(settings, run_dir, threads, True, progress, warn, backend)
    refuse_existing(run_dir, force=force)
    created = first_missing(run_dir)
    try:
        settings = prepare_new(run_dir, settings or Settings(), force=force)
        return _evolve(settings, run_dir, threads, False, progress, warn, backend)
    except BaseException:  # (a bad setting found late, Ctrl-C, a lost cluster): a run that
        # never wrote a checkpoint leaves nothing behind, and a retry starts afresh
        if not any((run_dir / name).exists() for name in (CHECKPOINT, PREVIOUS)):
            discard_new(run_dir, created)
        raise


def _evolve(settings, run_dir, threads, resume, progress, warn, backend) -> dict:
    log = RunLog(run_dir / LOG)
    for line in creature_warnings(settings):
        log(line)
        if warn is not None:
            warn(line)
    layout = settings.episode.layout  # (the brain's genes end the genome: its phases last)
    opt = make_optimizer(settings.optimizer.kind, getattr(settings, settings.optimizer.section),
                         size=settings.episode.genome_size, phases=layout.n_act,
                         seed=settings.run.seed, generations=settings.run.generations,
                         describe=body_descriptors(settings.episode,
                                                   settings.map_elites.descriptors),
                         body_genes=settings.episode.body_genes)
    lights = (TrainingLights(settings.task, settings.run.seed) if settings.task.multi_light
              else None)
    try:
        evaluator, release = make_evaluator(settings.episode, threads, backend)
    except (RayLost, RayError) as err:
        raise (ClusterLost if isinstance(err, RayLost) else RunError)(str(err)) from None
    try:
        summary = _generations(settings, run_dir, log, opt, lights, evaluator, resume, threads,
                               progress)
    except ClusterLost:
        raise  # the cluster is gone: releasing it could hang
    except BaseException:
        release()
        raise
    release()
    return summary


def extended(run_dir: Path, saved: Settings, asked: Settings) -> Settings:
    """The settings of ``run_dir`` continued to ``asked.run.generations``, written to its
    config.toml, where that is the only difference and a larger number than the run's (a run
    asked for N generations from the start computes the same: the loop goes on from the
    checkpoint's state); otherwise one RunError naming the difference."""
    diff = settings_difference(saved, asked)
    if [d.split(":")[0] for d in diff] != ["run.generations"]:
        raise RunError(f"{run_dir} was run with other settings; refusing to resume with "
                       f"these: " + "; ".join(diff) + " (only run.generations may grow)")
    have, want = saved.run.generations, asked.run.generations
    if want < have:
        raise RunError(f"{run_dir} is a run of {have} generations: --generations {want} would "
                       f"shorten it (a larger number extends it)")
    if saved.optimizer.kind == "nevergrad":
        raise RunError(f"{run_dir} cannot be extended: nevergrad's optimizers fix their budget "
                       f"({have} generation{'' if have == 1 else 's'} x the population) when "
                       f"built; start a new run with --generations {want}")
    rewrite_generations(run_dir, want)
    return saved_settings(run_dir)


def _generations(settings, run_dir, log, opt, lights, evaluator, resume, threads, progress):
    generations = settings.run.generations
    kind, label = settings.optimizer.kind, optimizer_label(settings)
    history = np.zeros((0, COLUMNS))
    elapsed, evaluations = 0.0, 0
    if resume:
        ck = newest_checkpoint(run_dir, log, kind)
        if ck is not None:
            try:
                opt.load_state_dict(ck.state)
            except Exception as err:  # a pickle of other code, or a garbled state
                raise RunError(f"cannot restore the optimizer's state from the checkpoint of "
                               f"{run_dir} ({type(err).__name__}: {err})") from None
            history, elapsed, evaluations = ck.history, ck.elapsed, ck.evaluations
            if lights is not None and ck.lights is not None:
                lights.load_state_dict(ck.lights)
            if ck.cache is not None:
                evaluator.load_cache_state(ck.cache)
        if len(history) >= generations:
            if not (run_dir / CONVERGENCE).exists():  # (killed before its end-of-run check)
                final_elite(settings, run_dir, log, opt, evaluator, threads)
            return {"finished": True, "already": True, "generations": len(history),
                    "best": opt.best_fitness, "evaluations": evaluations,
                    "run_dir": str(run_dir)}
        if (run_dir / CONVERGENCE).exists():  # a finished run, extended: from the checkpoint's
            # state, not from the end-of-run check's choice of elite
            (run_dir / CONVERGENCE).unlink()
            if opt.best_genome is not None:
                write_elite(run_dir, opt.best_genome, opt.best_fitness, opt.best_generation)
            log(f"extend to {generations} generations")
        log(f"resume at generation {len(history)} of {generations}")
    else:
        log(f"start: {generations} generation{'' if generations == 1 else 's'}, optimizer "
            f"{label}, population "
            f"{settings.population or 'the library default'}, seed {settings.run.seed}")
    write_history(run_dir, history)  # drops rows past the checkpoint
    where = ("local" if evaluator.pool is None else
             f"ray: {len(evaluator.pool.actors)} actors on {evaluator.pool.where}")
    log(f"backend {where}; threads {evaluator.threads}; genome of {evaluator.genome_size} "
        f"genes; {evaluator.nstep} physics steps an episode")
    screen = half_dt_screen(settings, opt, threads)
    bar = Progress(generations, len(history), progress, label, fitness_unit(settings.task))
    state_bytes = 0
    eval_time = total_time = 0.0
    try:
        with open(run_dir / HISTORY, "a") as hist:
            for g in range(len(history), generations):
                t0 = time.perf_counter()
                population = opt.ask()
                t1 = time.perf_counter()
                try:
                    if lights is None:
                        result = evaluator.evaluate(population)
                    else:
                        result = evaluator.evaluate_multi(
                            population, lights.for_generation(),
                            reuse=not settings.task.resample_lights)
                except Exception as err:
                    if evaluator.pool is None:
                        raise
                    if not isinstance(err, RayError):
                        raise
                    log(f"generation {g}: {err}")
                    message = (f"{err}; the {len(history)} generations done are kept: continue "
                               f"with aquaevo evolve --resume {run_dir} (locally, or on Ray)")
                    if isinstance(err, RayLost):
                        raise ClusterLost(message) from None
                    raise RunError(message) from None
                told = result.fitness
                if screen is not None:
                    told, screened = screen(population, result.fitness)
                    evaluations += screened
                t2 = time.perf_counter()
                before = opt.best_fitness
                opt.tell(told)
                evaluations += result.episodes
                row = history_row(g, result.fitness, elapsed + (t2 - t0), evaluations)
                hist.write(csv_line(row))
                hist.flush()
                if opt.best_fitness < before:
                    write_elite(run_dir, opt.best_genome, opt.best_fitness, opt.best_generation)
                if hasattr(opt, "elites"):  # map-elites: the archive after every generation
                    write_archive(run_dir, opt.elites(), settings.map_elites.descriptors)
                history = np.vstack([history, row])
                elapsed = row[5]
                if (g + 1) % checkpoint_every(state_bytes) == 0 or g + 1 == generations:
                    state = opt.state_dict()
                    state_bytes = sum(v.nbytes for v in state.values()
                                      if isinstance(v, np.ndarray))
                    save_checkpoint(run_dir, Checkpoint(
                        kind, state, history, elapsed,
                        None if lights is None else lights.state_dict(),
                        evaluator.cache_state()))
                t3 = time.perf_counter()
                eval_time += t2 - t1
                total_time += t3 - t0
                if result.diverged.any():
                    log(f"generation {g}: {int(result.diverged.sum())} diverged (scored inf)")
                bar.update(row, opt.best_fitness)
    except KeyboardInterrupt:
        bar.close()
        log(f"interrupted after generation {len(history) - 1}")
        raise
    bar.close()
    overhead = 1 - eval_time / total_time if total_time else 0.0
    if screen is not None:
        log(f"screen at dt/2: {screen.checked} genomes that would enter the archive re-simulated, "
            f"{screen.rejected} kept out (over 3 %)")
    if getattr(evaluator, "refused", 0):
        log(f"{evaluator.refused} bodies could not be built (each scored inf); "
            f"{evaluator.compiled} were")
    log(f"finished: best {opt.best_fitness!r} (generation {opt.best_generation}); bookkeeping and "
        f"I/O {100 * overhead:.2f} % of generation time")
    convergence, warning, record = final_elite(settings, run_dir, log, opt, evaluator, threads)
    return {"finished": True, "already": False, "generations": len(history),
            "evaluations": evaluations, "best": opt.best_fitness,
            "best_generation": opt.best_generation,
            "bookkeeping_fraction": overhead, "seconds": total_time, "run_dir": str(run_dir),
            "convergence": convergence, "warning": warning,
            "replaced": None if record is None else record["replaced"],
            "elite_fitness": None if record is None else record["elite"]["fitness_told"]}


def half_dt_screen(settings, opt, threads):
    """The run's HalfDtScreen (``map_elites.screen_half_dt``), or None."""
    if settings.optimizer.kind != "map-elites" or not settings.map_elites.screen_half_dt:
        return None
    return HalfDtScreen(settings, opt, threads)


class HalfDtScreen:
    """``screen(genomes, fitness) -> (told, episodes)``: the fitness to tell the archive, in
    which a genome that would enter it (``would_enter``) and whose fitness at dt/2 changes by
    more than the convergence criterion's tolerance is +inf (kept out, ranked last by its
    emitter), and the dt/2 episodes simulated. Counts what it did in ``checked`` and
    ``rejected``."""

    def __init__(self, settings, opt, threads):
        from aquaevo.measure.convergence import HALF_DT_TOL, refined, relative_change

        self.opt, self.tol, self.change = opt, HALF_DT_TOL, relative_change
        self.fine, _ = make_evaluator(refined(settings.episode, 2), threads, None)
        self.checked = self.rejected = 0

    def __call__(self, genomes, fitness):
        enter = np.flatnonzero(self.opt.would_enter(fitness))
        told = np.array(fitness, dtype=np.float64)
        if not len(enter):
            return told, 0
        fine = self.fine.evaluate(genomes[enter], reuse=False)
        out = [i for i, f2 in zip(enter, fine.fitness, strict=True)
               if self.change(told[i], f2) > self.tol]
        told[out] = np.inf
        self.checked += len(enter)
        self.rejected += len(out)
        return told, fine.episodes


def final_elite(settings, run_dir, log, opt, evaluator, threads):
    """The end-of-run timestep convergence check of the elite (``aquaevo.measure.convergence``).
    An elite that fails it is replaced by the best of up to ``run.converged_candidates`` other
    genomes that passes (the last generation's, by their fitness there; map-elites: the
    archive's elites, by theirs), written to elite.npz with that fitness; the outcome is
    convergence.json. Returns (the reported elite's check, the warning line or None, the record
    written to convergence.json); (None, the warning, None) when every individual diverged."""
    if opt.best_genome is None:
        warning = ("warning: every individual diverged (scored inf): there is no elite to check "
                   "for timestep convergence")
        log(warning)
        return None, warning, None

    def check(genome):
        episode, body_genome = settings.episode.body_of(genome)  # (its body, if it evolves)
        return timestep_convergence(body_genome, episode, threads=threads)

    def line(c):
        return (f"at dt/2: {c['fitness_half_dt']!r}, at dt/4: {c['fitness_quarter_dt']!r} "
                f"(changes {c['change_half_dt']:.4%}, {c['change_quarter_dt']:.4%}): "
                + ("converged" if c["passed"] else "NOT converged"))

    convergence = check(opt.best_genome)
    log("elite " + line(convergence))
    record = {"elite": {**convergence, "fitness_told": opt.best_fitness,
                        "generation": opt.best_generation},
              "replaced": None, "candidates_checked": 0}
    limit = settings.run.converged_candidates
    if not convergence["passed"] and limit:
        last = settings.run.generations - 1
        for k, (genome, fitness) in enumerate(_candidates(opt, evaluator, limit)):
            c = check(genome)
            record["candidates_checked"] = k + 1
            log(f"candidate {k + 1} (fitness {fitness!r}) " + line(c))
            if c["passed"]:
                record["replaced"] = record["elite"]
                record["elite"] = {**c, "fitness_told": fitness, "generation": last}
                write_elite(run_dir, genome, fitness, last)
                log(f"the elite is now candidate {k + 1}: fitness {fitness!r} (the unconverged "
                    f"best, {opt.best_fitness!r} of generation {opt.best_generation}, is kept in "
                    f"{CONVERGENCE})")
                convergence = c
                break
        if record["replaced"] is None:
            log(f"none of {record['candidates_checked']} candidates converged either")
    if record["replaced"] is not None:
        record["replaced"]["genome"] = opt.best_genome.tolist()
    write_convergence(run_dir, record)
    warning = convergence_warning(convergence)
    if warning:
        log(warning)
    return convergence, warning, record


def _candidates(opt, evaluator, limit):
    """Up to ``limit`` (genome, fitness) other than the elite, best first: the archive's elites
    (map-elites) or the last generation's genomes (the evaluator's reuse cache holds exactly
    them, also after a resume)."""
    if hasattr(opt, "elites"):
        elites = opt.elites()
        genomes, fitness = elites["genomes"], elites["fitness"]
    else:
        cache = evaluator.cache_state()
        genomes, fitness = cache["genomes"], cache["fitness"]
    out = []
    for i in np.argsort(fitness, kind="stable"):
        if len(out) == limit or not np.isfinite(fitness[i]):
            break
        if not np.array_equal(genomes[i], opt.best_genome):
            out.append((np.array(genomes[i], np.float64), float(fitness[i])))
    return out


def body_descriptors(episode, names=("fineness", "bending_share")):
    """``describe(genomes) -> (P, 2)`` of map-elites for an episode whose body evolves (None
    otherwise): each genome's body's descriptors ``names``; a body that cannot be built gets 0,
    0 (its fitness is +inf: it holds no cell of archive.csv)."""
    if not episode.morphology.evolve:
        return None
    from aquaevo.creature.morphology import descriptors

    def describe(genomes: np.ndarray) -> np.ndarray:
        out = np.zeros((len(genomes), 2))
        for i, g in enumerate(genomes):
            try:
                out[i] = descriptors(episode.body_of(g)[0].creature, names)
            except ValueError:
                out[i] = -np.inf
        return np.where(np.isfinite(out), out, 0.0)

    return describe


def creature_warnings(settings: Settings) -> list[str]:
    """``warning:`` lines about the creature: not neutrally buoyant; servos too stiff for the
    timestep (their fastest coupled mode beyond the explicit integrator's stability)."""
    out = []
    line = settings.creature.density_warning(settings.water.density)
    if line:
        out.append(line)
    episode = settings.episode
    if episode.morphology.evolve:  # the template body (each evolved body is checked as it goes)
        episode = dataclasses.replace(episode, morphology=type(episode.morphology)())
    line = servo_stability(build_world(episode, brain=False).model)
    if line:
        out.append(line)
    return out


