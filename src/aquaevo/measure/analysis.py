"""``aquaevo analyze``: quantitative measures of an evolved swimmer (the paper's future work).

Every measure re-simulates the elite with the evaluation's model (``aquaevo.evaluate.record``):

- ``fitness``: eq. (4) of the re-simulated elite;
- ``motionless_fitness``: eq. (4) of the same creature whose servos are all commanded 0 rad/s
  (zero actuator output), same steps: the score of not swimming at all;
- ``min_distance_m``, ``final_distance_m``: the mean distance of the two sensors to the light,
  smallest over the episode and at its end;
- ``speed_to_light_mps``: the mean speed towards the light, (d(0) - d(end)) / episode duration, d
  the mean sensor distance;
- ``fitness_half_dt``, ``fitness_quarter_dt``: eq. (4) re-simulated at half and a quarter of the
  physics timestep; ``timestep_converged``: both within 3 % of ``fitness`` (the convergence
  criterion of ``aquaevo.measure.convergence``: a real gait survives a finer timestep);
- ``largest_angle_over_limit``: the largest |joint angle| over its joint's limit, at any control
  step, over the servos' joints and the wave's sprung ones (the passive ray's bends) (1.0: at the
  stop; more: pushed past it, where the soft limit constraint gives way);
- ``rear_to_front_activity``: the rear actuator's output amplitude over the front one's (of the
  creature's ``wave_actuators``: the shark's body, the ray's left fin; null for a wave of one
  servo, the passive ray's flap); an
  output's amplitude is sqrt(2) x the standard deviation of its servo command (rad/s), which is A
  for a sinusoid of amplitude A;
- ``wave``: the travelling wave of the joint angles (below).

The wave measure: ``aquaevo.measure.signals``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from aquaevo.evaluate import record
from aquaevo.measure.convergence import timestep_convergence
from aquaevo.measure.signals import travelling_wave
from aquaevo.measure.swimming import swimming_measures
from aquaevo.task.world import EpisodeSettings, build_world


def output_amplitude(command: np.ndarray) -> np.ndarray:
    """sqrt(2) x standard deviation of each servo command (T, n) -> (n,) rad/s."""
    return math.sqrt(2) * np.std(command, axis=0)


def motionless_fitness(settings: EpisodeSettings) -> float:
    """Eq. (4) for the creature with every servo commanded 0 rad/s, same steps."""
    world = build_world(settings, brain=False)
    model, data = world.model, mujoco.MjData(world.model)
    light = np.array(settings.task.light)
    total = 0.0
    for t in range(settings.task.steps + 1):
        mujoco.mj_forward(model, data)
        total += float(np.linalg.norm(data.site_xpos[list(world.sensor_sites)] - light,
                                      axis=1).sum())
        if t < settings.task.steps:
            mujoco.mj_step(model, data, nstep=settings.physics.substeps)
    return total


def _limits(model: mujoco.MjModel, joints) -> np.ndarray:
    """rad: each joint's limit, the larger side (inf where the joint is free)."""
    return np.array([np.max(np.abs(model.jnt_range[j])) if model.jnt_limited[j] else np.inf
                     for j in joints])


def joint_limits(model: mujoco.MjModel) -> np.ndarray:
    """(n_act,) rad: each servo's joint limit, the larger side (inf where the joint is free)."""
    return _limits(model, [model.actuator_trnid[i, 0] for i in range(model.nu)])


