"""Evaluation and sweeps on real Ray, started by the tests on 127.0.0.1 and stopped after: the
same history as the local backend, a killed worker costs time not results, a lost cluster ends the
run with one line and --resume continues it, bad addresses and impossible requests are refused at
once, an actor of another build is refused; `aquaevo sweep` locally and on Ray."""

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import SMALL_RUN, history_columns

pytest.importorskip("ray")
# `make test` runs these alone, after the rest (pyproject.toml, markers)
pytestmark = pytest.mark.ray

SMALL = SMALL_RUN
ENV = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
ENV.pop("RAY_ADDRESS", None)


def config(tmp_path, steps=60, generations=4, name="small"):
    path = tmp_path / f"{name}.toml"
    path.write_text(SMALL.format(steps=steps, generations=generations))
    return path


def aquaevo(*args, check=True, env=ENV, **kw):
    out = subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                         capture_output=True, text=True, env=env, **kw)
    if check and out.returncode != 0:
        raise AssertionError(out.stderr + out.stdout)
    return out


columns = history_columns


def descendants(pid: int) -> list[int]:
    """The process ids below pid (from /proc)."""
    children: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def rows(run_dir: Path) -> int:
    try:
        return len((run_dir / "history.csv").read_text().splitlines()) - 1
    except FileNotFoundError:
        return 0


def start(args, run_dir):
    return subprocess.Popen([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)


def wait_rows(proc, run_dir, n, limit=120):
    deadline = time.time() + limit
    while proc.poll() is None and rows(run_dir) < n and time.time() < deadline:
        time.sleep(0.05)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ref")
    cfg = config(tmp, steps=120, generations=12)
    aquaevo("evolve", "--config", cfg, "--out", tmp / "local", "--quiet")
    return cfg, tmp / "local"


def test_the_ray_backend_gives_the_local_history_whatever_the_actors(reference, tmp_path):
    cfg, local = reference
    out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "ray", "--backend", "ray")
    assert np.array_equal(columns(tmp_path / "ray"), columns(local))
    assert "backend ray: 2 actors on this process's own Ray (127.0.0.1)" in (
        tmp_path / "ray" / "run.log").read_text()
    assert "generation 12/12" in out.stdout
    # one actor of two threads, resumed locally half-way: still the same history
    half = tmp_path / "half"
    text = cfg.read_text().replace("generations = 12", "generations = 6")
    (tmp_path / "half.toml").write_text(text)
    aquaevo("evolve", "--config", tmp_path / "half.toml", "--out", half, "--backend", "ray",
            "--ray-actors", 1, "--threads", 2, "--quiet")
    cfg_text = (half / "config.toml").read_text().replace("generations = 6", "generations = 12")
    (half / "config.toml").write_text(cfg_text)
    aquaevo("evolve", "--resume", half, "--quiet")
    assert np.array_equal(columns(half), columns(local))
    assert not [p for p in os.popen("pgrep -f gcs_server").read().split()
                if str(tmp_path) in cmdline(int(p))]


@pytest.mark.parametrize("brain", ["hidden = 4\nbiases = true", 'kind = "cpg"'])
def test_a_multi_light_run_on_ray_is_the_local_one(tmp_path, brain):
    """The phototaxis recipes' kind of run (the fish, a small network with biases or the
    steering CPG, full CMA-ES, 2 lights drawn anew every generation) gives the same history on
    Ray as locally."""
    cfg = tmp_path / "lights.toml"
    cfg.write_text(f'[creature]\nkind = "fish"\n[brain]\n{brain}\n'
                   '[task]\nsteps = 30\nn_lights = 2\nresample_lights = true\n'
                   '[optimizer]\nkind = "cmaes"\n[cmaes]\npopulation = 6\ninit_best_of = 6\n'
                   '[run]\ngenerations = 3\n')
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "local", "--quiet")
    aquaevo("evolve", "--config", cfg, "--out", tmp_path / "ray", "--backend", "ray", "--quiet")
    assert np.array_equal(columns(tmp_path / "ray"), columns(tmp_path / "local"))
    assert len(columns(tmp_path / "local")) == 3


