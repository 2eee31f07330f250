"""The parametric body plan (``[creature] kind = "chain"``): its bendings, its fins, the fairness
rules (one volume for every body, servo torque from the joint's cross-section), its refusals and
its TOML round trip. What every creature must do (neutral, righted, sensors, a short evolution)
is in test_swimmers.py, with two chains among the built-ins."""

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from aquaevo.creature import ChainDesign, creature_from_dict, creature_to_dict
from aquaevo.creature.mjcf import geom_volume
from aquaevo.experiment.settings import _coerce
from aquaevo.task import EpisodeSettings, build_world


def model_of(chain):
    return build_world(EpisodeSettings(creature=chain), brain=False).model


def test_each_joint_bends_the_way_it_is_told():
    chain = ChainDesign(segments=((0.2, 0.08, 0.04),) * 4,
                        bending=("vertical", "lateral", "vertical", "lateral"),
                        joint_range=(10.0, 20.0, 30.0, 40.0), pectoral_fin=(0.08, 0.15))
    model = model_of(chain)
    axes = [model.jnt_axis[model.actuator_trnid[i, 0]].tolist() for i in range(model.nu)]
    assert axes == [[0, 0, 1], [0, 1, 0], [0, 0, 1], [0, 1, 0], [0, 0, 1], [0, 0, 1]]
    limits = [math.degrees(model.jnt_range[model.actuator_trnid[i, 0], 1]) for i in range(4)]
    assert limits == pytest.approx([10, 20, 30, 40])
    assert chain.actuator_names == ["m1", "m2", "m3", "m4", "m_fin_left", "m_fin_right"]
    assert chain.wave_actuators == ["m1", "m2", "m3", "m4"]


def test_one_volume_for_every_body_and_the_same_mass():
    """volume scales every length (fins and eyes included) by one factor: the built body has
    exactly that volume, hence the water's mass; a second scaling changes nothing."""
    for chain in (ChainDesign(volume=0.005),
                  ChainDesign(volume=0.005, segments=((0.4, 0.05, 0.05),) * 6,
                              bending=("lateral",) * 6, joint_range=(30.0,) * 6,
                              pectoral_fin=(0.1, 0.2))):
        model = model_of(chain)
        volume = sum(geom_volume(model, g) for g in range(model.ngeom) if model.geom_bodyid[g])
        assert volume == pytest.approx(0.005, rel=1e-12)
        assert model.body_mass.sum() == pytest.approx(chain.density * 0.005, rel=1e-12)
        again = ChainDesign(**{**vars(chain)})
        assert again == chain
    small, big = ChainDesign(), ChainDesign(volume=8 * ChainDesign().body_volume)
    assert big.length == pytest.approx(2 * small.length)
    assert big.eye_radius == pytest.approx(2 * small.eye_radius)


def test_servo_torque_grows_with_the_joints_cross_section():
    chain = ChainDesign(motor_torque_per_area=1000.0)
    boxes = [chain.head, *chain.segments]
    expected = [1000.0 * min(a[1] * a[2], b[1] * b[2])
                for a, b in zip(boxes[:-1], boxes[1:], strict=True)]
    model = model_of(chain)
    assert model.actuator_forcerange[:, 1].tolist() == pytest.approx(expected)
    # the default gives the fish's first hinge (its rear body: 0.09 x 0.045 m) the fish's 20 N m
    assert ChainDesign().motor_torque_per_area * 0.09 * 0.045 == pytest.approx(20.25)


