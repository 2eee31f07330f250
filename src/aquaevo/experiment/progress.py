"""The progress of a long run: a bar with the generation, the evaluations, the best and mean
fitness, elapsed and remaining time (tqdm on a terminal, plain lines otherwise)."""

from __future__ import annotations

import sys
import time

import numpy as np


class Progress:
    """A tqdm bar on a terminal; plain lines otherwise."""

    def __init__(self, total: int, done: int, enabled: bool, label: str = "evolve") -> None:
        self.total, self.enabled, self.label = total, enabled, label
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
            self.bar.set_postfix_str(f"evals {evaluations} best {best:.1f} mean {mean:.1f}",
                                     refresh=False)
            self.bar.update(1)
        elif self.enabled:
            done = g + 1 - self.start_done
            elapsed = time.perf_counter() - self.start
            remaining = elapsed / done * (self.total - g - 1)
            print(f"{self.label}: generation {g + 1}/{self.total}  evaluations {evaluations}  "
                  f"best {best:.2f}  mean {mean:.2f}  elapsed {elapsed:.1f} s  "
                  f"remaining {remaining:.0f} s", flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