def test_a_killed_ray_worker_costs_time_not_results(reference, tmp_path):
    cfg, local = reference
    run = tmp_path / "run"
    proc = start(["evolve", "--config", cfg, "--out", run, "--backend", "ray", "--quiet"], run)
    killed = 0
    for target in (2, 5, 8):  # kill an actor process in the middle of three generations
        wait_rows(proc, run, target)
        time.sleep(0.05)
        workers = [p for p in descendants(proc.pid) if "_Worker" in cmdline(p)]
        if proc.poll() is None and workers:
            os.kill(workers[0], signal.SIGKILL)
            killed += 1
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert killed >= 2
    assert np.array_equal(columns(run), columns(local))


def test_a_lost_cluster_ends_the_run_with_one_line_and_resume_continues(reference, tmp_path):
    cfg, local = reference
    run = tmp_path / "run"
    proc = start(["evolve", "--config", cfg, "--out", run, "--backend", "ray", "--quiet"], run)
    wait_rows(proc, run, 3)
    cluster = [p for p in descendants(proc.pid)]
    assert cluster, "the run's own Ray has no processes?"
    lost_at = time.time()
    for p in cluster:  # the whole cluster: control store, raylet, workers
        try:
            os.kill(p, signal.SIGKILL)
        except ProcessLookupError:
            pass
    out, err = proc.communicate(timeout=120)
    assert time.time() - lost_at < 60
    assert proc.returncode == 2
    ours = [line for line in err.splitlines() if line.startswith("aquaevo evolve:")]
    assert len(ours) == 1 and "lost the Ray cluster" in ours[0] and "--resume" in ours[0], err
    assert "Traceback" not in err
    done = rows(run)
    assert 3 <= done < 12
    aquaevo("evolve", "--resume", run, "--quiet")  # locally
    assert np.array_equal(columns(run), columns(local))


@pytest.mark.parametrize(("flags", "message"), [
    (["--backend", "ray", "--ray-address", "127.0.0.1:1"], "no Ray cluster answers at 127.0.0.1:1"),
    (["--backend", "ray", "--ray-address", "nowhere"], "is not HOST:PORT"),
    (["--backend", "ray", "--ray-address", "ray://127.0.0.1:10001"], "Ray Client addresses"),
    (["--ray-actors", "2"], "--ray-address and --ray-actors need --backend ray"),
    (["--backend", "ray", "--ray-actors", str((os.cpu_count() or 1) + 1)],
     f"need {(os.cpu_count() or 1) + 1} CPUs, 1 on one node each, but this process's own Ray"),
])
def test_bad_addresses_and_impossible_requests_are_refused_at_once(tmp_path, flags, message):
    t = time.time()
    out = aquaevo("evolve", "--config", config(tmp_path), "--out", tmp_path / "r", *flags,
                  check=False)
    assert out.returncode == 2 and message in out.stderr, out.stderr
    ours = [line for line in out.stderr.splitlines() if line.startswith("aquaevo evolve:")]
    assert len(ours) == 1 and "Traceback" not in out.stderr
    assert time.time() - t < 60
    assert not (tmp_path / "r" / "history.csv").exists() or rows(tmp_path / "r") == 0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_joining_a_cluster_and_refusing_an_actor_of_another_build(reference, tmp_path):
    """A cluster started with `ray start` (its workers import this build); a driver whose
    plugins differ by one byte is refused; this build's driver joins and gets the same history."""
    cfg, local = reference
    ray_bin = Path(sys.executable).with_name("ray")
    port = _free_port()
    # on the loopback address, without Ray's token authentication (the test's own cluster)
    env = {**ENV, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled"}
    subprocess.run([ray_bin, "start", "--head", f"--port={port}", "--num-cpus=2",
                    "--include-dashboard=false", "--disable-usage-stats"], env=env, check=True,
                   capture_output=True, timeout=120)
    try:
        address = f"127.0.0.1:{port}"
        other = tmp_path / "other"
        src = Path(__file__).resolve().parents[1] / "src" / "aquaevo"
        shutil.copytree(src, other / "aquaevo")
        for lib in (other / "aquaevo").glob("*/_plugin*.so"):
            with open(lib, "ab") as f:
                f.write(b"\0")  # another build: the same code, other bytes
        env_other = {**env, "PYTHONPATH": str(other)}
        out = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "r", "--backend", "ray",
                      "--ray-address", address, check=False, env=env_other)
        assert out.returncode == 2 and "runs another build of aquaevo" in out.stderr, out.stderr
        ok = aquaevo("evolve", "--config", cfg, "--out", tmp_path / "ok", "--backend", "ray",
                     "--ray-address", address, "--quiet", env=env)
        assert ok.returncode == 0
        assert np.array_equal(columns(tmp_path / "ok"), columns(local))
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=env, capture_output=True, timeout=120)