def test_the_fins_are_where_they_belong():
    chain = ChainDesign(pectoral_fin=(0.08, 0.15))
    model = model_of(chain)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    head = model.body("seg0").id
    tip = model.site("tip").id
    axis = data.xmat[head].reshape(3, 3)[:, 0]
    front = data.xpos[head] @ axis + chain.head[0] / 2
    assert front - data.site_xpos[tip] @ axis == pytest.approx(chain.length)  # behind the caudal
    for side, sign in (("left", -1), ("right", 1)):
        fin = model.body(f"fin_{side}").id
        assert model.body_parentid[fin] == head
        assert sign * (data.xpos[fin] - data.xpos[head])[2] > chain.head[2] / 2
    without = ChainDesign(caudal_fin=(0, 0))
    assert without.length == pytest.approx(sum(s[0] for s in [without.head, *without.segments]))
    assert "caudal_fin" not in [model_of(without).geom(g).name
                                for g in range(model_of(without).ngeom)]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"segments": ((0.2, 0.1, 0.05),)}, "creature.segments must list 2 to 8 boxes"),
    ({"segments": ((0.2, 0.1, 0.05),) * 9}, "creature.segments must list 2 to 8 boxes"),
    ({"bending": ("lateral", "sideways", "lateral")}, "creature.bending must list 3 of"),
    ({"bending": ("lateral",)}, "creature.bending must list 3 of"),
    ({"joint_range": (30.0, 40.0, 95.0)}, r"creature.joint_range must list 3 limits in \(0, 90\]"),
    ({"caudal_fin": (0.1, 0.0)}, r"creature.caudal_fin must be two lengths > 0 \(m\), or \[0, 0\]"),
    ({"head": (0.3, 0.1)}, r"creature.head must be 3 lengths \(m\)"),
    ({"head": (0.05, 0.12, 0.06)}, "creature.eye_radius .* does not fit on the head"),
    ({"pectoral_fin": (0.5, 0.1)}, "creature.pectoral_fin's chord .* must fit on the head"),
    ({"volume": -1.0}, "creature.volume must be a finite number > 0"),
    ({"motor_torque_per_area": 0.0}, "creature.motor_torque_per_area must be a finite number"),
    ({"joint_spring": (0.0, 2.0)}, r"creature.joint_spring must list 3 numbers >= 0"),
    ({"joint_spring": (0.0, -2.0, 0.0)}, r"creature.joint_spring must list 3 numbers >= 0"),
    ({"joint_spring": (1.0, 2.0, 3.0)}, "a body without a servo cannot swim"),
])
def test_a_body_that_cannot_be_built_is_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ChainDesign(**kwargs)


def test_the_chain_round_trips_through_its_toml_table():
    chain = ChainDesign(volume=0.004, bending=("vertical", "lateral", "lateral"),
                        pectoral_fin=(0.07, 0.12))
    table = creature_to_dict(chain)
    assert table["kind"] == "chain" and table["bending"] == ["vertical", "lateral", "lateral"]
    back = creature_from_dict(table, _coerce)
    assert back == chain
    assert np.isclose(back.body_volume, 0.004, rtol=1e-12)


def test_the_body_genome_has_one_length_and_decodes_within_its_bounds():
    """Any real genes decode to a buildable chain of the genome's volume, with a padded brain
    (one genome length for every body), its counts, sizes and ranges inside the bounds."""
    from aquaevo.creature.chain import MAX_SEGMENTS, ChainGenome

    template = ChainDesign(segments_bounds=(3, 6), joint_range_bounds=(20.0, 50.0))
    genome = ChainGenome(template, volume=0.005)
    assert genome.size == 50
    rng = np.random.default_rng(2)
    sizes, keys = set(), set()
    for scale in (0.5, 2.0, 50.0):  # extreme genes saturate at the bounds
        for genes in rng.normal(size=(40, genome.size)) * scale:
            body = genome.decode(genes)
            assert body == genome.decode(genes.copy())
            assert 3 <= len(body.segments) <= 6 and body.padded_brain
            assert all(20.0 <= r <= 50.0 for r in body.joint_range)
            assert body.body_volume == pytest.approx(0.005, rel=1e-12)
            world = build_world(EpisodeSettings(creature=body))
            sizes.add(world.layout.size)
            keys.add(genome.layout_key(body))
    assert len(sizes) == 1  # every body, one brain
    assert {k[0] for k in keys} == {3, 4, 5, 6} and {k[2] for k in keys} == {False, True}
    assert MAX_SEGMENTS == 8
    with pytest.raises(ValueError, match="a chain's body genes must be 50 finite numbers"):
        genome.decode(np.zeros(49))


