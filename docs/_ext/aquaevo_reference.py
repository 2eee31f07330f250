"""The generated reference pages: every command and flag of ``aquaevo`` (from
``aquaevo.cli.build_parser()``) and every config section and key (from the settings' frozen
dataclasses and their fields' metadata).

``cli_markdown()`` and ``config_markdown()`` return MyST Markdown and import no Sphinx, so that
the tests can check them; ``setup(app)`` is the Sphinx extension, whose directives
``aquaevo-cli`` and ``aquaevo-config`` put that Markdown where they stand. A config key is a
``confval`` object (``{confval}`water.density``` links to it), a flag an ``option`` of its
``program`` (``{option}`aquaevo evolve --seed```); a flag's help links the keys it names.

A settings field's metadata: ``doc`` (what it is), ``unit`` (SI, or ``-`` for none) and,
optionally, ``valid`` (the values its validation accepts, when its type alone does not say).
A field without ``doc`` or ``unit`` is refused with one error naming it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import sys
import types
import typing

# the section intros that neither the section's class nor its module says in a line
INTROS = {
    "physics": "The control step, its physics substeps and the integrator, shared by every "
               "simulation.",
    "creature": "The body: ``kind`` chooses one of the kinds below, each with its own keys "
                "(a key of another kind is refused by name); [the creatures](creatures.md) "
                "describes them.",
    "task": "The world (y up, the bottom at y = 0), the light, the episode and the training "
            "lights. Fitness, eq. (4), minimised: the sum over control steps t = 0..steps and "
            "over the two eyes of the distance to the light, in m.",
    "morphology": "Whether the body evolves with its brain.",
    "optimizer": "Which optimizer evolves the genomes; its settings are its own section.",
    "ga": "The paper's genetic algorithm (``optimizer.kind = \"ga\"``, table 2).",
    "cmaes": "CMA-ES and sep-CMA-ES through pycma (``optimizer.kind = \"cmaes\"`` or "
             "``\"sep-cmaes\"``).",
    "nevergrad": "Any optimizer of nevergrad's registry (``optimizer.kind = \"nevergrad\"``).",
    "map_elites": "MAP-Elites through pyribs, a map of body plans (``optimizer.kind = "
                  "\"map-elites\"``, with ``[morphology] evolve = true``).",
    "run": "The seed, the length of the run and what happens to an elite that fails the "
           "timestep convergence criterion.",
}
_PUNCTUATION = set("\\`*_[]{}<>#+!|$~")


def escape(text: str) -> str:
    """Plain text as MyST Markdown that shows it as it is."""
    return "".join(f"\\{c}" if c in _PUNCTUATION else c for c in text)


# ---- config ------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Key:
    """One config key as the reference lists it."""

    section: str
    name: str
    type: str
    default: str  # TOML, or "unset"
    unit: str
    valid: str
    doc: str


def toml_value(value) -> str:
    """A default as TOML writes it (None: unset, a key left out of the file)."""
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def type_text(tp) -> str:
    """A field's annotation in words, e.g. ``list of 3 numbers``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(tp) if a is not type(None)]
        text = " or ".join(type_text(a) for a in options)
        return f"{text}, or unset" if len(options) < len(typing.get_args(tp)) else text
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {_plural(args[0])}"
        if len(set(args)) == 1:
            return f"list of {len(args)} {_plural(args[0])}"
        return "list of " + ", ".join(type_text(a) for a in args)
    return {float: "number", int: "integer", bool: "true or false", str: "string"}.get(
        tp, getattr(tp, "__name__", str(tp)))


def _plural(tp) -> str:
    if typing.get_origin(tp) is tuple:
        return f"[{', '.join(type_text(a) for a in typing.get_args(tp))}]"
    return {float: "numbers", int: "integers", bool: "booleans", str: "strings"}.get(
        tp, type_text(tp))


def keys_of(cls, section: str) -> list[Key]:
    """Every field of a settings dataclass as a Key; ValueError names a field without its
    ``doc`` or ``unit`` metadata."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        meta = f.metadata
        missing = [k for k in ("doc", "unit") if not meta.get(k)]
        if missing:
            raise ValueError(f"{cls.__module__}.{cls.__qualname__}.{f.name} ({section}.{f.name}) "
                             f"has no {' or '.join(missing)} in its field metadata: give it "
                             f"field(default=..., metadata={{\"unit\": ..., \"doc\": ...}})")
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            raise ValueError(f"{section}.{f.name} has no default")
        out.append(Key(section, f.name, type_text(hints[f.name]), toml_value(default),
                       meta["unit"], meta.get("valid", ""), meta["doc"]))
    return out


def sections() -> list[tuple[str, list[tuple[str, type]]]]:
    """(section, [(creature kind or "", dataclass)]) in the order of ``Settings``'s fields."""
    from aquaevo.creature import KINDS
    from aquaevo.experiment.settings import Settings

    hints = typing.get_type_hints(Settings)
    out = []
    for f in dataclasses.fields(Settings):
        if f.name == "creature":
            out.append((f.name, list(KINDS.items())))
        else:
            out.append((f.name, [("", hints[f.name])]))
    return out


