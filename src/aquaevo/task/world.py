"""The paper's world: y up, the origin a point on the bottom, water everywhere above it, the
flatfish starting at (0, 5, 0) and a light at (5.5, 5, 0).

Fitness, eq. (4), minimised: the sum over control steps t = 0..steps (901 terms for 900 steps) and
over the two sensors j of |P_light - P_j(t)|, the sensor positions being the eye centres. A
motionless flatfish scores about 901 x 2 x 5.4 = 9,800.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

from aquaevo.brain.config import PLUGIN_NAME as BRAIN_PLUGIN
from aquaevo.brain.config import BrainConfig, GenomeLayout
from aquaevo.creature import Creature, FlatfishDesign
from aquaevo.creature.base import substeps_in
from aquaevo.creature.morphology import MorphologySettings, body_genome
from aquaevo.physics import PhysicsSettings
from aquaevo.water.config import WaterConfig
from aquaevo.water.mjcf import add_water

GRAVITY = 9.80665  # m/s^2
LIGHT_BODY = "light"  # the mocap body (and site) whose position is each simulation's light


def _vec3(value, name: str) -> tuple[float, float, float]:
    try:
        vec = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be three numbers (x, y, z in m), got {value!r}") from None
    if len(vec) != 3 or not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in vec):
        raise ValueError(f"{name} must be three finite numbers (x, y, z in m, each within "
                         f"+-{MAX_COORDINATE:,.0f} m), got {value!r}")
    return vec


MAX_COORDINATE = 1e4  # m: a start or light farther from the origin overflows no sum, but is no
# swimming task


@dataclass(frozen=True)
class TaskSettings:
    start: tuple[float, float, float] = field(default=(0.0, 5.0, 0.0), metadata={
        "unit": "m", "valid": "x, y, z (y up, the bottom at y = 0), each within +-10,000",
        "doc": "the head's centre at t = 0"})
    light: tuple[float, float, float] = field(default=(5.5, 5.0, 0.0), metadata={
        "unit": "m", "valid": "x, y, z, each within +-10,000",
        "doc": "the light that fitness, eq. (4), measures to"})
    steps: int = field(default=900, metadata={
        "unit": "-", "valid": ">= 1", "doc": "control steps per episode (900: 15 s at 1/60 s)"})
    bottom_contact: bool = field(default=False, metadata={
        "unit": "-", "doc": "the creature collides with the bottom (costs twice as much per "
                            "step)"})
    n_lights: int = field(default=0, metadata={
        "unit": "-", "valid": "0-1024; excludes task.lights",
        "doc": "training over many lights: each genome is scored on K = n_lights lights drawn "
               "from the distribution below (also the held-out test's); 0: the single "
               "task.light"})
    light_distance_m: tuple[float, float] = field(default=(2.0, 4.0), metadata={
        "unit": "m", "valid": "[lo, hi], 0 < lo <= hi, lo beyond the creature's length",
        "doc": "a drawn light's distance from the start, uniform in [lo, hi]"})
    light_elevation_deg: float = field(default=30.0, metadata={
        "unit": "deg", "valid": "0-90, no light at or below the bottom",
        "doc": "a drawn light's elevation, uniform in angle within +-this"})
    resample_lights: bool = field(default=False, metadata={
        "unit": "-", "doc": "draw the K lights anew every generation (false: once per run)"})
    lights: tuple[tuple[float, float, float], ...] | None = field(default=None, metadata={
        "unit": "m", "valid": "a list of [x, y, z] above the bottom, beyond the creature's "
                             "length; excludes task.n_lights",
        "doc": "a fixed list of training lights instead of drawn ones; unset: none"})

    def __post_init__(self) -> None:
        if not isinstance(self.bottom_contact, bool):
            raise ValueError(f"task.bottom_contact must be true or false, got "
                             f"{self.bottom_contact!r}")
        object.__setattr__(self, "start", _vec3(self.start, "task.start"))
        object.__setattr__(self, "light", _vec3(self.light, "task.light"))
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 1:
            raise ValueError(f"task.steps must be an integer >= 1, got {self.steps!r}")
        n = self.n_lights
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 1024:
            raise ValueError(f"task.n_lights must be an integer in [0, 1024] (0: the single "
                             f"task.light), got {n!r}")
        try:
            lo, hi = (float(v) for v in self.light_distance_m)
        except (TypeError, ValueError):
            lo = hi = math.nan
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise ValueError(f"task.light_distance_m must be [lo, hi] with 0 < lo <= hi (m), "
                             f"got {self.light_distance_m!r}")
        object.__setattr__(self, "light_distance_m", (lo, hi))
        el = self.light_elevation_deg
        if isinstance(el, bool) or not isinstance(el, int | float) or not 0 <= el <= 90:
            raise ValueError(f"task.light_elevation_deg must be a number in [0, 90], got {el!r}")
        object.__setattr__(self, "light_elevation_deg", float(el))
        if not isinstance(self.resample_lights, bool):
            raise ValueError(f"task.resample_lights must be true or false, got "
                             f"{self.resample_lights!r}")
        if self.n_lights and self.start[1] - hi * math.sin(math.radians(el)) <= 0:
            raise ValueError(f"task.light_distance_m and task.light_elevation_deg put lights at "
                             f"or below the bottom (y <= 0) from the start {self.start}")
        if self.lights is not None:
            if self.n_lights:
                raise ValueError("task.lights and task.n_lights exclude each other; give one")
            if not self.lights:
                raise ValueError("task.lights must list at least one light [x, y, z] (m)")
            lights = tuple(_vec3(v, f"task.lights[{i}]") for i, v in enumerate(self.lights))
            for i, v in enumerate(lights):
                if v[1] <= 0:
                    raise ValueError(f"task.lights[{i}] = {list(v)} is at or below the bottom "
                                     "(y <= 0)")
            object.__setattr__(self, "lights", lights)

    @property
    def multi_light(self) -> bool:
        """Trained over several lights (n_lights or lights), not the single task.light."""
        return bool(self.n_lights) or self.lights is not None


@dataclass(frozen=True)
class EpisodeSettings:
    """Everything one episode depends on; frozen, saved with every run."""

    water: WaterConfig = field(default_factory=WaterConfig)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)
    creature: Creature = field(default_factory=FlatfishDesign)
    brain: BrainConfig = field(default_factory=BrainConfig)
    task: TaskSettings = field(default_factory=TaskSettings)
    morphology: MorphologySettings = field(default_factory=MorphologySettings)

    def __post_init__(self) -> None:
        if self.morphology.evolve:
            body_genome(self.creature)  # refuses a creature that is not a chain
        for name in self.brain.position_servos:
            if name not in self.creature.actuator_names:
                raise ValueError(f"brain.position_servos names {name!r}, which this "
                                 f"{self.creature.kind} does not have; its servos are "
                                 f"{', '.join(self.creature.actuator_names)}")
        if self.task.n_lights and self.task.light_distance_m[0] < self.creature.length:
            raise ValueError(f"task.light_distance_m = {list(self.task.light_distance_m)} puts "
                             f"lights inside the creature (its body length is "
                             f"{self.creature.length:.2f} m); start the range beyond it")
        for i, v in enumerate(self.task.lights or ()):
            if math.dist(v, self.task.start) < self.creature.length:
                raise ValueError(f"task.lights[{i}] = {list(v)} is inside the creature (within "
                                 f"its body length, {self.creature.length:.2f} m, of the start)")
        # a creature that declares its own substeps overrides physics.substeps; in a water that
        # sheds, one that does not runs at least SHEDDING_SUBSTEPS (aquaevo.creature.base)
        steps = substeps_in(self.creature, self.physics.substeps, self.water.shedding)
        if steps != self.physics.substeps:
            object.__setattr__(self, "physics", replace(self.physics, substeps=steps))

    @property
    def layout(self) -> GenomeLayout:
        """The brain's genome (for a body that evolves: the padded brain every body has)."""
        creature = replace(self.creature, padded_brain=True) if self.morphology.evolve \
            else self.creature
        slots = creature.brain_slots
        return self.brain.layout(creature.n_actuators, len(creature.sensor_names),
                                 slots[1] if slots else None)

    @property
    def position_indices(self) -> list[int]:
        """The actuator indices of the brain's position servos."""
        names = self.creature.actuator_names
        return [names.index(n) for n in self.brain.position_servos]

    @property
    def body_genes(self) -> int:
        """Genes of the body before the brain's (0 unless the body evolves)."""
        return body_genome(self.creature).size if self.morphology.evolve else 0

    @property
    def genome_size(self) -> int:
        """The whole genome: the body's genes (if it evolves), then the brain's."""
        return self.body_genes + self.layout.size

    def body_of(self, genome) -> tuple[EpisodeSettings, np.ndarray]:
        """The episode of one genome's body and that body's brain genes: for a body that
        evolves, its decoded chain (ValueError if it cannot be built); else this episode and the
        genome as it is."""
        genome = np.asarray(genome, dtype=np.float64)
        if not self.morphology.evolve:
            return self, genome
        if genome.shape != (self.genome_size,):
            raise ValueError(f"a genome must be a flat vector of {self.genome_size} floats (body "
                             f"{self.body_genes}, brain {self.layout.size}), got shape "
                             f"{genome.shape}")
        n = self.body_genes
        body = body_genome(self.creature).decode(genome[:n])
        return replace(self, creature=body, morphology=MorphologySettings()), genome[n:]