def test_fin_share_max_shrinks_an_evolved_bodys_fins_to_it_and_nothing_else():
    """creature.fin_share_max: a decoded body's fin plates (planform scaled alike) hold at most
    that share of its volume; the rest of the body, its volume and its plan are as without it,
    and a body under the bound decodes as without it, exactly."""
    from aquaevo.creature.chain import ChainGenome

    free, capped = (ChainGenome(ChainDesign(fin_share_max=m), volume=0.005) for m in (None, 0.1))
    rng = np.random.default_rng(4)
    shrunk = 0
    for genes in rng.normal(size=(200, free.size)) * 1.5:
        a, b = free.decode(genes), capped.decode(genes)
        assert b.body_volume == pytest.approx(0.005, rel=1e-12)
        assert b.fin_volume <= 0.1 * b.body_volume * (1 + 1e-12)
        assert (a.has_caudal, a.has_pectoral, a.bending) == (b.has_caudal, b.has_pectoral,
                                                             b.bending)
        if a.fin_volume <= 0.1 * a.body_volume:
            assert a == replace(b, fin_share_max=None)
        else:
            shrunk += 1
            assert b.fin_volume == pytest.approx(0.1 * b.body_volume, rel=1e-9)
            with np.errstate(invalid="ignore"):
                ratio = np.array(b.caudal_fin + b.pectoral_fin) / np.array(a.caudal_fin +
                                                                          a.pectoral_fin)
            ratio = ratio[np.isfinite(ratio)]  # (absent fins: 0 / 0)
            assert np.allclose(ratio, ratio[0]) and ratio[0] < 1  # the planform scaled alike
            head = np.array(b.head) / np.array(a.head)
            assert np.allclose(head, head[0]) and head[0] > 1  # the rest grows to the volume
    assert shrunk > 10
    with pytest.raises(ValueError, match=r"creature.fin_share_max must be a number in \(0, 1\)"):
        ChainDesign(fin_share_max=1.5)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"segments_bounds": (1, 8)}, r"creature.segments_bounds must be two integers lo <= hi "
                                  r"within \[2, 8\]"),
    ({"segments_bounds": (5, 4)}, "creature.segments_bounds must be two integers"),
    ({"length_bounds": (0.3, 0.1)}, "creature.length_bounds must be two numbers 0 < lo <= hi"),
    ({"joint_range_bounds": (10.0, 120.0)}, "creature.joint_range_bounds must be two numbers "
                                            "0 < lo <= hi <= 90"),
    ({"caudal_fin_bounds": ((0.02, 0.2),)}, "creature.caudal_fin_bounds must be two pairs"),
])
def test_bad_gene_bounds_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ChainDesign(**kwargs)


def test_a_body_whose_parts_overlap_at_rest_is_refused():
    """parts_at_rest is the compiled body (every geom's place and size at rest, in the head's
    frame); two parts on different bodies that overlap are refused, parts that only touch (every
    joint's faces, the fins' roots) are not."""
    chain = ChainDesign(pectoral_fin=(0.08, 0.15))
    model = model_of(chain)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    head = model.body("seg0").id
    geoms = {model.geom(g).name: g for g in range(model.ngeom) if model.geom_bodyid[g]}
    names = {"head": "box0_dorsal", "eye_left": "eye_left_ball", "segments[0]": "box1",
             "caudal_fin": "caudal_fin", "pectoral_fin (left)": "fin_left"}
    for name, _body, centre, half in chain.parts_at_rest():
        if name not in names:
            continue
        g = geoms[names[name]]
        local = data.xmat[head].reshape(3, 3).T @ (data.geom_xpos[g] - data.xpos[head])
        if name == "head":  # two halves: the upper one's centre is a quarter height up
            local[1] -= chain.head[1] / 4
            assert model.geom_size[g] == pytest.approx(np.array(half) * [1, 0.5, 1])
        elif name.startswith("eye"):
            assert model.geom_size[g][0] == pytest.approx(half[0])
        else:
            assert model.geom_size[g] == pytest.approx(half)
        assert local == pytest.approx(centre, abs=1e-12)

    class Overlapping(ChainDesign):
        def parts_at_rest(self):
            parts = super().parts_at_rest()
            name, body, centre, half = parts[3]  # the first segment, moved into the head
            return parts[:3] + [(name, body, (centre[0] + 0.05, 0.0, 0.0), half)] + parts[4:]

    with pytest.raises(ValueError, match="the head and the segments\\[0\\] overlap at rest"):
        Overlapping()


