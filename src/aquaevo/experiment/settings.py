"""All of a run's settings in one frozen tree, read from and written to TOML.

Sections (each a frozen dataclass with its own validation): ``water``, ``physics``, ``creature``,
``brain``, ``task``, ``optimizer`` (its ``kind``), ``ga``, ``cmaes`` (both CMA kinds),
``nevergrad``, ``run``. An unknown section or key, or a value of the wrong type, is
refused with one message naming it and saying what would be valid.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from aquaevo.brain.config import BrainConfig
from aquaevo.creature import Creature, FlatfishDesign, creature_from_dict, creature_to_dict
from aquaevo.creature.morphology import MorphologySettings
from aquaevo.optim.base import OptimizerSettings
from aquaevo.optim.cmaes import CMAESSettings, check_size
from aquaevo.optim.factory import optimizer_label as label
from aquaevo.optim.ga import GASettings
from aquaevo.optim.mapelites import MapElitesSettings
from aquaevo.optim.ng import NevergradSettings
from aquaevo.physics import PhysicsSettings
from aquaevo.task.world import EpisodeSettings, TaskSettings
from aquaevo.water.config import WaterConfig


@dataclass(frozen=True)
class RunOptions:
    seed: int = field(default=0, metadata={
        "unit": "-", "valid": ">= 0",
        "doc": "seeds the optimizer's random generator (and the training lights')"})
    generations: int = field(default=500, metadata={
        "unit": "-", "valid": ">= 1", "doc": "generations evaluated (one history row each)"})
    converged_candidates: int = field(default=16, metadata={
        "unit": "-", "valid": ">= 0",
        "doc": "when the elite fails the timestep convergence criterion at the end of the run, "
               "the best of up to this many other genomes (the last generation's; map-elites: "
               "the archive's elites) that passes it becomes the elite (convergence.json says "
               "which); 0: the elite is kept, with a warning. A run whose elite passes is not "
               "touched"})

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"run.seed must be an integer >= 0, got {self.seed!r}")
        if isinstance(self.generations, bool) or not isinstance(self.generations, int) \
                or self.generations < 1:
            raise ValueError(f"run.generations must be an integer >= 1, got "
                             f"{self.generations!r}")
        if isinstance(self.converged_candidates, bool) or \
                not isinstance(self.converged_candidates, int) or self.converged_candidates < 0:
            raise ValueError(f"run.converged_candidates must be an integer >= 0 (0: keep an "
                             f"elite that fails the convergence check), got "
                             f"{self.converged_candidates!r}")


@dataclass(frozen=True)
class Settings:
    """Everything a run's result depends on (threads are not: results do not depend on them)."""

    water: WaterConfig = field(default_factory=WaterConfig)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)
    creature: Creature = field(default_factory=FlatfishDesign)
    brain: BrainConfig = field(default_factory=BrainConfig)
    task: TaskSettings = field(default_factory=TaskSettings)
    morphology: MorphologySettings = field(default_factory=MorphologySettings)
    optimizer: OptimizerSettings = field(default_factory=OptimizerSettings)
    ga: GASettings = field(default_factory=GASettings)
    cmaes: CMAESSettings = field(default_factory=CMAESSettings)
    nevergrad: NevergradSettings = field(default_factory=NevergradSettings)
    map_elites: MapElitesSettings = field(default_factory=MapElitesSettings)
    run: RunOptions = field(default_factory=RunOptions)

    def __post_init__(self) -> None:
        episode = self.episode  # checks what involves several sections, e.g. lights
        check_size(self.optimizer.kind, episode.genome_size)
        if self.optimizer.kind == "map-elites" and not episode.morphology.evolve:
            raise ValueError("optimizer.kind = map-elites maps body plans: it needs [morphology] "
                             "evolve = true (and [creature] kind = \"chain\")")
        if self.optimizer.kind == "nevergrad":
            self.nevergrad.check()

    @property
    def population(self) -> int | None:
        """The chosen optimizer's population setting (None: the library's default)."""
        return getattr(self, self.optimizer.section).population

    @property
    def episode(self) -> EpisodeSettings:
        return EpisodeSettings(self.water, self.physics, self.creature, self.brain, self.task,
                               self.morphology)


def _type_name(tp) -> str:
    return {int: "an integer", float: "a number", bool: "true or false", str: "a string"}.get(
        tp, str(tp))


