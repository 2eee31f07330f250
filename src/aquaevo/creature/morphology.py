"""``[morphology]``: whether the body evolves with its brain.

With ``evolve = true`` (the creature must be a ``chain``, whose ``[creature]`` keys give the
body genes' bounds) every genome is ``[body genes (ChainGenome), brain genes]``: the body genes
decode to a chain of the creature's volume (its ``volume`` key, else its own body's) with a
padded brain, so that the brain's genes have one length for every body. ``evolve = false`` (the
default): the creature as the ``[creature]`` table gives it, as for any creature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aquaevo.creature.chain import ChainDesign, ChainGenome


@dataclass(frozen=True)
class MorphologySettings:
    evolve: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.evolve, bool):
            raise ValueError(f"morphology.evolve must be true or false, got {self.evolve!r}")


def body_genome(creature) -> ChainGenome:
    """The body genome of ``creature`` (a chain: its keys are the genes' bounds)."""
    if not isinstance(creature, ChainDesign):
        raise ValueError(f"morphology.evolve = true needs [creature] kind = \"chain\" (its keys "
                         f"are the body genes' bounds), got kind {creature.kind!r}")
    return ChainGenome(creature, creature.volume or creature.body_volume)


def descriptors(body: ChainDesign) -> tuple[float, float]:
    """A body plan's two descriptors (map-elites' archive): its fineness ratio, the length over
    the largest cross-section's equivalent diameter 2 sqrt(h w / pi) (a streamlined body's drag
    per volume is least near 4.5: Hoerner 1965), and the share of its length that bends (behind
    the head: the rest is one rigid body)."""
    boxes = [body.head, *body.segments]
    diameter = max(2 * math.sqrt(h * w / math.pi) for _, h, w in boxes)
    return body.length / diameter, 1.0 - body.head[0] / body.length
