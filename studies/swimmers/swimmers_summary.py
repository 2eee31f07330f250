"""The table of studies/swimmers/README.md: every body plan's elites (one row per run, then the
median per
creature), from ``aquaevo analyze --json`` saved as DIR/<kind>-seed<S>/analysis.json.
Usage: python studies/swimmers/swimmers_summary.py runs/swimmers"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

COLUMNS = [  # (header, key or function of the analysis, format)
    ("ratio", lambda a: a["fitness"] / a["motionless_fitness"], ".3f"),
    ("dt/2 (%)", lambda a: 100 * (a["fitness_half_dt"] / a["fitness"] - 1), "+.2f"),
    ("dt/4 (%)", lambda a: 100 * (a["fitness_quarter_dt"] / a["fitness"] - 1), "+.2f"),
    ("closest (m)", "min_distance_m", ".2f"),
    ("L (m)", "body_length_m", ".2f"),
    ("U (L/s)", "body_lengths_per_s", ".3f"),
    ("f (Hz)", "beat_frequency_hz", ".2f"),
    ("A (m)", "tail_amplitude_m", ".3f"),
    ("St", "strouhal", ".2f"),
    ("slip", "slip_ratio", ".2f"),
    ("CoT (J/(kg m))", "cost_of_transport", ".2f"),
]


def value(a: dict, key):
    v = key(a) if callable(key) else a[key]
    return None if v is None else float(v)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("study", type=Path)
    args = parser.parse_args()
    runs = sorted(p for p in args.study.glob("*-seed*") if (p / "analysis.json").exists())
    by_kind: dict[str, list] = {}
    for run in runs:
        kind, seed = run.name.rsplit("-seed", 1)
        by_kind.setdefault(kind, []).append((int(seed), json.loads((run / "analysis.json")
                                                                    .read_text())))
    head = ["creature", "seed", *[c[0] for c in COLUMNS], "converged", "reached 0.5 m", "wave"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))

    def fmt(v, f):
        return "-" if v is None else format(v, f)

    for kind, rows in by_kind.items():
        for seed, a in sorted(rows):
            cells = [fmt(value(a, k), f) for _, k, f in COLUMNS]
            print(f"| {kind} | {seed} | " + " | ".join(cells) + f" | "
                  f"{'yes' if a['timestep_converged'] else 'NO'} | "
                  f"{'yes' if a['min_distance_m'] <= 0.5 else 'no'} | "
                  f"{a['wave']['direction']} |")
        med = []
        for _, k, f in COLUMNS:
            vals = [v for _, a in rows if (v := value(a, k)) is not None]
            med.append(fmt(float(np.median(vals)) if vals else None, f))
        conv = sum(a["timestep_converged"] for _, a in rows)
        reached = [s for s, a in sorted(rows) if a["min_distance_m"] <= 0.5]
        print(f"| **{kind}** | median | " + " | ".join(med) + f" | {conv}/{len(rows)} | "
              f"{len(reached)}/{len(rows)} (seeds {', '.join(map(str, reached)) or 'none'}) | |")


if __name__ == "__main__":
    main()
