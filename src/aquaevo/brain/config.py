"""Settings of the controller and the layout of its genome (a flat float64 vector)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PLUGIN_NAME = "aquaevo.brain"
BRAIN_KINDS = ("network", "cpg")


@dataclass(frozen=True)
class BrainConfig:
    """The network and its oscillator outputs (paper section 3, eq. 3; ranges are ours).

    Each actuator i gets ``R_i = r_max (o + 1) / 2`` and ``Omega_i = omega_max (o' + 1) / 2``
    (rad/s) from two tanh outputs o, o'; its target joint speed is ``R_i sin(phase_i + phi_i)``.
    """

    r_max: float = field(default=12.0, metadata={
        "unit": "rad/s", "valid": "> 0",
        "doc": "largest oscillation amplitude of the target joint speed"})
    omega_max: float = field(default=4.0 * math.pi, metadata={
        "unit": "rad/s", "valid": "> 0", "doc": "largest oscillator frequency (4 pi: 2 Hz)"})
    hidden: int | None = field(default=None, metadata={
        "unit": "-", "valid": "1-1024, or unset",
        "doc": "hidden units; unset: twice the inputs (the paper's 58)"})
    biases: bool = field(default=False, metadata={
        "unit": "-", "doc": "the network has biases (the paper evolves weights only)"})
    max_speed: float = field(default=1000.0, metadata={
        "unit": "m/s or rad/s", "valid": "> 0",
        "doc": "any |qvel| beyond this flags the episode as diverged"})
    normalize: bool = field(default=True, metadata={
        "unit": "-", "doc": "scale the network's inputs to about [-1, 1] (false: the paper's "
                            "raw inputs)"})
    limit_brake: float = field(default=0.04, metadata={
        "unit": "s", "valid": ">= 0 (0: off)",
        "doc": "towards a joint limit a servo is commanded at most (distance to the limit) / "
               "limit_brake, at every physics step, so that no gait drives a joint into its "
               "limit; 0: the paper's literal servo (the oscillator's target as it is). With the "
               "servo's own time constant tau the approach is overdamped for limit_brake >= "
               "4 tau (damping ratio 0.5 sqrt(limit_brake / tau)); shorter brakes overshoot "
               "into the stop"})
    position_servos: tuple[str, ...] = field(default=(), metadata={
        "unit": "-", "valid": "distinct actuator names of the creature",
        "doc": "servos driven as position servos: the network's first output for each sets its "
               "joint's angle (the output x the joint's limit) and the servo closes in on it "
               "with time constant position_time; its second output is unused. For a fin that "
               "must hold an angle (a shark's pectoral planes); empty: every servo an "
               "oscillator"})
    position_time: float = field(default=0.1, metadata={
        "unit": "s", "valid": "> 0",
        "doc": "time constant of a position servo (position_servos, and every servo of the "
               "cpg)"})
    kind: str = field(default="network", metadata={
        "unit": "-", "valid": '"network" or "cpg"',
        "doc": "network: the paper's network; cpg: no network, a central pattern generator "
               "with a steering law drives every servo as a position servo: target_i = limit_i "
               "tanh((A + Ka u) sin(phase + phi) + B + Ky u + Kp v), u the light's bearing over "
               "pi, v its elevation over pi/2, one frequency for all"})

    def __post_init__(self) -> None:
        if self.kind not in BRAIN_KINDS:
            raise ValueError(f"brain.kind must be one of {', '.join(BRAIN_KINDS)}, got "
                             f"{self.kind!r}")
        if self.kind == "cpg" and (self.hidden is not None or self.biases or
                                   self.position_servos):
            raise ValueError("brain.kind = 'cpg' has no network and drives every servo as a "
                             "position servo: it takes none of brain.hidden, brain.biases, "
                             "brain.position_servos")
        v = self.limit_brake
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
            raise ValueError(f"brain.limit_brake must be a finite number of seconds >= 0 (0: off), "
                             f"got {v!r}")
        object.__setattr__(self, "limit_brake", float(v))
        names = self.position_servos
        if isinstance(names, str) or not isinstance(names, list | tuple) or \
                not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(names):
            raise ValueError(f"brain.position_servos must be a list of distinct servo names, got "
                             f"{names!r}")
        object.__setattr__(self, "position_servos", tuple(names))
        v = self.position_time
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"brain.position_time must be a finite number of seconds > 0, got "
                             f"{v!r}")
        object.__setattr__(self, "position_time", float(v))
        for name in ("r_max", "omega_max", "max_speed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"brain.{name} must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.hidden is not None and (isinstance(self.hidden, bool) or
                                        not isinstance(self.hidden, int) or
                                        not 1 <= self.hidden <= 1024):
            raise ValueError(f"brain.hidden must be an integer in [1, 1024] or unset, got "
                             f"{self.hidden!r}")
        for name in ("biases", "normalize"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"brain.{name} must be true or false, got "
                                 f"{getattr(self, name)!r}")

    def layout(self, n_actuators: int, n_sensors: int, n_slots: int | None = None
               ) -> GenomeLayout:
        """The genome of a network for ``n_actuators`` servos, or, with ``n_slots``, for that
        many servo slots (a body with fewer servos leaves some empty: the plugin's ``slots``)."""
        n = n_slots or n_actuators
        if self.kind == "cpg":
            return GenomeLayout(2, 0, 2 * n, n, False, "cpg")
        n_in = 7 * n + 4 * n_sensors
        return GenomeLayout(n_in, self.hidden or 2 * n_in, 2 * n, n, self.biases)

    def plugin_config(self, *, sensors: list[str], light, substeps: int,
                      light_body: str | None = None,
                      slots: tuple[list[int], int] | None = None,
                      position: list[int] = ()) -> dict[str, str]:
        """The plugin's config; with ``light_body`` (a mocap body) the light is that body's
        mocap_pos, each simulation's own, and ``light`` only its default; with ``slots`` (each
        servo's slot, the number of slots) a network sized for the slots."""
        cfg = {
            "sensors": " ".join(sensors),
            "light": " ".join(repr(float(v)) for v in light),
            "substeps": str(int(substeps)),
            "r_max": repr(self.r_max),
            "omega_max": repr(self.omega_max),
            "biases": "1" if self.biases else "0",
            "normalize": "1" if self.normalize else "0",
            "max_speed": repr(self.max_speed),
            "limit_brake": repr(self.limit_brake),
        }
        if self.hidden is not None:
            cfg["hidden"] = str(self.hidden)
        if light_body:
            cfg["light_body"] = light_body
        if slots is not None:
            cfg["slots"] = " ".join(str(int(i)) for i in slots[0])
            cfg["nslot"] = str(int(slots[1]))
        if position:  # (the position servos' actuator indices)
            cfg["position"] = " ".join(str(int(i)) for i in position)
            cfg["position_time"] = repr(self.position_time)
        if self.kind == "cpg":
            cfg["cpg"] = "1"
            cfg["position_time"] = repr(self.position_time)
        return cfg


@dataclass(frozen=True)
class GenomeLayout:
    """Where each parameter sits in the flat genome: ``[W1, b1?, W2, b2?, phi]``.

    W1 is (n_in, n_hidden) and W2 (n_hidden, n_out), row-major: ``hidden = tanh(x @ W1 + b1)``.
    ``kind = "cpg"`` (no network): ``[A, B, Ky, Kp, Ka (n_act each), g, phi (n_act)]``.
    """

    n_in: int
    n_hidden: int
    n_out: int
    n_act: int
    biases: bool
    kind: str = "network"

    @property
    def size(self) -> int:
        if self.kind == "cpg":
            return 6 * self.n_act + 1
        extra = self.n_hidden + self.n_out if self.biases else 0
        return self.n_in * self.n_hidden + self.n_hidden * self.n_out + self.n_act + extra

    def unpack(self, genome: np.ndarray) -> dict[str, np.ndarray]:
        """Views of W1 (n_in, n_hidden), b1, W2 (n_hidden, n_out), b2, phi (n_act)."""
        genome = np.asarray(genome, dtype=np.float64)
        if genome.shape != (self.size,):
            raise ValueError(f"a genome must be a flat vector of {self.size} floats, got shape "
                             f"{genome.shape}")
        i = 0
        if self.kind == "cpg":
            n = self.n_act
            return {"A": genome[:n], "B": genome[n:2 * n], "Ky": genome[2 * n:3 * n],
                    "Kp": genome[3 * n:4 * n], "Ka": genome[4 * n:5 * n], "g": genome[5 * n],
                    "phi": genome[5 * n + 1:]}

        def take(n, shape=None):
            nonlocal i
            part = genome[i : i + n]
            i += n
            return part.reshape(shape) if shape else part

        w1 = take(self.n_in * self.n_hidden, (self.n_in, self.n_hidden))
        b1 = take(self.n_hidden) if self.biases else np.zeros(self.n_hidden)
        w2 = take(self.n_hidden * self.n_out, (self.n_hidden, self.n_out))
        b2 = take(self.n_out) if self.biases else np.zeros(self.n_out)
        phi = take(self.n_act)
        return {"W1": w1, "b1": b1, "W2": w2, "b2": b2, "phi": phi}
