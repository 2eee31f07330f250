"""The generated reference pages (docs/_ext/aquaevo_reference.py) are complete: every config key
has its meaning and unit in its field's metadata and is listed, every command and flag is
listed. A new key without metadata, or a new flag, fails here before it reaches the docs."""

import dataclasses
import importlib.util
import sys
import typing
from pathlib import Path

import pytest

from aquaevo.cli import build_parser
from aquaevo.creature import KINDS
from aquaevo.experiment.settings import Settings, settings_to_dict

ROOT = Path(__file__).resolve().parents[1]
METADATA_KEYS = {"doc", "unit", "valid"}


def _generator():
    spec = importlib.util.spec_from_file_location(
        "aquaevo_reference", ROOT / "docs" / "_ext" / "aquaevo_reference.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # (its dataclass needs its module registered)
    spec.loader.exec_module(module)
    return module


reference = _generator()


def _section_classes() -> list[tuple[str, type]]:
    """(section or creature.<kind>, dataclass) of every config section."""
    hints = typing.get_type_hints(Settings)
    out = []
    for f in dataclasses.fields(Settings):
        if f.name == "creature":
            out += [(f"creature.{kind}", cls) for kind, cls in KINDS.items()]
        else:
            out.append((f.name, hints[f.name]))
    return out


SECTIONS = _section_classes()


@pytest.mark.parametrize(("section", "cls"), SECTIONS, ids=[s for s, _ in SECTIONS])
def test_every_field_of_every_section_has_a_doc_and_a_unit(section, cls):
    assert dataclasses.fields(cls)
    for f in dataclasses.fields(cls):
        meta = f.metadata
        where = f"{section}.{f.name}"
        assert set(meta) <= METADATA_KEYS, f"{where}: unknown metadata {set(meta) - METADATA_KEYS}"
        assert isinstance(meta.get("doc"), str) and meta["doc"].strip(), f"{where} has no doc"
        assert isinstance(meta.get("unit"), str) and meta["unit"].strip(), \
            f"{where} has no unit (\"-\" for none)"
        assert meta["doc"] == meta["doc"].strip() and "  " not in meta["doc"], where
        if "valid" in meta:
            assert isinstance(meta["valid"], str) and meta["valid"].strip(), where


def test_the_config_page_lists_every_key_of_the_settings_with_its_default():
    text = reference.config_markdown()
    settings = Settings()
    for f in dataclasses.fields(settings):
        section = getattr(settings, f.name)
        label = f"creature.{section.kind}" if f.name == "creature" else f.name
        assert f"## `[{f.name}]`" in text
        for key in dataclasses.fields(section):
            entry = f"````{{confval}} {label}.{key.name}\n"
            assert entry in text, f"{label}.{key.name} is missing from the config page"
            default = reference.toml_value(getattr(section, key.name))
            assert text.split(entry)[1].split("\n")[1] == f":default: '`{default}`'", \
                f"{label}.{key.name}: the page's default is not the setting's"
    # what a run directory's config.toml holds is all on the page
    for name, table in settings_to_dict(settings).items():
        prefix = f"creature.{table['kind']}" if name == "creature" else name
        for key in table:
            assert (f"{{confval}} {prefix}.{key}\n" in text
                    or (name, key) == ("creature", "kind") and "{confval} creature.kind\n" in text)


def test_every_creature_kind_has_its_own_heading_and_keys():
    text = reference.config_markdown()
    for kind, cls in KINDS.items():
        assert f'### `kind = "{kind}"`' in text
        for f in dataclasses.fields(cls):
            assert f"{{confval}} creature.{kind}.{f.name}\n" in text


def test_a_field_without_metadata_is_refused_by_name():
    @dataclasses.dataclass(frozen=True)
    class Bare:
        width: float = 1.0

    with pytest.raises(ValueError, match=r"bare\.width.*no doc or unit"):
        reference.keys_of(Bare, "bare")


def test_the_cli_page_lists_every_command_and_flag():
    import argparse

    text = reference.cli_markdown()
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert commands.choices
    for name, sub in commands.choices.items():
        assert f"```{{program}} aquaevo {name}\n" in text, f"aquaevo {name} is missing"
        body = text.split(f"```{{program}} aquaevo {name}\n")[1].split("{program}")[0]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings or [action.metavar or action.dest]:
                assert f"```{{option}} {flag}" in body or f", {flag}" in body, \
                    f"aquaevo {name} {flag} is missing"


@pytest.mark.parametrize(("value", "toml"), [
    (None, "unset"), (True, "true"), (0.5, "0.5"), (3, "3"), ("rk4", '"rk4"'),
    ((), "[]"), (((0.3, 0.04), (1.0, 2.0)), "[[0.3, 0.04], [1.0, 2.0]]")])
def test_defaults_are_written_as_toml_writes_them(value, toml):
    assert reference.toml_value(value) == toml


def test_a_flag_help_links_the_config_keys_it_names():
    text = reference.linked("run.seed (default 0); map_elites.population_x, not xrun.seed",
                            {"run.seed", "map_elites.population"})
    assert text == "{confval}`run.seed` (default 0); map\\_elites.population\\_x, not xrun.seed"
