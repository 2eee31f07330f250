"""Putting the water into a model: an ``MjSpec`` or an MJCF string."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco

from aquaevo._native import load_plugins
from aquaevo.water.config import PLUGIN_NAME, WaterConfig


def add_water(
    spec: mujoco.MjSpec, config: WaterConfig | None = None, *, name: str = "water"
) -> mujoco.MjsPlugin:
    """Add an ``aquaevo.water`` instance named ``name`` to ``spec`` (in place) and return it."""
    load_plugins()  # the plugin is registered before the spec is compiled (idempotent)
    config = config or WaterConfig()
    spec.activate_plugin(PLUGIN_NAME)
    plugin = spec.add_plugin(name=name, plugin_name=PLUGIN_NAME, active=True)
    plugin.config = {k: v for k, v in config.plugin_config().items() if v}
    if config.added_mass:  # a simple body's mass matrix is diagonal: no room for added mass
        for body in spec.bodies:
            body.simple = 0
    return plugin


def add_water_to_xml(xml: str, config: WaterConfig | None = None, *, name: str = "water") -> str:
    """Return the MJCF ``xml`` with an ``aquaevo.water`` instance added to its ``<extension>``."""
    load_plugins()
    config = config or WaterConfig()
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as err:
        raise ValueError(f"not a valid MJCF document: {err}") from None
    if root.tag != "mujoco":
        raise ValueError(f"not an MJCF document: the root element is <{root.tag}>, not <mujoco>")
    for plugin in root.iter("plugin"):
        if plugin.get("plugin") == PLUGIN_NAME and plugin.find("instance") is not None:
            raise ValueError(f"the model already has an {PLUGIN_NAME} instance")
    extension = root.find("extension")
    if extension is None:
        extension = ET.Element("extension")
        root.insert(0, extension)
    plugin = ET.SubElement(extension, "plugin", plugin=PLUGIN_NAME)
    instance = ET.SubElement(plugin, "instance", name=name)
    for key, value in config.plugin_config().items():
        if value:
            ET.SubElement(instance, "config", key=key, value=value)
    if config.added_mass:  # a simple body's mass matrix is diagonal: no room for added mass
        for body in root.iter("body"):
            body.set("simple", "false")
    return ET.tostring(root, encoding="unicode")