def test_a_passive_joint_is_a_spring_of_its_frequency_and_has_no_servo():
    """joint_spring f > 0: the hinge has no servo and a spring k = I (2 pi f)^2, I its inertia
    at rest with the rest free; so the body's spring mode rate is 2 pi f, and, servos off and
    no water, the joint rings freely at f (measured from its zero crossings)."""
    from aquaevo.creature.base import spring_mode_rate

    chain = ChainDesign(joint_spring=(0.0, 2.5, 0.0), bending=("lateral", "vertical", "lateral"),
                        pectoral_fin=(0.08, 0.15), padded_brain=True)
    assert chain.actuator_names == ["m1", "m3", "m_fin_left", "m_fin_right"]
    assert chain.wave_actuators == ["m1", "m3"] and chain.wave_joints == ["j1", "j2", "j3"]
    assert chain.brain_slots == ([0, 2, 8, 9], 10)
    model = model_of(chain)
    assert model.nu == 4 and [model.actuator_trnid[i, 0] for i in range(2)] == [1, 3]
    assert model.jnt_stiffness[2] > 0 and model.jnt_stiffness[[0, 1, 3, 4, 5]].tolist() == [0] * 5
    assert spring_mode_rate(model) == pytest.approx(2 * math.pi * 2.5, rel=1e-9)
    spec = mujoco.MjSpec()  # no water, no gravity, servos off: every joint free
    chain.build(spec, (0.0, 0.0, 0.0))
    spec.option.gravity = [0, 0, 0]
    spec.option.timestep = 1e-4
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    dry = spec.compile()
    dry.actuator_gainprm[:] = 0
    dry.actuator_biasprm[:] = 0
    data = mujoco.MjData(dry)
    data.qpos[dry.jnt_qposadr[2]] = 0.01
    angle = []
    for _ in range(12_000):  # 1.2 s: 3 periods
        mujoco.mj_step(dry, data)
        angle.append(data.qpos[dry.jnt_qposadr[2]])
    angle = np.array(angle)
    up = np.flatnonzero((angle[:-1] < 0) & (angle[1:] >= 0))
    assert len(up) >= 2
    assert 1 / (np.diff(up).mean() * 1e-4) == pytest.approx(2.5, rel=0.01)


def test_the_body_genome_with_springs_chooses_each_joints_servo_or_spring():
    """passive_joints: 16 more genes, after the 50 of a chain with a servo on every joint,
    which decode to the same body but its springs; a spring's frequency within its bounds; a
    body left without a servo is refused (ValueError: scored worst, counted)."""
    from aquaevo.creature.chain import ChainGenome

    plain = ChainGenome(ChainDesign(), volume=0.005)
    sprung = ChainGenome(ChainDesign(passive_joints=True, spring_frequency_bounds=(1.5, 4.0)),
                         volume=0.005)
    assert (plain.size, sprung.size) == (50, 66)
    rng = np.random.default_rng(5)
    passive = []
    for genes in rng.normal(size=(60, 66)):
        genes[48] = -5.0  # no pectoral fins: a body may then have no servo
        try:
            body = sprung.decode(genes)
        except ValueError as err:
            assert "without a servo cannot swim" in str(err)
            assert all(g > 0 for g in genes[50:50 + 2 * len(plain.decode(genes[:50]).segments):2])
            continue
        same = plain.decode(genes[:50])
        assert replace(body, joint_spring=(), passive_joints=False,
                       spring_frequency_bounds=same.spring_frequency_bounds) == same
        n = len(body.segments)
        assert body.passive == [g > 0 for g in genes[50:50 + 2 * n:2]]
        assert all(f == 0 or 1.5 <= f <= 4.0 for f in body.joint_spring)
        passive.append(sum(body.passive))
    assert min(passive) == 0 and max(passive) >= 2
    with pytest.raises(ValueError, match="must be 66 finite numbers"):
        sprung.decode(np.zeros(50))
