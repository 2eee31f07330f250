"""The table and figure of studies/optimizers/README.md, from the runs of
studies/optimizers/optimizers.sh
(DIR/<name>-seed<S>/): best fitness so far against evaluations (episodes simulated), the
evaluations each optimizer needs to reach the GA's median final fitness and each seed's GA final
fitness, final fitness, the elites' fitness at dt/2 and dt/4 (the convergence criterion) and
wall
time.
Usage: python studies/optimizers/optimizers_summary.py runs/optimizers [--figure PATH] [--json
       PATH]"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))
from aquaevo.experiment.rundir import load_elite, read_history, saved_settings  # noqa: E402
from aquaevo.experiment.settings import optimizer_label
from aquaevo.measure.convergence import timestep_convergence  # noqa: E402


def best_so_far(history: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(evaluations, best fitness so far) after each generation."""
    return history[:, 6], np.minimum.accumulate(history[:, 1])


def evaluations_to_reach(history: np.ndarray, target: float) -> int | None:
    evals, best = best_so_far(history)
    hit = np.flatnonzero(best <= target)
    return int(evals[hit[0]]) if len(hit) else None


def load(study: Path) -> dict:
    runs: dict[str, dict[int, dict]] = {}
    for run in sorted(study.glob("*-seed*")):
        if not (run / "history.csv").exists():
            continue
        name, seed = run.name.rsplit("-seed", 1)
        settings = saved_settings(run)
        history = read_history(run)
        if len(history) < settings.run.generations:
            print(f"note: {run.name} is unfinished ({len(history)} of "
                  f"{settings.run.generations} generations)", file=sys.stderr)
        cache = run / "convergence.json"
        if cache.exists() and cache.stat().st_mtime >= (run / "elite.npz").stat().st_mtime:
            conv = json.loads(cache.read_text())
        else:
            genome, _ = load_elite(run, settings.episode.layout.size)
            conv = timestep_convergence(genome, settings.episode)
            cache.write_text(json.dumps(conv))
        runs.setdefault(name, {})[int(seed)] = {
            "history": history, "label": optimizer_label(settings), "convergence": conv,
            "population": settings.population, "generations": len(history)}
    return runs


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    parser.add_argument("--figure", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    runs = load(args.study)
    ga = runs["ga"]
    ga_final = {s: float(r["history"][:, 1].min()) for s, r in ga.items()}
    ga_budget = {s: int(r["history"][-1, 6]) for s, r in ga.items()}
    target = float(np.median(list(ga_final.values())))
    print(f"GA median final fitness {target:.2f} over seeds {sorted(ga_final)}; GA budget "
          f"{sorted(set(ga_budget.values()))} evaluations\n")
    head = ["optimizer", "evaluations to the GA's median final (median; per seed)",
            "evaluations to that seed's GA final (per seed)", "within 1/4 of the GA's budget",
            "final fitness (median; range)", "dt/2 change (max %)", "dt/4 change (max %)",
            "converged", "wall time (median s)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    out = {"ga_median_final": target, "ga_final": ga_final, "optimizers": {}}
    for name, seeds in runs.items():
        to_median = {s: evaluations_to_reach(r["history"], target) for s, r in seeds.items()}
        to_own = {s: evaluations_to_reach(r["history"], ga_final[s])
                  for s, r in seeds.items() if s in ga_final}
        quarter = [s for s, e in to_own.items() if e is not None and e <= ga_budget[s] / 4]
        finals = [float(r["history"][:, 1].min()) for r in seeds.values()]
        half = [100 * r["convergence"]["change_half_dt"] for r in seeds.values()]
        quart = [100 * r["convergence"]["change_quarter_dt"] for r in seeds.values()]
        passed = sum(r["convergence"]["passed"] for r in seeds.values())
        wall = [float(r["history"][-1, 5]) for r in seeds.values()]
        reached = [e for e in to_median.values() if e is not None]

        def per_seed(d):
            return ", ".join(f"{s}: {'-' if e is None else e}" for s, e in sorted(d.items()))

        label = next(iter(seeds.values()))["label"]
        med = (f"{int(np.median(reached))}" if len(reached) == len(to_median) else
               f"{len(reached)}/{len(to_median)} reach it")
        print(f"| {name} ({label}) | {med}; {per_seed(to_median)} | {per_seed(to_own)} | "
              f"{len(quarter)}/{len(to_own)} | {np.median(finals):.1f}; {min(finals):.1f}-"
              f"{max(finals):.1f} | {max(half):.2f} | {max(quart):.2f} | "
              f"{passed}/{len(seeds)} | {np.median(wall):.0f} |")
        out["optimizers"][name] = {
            "label": label, "to_ga_median": to_median, "to_own_ga_final": to_own,
            "within_quarter": quarter, "final": dict(zip(seeds, finals, strict=True)),
            "change_half_dt_pct": half, "change_quarter_dt_pct": quart,
            "converged": passed, "wall_s": wall}
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7.2, 4.2), dpi=120)
        colors = dict(zip(runs, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
        for name, seeds in runs.items():
            for i, (_, r) in enumerate(sorted(seeds.items())):
                e, b = best_so_far(r["history"])
                ax.plot(e, b, color=colors[name], lw=1.1, alpha=0.8,
                        label=(name if name == r["label"] else f"{name} ({r['label']})")
                        if i == 0 else None)
        budget = max(ga_budget.values())
        ax.axhline(target, color="k", lw=0.8, ls="--", label="GA median final")
        ax.axvline(budget / 4, color="0.5", lw=0.8, ls=":", label="1/4 of the GA's budget")
        ax.set_xlabel("evaluations (episodes simulated)")
        ax.set_ylabel("best fitness so far, eq. (4) (lower is better)")
        ax.set_xlim(0, budget * 1.02)
        lo = min(float(r["history"][:, 1].min()) for s in runs.values() for r in s.values())
        ax.set_ylim(lo - 200, target + 2500)
        ax.grid(alpha=0.3)
        ax.legend(frameon=False, fontsize=8)
        ax.set_title("the paper's task (flatfish, one light), seeds 0-4", fontsize=10)
        fig.tight_layout()
        fig.savefig(args.figure)


if __name__ == "__main__":
    main()
