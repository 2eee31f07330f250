"""Evaluation: genomes in, fitness out. Whole populations simulated natively (``local``, on
``mujoco.batch``) or on Ray actors (``ray``), the backend chosen in one place (``backend``); one
episode recorded at every control step (``record``).

Imports the task (its world), the creature, the brain and the water below it; nothing above.
"""

from aquaevo.evaluate.local import Evaluation, Evaluator, evaluate, evaluate_serial, light_mocap
from aquaevo.evaluate.record import Recording, record

__all__ = ["Evaluation", "Evaluator", "Recording", "evaluate", "evaluate_serial", "light_mocap",
           "record"]