def all_keys() -> list[Key]:
    """Every key of every section (a creature's under ``creature.<kind>``)."""
    return [k for name, classes in sections() for kind, cls in classes
            for k in keys_of(cls, f"{name}.{kind}" if kind else name)]


def section_labels() -> dict[str, str]:
    """The config page's label of each section's (and creature kind's) class, by its full
    name: what a ``py:class`` reference to a settings class links to."""
    out = {}
    for name, classes in sections():
        for kind, cls in classes:
            label = f"config-creature-{kind}" if kind else f"config-{name.replace('_', '-')}"
            out[f"{cls.__module__}.{cls.__qualname__}"] = label
    return out


def _intro(name: str, cls) -> str:
    if name in INTROS:
        return INTROS[name]
    doc = (cls.__doc__ or "").strip()
    if doc and not doc.startswith(cls.__name__ + "("):  # (not dataclass's generated one)
        return " ".join(doc.split("\n\n")[0].split())
    return ""


def _rst_literals(text: str) -> str:
    """A docstring's ``literal`` as Markdown's `literal`."""
    return text.replace("``", "`")


def _option(name: str, value: str) -> str:
    """A directive option, quoted (MyST reads options as YAML)."""
    return f":{name}: '" + value.replace("'", "''") + "'"


def _confval(key: Key, label: str) -> list[str]:
    lines = [f"````{{confval}} {label}", _option("type", key.type),
             _option("default", f"`{key.default}`"), _option("unit", key.unit)]
    if key.valid:
        lines.append(_option("valid", key.valid))
    return lines + ["", escape(key.doc), "````", ""]


def config_markdown() -> str:
    """The config reference: a heading per section (a creature kind's under
    ``[creature]``) and a ``confval`` per key, with its type, default, unit, valid values and
    meaning."""
    from aquaevo.creature import KINDS

    out = []
    for name, classes in sections():
        cls = classes[0][1]
        out += [f"(config-{name.replace('_', '-')})=", f"## `[{name}]`", ""]
        intro = _intro(name, cls)
        if intro:
            out += [_rst_literals(intro), ""]
        if name == "creature":
            kinds = ", ".join(f'"{k}"' for k in KINDS)
            out += _confval(Key(name, "kind", "string", '"flatfish"', "-", f"one of {kinds}",
                                "the creature's kind; the keys below are those of this kind"),
                            "creature.kind")
            for kind, kcls in classes:
                out += [f"(config-creature-{kind})=", f"### `kind = \"{kind}\"`", ""]
                doc = " ".join((sys.modules[kcls.__module__].__doc__ or "").split())
                first = re.match(r"(.*?\.)(\s|$)", doc)
                if first:
                    out += [_rst_literals(first.group(1)), ""]
                for key in keys_of(kcls, f"creature.{kind}"):
                    out += _confval(key, f"creature.{kind}.{key.name}")
        else:
            for key in keys_of(cls, name):
                out += _confval(key, f"{name}.{key.name}")
    return "\n".join(out)


