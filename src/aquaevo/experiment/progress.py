"""The progress of a long run: a bar with the generation, the evaluations, the best and mean
fitness (lower is better, with its unit), elapsed and remaining time (tqdm on a terminal, plain
lines otherwise)."""

from __future__ import annotations

import sys
import time

import numpy as np


def fitness_unit(task) -> str:
    """The unit of a task's fitness: eq. (4) sums the eyes' distances to the light over the
    control steps (m); over several lights each light's is divided by a motionless body's
    (a ratio: 1 is motionless)."""
    return "x motionless" if task.multi_light else "m"


class Progress:
    """A tqdm bar on a terminal; plain lines otherwise. ``unit``: the fitness's."""

    def __init__(self, total: int, done: int, enabled: bool, label: str = "evolve",
                 unit: str = "m") -> None:
        self.total, self.enabled, self.label, self.unit = total, enabled, label, unit
        self.bar = None
        self.start, self.start_done = time.perf_counter(), done
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, unit="gen", dynamic_ncols=True,
                            desc=label)

    def update(self, row: np.ndarray, best: float) -> None:
        """After generation row[0]; ``best`` is the best so far (the row's is the generation's)."""
        g, mean, evaluations = int(row[0]), row[2], int(row[6])
        if self.bar is not None:
            self.bar.set_postfix_str(f"evals {evaluations} best {best:.4g} mean {mean:.4g} "
                                     f"{self.unit} (lower is better)", refresh=False)
            self.bar.update(1)
        elif self.enabled:
            done = g + 1 - self.start_done
            elapsed = time.perf_counter() - self.start
            remaining = elapsed / done * (self.total - g - 1)
            print(f"{self.label}: generation {g + 1}/{self.total}  evaluations {evaluations}  "
                  f"fitness best {best:.2f}  mean {mean:.2f} {self.unit} (lower is better)  "
                  f"elapsed {elapsed:.1f} s  remaining {remaining:.0f} s", flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
