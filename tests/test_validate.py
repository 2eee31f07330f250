"""`aquaevo validate`: every closed-form check passes, the CLI reports it as documented."""

import json
import subprocess
import sys
from dataclasses import replace

import pytest

from aquaevo.tools.validate import run_checks, summary
from aquaevo.water import WaterConfig
from aquaevo.water.checks import all_checks, cube_edge_on_terminal, plate_decay

from conftest import small_run_config


@pytest.mark.parametrize("index", range(len(all_checks())))
def test_closed_form_check_passes(index):
    check = all_checks()[index]()
    assert check.passed, check


def test_measurements_follow_the_physics_not_the_formula():
    """Doubling C_D in the plugin slows the fall by sqrt(2): against the C_D = 1.5 formula the
    measurement would fail the check; the two readings' formulas differ by a factor 2 in S."""
    water = WaterConfig()
    honest = cube_edge_on_terminal(water)
    doubled = cube_edge_on_terminal(replace(water, cd_box=2 * water.cd_box))
    assert honest.passed and doubled.passed
    assert doubled.measured / honest.expected == pytest.approx(2**-0.5, rel=1e-4)
    assert abs(doubled.measured / honest.expected - 1) > 0.25
    p = cube_edge_on_terminal(replace(water, drag="pressure")).measured
    q = cube_edge_on_terminal(replace(water, drag="projected")).measured
    assert p / q == pytest.approx(2**0.5, rel=1e-4)
    assert plate_decay(water, 1, "spin").measured < 0.5 * 10.0  # the spinning plate really slows


def test_cli_json_schema_and_exit_code():
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--json"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["passed"] is True and len(doc["checks"]) > len(all_checks())
    names = {c["name"] for c in doc["checks"]}
    assert "creature_random_median_fitness_change_at_half_dt" in names
    for kind in ("eel", "fish", "shark", "ray"):  # every built-in body plan is checked
        assert f"creature_random_{kind}_median_fitness_change_at_half_dt" in names
        assert f"creature_random_{kind}0_joint_speed_over_command" in names
    for check in doc["checks"]:
        assert {"name", "expected", "measured", "rel_error", "passed"} <= set(check)
        assert check["passed"] is True


def test_validate_in_a_configs_water(tmp_path):
    """--config: the closed forms in that config's water (the physical one passes them all); a
    config that cannot be read is one clear error, exit 2."""
    from aquaevo.water import WaterConfig
    from aquaevo.water.config import PHYSICAL

    checks = run_checks(WaterConfig(**PHYSICAL), creature=False)
    assert checks and all(c.passed for c in checks)
    bad = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--config",
                          str(tmp_path / "none.toml")], capture_output=True, text=True)
    assert bad.returncode == 2 and "cannot read config file" in bad.stderr
    typo = tmp_path / "typo.toml"
    typo.write_text("[water]\nshedding = 1\n")
    bad = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--config",
                          str(typo)], capture_output=True, text=True)
    assert bad.returncode == 2 and "water.shedding must be true or false" in bad.stderr


def test_summary_fails_when_one_check_fails():
    checks = run_checks(creature=False)
    broken = [*checks[:-1], replace(checks[-1], passed=False)]
    assert summary(checks)["passed"] is True and summary(broken)["passed"] is False


def test_cli_human_readable_and_bad_flag():
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate"], capture_output=True,
                         text=True)
    assert out.returncode == 0 and "neutral_body_drift_5s" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--jsn"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unrecognized arguments: --jsn" in bad.stderr


def test_validate_checks_a_runs_elite_one_by_one(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(small_run_config())
    subprocess.run([sys.executable, "-m", "aquaevo.cli", "evolve", "--config", cfg, "--out",
                    tmp_path / "r", "--quiet"], check=True)
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--json", "--run",
                          tmp_path / "r"], capture_output=True, text=True)
    doc = json.loads(out.stdout)
    names = [c["name"] for c in doc["checks"]]
    assert "creature_elite_r_0_fitness_at_half_dt" in names
    assert "creature_elite_r_0_fitness_at_quarter_dt" in names
    elite = next(c for c in doc["checks"] if c["name"] == "creature_elite_r_0_fitness_at_half_dt")
    assert elite["rel_error"] == pytest.approx(
        abs(elite["measured"] - elite["expected"]) / elite["expected"])
    assert out.returncode == (0 if doc["passed"] else 1)
    bad = subprocess.run([sys.executable, "-m", "aquaevo.cli", "validate", "--run",
                          tmp_path / "nothing"], capture_output=True, text=True)
    assert bad.returncode == 2 and "holds no run" in bad.stderr