# ---- CLI ---------------------------------------------------------------------------------


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _help_of(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if not action.help or action.help == argparse.SUPPRESS:
        return ""
    return " ".join(parser._get_formatter()._expand_help(action).split())


def linked(text: str, keys: set[str]) -> str:
    """Plain text as MyST, each config key it names (``run.seed``) a link to the key."""
    if not keys:
        return escape(text)
    names = "|".join(map(re.escape, sorted(keys, key=len, reverse=True)))
    pattern = re.compile(rf"(?<![\w.])({names})(?!\w)")
    out, at = [], 0
    for m in pattern.finditer(text):
        out += [escape(text[at:m.start()]), f"{{confval}}`{m.group(1)}`"]
        at = m.end()
    return "".join(out + [escape(text[at:])])


def _signature(action: argparse.Action) -> str:
    if not action.option_strings:
        return action.metavar or action.dest
    if action.nargs == 0:
        return ", ".join(action.option_strings)
    metavar = action.metavar or (("{" + ",".join(map(str, action.choices)) + "}")
                                 if action.choices else action.dest.upper())
    if isinstance(metavar, tuple):
        metavar = " ".join(metavar)
    if action.nargs in ("*", "+", "?"):
        metavar = f"[{metavar} ...]" if action.nargs != "?" else f"[{metavar}]"
    return ", ".join(f"{s} {metavar}" for s in action.option_strings)


def _command(parser: argparse.ArgumentParser, prog: str, level: int,
             keys: set[str] = frozenset()) -> list[str]:
    sub = " " in prog  # -h, --help: listed once, at the top
    out = [f"(cli-{'-'.join(prog.split()[1:]) or 'aquaevo'})=", f"{'#' * level} `{prog}`", ""]
    if parser.description:
        out += [escape(" ".join(parser.description.split())), ""]
    usage = parser.format_usage().removeprefix("usage: ").strip()
    out += ["```text", usage, "```", "", f"```{{program}} {prog}", "```", ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions if not isinstance(a, argparse._SubParsersAction)
                   and a.help != argparse.SUPPRESS
                   and not (sub and isinstance(a, argparse._HelpAction))]
        if not actions:
            continue
        if group.title not in ("positional arguments", "options", "optional arguments"):
            out += [f"{'#' * (level + 1)} {escape(group.title)}", ""]
            if group.description:
                out += [escape(" ".join(group.description.split())), ""]
        for action in actions:
            out += [f"```{{option}} {_signature(action)}", linked(_help_of(parser, action), keys),
                    "```", ""]
    return out


def cli_markdown(parser: argparse.ArgumentParser | None = None, prog: str = "aquaevo") -> str:
    """The command-line reference: the top-level options, then a heading per command (and
    subcommand) with its description, usage and every argument and flag, with its help."""
    if parser is None:
        from aquaevo.cli import build_parser

        parser = build_parser()
    parser.prog = prog
    keys = {f"{k.section}.{k.name}" for k in all_keys() if "." not in k.section}
    keys.add("creature.kind")
    out = _command(parser, prog, 2, keys)
    for name, sub in _subcommands(parser).items():
        out += _command(sub, f"{prog} {name}", 2, keys)
        for subname, subsub in _subcommands(sub).items():
            out += _command(subsub, f"{prog} {name} {subname}", 3, keys)
    return "\n".join(out)


# ---- Sphinx ------------------------------------------------------------------------------


def setup(app):
    from docutils import nodes
    from docutils.parsers.rst import directives
    from docutils.statemachine import StringList
    from sphinx.domains.std import ConfigurationValue
    from sphinx.util.docutils import SphinxDirective

    class Generated(SphinxDirective):
        """The Markdown of ``make()``, parsed where the directive stands (headings too)."""

        make = staticmethod(lambda: "")

        def run(self):
            node = nodes.section()  # a holder: its children are returned
            node.document = self.state.document
            text = self.make()
            self.state.nested_parse(StringList(text.splitlines(), "<generated>"),
                                    self.content_offset, node, match_titles=True)
            return node.children

    class ConfigDirective(Generated):
        make = staticmethod(config_markdown)

    class CliDirective(Generated):
        make = staticmethod(cli_markdown)

    class ConfigKey(ConfigurationValue):
        """``confval`` with the key's unit and valid values beside its type and default."""

        option_spec = {**ConfigurationValue.option_spec, "unit": directives.unchanged,
                       "valid": directives.unchanged}

        def transform_content(self, content_node):
            super().transform_content(content_node)
            extra = nodes.field_list()
            for option, title in (("unit", "Unit"), ("valid", "Valid")):
                if self.options.get(option):
                    extra += nodes.field("", nodes.field_name("", title),
                                         nodes.field_body("", nodes.paragraph(
                                             "", self.options[option])))
            if extra.children:
                lists = [n for n in content_node.children if isinstance(n, nodes.field_list)]
                if lists:
                    lists[0].extend(extra.children)
                else:
                    content_node.insert(0, extra)

    labels = section_labels()

    def settings_class(app, env, node, contnode):
        """A settings class in a signature links to its section of the config page."""
        if node.get("refdomain") != "py" or node.get("reftype") != "class":
            return None
        target = env.domains.standard_domain.labels.get(labels.get(node["reftarget"], ""))
        if target is None:
            return None
        from sphinx.util.nodes import make_refnode

        return make_refnode(app.builder, node["refdoc"], target[0], target[1], contnode)

    app.connect("missing-reference", settings_class)
    app.add_directive_to_domain("std", "confval", ConfigKey, override=True)
    app.add_directive("aquaevo-config", ConfigDirective)
    app.add_directive("aquaevo-cli", CliDirective)
    # the generated pages read the code, not their source: read them again every build
    app.connect("env-get-outdated", lambda app, env, added, changed, removed: [
        d for d in ("docs/reference/cli", "docs/reference/config") if d in env.found_docs])
    return {"parallel_read_safe": True, "parallel_write_safe": True}
