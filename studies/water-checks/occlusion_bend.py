"""What occlusion decided at rest misses when the body bends (docs/explanation/water.md,
"Occlusion").

The plugin finds the covered parts of faces once, at the rest pose. Here covers are found again
at bent poses (every hinge at a fraction of its limit, alternating sides; neighbouring segments
cover each other only, so a turn, all one way, gives the same) and compared face by face with
the rest pose's: the covered area that differs, as a fraction of the area covered at rest and of
the body's whole box surface. With two tolerances: the plugin's (covered only where the face
touches the other box within 2 um: a strict per-step occlusion) and 5 mm (a wedge of water
thinner than that between two segments taken as no flow). Prints a markdown table; with --json
PATH also writes it.
Usage: python studies/water-checks/occlusion_bend.py [--creatures flatfish,eel,fish]
"""

from __future__ import annotations

import argparse
import itertools
import json

import mujoco

from aquaevo.creature import creature_named
from aquaevo.task.world import EpisodeSettings, build_world
from aquaevo.water import WaterConfig
from aquaevo.water.reference import face_covers, polygon_moments

WATER = WaterConfig(occlusion=True)


def covered_area(model, covers) -> dict:
    return {key: sum(s * polygon_moments(p)[(0, 0)] for s, p in parts)
            for key, parts in covers.items()}


def box_surface(model) -> float:
    boxes = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
             and model.geom_bodyid[g] != 0]
    return float(sum(8 * (s[0] * s[1] + s[1] * s[2] + s[0] * s[2])
                     for s in model.geom_size[boxes]))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--creatures", default="flatfish,eel,fish")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    print("| creature | pose | covered at rest (m^2) | differs when bent (m^2) | of covered | "
          "of surface |")
    print("|---|---|---|---|---|---|")
    for name in args.creatures.split(","):
        settings = EpisodeSettings(creature=creature_named(name), water=WATER)
        model = build_world(settings, brain=False).model
        hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        for gap, fraction in itertools.product((1e-6, 5e-3), (0.25, 0.5, 1.0)):
            rest = covered_area(model, face_covers(model, WATER, gap=gap))
            total = sum(rest.values())
            for pose in ("wave",):
                qpos = model.qpos0.copy()
                for i, j in enumerate(hinges):
                    sign = (-1) ** i if pose == "wave" else 1
                    qpos[model.jnt_qposadr[j]] = sign * fraction * model.jnt_range[j, 1]
                bent = covered_area(model, face_covers(model, WATER, qpos, gap))
                diff = sum(abs(bent.get(k, 0.0) - rest.get(k, 0.0)) for k in set(bent) | set(rest))
                row = {"creature": name, "gap_m": gap,
                       "pose": f"{pose} at {fraction:.2f} of the limits",
                       "covered_rest_m2": total, "differs_m2": diff,
                       "of_covered": diff / total, "of_surface": diff / box_surface(model)}
                rows.append(row)
                print(f"| {name} | {row['pose']}, gap {gap * 1000:g} mm | {total:.5f} | "
                      f"{diff:.5f} | {row['of_covered']:.1%} | {row['of_surface']:.2%} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
