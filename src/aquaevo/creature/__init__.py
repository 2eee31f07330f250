"""Creatures, a part a user swaps: ``[creature] kind = "flatfish" | "eel" | "fish" | "shark" |
"ray" | "chain" | "mjcf"``.

Each kind is one module and one frozen dataclass (its ``[creature]`` keys); every one declares
what the world, the brain, the evaluation, the replay, the report and the analysis read (see
``aquaevo.creature.base``). ``creature_from_dict`` builds one from a TOML table, refusing a key
of another kind by name.

A part: imports nothing else of aquaevo (the water, the brain and the task know it, not it them).
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

from aquaevo.creature.base import BodyPlan
from aquaevo.creature.chain import ChainDesign
from aquaevo.creature.eel import EelDesign
from aquaevo.creature.fish import FishDesign
from aquaevo.creature.flatfish import FlatfishDesign, add_flatfish
from aquaevo.creature.mjcf import MjcfCreature
from aquaevo.creature.ray import RayDesign
from aquaevo.creature.shark import SharkDesign

Creature = (FlatfishDesign | EelDesign | FishDesign | SharkDesign | RayDesign | ChainDesign |
            MjcfCreature)
KINDS: dict[str, type] = {c.kind: c for c in (FlatfishDesign, EelDesign, FishDesign, SharkDesign,
                                              RayDesign, ChainDesign, MjcfCreature)}
BUILT_IN = ("flatfish", "eel", "fish", "shark", "ray")


def _keys(cls) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)]


def creature_from_dict(values: dict, coerce, *, base_dir: Path | None = None) -> Creature:
    """A creature from a ``[creature]`` table (``kind`` defaults to flatfish). ``coerce(value,
    annotation, where)`` checks a value's type; a relative ``path`` is taken relative to
    ``base_dir`` (the config file's folder)."""
    values = dict(values)
    kind = values.pop("kind", "flatfish")
    if not isinstance(kind, str) or kind not in KINDS:
        raise ValueError(f"creature.kind must be one of {', '.join(map(repr, KINDS))}, got "
                         f"{kind!r}")
    cls = KINDS[kind]
    known = _keys(cls)
    for key in values:
        if key not in known:
            owners = [k for k, c in KINDS.items() if key in _keys(c)]
            if owners:
                raise ValueError(f"creature.{key} is a key of kind {' / '.join(owners)}, not of "
                                 f"kind {kind}; valid keys for {kind} are: kind, "
                                 f"{', '.join(sorted(known))}")
            raise ValueError(f"unknown config key creature.{key}; valid keys for kind {kind} "
                             f"are: kind, {', '.join(sorted(known))}")
    hints = typing.get_type_hints(cls)
    kwargs = {k: coerce(v, hints[k], f"creature.{k}") for k, v in values.items()}
    if "path" in kwargs and base_dir is not None and not Path(kwargs["path"]).is_absolute():
        kwargs["path"] = str(base_dir / kwargs["path"])
    return cls(**kwargs)


def creature_to_dict(creature: Creature) -> dict:
    out = {"kind": creature.kind}
    for f in dataclasses.fields(creature):
        v = getattr(creature, f.name)
        if v is not None:
            out[f.name] = [list(x) if isinstance(x, tuple) else x for x in v] \
                if isinstance(v, tuple) else v
    return out


def creature_named(name: str) -> Creature:
    """``--creature NAME``: a built-in's defaults, or a path ending in .xml (kind mjcf,
    relative to the current directory)."""
    if name in BUILT_IN or name == ChainDesign.kind:
        return KINDS[name]()
    if name.endswith(".xml"):
        return MjcfCreature(path=name)
    raise ValueError(f"--creature must be one of {', '.join(BUILT_IN)}, chain (the parametric "
                     f"body's defaults) or a path ending in .xml (an MJCF creature), got "
                     f"{name!r}")


__all__ = ["BUILT_IN", "KINDS", "BodyPlan", "ChainDesign", "Creature", "EelDesign", "FishDesign",
           "FlatfishDesign", "MjcfCreature", "RayDesign", "SharkDesign", "add_flatfish",
           "creature_from_dict", "creature_named", "creature_to_dict"]