@dataclass(frozen=True)
class World:
    """A compiled world and what the evaluation needs to know of it."""

    model: mujoco.MjModel
    settings: EpisodeSettings
    layout: GenomeLayout
    sensor_sites: tuple[int, ...]
    brain_state: slice  # the brain plugin's plugin_state in data.plugin_state

    @property
    def light(self) -> np.ndarray:
        return np.array(self.settings.task.light)


def build_spec(settings: EpisodeSettings, *, brain: bool = True, water: bool = True,
               external: bool = False) -> mujoco.MjSpec:
    """The world as an ``MjSpec``; ``brain=False`` leaves the controls to the caller,
    ``water=False`` leaves the creature in vacuum (for benchmarks); ``external``: the network's
    outputs come from userdata (a Gymnasium agent's actions; aquaevo.gym), the rest of the brain
    as it is."""
    if external and brain and settings.brain.kind != "network":
        raise ValueError(f"brain.kind = {settings.brain.kind!r} has no network whose outputs a "
                         f"Gymnasium agent could set: use brain.kind = 'network'")
    spec = settings.creature.base_spec()
    spec.modelname = f"aquaevo_{settings.creature.kind}"
    spec.option.gravity = [0.0, -GRAVITY, 0.0]
    settings.physics.apply(spec)
    # a diverged simulation must stay diverged (and be scored), not be silently reset
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    if not settings.task.bottom_contact:
        # nothing can collide: skip the collision stage, whose broad phase alone costs ~0.6-0.8 us
        # of a ~4 us step although it finds no pair (the results are the same bit for bit)
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.visual.headlight.ambient = [0.4, 0.4, 0.45]
    # the bottom, its top face at y = 0. Contact with it is off by default: MuJoCo runs its whole
    # collision pipeline every step as soon as any pair of geoms can collide, which measured twice
    # the cost of a step, and a creature that swims towards the light (5 m above the bottom, at
    # its height) never comes near it. task.bottom_contact = true turns it on.
    spec.worldbody.add_geom(name="bottom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[50, 0.1, 50],
                            pos=[0, -0.1, 0], rgba=[0.55, 0.6, 0.5, 1], contype=0,
                            conaffinity=2 if settings.task.bottom_contact else 0)
    # the light: a marker that collides with nothing (world geoms feel no water)
    spec.add_texture(name="water", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.25, 0.45, 0.6],
                     rgb2=[0.0, 0.05, 0.12], width=256, height=256)
    spec.add_material(name="glow", rgba=[1.0, 0.9, 0.3, 1], emission=1.0)
    spec.worldbody.add_geom(name="light", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.08, 0, 0],
                            pos=list(settings.task.light), contype=0, conaffinity=0,
                            material="glow", group=2)
    spec.worldbody.add_light(name="lamp", pos=list(settings.task.light), castshadow=False,
                             diffuse=[1, 0.95, 0.7])
    # with added mass the water goes in first, so that the servo rule (kv = I / tau, computed as
    # the creature is built) sees the inertia the servos really drive: the body's and the water's
    early = water and settings.water.added_mass
    if early:
        add_water(spec, settings.water)
    settings.creature.build(spec, settings.task.start)
    if early:
        for body in spec.bodies:  # (add_water's rule, for the creature's bodies too)
            body.simple = 0
    # where the brain sees the light: a mocap body (no geom, so the water ignores it; after the
    # creature, whose bodies keep their ids) whose mocap_pos is each simulation's own state, so
    # that one batch can hold several lights
    target = spec.worldbody.add_body(name=LIGHT_BODY, mocap=True, pos=list(settings.task.light))
    target.add_site(name=LIGHT_BODY, size=[0.02, 0, 0], group=5)
    _add_cameras(spec, settings)
    if water and not early:
        add_water(spec, settings.water)
    if brain:
        layout = settings.layout
        spec.nuserdata = layout.n_out + layout.n_act if external else layout.size
        spec.activate_plugin(BRAIN_PLUGIN)
        plugin = spec.add_plugin(name="brain", plugin_name=BRAIN_PLUGIN, active=True)
        config = settings.brain.plugin_config(
            sensors=settings.creature.sensor_names, light=settings.task.light,
            substeps=settings.physics.substeps, light_body=LIGHT_BODY,
            slots=settings.creature.brain_slots,
            position=settings.position_indices)
        plugin.config = {**config, "external": "1"} if external else config
    return spec


