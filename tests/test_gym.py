"""The Gymnasium environments: registered, checked by Gymnasium itself, exact to the native
evaluation (a genome's episode replayed through the env; a NumPy policy of its network), seeded,
picklable, and a vector env in one mujoco.batch equal step for step to single envs."""

import pickle
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import aquaevo  # noqa: E402,F401  (registers the ids)
from aquaevo.evaluate import Evaluator, record  # noqa: E402
from aquaevo.gym.envs import IDS  # noqa: E402
from aquaevo.optim.factory import initial_sampler  # noqa: E402

CREATURES = {"flatfish": "aquaevo/Flatfish-v0", "eel": "aquaevo/Eel-v0", "fish": "aquaevo/Fish-v0",
             "shark": "aquaevo/Shark-v0", "ray": "aquaevo/Ray-v0"}


def genome_of(creature: str, seed: int = 3):
    env = gymnasium.make(CREATURES[creature]).unwrapped
    episode = env.task.episode
    layout = episode.layout
    g = initial_sampler(layout.n_act, 0.5)(np.random.default_rng(seed), 1, layout.size)[0]
    return g, episode


def test_import_aquaevo_does_not_need_gymnasium_and_module_ids_register_themselves():
    blocked = ("import sys; sys.modules['gymnasium'] = None; import aquaevo; "
               "assert not any(m.startswith('aquaevo.gym') for m in sys.modules); print('ok')")
    out = subprocess.run([sys.executable, "-c", blocked], capture_output=True, text=True)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr
    alone = ("import gymnasium; env = gymnasium.make('aquaevo:aquaevo/Fish-v0'); "
             "print(env.observation_space.shape)")
    out = subprocess.run([sys.executable, "-c", alone], capture_output=True, text=True)
    assert out.returncode == 0 and "(29,)" in out.stdout, out.stderr


@pytest.mark.parametrize("env_id", sorted(IDS))
def test_gymnasiums_own_checker_passes_without_warnings(env_id, monkeypatch):
    from gymnasium.utils.env_checker import check_env

    monkeypatch.setenv("MUJOCO_GL", "egl")
    env = gymnasium.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    frame = env.unwrapped.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8 and frame.std() > 0
    assert env.unwrapped.metadata["render_modes"] == ["rgb_array"]
    assert env.unwrapped.metadata["render_fps"] == 60
    n_act = env.unwrapped.task.n_act
    assert env.action_space.shape == (2 * n_act,) and env.action_space.dtype == np.float64
    assert np.all(np.isfinite(env.observation_space.high))


@pytest.mark.parametrize("creature", ["flatfish", "eel", "fish"])
def test_the_native_outputs_replayed_through_the_env_give_the_native_episode(creature):
    """(a): the env fed the network outputs that the native evaluation of a genome produced
    returns -(fitness - its t = 0 term)."""
    genome, episode = genome_of(creature)
    n = episode.creature.n_actuators
    rec = record(genome, episode)
    fitness = Evaluator(episode).evaluate(genome[None], reuse=False).fitness[0]
    assert rec.outputs.shape == (episode.task.steps + 1, 2 * n)
    env = gymnasium.make(CREATURES[creature], phases=list(genome[-n:]))
    _, info = env.reset(seed=0)
    total, steps = 0.0, 0
    for t in range(episode.task.steps):
        _, reward, terminated, truncated, _ = env.step(rec.outputs[t])
        total += reward
        steps += 1
        assert not terminated
        if truncated:
            break
    assert steps == episode.task.steps and truncated
    expected = -(fitness - info["distance"])
    assert abs(total - expected) <= 1e-9 * abs(expected)


def test_a_numpy_policy_of_the_genomes_network_agrees_with_the_native_episode():
    """(b): the genome's network in NumPy, fed the env's observations, acts as the native brain
    did, over the first 20 control steps."""
    genome, episode = genome_of("flatfish", seed=5)
    p = episode.layout.unpack(genome)
    rec = record(genome, episode)
    env = gymnasium.make("aquaevo/Flatfish-v0", phases=list(p["phi"]))
    obs, _ = env.reset()
    for t in range(20):
        h = np.tanh(obs @ p["W1"] + (p["b1"] if p["b1"] is not None else 0))
        action = np.tanh(h @ p["W2"] + (p["b2"] if p["b2"] is not None else 0))
        np.testing.assert_allclose(action, rec.outputs[t], rtol=0, atol=1e-9)
        obs, *_ = env.step(action)


def test_seeding_gives_identical_episodes_and_the_env_pickles_mid_episode():
    def episode(env, seed):
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(30):
            out.append(env.step(env.action_space.sample())[0])
        return np.array(out)

    a = gymnasium.make("aquaevo/Eel-v0")
    b = gymnasium.make("aquaevo/Eel-v0")
    assert np.array_equal(episode(a, 7), episode(b, 7))
    env = gymnasium.make("aquaevo/Flatfish-v0").unwrapped
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for a_ in rng.uniform(-1, 1, (10, 6)):
        env.step(a_)
    clone = pickle.loads(pickle.dumps(env))
    for a_ in rng.uniform(-1, 1, (10, 6)):
        o1, r1, *_ = env.step(a_)
        o2, r2, *_ = clone.step(a_)
        assert np.array_equal(o1, o2) and r1 == r2
    assert clone.t == env.t == 20
    # Phototaxis: the light and the random stream of the lights to come travel with the copy
    env = gymnasium.make("aquaevo/Phototaxis-v0").unwrapped
    env.reset(seed=4)
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.light, env.light)
    assert np.array_equal(clone.reset()[1]["light"], env.reset()[1]["light"])


