"""Bad input, fuzzed (issue 37, item 9), as MuJoCo's own parser is fuzzed.

Valid config files (``examples/*.toml`` and the paper's settings as ``settings_to_dict`` writes
them) and the MJCF creature ``examples/creature.xml`` are mutated by hypothesis (keys dropped,
renamed, retyped, put out of range; sections added; the text cut or a line doubled; XML elements
removed, renamed or doubled, attributes dropped or corrupted) and fed to ``aquaevo evolve``,
``aquaevo validate --config`` and ``aquaevo.evolve``. Whatever the input: no traceback, no
directory left behind, and one line on stderr naming what is wrong (exit status 2; the API: one
``ValueError`` or ``RunError`` with a one-line message). A mutant that is still valid runs
(cheaply: one generation of 12, 30 steps) and must leave a complete run directory.

Most examples call ``aquaevo.cli.main`` in-process (an exception escaping it is the traceback);
a few run the real command in a subprocess. Extreme numbers in a config and nan and inf in a
creature are properties of their own, beside a minimal repro of each bug they found
(test_found_bug: the regression tests).
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import io
import math
import os
import signal
import subprocess
import sys
import tempfile
import tomllib
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import event as _event
from hypothesis import strategies as st
from hypothesis.control import currently_in_test_context

import aquaevo
from aquaevo import cli
from aquaevo.experiment.errors import RunError
from aquaevo.experiment.settings import Settings, settings_to_dict

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
AQUAEVO = Path(sys.executable).with_name("aquaevo")

# a surviving mutant runs in about a second: one generation of 12 (>= ga.elite + ga.random), 30
# control steps
CHEAP = {"generations": 1, "population": 12, "steps": 30}
CHEAP_FLAGS = [f"--{k}={v}" for k, v in CHEAP.items()]
RUN_FILES = ("config.toml", "history.csv", "checkpoint.npz", "run.log")  # and elite.npz
PER_CALL_S = 60  # an input that hangs a call fails the example instead of the suite

FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _sources() -> dict[str, dict]:
    docs = {p.stem: tomllib.loads(p.read_text()) for p in sorted(EXAMPLES.glob("*.toml"))}
    docs["defaults"] = settings_to_dict(Settings())
    return docs


SOURCES = _sources()
CREATURE = (EXAMPLES / "creature.xml").read_text()


# --- config mutations ---------------------------------------------------------------------

KEY = st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12)
RETYPED = st.sampled_from(["", "fast", "1.5", "true", 0, 1, -3, 2.5, True, False, [], [1, 2],
                           ["a"], {"x": 1}, {}, datetime.date(2026, 12, 24),
                           datetime.time(12, 30)])
# out of range by sign or zero; the extremes (EXTREME_INT, EXTREME_FLOAT: non-finite, huge, tiny)
# have a property of their own (test_extreme_numbers_in_config). Nothing so
# large that a valid setting would simulate for long: that is a cost, not bad input
BAD_INT = st.sampled_from([-1, 0, 65, -(2**63)])
BAD_FLOAT = st.sampled_from([-1.0, 0.0, -0.0, -2.5])
EXTREME_INT = st.sampled_from([2**63 - 1, 10**13])  # (fail at once: no memory is that large)
EXTREME_FLOAT = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e30, 1e-300])
BAD_STRING = st.sampled_from(["", " ", "GA", "none", "map_elites", "../x", "\u00e9", "a" * 200])


def _paths(doc: dict, prefix: tuple = ()) -> list[tuple]:
    """Every section, key and list item of a TOML document, as a path of keys and indices."""
    out = []
    items = doc.items() if isinstance(doc, dict) else enumerate(doc)
    for k, v in items:
        out.append((*prefix, k))
        if isinstance(v, dict | list):
            out.extend(_paths(v, (*prefix, k)))
    return out


def _parent(doc: dict, path: tuple):
    for k in path[:-1]:
        doc = doc[k]
    return doc


def _out_of_range(draw, value, ints=BAD_INT, floats=BAD_FLOAT):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return draw(ints)
    if isinstance(value, float):
        return draw(floats)
    if isinstance(value, str):
        return draw(BAD_STRING)
    if isinstance(value, list):
        return draw(st.sampled_from([[], value[:1], value + value[-1:], [math.nan] * len(value)]))
    return {}


@st.composite
def mutated_configs(draw) -> tuple[str, dict]:
    """(source name, a mutated copy of its document): one to three mutations."""
    name = draw(st.sampled_from(sorted(SOURCES)))
    doc = copy.deepcopy(SOURCES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        op = draw(st.sampled_from(["drop", "rename", "retype", "range", "range", "add"]))
        if op == "add" or not paths:
            section = draw(st.sampled_from([*sorted(doc), "extra"]))
            table = doc.setdefault(section, {})
            if isinstance(table, dict):
                table[draw(KEY)] = copy.deepcopy(draw(RETYPED))
            continue
        path = draw(st.sampled_from(paths))
        parent, key = _parent(doc, path), path[-1]
        if op == "drop":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            new = draw(st.sampled_from([key + "s", key.upper(), key[:-1] or "_", key + "_"]))
            parent[new] = parent.pop(key)
        elif op == "retype":
            parent[key] = copy.deepcopy(draw(RETYPED))
        else:
            parent[key] = _out_of_range(draw, parent[key])
    return name, doc


@st.composite
def extreme_configs(draw) -> tuple[str, str]:
    """(what was done, a config file's text): one number of a valid document made extreme
    (EXTREME_INT, EXTREME_FLOAT; a list's numbers all), everything else left valid."""
    name = draw(st.sampled_from(sorted(SOURCES)))
    doc = copy.deepcopy(SOURCES[name])
    numeric = [p for p in _paths(doc) if len(p) == 2 and _is_numeric(_parent(doc, p)[p[-1]])]
    path = draw(st.sampled_from(numeric))
    parent, key = _parent(doc, path), path[-1]
    value = parent[key]
    pools = (EXTREME_INT, EXTREME_FLOAT)
    parent[key] = ([_out_of_range(draw, v, *pools) for v in value] if isinstance(value, list)
                   else _out_of_range(draw, value, *pools))
    return f"{name}: {'.'.join(map(str, path))} = {parent[key]!r}", tomli_w.dumps(doc)


def _is_numeric(value) -> bool:
    if isinstance(value, list):
        return bool(value) and all(_is_numeric(v) for v in value)
    return isinstance(value, int | float) and not isinstance(value, bool)


@st.composite
def config_texts(draw) -> tuple[str, str]:
    """(what was done, a config file's text): a mutated document, or its text damaged."""
    name, doc = draw(mutated_configs())
    text = tomli_w.dumps(doc)
    damage = draw(st.sampled_from(["none", "none", "none", "cut", "double", "garble"]))
    lines = text.splitlines(keepends=True)
    if damage == "cut":
        text = text[:draw(st.integers(0, len(text)))]
    elif damage == "double" and lines:
        i = draw(st.integers(0, len(lines) - 1))
        text = "".join(lines[:i + 1] + lines[i:])
    elif damage == "garble" and text:
        i = draw(st.integers(0, len(text) - 1))
        text = text[:i] + draw(st.sampled_from(["=", "[", "]", '"', "\x00", "\n", "#"])) + text[i:]
    return f"{name}, {damage}", text


# --- MJCF mutations -------------------------------------------------------------------------

# finite bad numbers; NON_FINITE (test_non_finite_numbers_in_creature) apart
BAD_NUMBER = st.sampled_from(["0", "-1", "-0.5", "2", "1e-308", "x", "", "0x10"])
NON_FINITE = st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "NaN"])
BAD_WORD = st.sampled_from(["", "cylinder", "capsule", "plane", "ellipsoid", "slide", "ball",
                            "free", "light", "water", "brain", "eye", "eye_left", "tip", "j1",
                            "j2", "head", "fin", "m1", "nothing", "radian", "true"])
