"""``mjcf``: a user's creature from an MJCF file. The contract (docs/reference/creatures.md, example
``examples/creature.xml``):

- the worldbody holds exactly one body, the root: the head, placed at the task's start with its
  frame along the world's (forward +x, up +y); a free joint is added if it has none;
- every actuator is a ``velocity`` actuator on a hinge: a servo the brain drives, in file order;
  the servo rule (kv = I / tau) sets its gain unless ``keep_gains``; its force range is the
  file's, else ``motor_torque``;
- every site whose name starts with ``eye`` is a light sensor, in file order (1 to 8); a site
  ``tip`` marks the tail tip (else the rear-most point of the geoms);
- geoms are boxes, spheres or meshes; masses are the file's, buoyancy comes from the volumes;
- no ``<option>`` and no aquaevo plugin (the run sets both), no ``<include>`` and no files but
  meshes, no element named as one of the world's own (RESERVED_NAMES), servos with gear 1.

Everything else is refused with one line naming the element. Mesh files are read from a folder
``creature/`` beside the file when there is one (a run directory's copy), else from where the
file's ``<compiler meshdir>`` says.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import mujoco
import numpy as np

from aquaevo.creature.base import (
    MAX_EYES,
    MAX_SERVOS,
    WATER_DENSITY,
    BodyPlan,
    check_substeps,
    effective_inertias,
    positive,
    rest_geometry,
)

MESH_FOLDER = "creature"  # beside a run's creature.xml
ALLOWED_GEOMS = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
                 int(mujoco.mjtGeom.mjGEOM_MESH): "mesh"}


def _label(element, tag: str, index: int) -> str:
    name = getattr(element, "name", "")
    return f'{tag} "{name}"' if name else f"{tag} #{index} (unnamed)"


def _is_velocity_servo(act) -> bool:
    return (act.gaintype == mujoco.mjtGain.mjGAIN_FIXED
            and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE
            and act.dyntype == mujoco.mjtDyn.mjDYN_NONE
            and act.biasprm[0] == 0 and act.biasprm[1] == 0
            and act.biasprm[2] == -act.gainprm[0] and act.gainprm[0] > 0)


def geom_volume(model: mujoco.MjModel, g: int) -> float:
    """m^3: of a box, a sphere or a mesh (its triangles, as the water sees them)."""
    t = model.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return 8 * float(np.prod(model.geom_size[g]))
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return 4 / 3 * math.pi * float(model.geom_size[g, 0]) ** 3
    m = model.geom_dataid[g]
    vert = model.mesh_vert[model.mesh_vertadr[m]:model.mesh_vertadr[m] + model.mesh_vertnum[m]]
    face = model.mesh_face[model.mesh_faceadr[m]:model.mesh_faceadr[m] + model.mesh_facenum[m]]
    a, b, c = (vert[face[:, k]].astype(float) for k in range(3))
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6)


def sha256_of(path: Path, meshes: tuple[Path, ...] = ()) -> str:
    """SHA-256 of the file followed by its mesh files, in order (of the file alone without)."""
    digest = hashlib.sha256(path.read_bytes())
    for mesh in meshes:
        digest.update(mesh.read_bytes())
    return digest.hexdigest()


# names the world gives its own elements (task/world.py): a creature may not use them
RESERVED_NAMES = {"bottom", "light", "lamp", "water", "glow", "follow", "overview", "brain"}
OTHER_FILES = ("include", "texture", "hfield", "skin", "model")  # tags that may name a file


def _one_line(err: Exception) -> str:
    return " ".join(str(err).split())


@dataclass(frozen=True)
class CreatureFile:
    """What a checked creature file declares."""

    bodies: tuple[str, ...]
    actuators: tuple[str, ...]
    eyes: tuple[str, ...]
    tip: str | None
    meshes: tuple[Path, ...]  # mesh files, absolute
    mesh_names: tuple[str, ...]  # their file attributes (relative)
    mean_density: float  # kg/m^3, total mass over total geom volume
    length: float  # m, at rest along the root's x axis


def open_spec(path: Path) -> mujoco.MjSpec:
    """The file as an ``MjSpec`` with its mesh folder resolved (see the module docstring)."""
    spec = mujoco.MjSpec.from_file(str(path))
    folder = path.parent / MESH_FOLDER
    spec.meshdir = str(folder if folder.is_dir() else path.parent / spec.meshdir)
    return spec


# attributes that hold names, not numbers (a name may read as a number: "inf")
NAME_ATTRIBUTES = frozenset({"name", "class", "childclass", "joint", "joint1", "joint2", "target",
                             "site", "body", "body1", "body2", "mesh", "material", "texture",
                             "file", "meshdir", "texturedir", "tendon", "objname", "parent",
                             "geom", "geom1", "geom2", "plugin", "instance", "key", "value"})


def _finite_numbers(value: str) -> bool:
    """False when ``value`` is a list of numbers one of which is not finite."""
    try:
        numbers = [float(v) for v in value.split()]
    except ValueError:
        return True  # words, not numbers: MuJoCo's parser judges them
    return all(math.isfinite(v) for v in numbers)


def check_file(path: Path) -> CreatureFile:
    """Parse and check a creature file; ValueError with one line naming what is wrong."""
    where = f"creature file {path}"
    try:
        tree = ET.parse(path)
    except FileNotFoundError:
        raise ValueError(f"{where} does not exist") from None
    except (ET.ParseError, OSError) as err:
        raise ValueError(f"{where} does not parse as XML: {err}") from None
    for el in tree.iter():
        if el.tag in OTHER_FILES and (el.tag == "include" or el.get("file")):
            raise ValueError(f"{where}: <{el.tag}{' file' if el.tag != 'include' else ''}> is "
                             "not supported in a creature (the run copies the file and its "
                             "mesh files only); inline it")
        if el.get("name") in RESERVED_NAMES:
            raise ValueError(f"{where}: the name \"{el.get('name')}\" (a <{el.tag}>) is the "
                             f"world's own; rename it (reserved: "
                             f"{', '.join(sorted(RESERVED_NAMES))})")
        if el.tag == "worldbody" and any(child.tag == "frame" for child in el):
            raise ValueError(f"{where}: the worldbody must hold the creature's root body itself, "
                             "not inside a <frame> (the run places the root)")
        if el.tag == "option":
            raise ValueError(f"{where}: <option> is not allowed in a creature (the run sets the "
                             "timestep, integrator and gravity); remove it")
        if el.tag in ("plugin", "instance") and el.get("plugin", "").startswith("aquaevo."):
            raise ValueError(f"{where}: the plugin {el.get('plugin')} is not allowed in a "
                             f"creature (the run adds the water and the brain); remove it")
        for attr, value in el.attrib.items():
            if attr not in NAME_ATTRIBUTES and not _finite_numbers(value):
                label = f" name=\"{el.get('name')}\"" if el.get("name") else ""
                raise ValueError(f"{where}: <{el.tag}{label}> {attr}=\"{value}\" holds a number "
                                 "that is not finite (nan, inf or beyond a double); give finite "
                                 "numbers")
    try:
        spec = open_spec(path)
    except ValueError as err:
        raise ValueError(f"{where} is not valid MJCF: {_one_line(err)}") from None
    roots = list(spec.worldbody.bodies)
    if len(roots) != 1:
        raise ValueError(f"{where}: the worldbody must hold exactly one body (the creature's "
                         f"root, its head), it holds {len(roots)}")
    if spec.worldbody.geoms or spec.worldbody.sites:
        raise ValueError(f"{where}: the worldbody must hold only the creature's root body (move "
                         "its geoms and sites into a body)")
    root = roots[0]
    for j in root.joints:
        if j.type != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"{where}: {_label(j, 'joint', 0)} of the root body is not a free "
                             "joint; the root may have a free joint or none (one is added)")
    for i, g in enumerate(spec.geoms):
        if int(g.type) not in ALLOWED_GEOMS:
            raise ValueError(f"{where}: {_label(g, 'geom', i)} is a {g.type.name[7:].lower()}; "
                             "the water supports box, sphere and mesh geoms only")
    for i, m in enumerate(spec.meshes):
        if m.file and (Path(m.file).is_absolute() or ".." in Path(m.file).parts):
            raise ValueError(f"{where}: {_label(m, 'mesh', i)} names the file {m.file!r}; give "
                             "it relative to the creature file (or its meshdir), inside it")
    joints = {j.name: j for j in spec.joints if j.name}
    if not spec.actuators:
        raise ValueError(f"{where} has no actuator; the brain needs 1 to {MAX_SERVOS} velocity "
                         "servos on hinge joints")
    if len(spec.actuators) > MAX_SERVOS:
        raise ValueError(f"{where} has {len(spec.actuators)} actuators; the brain supports at "
                         f"most {MAX_SERVOS}")
    for i, a in enumerate(spec.actuators):
        joint = joints.get(a.target)
        if (a.trntype != mujoco.mjtTrn.mjTRN_JOINT or joint is None
                or joint.type != mujoco.mjtJoint.mjJNT_HINGE or not _is_velocity_servo(a)):
            raise ValueError(f"{where}: {_label(a, 'actuator', i)} is not a velocity servo on a "
                             "hinge joint; every actuator must be <velocity joint=\"HINGE\" "
                             "kv=\"...\"/>")
        if list(a.gear) != [1, 0, 0, 0, 0, 0]:
            raise ValueError(f"{where}: {_label(a, 'actuator', i)} has gear "
                             f"{' '.join(f'{g:g}' for g in a.gear)}; a servo must have gear 1 "
                             "(the servo rule and the brain's speeds are the joint's own)")
    eyes = [s.name for s in spec.sites if s.name.startswith("eye")]
    if not 1 <= len(eyes) <= MAX_EYES:
        raise ValueError(f"{where} has {len(eyes)} eye sites (sites named eye...); a creature "
                         f"needs 1 to {MAX_EYES}")
    tip = "tip" if any(s.name == "tip" for s in spec.sites) else None
    try:
        model = spec.copy().compile()
    except ValueError as err:
        raise ValueError(f"{where} does not compile: {_one_line(err)}") from None
    volume = sum(geom_volume(model, g) for g in range(model.ngeom))
    if volume <= 0:
        raise ValueError(f"{where} has no geom with a volume; the water needs boxes, spheres or "
                         "meshes")
    meshdir = Path(spec.meshdir)
    files = [m.file for m in spec.meshes if m.file]
    return CreatureFile(
        bodies=tuple(b.name or f"body{i}" for i, b in enumerate(spec.bodies) if i > 0),
        actuators=tuple(a.name or f"actuator{i}" for i, a in enumerate(spec.actuators)),
        eyes=tuple(eyes), tip=tip, meshes=tuple(meshdir / f for f in files),
        mesh_names=tuple(files),
        mean_density=float(model.body_mass.sum()) / volume,
        length=rest_geometry(model, 1)["length"])


@dataclass(frozen=True)
class MjcfCreature(BodyPlan):
    kind: ClassVar[str] = "mjcf"
    path: str = field(default="", compare=False, metadata={
        "unit": "-", "valid": "an MJCF creature file (relative to the config file's folder)",
        "doc": "the creature's MJCF file (absolute once loaded)"})
    sha256: str | None = field(default=None, metadata={
        "unit": "-", "valid": "a SHA-256 in hex, or unset",
        "doc": "of the file and its meshes; when given, the file must still have it (a run "
               "directory records it)"})
    keep_gains: bool = field(default=False, metadata={
        "unit": "-", "doc": "keep the file's kv instead of the servo rule's"})
    motor_time_constant: float = field(default=0.008, metadata={
        "unit": "s", "valid": "> 0", "doc": "each servo's response time (kv = I / tau)"})
    motor_torque: float = field(default=20.0, metadata={
        "unit": "N m", "valid": "> 0",
        "doc": "the torque limit of servos whose force range the file leaves open"})
    substeps: int | None = field(default=None, metadata={
        "unit": "-", "valid": "1-64, or unset",
        "doc": "physics steps per control step; unset: physics.substeps"})

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path:
            raise ValueError("creature.path must name the creature's MJCF file (kind = \"mjcf\")")
        if not isinstance(self.keep_gains, bool):
            raise ValueError(f"creature.keep_gains must be true or false, got "
                             f"{self.keep_gains!r}")
        for name in ("motor_time_constant", "motor_torque"):
            object.__setattr__(self, name, positive("creature", name, getattr(self, name)))
        check_substeps(self.substeps)
        path = Path(self.path).expanduser().resolve()
        object.__setattr__(self, "path", str(path))
        info = check_file(path)
        digest = sha256_of(path, info.meshes)
        if self.sha256 is not None and self.sha256 != digest:
            raise ValueError(f"creature file {path} was changed after the run started (its "
                             f"SHA-256 is {digest}, the run recorded {self.sha256}); restore it "
                             "or start a new run")
        object.__setattr__(self, "sha256", digest)
        object.__setattr__(self, "_info", info)

    @property
    def info(self) -> CreatureFile:
        return self._info  # type: ignore[attr-defined]

    @property
    def length(self) -> float:
        return self.info.length

    @property
    def body_names(self) -> list[str]:
        return list(self.info.bodies)

    @property
    def actuator_names(self) -> list[str]:
        return list(self.info.actuators)

    @property
    def sensor_names(self) -> list[str]:
        return list(self.info.eyes)

    @property
    def tip_site(self) -> str | None:
        return self.info.tip

    def density_warning(self, water_density: float = WATER_DENSITY) -> str | None:
        rho = self.info.mean_density
        if abs(rho - water_density) <= 0.05 * water_density:
            return None
        return (f"warning: the creature's mean density is {rho:.1f} kg/m^3, "
                f"{100 * (rho / water_density - 1):+.1f} % from the water's "
                f"{water_density:.1f}: it will {'sink' if rho > water_density else 'float up'}")

    def base_spec(self) -> mujoco.MjSpec:
        spec = open_spec(Path(self.path))
        for i, b in enumerate(spec.bodies):
            if i > 0 and not b.name:
                b.name = f"body{i}"
        for i, a in enumerate(spec.actuators):
            if not a.name:
                a.name = f"actuator{i}"
        return spec

    def build(self, spec: mujoco.MjSpec, start) -> None:
        """Place the root (the spec is ``base_spec()``), add its free joint if it has none, and
        set the servos' gains and force ranges."""
        root = next(iter(spec.worldbody.bodies))
        root.pos = list(start)
        root.quat = [1, 0, 0, 0]
        if not list(root.joints):
            taken = any(j.name == "root" for j in spec.joints)
            root.add_freejoint(**({} if taken else {"name": "root"}))
        actuators = list(spec.actuators)
        if not self.keep_gains:
            gains = effective_inertias(spec, [a.target for a in actuators])
            for a, inertia in zip(actuators, gains, strict=True):
                kv = inertia / self.motor_time_constant
                a.gainprm[0], a.biasprm[2] = kv, -kv
        for a in actuators:
            limited = a.forcelimited == mujoco.mjtLimited.mjLIMITED_TRUE or (
                a.forcelimited == mujoco.mjtLimited.mjLIMITED_AUTO and a.forcerange[0] <
                a.forcerange[1])
            if not limited:
                a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
                a.forcerange = [-self.motor_torque, self.motor_torque]
            a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE

    def copy_into(self, run_dir: Path) -> MjcfCreature:
        """Copy the file (as ``creature.xml``) and its meshes (into ``creature/``) into a run
        directory; the creature of the copy."""
        target = run_dir / "creature.xml"
        shutil.copyfile(self.path, target)
        for src, name in zip(self.info.meshes, self.info.mesh_names, strict=True):
            dest = run_dir / MESH_FOLDER / name
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dest)
        return replace(self, path=str(target))