def largest_angle_over_limit(rec, model: mujoco.MjModel, wave_joints: list[int] | None) -> float:
    """The largest |angle| / limit over the servos' joints and, where the recording holds them,
    the wave's joints without a servo (the passive ray's sprung bends), at any control step."""
    ratio = float(np.max(np.abs(rec.joint_angle) / joint_limits(model)))
    if rec.wave_angle is not None:
        ratio = max(ratio, float(np.max(np.abs(rec.wave_angle) / _limits(model, wave_joints))))
    return ratio


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def analyze(genome: np.ndarray, settings: EpisodeSettings) -> dict:
    """Every measure of the module docstring for one genome (JSON-able; no NaN: unknown values
    are null)."""
    world = build_world(settings)
    rec = record(genome, world=world)
    light = np.array(settings.task.light)
    dist = rec.light_distance(light)
    duration = settings.task.steps * settings.physics.control_dt
    conv = timestep_convergence(genome, settings)
    amp = output_amplitude(rec.target)
    creature = settings.creature
    wave_servos = [creature.actuator_names.index(n) for n in creature.wave_actuators]
    front, rear = amp[wave_servos[0]], amp[wave_servos[-1]]  # (along the body's wave)
    # (a wave of one servo, the passive ray's flap: no rear servo to compare, null)
    activity = math.nan if len(wave_servos) < 2 else rear / front if front > 0 else math.inf
    wave_joints = None if creature.wave_joints is None else [
        mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in creature.wave_joints]
    wave_angle = rec.joint_angle[:, wave_servos] if rec.wave_angle is None else rec.wave_angle
    swimming = swimming_measures(rec, world.model, light, creature.root,
                                 settings.physics.control_dt, wave_servos, wave_joints)
    return {
        "fitness": _finite_or_none(rec.fitness),
        "motionless_fitness": motionless_fitness(settings),
        "min_distance_m": float(dist.min()),
        "final_distance_m": float(dist[-1]),
        "speed_to_light_mps": float((dist[0] - dist[-1]) / duration),
        "fitness_half_dt": _finite_or_none(conv["fitness_half_dt"]),
        "fitness_quarter_dt": _finite_or_none(conv["fitness_quarter_dt"]),
        "timestep_converged": conv["passed"],
        "largest_angle_over_limit": _finite_or_none(largest_angle_over_limit(
            rec, world.model, wave_joints)),
        "rear_to_front_activity": _finite_or_none(activity),
        "wave": travelling_wave(wave_angle, settings.physics.control_dt),
        "output_amplitude_rad_s": [float(a) for a in amp],
        "diverged": rec.diverged,
        "creature": settings.creature.kind,
        "light": [float(v) for v in settings.task.light],
        **swimming,
    }


def format_analysis(a: dict) -> str:
    def num(x, fmt):
        return "n/a" if x is None else format(x, fmt)

    w = a["wave"]
    lags = ", ".join("n/a" if v is None else f"{v:+.2f}" for v in w["phase_lag_rad"])
    ratio = (a["fitness"] / a["motionless_fitness"]) if a["fitness"] is not None else None
    def change(key):
        return (100 * abs(a[key] - a["fitness"]) / a["fitness"]
                if a["fitness"] is not None and a[key] is not None else None)

    return "\n".join([
        "fitness: eq. (4), the eyes' distances to the light summed over the control steps, "
        "in m; lower is better",
        f"fitness                 {num(a['fitness'], '.2f')}   "
        f"(motionless {a['motionless_fitness']:.2f}; ratio {num(ratio, '.3f')})",
        f"fitness at dt/2         {num(a['fitness_half_dt'], '.2f')}   "
        f"(change {num(change('fitness_half_dt'), '.2f')} %)",
        f"fitness at dt/4         {num(a['fitness_quarter_dt'], '.2f')}   "
        f"(change {num(change('fitness_quarter_dt'), '.2f')} %; "
        f"{'converged' if a['timestep_converged'] else 'NOT converged'}, tolerance 3 %)",
        f"distance to the light   closest {a['min_distance_m']:.3f} m, "
        f"final {a['final_distance_m']:.3f} m",
        f"speed towards the light {a['speed_to_light_mps']:.3f} m/s",
        f"largest angle / limit   {num(a['largest_angle_over_limit'], '.3f')}   "
        "(the largest |joint angle| over its joint's range; 1 or more: it rides its stops)",
        f"rear / front activity   {num(a['rear_to_front_activity'], '.3f')}   "
        "(the rear servo's command amplitude over the front's; output amplitudes "
        f"{', '.join(f'{v:.2f}' for v in a['output_amplitude_rad_s'])} "
        "rad/s, in the servos' order)",
        f"body length             {a['body_length_m']:.3f} m; steady window "
        f"{a['steady_window_s'][0]:.2f}-{a['steady_window_s'][1]:.2f} s",
        f"speed                   {num(a['body_lengths_per_s'], '.3f')} body lengths/s",
        f"tail beat               {num(a['beat_frequency_hz'], '.3f')} Hz, peak-to-peak "
        f"{num(a['tail_amplitude_m'], '.3f')} m; Strouhal {num(a['strouhal'], '.3f')}",
        f"slip ratio              {num(a['slip_ratio'], '.3f')}; cost of transport "
        f"{num(a['cost_of_transport'], '.3f')} J/(kg m)",
        f"wave                    {w['direction']}, {w['frequency_hz']:.3f} Hz, lags [{lags}] "
        f"rad, amplitudes [{', '.join(f'{v:.2f}' for v in w['amplitude_rad'])}] rad",
    ])