OTHER_TAGS = st.sampled_from(["frame", "option", "include", "plugin", "motor", "position",
                              "general", "joint", "freejoint", "site", "body", "geom",
                              "camera", "light", "texture", "foo"])
NEW_ATTRIBUTE = st.sampled_from(["name", "pos", "size", "type", "joint", "mesh", "file",
                                 "plugin", "gear", "kv", "mass", "class", "fromto"])


def _numbers(value: str) -> list[str] | None:
    try:
        [float(v) for v in value.split()]
    except ValueError:
        return None
    return value.split() or None


@st.composite
def creature_texts(draw, numbers=BAD_NUMBER, ops=("remove", "remove", "retag", "double",
                                                   "drop_attr", "corrupt", "corrupt", "number",
                                                   "number", "add_attr"), cut=True) -> str:
    """examples/creature.xml with one to three mutations (or its text cut): an element removed,
    renamed or doubled; an attribute removed, added, or one of its numbers or its word
    replaced by one out of range, of the wrong kind or naming something else."""
    root = ET.fromstring(CREATURE)
    for _ in range(draw(st.integers(1, 3))):
        parents = {child: parent for parent in root.iter() for child in parent}
        el = draw(st.sampled_from(list(parents)))
        op = draw(st.sampled_from(ops))
        if op == "number":  # an attribute of numbers, anywhere
            numeric = [(e, a) for e in parents for a in sorted(e.attrib) if _numbers(e.get(a))]
            if numeric:
                el, name = draw(st.sampled_from(numeric))
                values = _numbers(el.get(name))
                i = draw(st.integers(0, len(values)))  # len(values): one number too many
                values[i:i + 1] = [draw(numbers)]
                el.set(name, " ".join(values))
            continue
        names = sorted(el.attrib)
        if op == "remove":
            parents[el].remove(el)
        elif op == "retag":
            el.tag = draw(OTHER_TAGS)
        elif op == "double":
            parents[el].append(copy.deepcopy(el))
        elif op == "drop_attr" and names:
            del el.attrib[draw(st.sampled_from(names))]
        elif op == "corrupt" and names:
            name = draw(st.sampled_from(names))
            values = _numbers(el.get(name))
            if values is None:
                el.set(name, draw(BAD_WORD))
            else:
                i = draw(st.integers(0, len(values)))  # len(values): one number too many
                values[i:i + 1] = [draw(numbers)]
                el.set(name, " ".join(values))
        else:
            el.set(draw(NEW_ATTRIBUTE), draw(st.one_of(BAD_WORD, numbers)))
    text = ET.tostring(root, encoding="unicode")
    if cut and draw(st.sampled_from([False] * 9 + [True])):
        text = text[:draw(st.integers(0, len(text)))]
    return text