def _camera_axes(view_dir: np.ndarray) -> list[float]:
    """xyaxes of a camera looking along view_dir with image right = world +x projected and image
    up = world +y projected (upright in the y-up world)."""
    z = -view_dir / np.linalg.norm(view_dir)  # MuJoCo cameras look along their -z
    up = np.array([0.0, 1.0, 0.0])
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return [*x, *y]


def _add_cameras(spec: mujoco.MjSpec, settings: EpisodeSettings) -> None:
    """``follow``: keeps the creature in view (tracks the head's subtree, fixed orientation);
    ``overview``: fixed, sees the start and the light from the side and above."""
    offset = np.array([0.0, 1.2, 3.2])  # beside (+z) and above the creature
    spec.body(settings.creature.root).add_camera(
        name="follow", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=list(offset),
        xyaxes=_camera_axes(-offset), fovy=45)
    start, light = np.array(settings.task.start), np.array(settings.task.light)
    tail = start - np.array([settings.creature.length, 0.0, 0.0])
    centre = (tail + light) / 2
    span = max(np.linalg.norm(light - tail), 1.0)
    eye = centre + np.array([0.0, 0.35, 1.0]) * span * 1.25
    spec.worldbody.add_camera(name="overview", pos=list(eye), xyaxes=_camera_axes(centre - eye),
                              fovy=45)


def build_world(settings: EpisodeSettings | None = None, *, brain: bool = True,
                external: bool = False) -> World:
    settings = settings or EpisodeSettings()
    if settings.morphology.evolve:
        raise ValueError("an episode whose body evolves has a world per genome: build the "
                         "world of EpisodeSettings.body_of(genome)[0]")
    try:
        model = build_spec(settings, brain=brain, external=external).compile()
    except ValueError as err:  # MuJoCo's compiler: its message on one line, the body named
        raise ValueError(f"the creature ({settings.creature.kind}) cannot be built: "
                         + " ".join(str(err).split())) from None
    sites = tuple(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
                  for n in settings.creature.sensor_names)
    state = slice(0, 0)
    for i in range(model.nplugin):
        if mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_PLUGIN, i) == "brain":
            adr = model.plugin_stateadr[i]
            state = slice(adr, adr + model.plugin_statenum[i])
    return World(model, settings, settings.layout, sites, state)
