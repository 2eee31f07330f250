"""A user's MJCF creature (kind = "mjcf"): the contract, the shipped example, the run's copy, and
every refusal, each one line naming the element, with no run directory left behind."""

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from aquaevo.creature import MjcfCreature
from aquaevo.evaluate import record
from aquaevo.experiment.rundir import load_elite, saved_settings
from aquaevo.experiment.settings import load_settings
from aquaevo.task import EpisodeSettings, build_world
from aquaevo.tools.replay import replay_data

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "creature.xml"
SMALL = ["--generations", "2", "--population", "12", "--steps", "60", "--quiet"]


def aquaevo(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "aquaevo.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


BODY = """<body name="head" {root_attrs}>
      {root_joint}
      <geom name="hull" type="box" size="0.15 0.05 0.05" density="998.203"/>
      {eyes}
      <body name="tail" pos="-0.3 0 0">
        <joint name="j1" type="{joint_type}" axis="0 1 0" range="-40 40"/>
        <geom name="fin" type="{geom_type}" size="0.15 0.05 0.01" density="998.203"/>
      </body>
    </body>"""


def creature_xml(*, bodies=1, root_joint="", joint_type="hinge", geom_type="box", eyes=2,
                 actuators='<velocity name="m1" joint="j1" kv="1"/>', extra="", inside=""):
    eye_sites = "\n      ".join(f'<site name="eye{i}" pos="0.1 0 {0.05 * i}"/>'
                                for i in range(eyes))
    body = BODY.format(root_attrs="", root_joint=root_joint, joint_type=joint_type,
                       geom_type=geom_type, eyes=eye_sites)
    world = "\n    ".join([body] + [body.replace('name="', f'name="b{k}_')
                                     for k in range(1, bodies)])
    return (f'<mujoco model="test">\n  <compiler angle="degree"/>\n  {extra}\n'
            f'  <worldbody>\n    {world}\n    {inside}\n  </worldbody>\n'
            f'  <actuator>{actuators}</actuator>\n</mujoco>\n')


def test_the_example_follows_the_contract():
    creature = MjcfCreature(path=str(EXAMPLE))
    assert creature.body_names == ["head", "tail", "fin"]
    assert creature.actuator_names == ["m1", "m2"]
    assert creature.sensor_names == ["eye_left", "eye_right"]
    assert creature.tip_site == "tip"
    assert creature.density_warning() is None
    world = build_world(EpisodeSettings(creature=creature))
    model = world.model
    assert model.nu == 2 and world.layout.n_in == 7 * 2 + 4 * 2
    head = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
    assert model.jnt_type[model.body_jntadr[head]] == mujoco.mjtJoint.mjJNT_FREE  # added
    np.testing.assert_array_equal(model.body_pos[head], [0, 5, 0])  # at the task's start
    # the servo rule replaced kv = 1: kv_i (M^-1)_ii = 1 / tau
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    inv = np.linalg.inv(full)
    for i in range(2):
        dof = model.jnt_dofadr[model.actuator_trnid[i, 0]]
        assert model.actuator_gainprm[i, 0] * inv[dof, dof] == pytest.approx(1 / 0.008)
    # force ranges: the file's where given, else motor_torque
    assert model.actuator_forcerange[:2].tolist() == [[-20, 20], [-10, 10]]
    kept = build_world(EpisodeSettings(creature=MjcfCreature(path=str(EXAMPLE),
                                                             keep_gains=True))).model
    assert kept.actuator_gainprm[:2, 0].tolist() == [1.0, 1.0]
    # neutral: it stays where it is
    bare = build_world(EpisodeSettings(creature=creature), brain=False).model
    d = mujoco.MjData(bare)
    mujoco.mj_step(bare, d, nstep=240)
    assert np.linalg.norm(d.qpos[:3] - [0, 5, 0]) < 1e-5


def test_the_example_evolves_and_the_run_keeps_its_own_copy(tmp_path):
    src = tmp_path / "mine"
    src.mkdir()
    shutil.copy(EXAMPLE, src / "swimmer.xml")
    (tmp_path / "exp.toml").write_text('[creature]\nkind = "mjcf"\npath = "mine/swimmer.xml"\n')
    run = tmp_path / "run"
    out = aquaevo("evolve", "--config", tmp_path / "exp.toml", "--out", run, *SMALL)
    assert out.returncode == 0, out.stderr
    copy = run / "creature.xml"
    assert copy.read_bytes() == EXAMPLE.read_bytes()
    config = (run / "config.toml").read_text()
    assert 'path = "creature.xml"' in config
    assert hashlib.sha256(copy.read_bytes()).hexdigest() in config
    (src / "swimmer.xml").unlink()  # the run no longer needs the original
    assert aquaevo("evolve", "--resume", run, "--quiet").returncode == 0
    out = aquaevo("replay", run)
    assert out.returncode == 0 and "identical, bit for bit" in out.stdout, out.stderr
    out = aquaevo("analyze", run, "--json")
    assert out.returncode == 0, out.stderr
    assert '"creature": "mjcf"' in out.stdout
    # a changed copy is refused on resume, naming the file
    copy.write_text(copy.read_text() + "<!-- edited -->\n")
    out = aquaevo("evolve", "--resume", run, "--quiet")
    assert out.returncode == 2
    assert "creature.xml was changed after the run started" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_command_line_path_is_relative_to_the_current_directory(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "swimmer.xml")
    out = aquaevo("evolve", "--creature", "swimmer.xml", "--out", "run", *SMALL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert saved_settings(tmp_path / "run").creature.kind == "mjcf"


def test_mesh_files_are_copied_beside_the_runs_copy(tmp_path):
    (tmp_path / "meshes").mkdir()
    # a closed box-shaped OBJ mesh, 0.3 x 0.1 x 0.02 m
    v = [(x, y, z) for x in (-0.15, 0.15) for y in (-0.05, 0.05) for z in (-0.01, 0.01)]
    faces = [(1, 2, 4, 3), (5, 7, 8, 6), (1, 5, 6, 2), (3, 4, 8, 7), (1, 3, 7, 5), (2, 6, 8, 4)]
    (tmp_path / "meshes" / "fin.obj").write_text(
        "".join(f"v {x} {y} {z}\n" for x, y, z in v)
        + "".join(f"f {a} {b} {c}\nf {a} {c} {d}\n" for a, b, c, d in faces))
    xml = creature_xml(geom_type="mesh",
                       extra='<compiler meshdir="meshes"/><asset><mesh name="fin" '
                             'file="fin.obj"/></asset>').replace(
        'type="mesh" size="0.15 0.05 0.01"', 'type="mesh" mesh="fin"')
    (tmp_path / "mesh.xml").write_text(xml)
    run = tmp_path / "run"
    out = aquaevo("evolve", "--creature", tmp_path / "mesh.xml", "--out", run, *SMALL)
    assert out.returncode == 0, out.stderr
    assert (run / "creature" / "fin.obj").read_bytes() == \
        (tmp_path / "meshes" / "fin.obj").read_bytes()
    shutil.rmtree(tmp_path / "meshes")
    settings = saved_settings(run).episode
    assert settings.creature.sha256 != hashlib.sha256((run / "creature.xml").read_bytes()) \
        .hexdigest()  # the meshes are in the digest too
    genome, info = load_elite(run, settings.layout.size)
    world = build_world(settings)
    assert record(genome, world=world).fitness == info["fitness"]
    page = replay_data(record(genome, world=world), world)
    meshes = [g for b in page["bodies"] for g in b["geoms"] if g["type"] == "mesh"]
    assert len(meshes) == 1 and len(meshes[0]["faces"]) == 3 * 12
    assert len(meshes[0]["vertices"]) == 3 * 8
    # a changed mesh file of the copy is refused on resume, in one line
    with open(run / "creature" / "fin.obj", "a") as f:
        f.write("# edited\n")
    out = aquaevo("evolve", "--resume", run, "--quiet")
    assert out.returncode == 2 and "was changed after the run started" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_a_creature_of_another_density_is_accepted_with_a_warning(tmp_path):
    (tmp_path / "heavy.xml").write_text(creature_xml().replace("998.203", "1200"))
    out = aquaevo("evolve", "--creature", tmp_path / "heavy.xml", "--out", tmp_path / "run",
                  *SMALL)
    assert out.returncode == 0, out.stderr
    assert "warning: the creature's mean density is 1200.0 kg/m^3, +20.2 % from the water's" \
        in out.stderr and "sink" in out.stderr
    assert "mean density" in (tmp_path / "run" / "run.log").read_text()


REFUSALS = {
    "does_not_parse": ("<mujoco><worldbody><body></mujoco>", "does not parse as XML"),
    "no_body": ('<mujoco><worldbody/><actuator/></mujoco>',
                "the worldbody must hold exactly one body (the creature's root, its head), it "
                "holds 0"),
    "two_roots": (creature_xml(bodies=2, actuators='<velocity joint="j1" kv="1"/>'),
                  "it holds 2"),
    "root_joint_not_free": (creature_xml(root_joint='<joint name="swing" type="hinge"/>'),
                            'joint "swing" of the root body is not a free joint'),
    "capsule": (creature_xml(geom_type="capsule"),
                'geom "fin" is a capsule; the water supports box, sphere and mesh geoms only'),
    "no_eye": (creature_xml(eyes=0), "has 0 eye sites (sites named eye...); a creature needs "
                                     "1 to 8"),
    "nine_eyes": (creature_xml(eyes=9), "has 9 eye sites"),
    "no_servo": (creature_xml(actuators=""), "has no actuator; the brain needs 1 to 16 "
                                             "velocity servos on hinge joints"),
    "seventeen_servos": (creature_xml(actuators='<velocity joint="j1" kv="1"/>' * 17),
                         "has 17 actuators; the brain supports at most 16"),
    "motor": (creature_xml(actuators='<motor name="push" joint="j1"/>'),
              'actuator "push" is not a velocity servo on a hinge joint'),
    "position": (creature_xml(actuators='<position joint="j1" kp="3"/>'),
                 "actuator #0 (unnamed) is not a velocity servo on a hinge joint"),
    "slide": (creature_xml(joint_type="slide", actuators='<velocity name="m" joint="j1" '
                                                         'kv="1"/>'),
              'actuator "m" is not a velocity servo on a hinge joint'),
    "option": (creature_xml(extra='<option timestep="0.001"/>'),
               "<option> is not allowed in a creature"),
    "water_plugin": (creature_xml(extra='<extension><plugin plugin="aquaevo.water"><instance '
                                        'name="w"/></plugin></extension>'),
                     "the plugin aquaevo.water is not allowed in a creature"),
    "missing_file": (None, "does not exist"),
    "include": (creature_xml(extra='<include file="more.xml"/>'),
                "<include> is not supported in a creature"),
    "texture_file": (creature_xml(extra='<asset><texture name="t" type="2d" file="t.png"/>'
                                        '</asset>'), "<texture file> is not supported"),
    "root_in_a_frame": (creature_xml().replace('<body name="head" >', '<frame pos="1 2 3">'
                                               '<body name="head">').replace(
        "</body>\n    \n  </worldbody>", "</body></frame>\n  </worldbody>"),
        "not inside a <frame>"),
    "gear": (creature_xml(actuators='<velocity name="g" joint="j1" kv="1" gear="2"/>'),
             'actuator "g" has gear 2 0 0 0 0 0; a servo must have gear 1'),
    "reserved_name": (creature_xml().replace('name="hull"', 'name="light"'),
                      'the name "light" (a <geom>) is the world\'s own'),
    "mesh_outside": (creature_xml(geom_type="mesh", extra='<asset><mesh name="fin" '
                                                          'file="../fin.obj"/></asset>').replace(
        'type="mesh" size="0.15 0.05 0.01"', 'type="mesh" mesh="fin"'),
        "names the file '../fin.obj'; give it relative to the creature file"),
}


@pytest.mark.parametrize("case", sorted(REFUSALS))
def test_every_refusal_is_one_line_and_leaves_no_run(case, tmp_path):
    xml, message = REFUSALS[case]
    path = tmp_path / f"{case}.xml"
    if xml is not None:
        path.write_text(xml)
    for how in ("flag", "config"):
        run = tmp_path / f"run-{how}"
        if how == "flag":
            out = aquaevo("evolve", "--creature", path, "--out", run, *SMALL)
        else:
            (tmp_path / "c.toml").write_text(f'[creature]\nkind = "mjcf"\npath = "{path.name}"\n')
            out = aquaevo("evolve", "--config", tmp_path / "c.toml", "--out", run, *SMALL)
        assert out.returncode == 2, (case, out.stdout)
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (case, out.stderr)
        assert path.name in lines[0]
        assert not run.exists()


def test_settings_keys_of_the_mjcf_kind(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "c.xml")
    (tmp_path / "a.toml").write_text('[creature]\nkind = "mjcf"\npath = "c.xml"\n'
                                     'motor_time_constant = 0.01\n')
    settings = load_settings(tmp_path / "a.toml")
    assert settings.creature.path == str(tmp_path / "c.xml")
    assert settings.creature.motor_time_constant == 0.01
    (tmp_path / "b.toml").write_text('[creature]\nkind = "mjcf"\npath = "c.xml"\nsegments = 3\n')
    with pytest.raises(ValueError, match="creature.segments is a key of kind flatfish / eel / "
                                         "fish / shark / chain, not of kind mjcf"):
        load_settings(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text('[creature]\nkind = "mjcf"\n')
    with pytest.raises(ValueError, match="creature.path must name the creature's MJCF file"):
        load_settings(tmp_path / "c.toml")


def test_the_flag_replaces_only_the_path_of_a_configs_mjcf_creature(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "a.xml")
    (tmp_path / "b.xml").write_text(EXAMPLE.read_text().replace('range="-50 50"',
                                                                'range="-45 45"'))
    (tmp_path / "c.toml").write_text('[creature]\nkind = "mjcf"\npath = "a.xml"\n'
                                     "keep_gains = true\n")
    out = aquaevo("evolve", "--config", tmp_path / "c.toml", "--creature", "b.xml", "--out",
                  "run", *SMALL, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    creature = saved_settings(tmp_path / "run").creature
    assert creature.keep_gains is True  # the config's key stays
    assert (tmp_path / "run" / "creature.xml").read_text() == (tmp_path / "b.xml").read_text()


def test_a_sweep_of_an_mjcf_creature_resumes_from_the_runs_copy(tmp_path):
    """A sweep's run keeps its own copy of the file: run again (more generations), it resumes."""
    cfg = tmp_path / "tadpole.toml"
    cfg.write_text(f'[creature]\nkind = "mjcf"\npath = "{EXAMPLE}"\n[task]\nsteps = 30\n'
                   "[run]\ngenerations = 2\n")
    out = aquaevo("sweep", "--config", cfg, "--seeds", "0", "--out", tmp_path / "s")
    assert out.returncode == 0 and "tadpole-seed0: ran" in out.stdout, out.stderr
    cfg.write_text(cfg.read_text().replace("generations = 2", "generations = 3"))
    again = aquaevo("sweep", "--config", cfg, "--seeds", "0", "--out", tmp_path / "s")
    assert again.returncode == 0 and "tadpole-seed0: resumed" in again.stdout, again.stderr
    assert len((tmp_path / "s" / "tadpole-seed0" / "history.csv").read_text().splitlines()) == 4
