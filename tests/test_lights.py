"""The light per simulation (issue 11, item 1): a mocap body whose position each simulation holds,
so that one batch evaluates a population on several lights, bit-identically to worlds built with
each light, and the default (one fixed light) unchanged."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.creature import EelDesign
from aquaevo.evaluate import Evaluator, evaluate_serial, light_mocap, record
from aquaevo.task import EpisodeSettings, TaskSettings, build_world
from aquaevo.validate_creature import random_genomes

LIGHTS = np.array([[5.5, 5.0, 0.0], [-2.0, 6.0, 1.5], [0.5, 4.0, -3.0]])


@pytest.mark.parametrize("creature", [None, EelDesign()], ids=["flatfish", "eel"])
def test_a_batch_of_population_x_lights_equals_one_world_per_light(creature):
    settings = EpisodeSettings(task=TaskSettings(steps=120))
    if creature is not None:
        settings = replace(settings, creature=creature)
    genomes = random_genomes(settings, 3, seed=2)
    fitness, diverged = Evaluator(settings, threads=2).evaluate_lights(genomes, LIGHTS)
    assert fitness.shape == (3, 3) and not diverged.any()
    for k, light in enumerate(LIGHTS):
        moved = replace(settings, task=replace(settings.task, light=tuple(light)))
        one = Evaluator(moved, threads=1).evaluate(genomes, reuse=False).fitness
        assert fitness[:, k].tolist() == one.tolist()  # bit for bit
        world = build_world(settings)  # the run's world, the light set in its state
        assert record(genomes[0], world=world, light=light).fitness == fitness[0, k]
    assert len(set(fitness[0].tolist())) == 3  # the lights matter


def test_the_default_light_is_the_task_light_and_the_mocap_body_feels_no_water():
    settings = EpisodeSettings(task=TaskSettings(steps=60))
    world = build_world(settings)
    model = world.model
    data = mujoco.MjData(model)
    np.testing.assert_array_equal(data.mocap_pos[light_mocap(model)], settings.task.light)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "light")
    assert model.body_geomnum[body] == 0  # only a site: nothing for the water to act on
    genome = random_genomes(settings, 1, seed=4)
    plain = Evaluator(settings).evaluate(genome, reuse=False).fitness[0]
    assert plain == evaluate_serial(genome[0], world)
    assert Evaluator(settings).evaluate_lights(genome, [settings.task.light])[0][0, 0] == plain


def test_bad_lights_are_refused():
    ev = Evaluator(EpisodeSettings(task=TaskSettings(steps=10)))
    genome = random_genomes(ev.settings, 1)
    with pytest.raises(ValueError, match=r"lights must be a \(K, 3\) array"):
        ev.evaluate_lights(genome, [[1.0, 2.0]])
    with pytest.raises(ValueError, match="finite"):
        ev.evaluate_lights(genome, [[np.nan, 2.0, 0.0]])


def test_the_plugin_refuses_a_light_body_that_is_not_mocap():
    from aquaevo.task.world import build_spec

    spec = build_spec(EpisodeSettings())
    plugin = next(p for p in spec.plugins if p.name == "brain")
    plugin.config = {**plugin.config, "light_body": "seg0"}
    with pytest.raises(Exception, match="config key 'light_body' must name a mocap body"):
        spec.compile()
