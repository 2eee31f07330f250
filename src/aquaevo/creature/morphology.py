"""``[morphology]``: whether the body evolves with its brain.

With ``evolve = true`` (the creature must be a ``chain``, whose ``[creature]`` keys give the
body genes' bounds) every genome is ``[body genes (ChainGenome), brain genes]``: the body genes
decode to a chain of the creature's volume (its ``volume`` key, else its own body's) with a
padded brain, so that the brain's genes have one length for every body. ``evolve = false`` (the
default): the creature as the ``[creature]`` table gives it, as for any creature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from aquaevo.creature.chain import ChainDesign, ChainGenome


@dataclass(frozen=True)
class MorphologySettings:
    evolve: bool = field(default=False, metadata={
        "unit": "-", "doc": "the body evolves with its brain (needs [creature] kind = \"chain\", "
                            "whose keys give the body genes' bounds); false: the creature as "
                            "[creature] gives it"})

    def __post_init__(self) -> None:
        if not isinstance(self.evolve, bool):
            raise ValueError(f"morphology.evolve must be true or false, got {self.evolve!r}")


def body_genome(creature) -> ChainGenome:
    """The body genome of ``creature`` (a chain: its keys are the genes' bounds)."""
    if not isinstance(creature, ChainDesign):
        raise ValueError(f"morphology.evolve = true needs [creature] kind = \"chain\" (its keys "
                         f"are the body genes' bounds), got kind {creature.kind!r}")
    return ChainGenome(creature, creature.volume or creature.body_volume)


def descriptor_values(body: ChainDesign) -> dict[str, float]:
    """Every descriptor map-elites may put on its archive's axes (``[map_elites] descriptors``):

    - ``fineness``: the length over the largest cross-section's equivalent diameter
      2 sqrt(h w / pi) (a streamlined body's drag per volume is least near 4.5: Hoerner 1965);
    - ``bending_share``: the share of the length that bends (behind the head: the rest is one
      rigid body);
    - ``segments``: the number of segments behind the head (2-8);
    - ``vertical_share``: the share of the joints that bend up and down (the rest bend sideways).

    The last two are the body plan itself (with the fins, what a "distinct plan" counts), so an
    archive over them is a map of plans; the first two are its shape."""
    boxes = [body.head, *body.segments]
    diameter = max(2 * math.sqrt(h * w / math.pi) for _, h, w in boxes)
    return {"fineness": body.length / diameter,
            "bending_share": 1.0 - body.head[0] / body.length,
            "segments": float(len(body.segments)),
            "vertical_share": sum(b == "vertical" for b in body.bending) / len(body.bending)}


def descriptors(body: ChainDesign,
                names: tuple[str, ...] = ("fineness", "bending_share")) -> tuple[float, ...]:
    """A body plan's descriptors ``names`` (descriptor_values), in order."""
    values = descriptor_values(body)
    return tuple(values[n] for n in names)