@pytest.fixture
def token_cluster(tmp_path):
    """A cluster started as a user starts one, `ray start --head`, with Ray's default
    authentication: a token in ~/.ray/auth_token (there after any local Ray, or `ray
    get-auth-token --generate`) turns it on. HOME is the test's own; yields (address, env of a
    driver on this machine, the token)."""
    ray_bin = Path(sys.executable).with_name("ray")
    home = tmp_path / "home"
    home.mkdir()
    env = {**ENV, "HOME": str(home), "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    for k in ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN", "RAY_AUTH_TOKEN_PATH"):
        env.pop(k, None)
    subprocess.run([ray_bin, "get-auth-token", "--generate"], env=env, check=True,
                   capture_output=True, timeout=60)
    token = (home / ".ray" / "auth_token").read_text().strip()
    port = _free_port()
    head = subprocess.run([ray_bin, "start", "--head", f"--port={port}", "--num-cpus=2",
                           "--include-dashboard=false", "--disable-usage-stats"], env=env,
                          check=True, capture_output=True, text=True, timeout=120)
    assert "Token authentication is enabled" in head.stdout + head.stderr  # Ray's default here
    try:
        yield f"127.0.0.1:{port}", env, token
    finally:
        subprocess.run([ray_bin, "stop", "--force"], env=env, capture_output=True, timeout=120)


def test_joining_a_cluster_with_token_authentication_by_its_address_alone(reference,
                                                                          token_cluster,
                                                                          tmp_path):
    """The token where Ray looks for it (~/.ray/auth_token, or RAY_AUTH_TOKEN) and the address:
    the run is done by the cluster's actors, with the local history bit for bit."""
    cfg, local = reference
    address, env, token = token_cluster
    for name, driver in (("file", env),
                         ("variable", {**env, "HOME": str(tmp_path), "RAY_AUTH_TOKEN": token})):
        run = tmp_path / name
        aquaevo("evolve", "--config", cfg, "--out", run, "--backend", "ray", "--ray-address",
                address, "--quiet", env=driver)
        assert f"actors on the Ray cluster at {address}" in (run / "run.log").read_text()
        assert np.array_equal(columns(run), columns(local))


@pytest.mark.parametrize("case, line", [
    ("wrong", "refused this machine's authentication token (from RAY_AUTH_TOKEN)"),
    ("none", "wants an authentication token, and this machine has none"),
    ("disabled", "wants an authentication token, but RAY_AUTH_MODE=disabled here"),
])
def test_a_cluster_that_wants_another_token_is_refused_in_one_line(token_cluster, tmp_path,
                                                                   case, line):
    address, env, _ = token_cluster
    driver = {"wrong": {**env, "RAY_AUTH_TOKEN": "0" * 32},
              "none": {**env, "HOME": str(tmp_path)},
              "disabled": {**env, "RAY_AUTH_MODE": "disabled"}}[case]
    t = time.time()
    out = aquaevo("evolve", "--config", config(tmp_path), "--out", tmp_path / "r", "--backend",
                  "ray", "--ray-address", address, check=False, env=driver)
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().splitlines() == [out.stderr.strip()], out.stderr  # one line only
    assert out.stderr.startswith("aquaevo evolve: error: ") and line in out.stderr, out.stderr
    assert "ray get-auth-token" in out.stderr and "RAY_AUTH_TOKEN" in out.stderr
    assert time.time() - t < 30  # within the join's time limit
    assert not (tmp_path / "r").exists()  # no run directory left behind
    # a sweep on the cluster says the same, and leaves no output directory either
    out = aquaevo("sweep", "--config", config(tmp_path), "--seeds", "0", "--out",
                  tmp_path / "s", "--backend", "ray", "--ray-address", address, check=False,
                  env=driver)
    assert out.returncode == 2 and line in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and not (tmp_path / "s").exists()