def _coerce(value: Any, tp, where: str) -> Any:
    """Check a TOML value against a field's annotation; lists become tuples."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(tp)
        if value is None and type(None) in options:
            return None
        errors = []
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(value, option, where)
            except ValueError as err:
                errors.append(str(err))
        raise ValueError(errors[0])
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"{where} must be a list, got {value!r}")
        args = typing.get_args(tp)
        inner = args[0] if args else Any
        return tuple(_coerce(v, inner, f"{where}[{i}]") for i, v in enumerate(value))
    if tp is Any:
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where} must be a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where} must be an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ValueError(f"{where} must be a string, got {value!r}")
        return value
    return value


def _build(cls, values: dict, where: str):
    if not isinstance(values, dict):
        raise ValueError(f"[{where}] must be a table of keys, got {values!r}")
    hints = typing.get_type_hints(cls)
    known = {f.name for f in fields(cls)}
    for key in values:
        if key not in known:
            raise ValueError(f"unknown config key {where}.{key}; valid keys in [{where}] are: "
                             f"{', '.join(sorted(known))}")
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}") for k, v in values.items()}
    return cls(**kwargs)


def settings_from_dict(doc: dict, *, base_dir: Path | None = None) -> Settings:
    """Settings from a parsed TOML document (missing keys take the paper's defaults); a
    creature's relative ``path`` is relative to ``base_dir`` (the config file's folder)."""
    doc = {k: v for k, v in doc.items() if k != "versions"}
    sections = {f.name: f for f in fields(Settings)}
    for name in doc:
        if name not in sections:
            raise ValueError(f"unknown config section [{name}]; valid sections are: "
                             f"{', '.join(sections)}")
    hints = typing.get_type_hints(Settings)
    built = {}
    for name in doc:
        if name == "creature":
            if not isinstance(doc[name], dict):
                raise ValueError(f"[creature] must be a table of keys, got {doc[name]!r}")
            built[name] = creature_from_dict(doc[name], _coerce, base_dir=base_dir)
        else:
            built[name] = _build(hints[name], doc[name], name)
    return Settings(**built)


def load_settings(path: str | Path, *, legacy: dict | None = None) -> Settings:
    """Settings of a TOML file; ``legacy`` maps (section, key) to the value a key takes when a
    file that has that section lacks it (a run directory's config written before the key), or
    (section, key, kind) to the value it takes there only where the section's ``kind`` is that
    one (a creature's key: another kind has no such key)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ValueError(f"cannot read config file {path}: {err.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"config file {path} is not valid TOML: {err}") from None
    for (section, key, *kind), value in (legacy or {}).items():
        part = doc.get(section)
        if isinstance(part, dict) and key not in part and (not kind or part.get("kind") == kind[0]):
            part[key] = value
    try:
        return settings_from_dict(doc, base_dir=path.parent)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def _plain(value):
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def settings_to_dict(settings: Settings) -> dict:
    """The fully resolved settings as TOML-able tables (None values are left out)."""
    out = {}
    for f in fields(settings):
        section = getattr(settings, f.name)
        out[f.name] = creature_to_dict(section) if f.name == "creature" else {
            k: _plain(v) for k, v in dataclasses.asdict(section).items() if v is not None}
    return out


def optimizer_label(settings: Settings) -> str:
    """The run's optimizer in words, e.g. ``ga``, ``sep-cmaes``, ``nevergrad DE``."""
    return label(settings.optimizer.kind, settings.nevergrad.optimizer)


def replace_settings(settings: Settings, **changes: dict) -> Settings:
    """A copy with some fields of some sections changed, e.g. ``ga={"population": 8}``."""
    return dataclasses.replace(settings, **{
        name: dataclasses.replace(getattr(settings, name), **values)
        for name, values in changes.items() if values})


# what ``aquaevo evolve``'s run flags and ``aquaevo.evolve``'s keywords may change
OVERRIDES = ("seed", "generations", "optimizer", "population", "steps", "creature")


def with_overrides(base: Settings, **overrides) -> Settings:
    """``base`` with the run flags applied (``OVERRIDES``; None leaves a setting as it is):
    ``seed`` (run.seed), ``generations`` (run.generations), ``optimizer`` (optimizer.kind),
    ``population`` (the chosen optimizer's population), ``steps`` (task.steps) and
    ``creature`` (a built-in's name or an MJCF file's path: it wins over ``[creature]``,
    whose other keys stay when it names the same kind). A bad name or value raises one
    ValueError naming it and saying what would be valid."""
    from aquaevo.creature import creature_named
    from aquaevo.optim.base import KINDS, SECTION

    unknown = sorted(set(overrides) - set(OVERRIDES))
    if unknown:
        raise ValueError(f"unknown setting {unknown[0]!r}; the run's overrides are: "
                         f"{', '.join(OVERRIDES)} (a config file sets the rest)")
    given = {k: v for k, v in overrides.items() if v is not None}
    for name in ("seed", "generations", "population", "steps"):
        value = given.get(name)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise ValueError(f"{name} must be a whole number, got {value!r}")
    for name in ("optimizer", "creature"):
        if name in given and not isinstance(given[name], str | Path):
            raise ValueError(f"{name} must be a name (a string), got {given[name]!r}")
    if "optimizer" in given and given["optimizer"] not in KINDS:
        raise ValueError(f"optimizer must be one of {', '.join(KINDS)}, got "
                         f"{given['optimizer']!r}")
    settings = base
    if "creature" in given:
        chosen = creature_named(str(given["creature"]))
        if chosen.kind != base.creature.kind:
            settings = dataclasses.replace(settings, creature=chosen)
        elif chosen.kind == "mjcf":
            settings = dataclasses.replace(settings, creature=dataclasses.replace(
                base.creature, path=chosen.path, sha256=None))
    changes: dict[str, dict] = {"run": {}, "task": {}, "optimizer": {}}
    for name, (section, key) in {"seed": ("run", "seed"), "generations": ("run", "generations"),
                                 "optimizer": ("optimizer", "kind"),
                                 "steps": ("task", "steps")}.items():
        if name in given:
            changes[section][key] = given[name]
    if "population" in given:
        section = SECTION[given.get("optimizer", settings.optimizer.kind)]
        changes[section] = {"population": given["population"]}
    return replace_settings(settings, **changes)
