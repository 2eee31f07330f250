"""Creatures: bodies, joints and motors, built procedurally into an ``MjSpec``."""

from aquaevo.creature.flatfish import FlatfishDesign, add_flatfish

__all__ = ["FlatfishDesign", "add_flatfish"]