def test_local_commands_do_not_import_ray(tmp_path):
    code = ("import sys, aquaevo.cli as c; rc = c.main(['evolve', '--config', sys.argv[1], "
            "'--out', sys.argv[2], '--quiet']); assert rc == 0; "
            "assert 'ray' not in sys.modules, 'ray imported'; print('ok')")
    out = subprocess.run([sys.executable, "-c", code, str(config(tmp_path, generations=1)),
                          str(tmp_path / "r")], capture_output=True, text=True, env=ENV)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr


def test_sweep_locally_and_on_ray(tmp_path):
    a = config(tmp_path, steps=40, generations=3, name="alpha")
    b = tmp_path / "beta.toml"
    b.write_text(a.read_text() + '[water]\ndrag = "projected"\n')
    out = tmp_path / "local"
    res = aquaevo("sweep", "--config", a, "--config", b, "--seeds", "0,2-3", "--out", out)
    names = sorted(p.name for p in out.glob("*-seed*"))
    assert names == [f"{c}-seed{s}" for c in ("alpha", "beta") for s in (0, 2, 3)]
    for name in names:
        assert (out / name / "analysis.json").exists() and rows(out / name) == 3
    lines = (out / "summary.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[:3] == ["config", "seed", "fitness"] and "wave.frequency_hz" in head
    assert len(lines) == 1 + 6 and lines[1].startswith("alpha,0,")
    md = (out / "summary.md").read_text()
    assert "| **alpha** | **median** |" in md and "| **beta** | **median** |" in md
    assert "alpha-seed0: ran" in res.stdout
    # a sweep run again keeps what is finished and resumes what is not (here: more generations)
    b.write_text(b.read_text().replace("generations = 3", "generations = 4"))
    again = aquaevo("sweep", "--config", a, "--config", b, "--seeds", "0,2-3", "--out", out)
    assert "alpha-seed0: kept" in again.stdout and "beta-seed3: resumed" in again.stdout
    assert rows(out / "beta-seed3") == 4 and rows(out / "alpha-seed3") == 3
    # on Ray, side by side: the same histories
    ray_out = tmp_path / "ray"
    aquaevo("sweep", "--config", a, "--seeds", "2-3", "--out", ray_out, "--backend", "ray",
            "--quiet")
    for s in (2, 3):
        assert np.array_equal(columns(ray_out / f"alpha-seed{s}"), columns(out / f"alpha-seed{s}"))
    # a failing run: the others go on, the exit status says which
    (ray_out / "alpha-seed3" / "checkpoint.npz").write_bytes(b"garbage")
    (ray_out / "alpha-seed3" / "checkpoint.prev.npz").write_bytes(b"garbage")
    cfg3 = ray_out / "alpha-seed3" / "config.toml"
    cfg3.write_text(cfg3.read_text().replace("generations = 3", "generations = 5"))
    bad = aquaevo("sweep", "--config", a, "--seeds", "2-3", "--out", ray_out, check=False)
    assert bad.returncode == 1 and "1 run failed: alpha-seed3" in bad.stderr
    # a config changed under finished runs: those runs are refused by name, not kept
    a.write_text(a.read_text().replace("steps = 40", "steps = 50"))
    changed = aquaevo("sweep", "--config", a, "--seeds", "0", "--out", out, check=False)
    assert changed.returncode == 1 and "alpha-seed0" in changed.stderr
    assert "task.steps: run has 40, asked 50" in changed.stderr
    a.write_text(a.read_text().replace("steps = 50", "steps = 40"))
    # two configs with one stem are refused
    (tmp_path / "x").mkdir()
    shutil.copy(a, tmp_path / "x" / "alpha.toml")
    dup = aquaevo("sweep", "--config", a, "--config", tmp_path / "x" / "alpha.toml",
                  "--seeds", "0", "--out", tmp_path / "dup", check=False)
    assert dup.returncode == 2 and "two configs have the stem 'alpha'" in dup.stderr