# --- running and checking -------------------------------------------------------------------

def event(what: str) -> None:
    """Count what happened (``--hypothesis-show-statistics``), inside a property."""
    if currently_in_test_context():
        _event(what)


class Hung(Exception):
    """A call took longer than PER_CALL_S (not a ValueError: it fails the example)."""


@contextlib.contextmanager
def _time_limit(seconds: int):
    def alarm(signum, frame):
        raise Hung(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _main(argv: list[str]) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``aquaevo ARGV`` in this process; an exception that
    escapes ``main`` (the traceback a user would see) propagates. Python warnings count as
    stderr lines, as the real command would print them."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, _time_limit(PER_CALL_S), \
            contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        try:
            status = cli.main(argv)
        except SystemExit as exc:  # argparse
            status = exc.code
    shown = "".join(f"{w.category.__name__}: {w.message}\n" for w in caught)
    return status, out.getvalue(), err.getvalue() + shown


def _one_error_line(stderr: str, command: str) -> str:
    """The one error line of stderr (beside the creature's ``warning:`` lines, which evolve
    prints before its first generation)."""
    lines = [line for line in stderr.splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1, f"expected one error line on stderr, got:\n{stderr}"
    assert lines[0].startswith(f"aquaevo {command}: error: "), stderr
    assert len(lines[0]) > len(f"aquaevo {command}: error: ") + 10, stderr
    return lines[0]


def _check_run(out: Path) -> None:
    """A complete run directory of one generation (elite.npz too, unless every individual
    diverged, which run.log and the warning say)."""
    missing = [name for name in RUN_FILES if not (out / name).exists()]
    assert not missing, f"{out} lacks {missing}"
    run = aquaevo.load_run(out)
    assert len(run.history["generation"]) == 1
    if (out / "elite.npz").exists():
        assert run.elite.shape == (run.settings.episode.genome_size,)
    else:
        assert "every individual diverged" in (out / "run.log").read_text()
        event("a run in which every individual diverged")


def _affordable(config: Path) -> list[str]:
    """Flags that keep a surviving mutant cheap: map-elites' first generation costs pyribs'
    JIT compilation (~15 s), so such a run is made with the GA instead (the map-elites
    settings were still read and checked)."""
    from aquaevo.experiment.settings import load_settings

    try:
        kind = load_settings(config).optimizer.kind
    except ValueError:
        return []
    return ["--optimizer=ga"] if kind == "map-elites" else []


def _evolve_cli(tmp: Path, args: list[str]) -> tuple[int, str]:
    """``aquaevo evolve ARGS --out TMP/new/run`` (cheap flags), checked: exit 0 with a complete
    run directory, or exit 2 with one error line and nothing left behind. (status, stderr)"""
    out = tmp / "new" / "run"
    status, _, stderr = _main(["evolve", *args, "--out", str(out), "--quiet", *CHEAP_FLAGS])
    event(f"evolve: exit {status}")
    if status == 0:
        _check_run(out)
    else:
        assert status == 2, f"exit status {status}:\n{stderr}"
        _one_error_line(stderr, "evolve")
        assert not out.exists(), f"{out} left behind after: {stderr}"
        assert not out.parent.exists(), f"{out.parent} (made for --out) left behind: {stderr}"
    return status, stderr


def _evolve_api(tmp: Path, **kwargs) -> None:
    """``aquaevo.evolve(**kwargs, out=TMP/api/run)`` (cheap), checked as the CLI is."""
    out = tmp / "api" / "run"
    err = io.StringIO()
    with _time_limit(PER_CALL_S), warnings.catch_warnings(), contextlib.redirect_stderr(err), \
            contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        try:
            cheap = {k: v for k, v in CHEAP.items() if kwargs.get(k) is None}
            run = aquaevo.evolve(out=out, progress=False, **{**kwargs, **cheap})
        except (ValueError, RunError) as exc:
            event(f"api: {type(exc).__name__}")
            message = str(exc)
            assert message and "\n" not in message, f"{type(exc).__name__}: {message!r}"
            assert not out.exists(), f"{out} left behind after: {message}"
            assert not out.parent.exists(), f"{out.parent} left behind after: {message}"
            return
    event("api: a run")
    assert run.path == out
    _check_run(out)


class Survived(Exception):
    """validate --config accepted the config (its checks, a minute of physics, are not run)."""


def _validate_cli(config: Path) -> tuple[int, str]:
    """``aquaevo validate --config CONFIG``: exit 2 with one line, or the config accepted (the
    closed-form checks are stubbed out: they take a minute and are test_validate's)."""
    import aquaevo.tools.validate as validate

    def stub(water=None, runs=()):
        assert water is not None
        raise Survived

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(validate, "run_checks", stub)
        try:
            status, _, stderr = _main(["validate", "--config", str(config)])
        except Survived:
            return 0, ""
    assert status == 2, f"exit status {status}:\n{stderr}"
    _one_error_line(stderr, "validate")
    return status, stderr


# --- the properties -------------------------------------------------------------------------

def _config_case(what: str, text: str, *, api: bool) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        config = tmp / "config.toml"
        config.write_text(text)
        affordable = _affordable(config)
        if api:
            _evolve_api(tmp, config=config, **({"optimizer": "ga"} if affordable else {}))
            return
        status, stderr = _evolve_cli(tmp, ["--config", str(config), *affordable])
        valid, _ = _validate_cli(config)
        if status == 2 and valid == 0:  # only a run flag or the run itself refused it
            assert any(f in stderr for f in ("population", "generations", "steps",
                                             "optimizer")), (what, stderr)


@FUZZ
@given(config_texts())
def test_mutated_config_evolve_and_validate(case):
    """A mutated config file: evolve runs it or refuses it in one line, leaving nothing;
    validate --config refuses it in one line where evolve's settings did."""
    _config_case(*case, api=False)


@FUZZ
@given(config_texts())
def test_mutated_config_api(case):
    """The same through ``aquaevo.evolve(config=...)``: a Run, or one one-line error."""
    _config_case(*case, api=True)


def _creature_case(text: str, how: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        xml = tmp / "creature.xml"
        xml.write_text(text)
        if how == "flag":
            _evolve_cli(tmp, ["--creature", str(xml)])
        elif how == "api":
            _evolve_api(tmp, creature=str(xml))
        else:
            config = tmp / "config.toml"
            config.write_text('[creature]\nkind = "mjcf"\npath = "creature.xml"\n')
            status, _ = _evolve_cli(tmp, ["--config", str(config)])
            valid, _ = _validate_cli(config)
            assert valid == 0 or status == 2


HOW = st.sampled_from(["flag", "config", "api"])


@FUZZ
@given(creature_texts(), HOW)
def test_mutated_creature(text, how):
    """A mutated MJCF creature, given as --creature FILE.xml, as [creature] kind = "mjcf" in a
    config file (also to validate --config), or to ``aquaevo.evolve(creature=...)``."""
    _creature_case(text, how)


OVERRIDE_VALUES = st.sampled_from([None, 0, -1, 1, 2.0, "3", True, [1], "ga", "flatfish",
                                   "nowhere.xml", "cmaes", "shark", "", "chain"])


@FUZZ
@given(st.dictionaries(st.sampled_from(["seed", "generations", "population", "steps",
                                        "optimizer", "creature", "speed"]),
                       OVERRIDE_VALUES, min_size=1, max_size=3))
def test_api_overrides(overrides):
    """``aquaevo.evolve``'s keywords, mistyped or out of range: refused as the CLI refuses its
    flags (a ValueError naming the keyword), or run."""
    with tempfile.TemporaryDirectory() as tmp:
        _evolve_api(Path(tmp), **overrides)


# --- extreme numbers (the bugs they found have a minimal repro each below) -----------------
# (no shrinking: a failing example is printed as found)
EXTREME = settings(FUZZ, max_examples=25, phases=[Phase.explicit, Phase.generate],
                    report_multiple_bugs=False)


@EXTREME
@given(extreme_configs())
def test_extreme_numbers_in_config(case):
    """One number of a valid config made extreme (nan, inf, 1e300, 1e-300, 2**63 - 1, ...):
    refused in one line, or run."""
    _config_case(*case, api=False)


@EXTREME
@given(creature_texts(numbers=NON_FINITE, ops=("number",), cut=False), HOW)
def test_non_finite_numbers_in_creature(text, how):
    """A creature's numbers made nan, inf or 1e308: refused in one line naming the file, or run."""
    _creature_case(text, how)


def _repro_creature(tmp: Path, old: str, new: str) -> list[str]:
    assert old in CREATURE
    (tmp / "bad.xml").write_text(CREATURE.replace(old, new, 1))
    return ["--creature", str(tmp / "bad.xml")]


def _repro_config(tmp: Path, text: str) -> list[str]:
    (tmp / "bad.toml").write_text(text)
    return ["--config", str(tmp / "bad.toml")]


@pytest.mark.parametrize("make", [
    # a traceback: creature_from_dict's `kind not in KINDS` on a list
    pytest.param(lambda t: _repro_config(t, "[creature]\nkind = []\n"), id="kind-list"),
    # the brain plugin refuses it after the run directory was made
    pytest.param(lambda t: _repro_config(t, "[physics]\nsubsteps = 2000000\n"),
                 id="substeps-over-plugin-limit"),
    # MuJoCo's compile error, two lines, after the run directory was made
    pytest.param(lambda t: _repro_config(t, "[creature]\neye_radius = 1e300\n"),
                 id="flatfish-eye-radius-huge"),
    # "Array must not contain infs or NaNs" and RuntimeWarnings, after the directory was made
    pytest.param(lambda t: _repro_config(t, "[task]\nstart = [1e300, 5.0, 0.0]\n"),
                 id="task-start-huge"),
    # MemoryError (a traceback) drawing 10**13 genomes, after the directory was made
    pytest.param(lambda t: _repro_config(t, '[optimizer]\nkind = "cmaes"\n\n[cmaes]\n'
                                            'init_best_of = 10000000000000\n'),
                 id="cmaes-init-best-of-huge"),
    # check_file passes it; servo_stability's eigvals fail, after the directory was made
    pytest.param(lambda t: _repro_creature(t, 'axis="0 1 0"', 'axis="0 nan 0"'),
                 id="mjcf-axis-nan"),
    pytest.param(lambda t: _repro_creature(t, 'pos="-0.24 0 0"', 'pos="inf 0 0"'),
                 id="mjcf-body-pos-inf"),
])
def test_found_bug(make):
    """Each bug the strategies above found, at its smallest: evolve must refuse it with one
    line (exit 2) and leave no directory behind."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        assert _evolve_cli(tmp, make(tmp))[0] == 2


# --- the real command, in a subprocess ------------------------------------------------------

def _command(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    return subprocess.run([str(AQUAEVO), *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=120)


@pytest.mark.slow
@pytest.mark.parametrize("command, config, fragment", [
    ("evolve", "[ga]\npopulaton = 20\n", "ga.populaton"),
    ("validate", "[water]\ndensity = \"heavy\"\n", "water.density"),
    ("validate", "[run\nseed = 0\n", "not valid TOML"),
    ("evolve", '[creature]\nkind = "mjcf"\npath = "creature.xml"\n', "<frame>"),
])
def test_command_refuses_in_one_line(tmp_path, command, config, fragment):
    """The real ``aquaevo evolve`` / ``validate --config``: exit 2, one stderr line naming what
    is wrong, no traceback, no run directory (the creature here has its root body in a
    <frame>)."""
    (tmp_path / "config.toml").write_text(config)
    (tmp_path / "creature.xml").write_text(CREATURE.replace('<body name="head">', "<frame>")
                                           .replace("</body>\n  </worldbody>",
                                                    "</frame>\n  </worldbody>"))
    args = ["--config", "config.toml"]
    if command == "evolve":
        args += ["--out", "new/run", *CHEAP_FLAGS]
    result = _command(command, *args, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.splitlines()) == 1, result.stderr
    assert fragment in result.stderr, result.stderr
    assert not (tmp_path / "new").exists()
