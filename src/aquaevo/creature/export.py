"""``aquaevo export``: a creature's body as an MJCF file of the MJCF creature contract
(``aquaevo.creature.mjcf``): the body alone (its head the worldbody's one body, placed at the
task's start), its hinges, velocity servos with their gains and torque limits, the eye sites and
the tip, written by MuJoCo's own ``MjSpec.to_xml`` and read back through the contract's checks
before it is kept. So a body evolved with its brain can be evolved further (``--creature
FILE.xml``, with a brain of its own servos) or used elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco


def export_creature(creature, path: Path, *, start) -> Path:
    """Write ``creature``'s body to ``path`` (an .xml file); ValueError if the file would not
    pass the MJCF creature contract (nothing is left behind then)."""
    from aquaevo.creature.mjcf import MjcfCreature

    path = Path(path)
    if path.suffix != ".xml":
        raise ValueError(f"--out must be a file ending in .xml, got {str(path)!r}")
    spec = mujoco.MjSpec()
    spec.modelname = f"aquaevo_{creature.kind}"
    creature.build(spec, list(start))
    xml = spec.to_xml()
    tmp = path.with_name(path.name + ".tmp.xml")
    try:
        tmp.write_text(xml)
        try:
            checked = MjcfCreature(path=str(tmp), keep_gains=True)
        except ValueError as err:
            raise ValueError(f"the exported body would not be a valid MJCF creature: "
                             f"{err}") from None
        if checked.n_actuators != creature.n_actuators:  # (the contract read it all)
            raise ValueError(f"the exported body would not be a valid MJCF creature: "
                             f"{checked.n_actuators} servos read back, {creature.n_actuators} "
                             f"written")
        os.replace(tmp, path)
    except OSError as err:
        raise ValueError(f"cannot write {path}: {err.strerror}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path