def test_the_vector_env_takes_one_seed_each_and_reports_its_lights():
    vec = gymnasium.make_vec("aquaevo/Phototaxis-v0", num_envs=3)
    _, info = vec.reset(seed=[7, 3, 9])
    singles = [gymnasium.make("aquaevo/Phototaxis-v0").reset(seed=s)[1]["light"]
               for s in (7, 3, 9)]
    assert np.array_equal(info["light"], np.array(singles))
    with pytest.raises(ValueError, match="reset needs 3 seeds, got 2"):
        vec.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="threads must be an integer >= 1"):
        gymnasium.make_vec("aquaevo/Flatfish-v0", num_envs=2, threads=0)


@pytest.mark.parametrize("env_id", ["aquaevo/Flatfish-v0", "aquaevo/Phototaxis-v0"])
def test_the_vector_env_equals_single_envs_step_for_step_across_autoresets(env_id):
    """Sub-env i seeded with seed + i; for Phototaxis each reset draws that sub-env's light."""
    n, steps = 5, 4
    settings = {"task": {"steps": steps}}
    vec = gymnasium.make_vec(env_id, num_envs=n, settings=settings)
    assert type(vec).__name__ == "AquaevoVectorEnv"
    assert vec.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
    single = [gymnasium.make(env_id, settings=settings) for _ in range(n)]
    obs, _ = vec.reset(seed=10)
    assert np.array_equal(obs, np.array([e.reset(seed=10 + i)[0]
                                         for i, e in enumerate(single)]))
    rng = np.random.default_rng(0)
    pending = [False] * n
    resets = 0
    for _ in range(3 * steps + 2):
        actions = rng.uniform(-1.2, 1.2, (n, *vec.single_action_space.shape))  # out of the box
        # too: clipped alike
        obs, reward, term, trunc, _ = vec.step(actions)
        for i, env in enumerate(single):
            if pending[i]:  # Gymnasium's next-step autoreset
                o, r, te, tr = env.reset()[0], 0.0, False, False
                resets += 1
            else:
                o, r, te, tr, _ = env.step(actions[i])
            pending[i] = te or tr
            assert np.array_equal(o, obs[i]) and r == reward[i]
            assert (te, tr) == (term[i], trunc[i])
    assert resets >= 2 * n


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"settings": {"ga": {"population": 4}}}, "settings has section 'ga', which is not an episode"),
    ({"settings": {"task": {"stepz": 4}}}, "unknown config key task.stepz"),
    ({"settings": {"creature": {"kind": "eel"}}}, "this environment's creature is 'flatfish'"),
    ({"phases": [0.0, 1.0]}, "phases must be 3 finite numbers"),
    ({"settings": [1]}, "settings must be a dict of sections"),
])
def test_bad_env_kwargs_get_one_clear_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("aquaevo/Flatfish-v0", **kwargs)
    with pytest.raises(ValueError, match=message):
        gymnasium.make_vec("aquaevo/Flatfish-v0", num_envs=2, **kwargs)


def test_render_modes_other_than_rgb_array_are_refused():
    from aquaevo.gym.envs import AquaevoEnv

    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array'"):
        AquaevoEnv(render_mode="human")


def test_phototaxis_uses_the_recipes_creature():
    from pathlib import Path

    from aquaevo.experiment.settings import load_settings
    from aquaevo.gym import IDS, PHOTOTAXIS

    recipe = Path(__file__).resolve().parents[1] / "examples" / "phototaxis.toml"
    assert IDS[PHOTOTAXIS] == load_settings(recipe).episode.creature.kind == "shark"
    env = gymnasium.make(PHOTOTAXIS)
    assert env.unwrapped.task.episode.creature.kind == "shark"


def test_phototaxis_draws_a_light_from_the_tasks_distribution_at_every_reset():
    env = gymnasium.make("aquaevo/Phototaxis-v0")
    lights = [env.reset(seed=s)[1]["light"] for s in (1, 1, 2)]
    assert np.array_equal(lights[0], lights[1]) and not np.array_equal(lights[0], lights[2])
    start = np.array(env.unwrapped.task.episode.task.start)
    drawn = np.array([env.reset()[1]["light"] for _ in range(50)])
    d = np.linalg.norm(drawn - start, axis=1)
    assert np.all((d >= 2.0) & (d <= 4.0)) and len({tuple(x) for x in drawn}) == 50
    elevation = np.degrees(np.arcsin((drawn - start)[:, 1] / d))
    assert np.all(np.abs(elevation) <= 30 + 1e-9)
