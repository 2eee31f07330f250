"""Settings and bad input: WaterConfig, the plugin's config keys, unsupported geoms."""

import mujoco
import pytest
import tomli_w

from aquaevo.water import WaterConfig, add_water, add_water_to_xml

MODEL = """<mujoco><worldbody><body><freejoint/>{geoms}</body></worldbody></mujoco>"""
BOX = '<geom type="box" size="0.1 0.1 0.1"/>'


def compile_with(config_xml: str, geoms: str = BOX) -> mujoco.MjModel:
    xml = MODEL.format(geoms=geoms).replace(
        "<worldbody>",
        '<extension><plugin plugin="aquaevo.water"><instance name="water">'
        f"{config_xml}</instance></plugin></extension><worldbody>",
    )
    return mujoco.MjModel.from_xml_string(xml)


def test_defaults_are_the_papers():
    c = WaterConfig()
    assert (c.density, c.cd_sphere, c.cd_box, c.cd_mesh) == (998.203, 0.47, 1.5, 2.1)
    assert c.drag == "pressure" and c.exclude_groups == ()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"density": -1.0}, "water.density must be a finite number >= 0"),
        ({"cd_box": float("nan")}, "water.cd_box"),
        ({"cd_mesh": "2.1"}, "water.cd_mesh must be a number"),
        ({"drag": "viscous"}, "'pressure', 'projected'"),
        ({"exclude_groups": (1, 40)}, "integers 0-30"),
        ({"exclude_groups": "3"}, "list of integers"),
    ],
)
def test_water_config_refuses_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        WaterConfig(**kwargs)


def test_from_mapping_names_unknown_key():
    with pytest.raises(ValueError,
                       match=r"unknown key water\.densty; valid keys are: added_mass, cd_box"):
        WaterConfig.from_mapping({"densty": 1000.0})
    assert WaterConfig.from_mapping({"drag": "projected", "exclude_groups": [3]}) == WaterConfig(
        drag="projected", exclude_groups=(3,)
    )


@pytest.mark.parametrize(
    ("config_xml", "message"),
    [
        ('<config key="density" value="-1"/>', "'density' must be a finite number >= 0, got '-1'"),
        ('<config key="cd_box" value="fast"/>', "'cd_box' must be a finite number >= 0, got 'fa"),
        ('<config key="cd_sphere" value="inf"/>', "'cd_sphere' must be a finite number"),
        ('<config key="drag" value="viscous"/>', "'drag' must be 'pressure' or 'projected'"),
        ('<config key="exclude_groups" value="1 x"/>', "'exclude_groups' must be geom groups"),
        ('<config key="viscosity" value="1"/>', "unrecognized attribute 'plugin:viscosity'"),
    ],
)
def test_plugin_refuses_bad_config_at_compile_time(config_xml, message):
    with pytest.raises(ValueError, match=message):
        compile_with(config_xml)


@pytest.mark.parametrize("kind", ["capsule", "cylinder", "ellipsoid"])
def test_unsupported_geom_is_refused_by_name(kind):
    geoms = BOX + f'<geom name="fin" type="{kind}" size="0.05 0.1 0.1" group="2"/>'
    with pytest.raises(ValueError, match=rf"geom 'fin' \(id 1, body .*\) is a {kind}.*value=\"2\""):
        compile_with("", geoms)
    model = compile_with('<config key="exclude_groups" value="2 4"/>', geoms)
    mujoco.MjData(model)  # excluded: accepted


def test_world_geoms_of_any_type_are_ignored():
    xml = add_water_to_xml(
        '<mujoco><worldbody><geom type="plane" size="1 1 1"/><geom type="capsule" size="1 1"/>'
        '<geom type="box" size="1 1 1"/></worldbody></mujoco>'
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # nothing to move, nothing refused


def test_add_water_to_xml_keeps_existing_extension_and_refuses_a_second_water():
    xml = (
        '<mujoco><extension><plugin plugin="mujoco.pid"/></extension>'
        '<worldbody><body><freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody>'
        "</mujoco>"
    )
    once = add_water_to_xml(xml, WaterConfig(drag="projected"))
    spec = mujoco.MjSpec.from_string(once)
    water = [p for p in spec.plugins if p.plugin_name == "aquaevo.water"]
    assert len(water) == 1 and water[0].config["drag"] == "projected"
    assert spec.compile().nplugin == 1
    with pytest.raises(ValueError, match="already has an aquaevo.water instance"):
        add_water_to_xml(once)
    with pytest.raises(ValueError, match="root element is <robot>"):
        add_water_to_xml("<robot/>")
    with pytest.raises(ValueError, match="not a valid MJCF document"):
        add_water_to_xml("<mujoco>")


def test_add_water_to_spec_writes_exact_values():
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body()
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1])
    add_water(spec, WaterConfig(density=1000.0 / 3.0, exclude_groups=(1, 2)))
    spec.compile()
    config = spec.plugins[0].config
    assert float(config["density"]) == 1000.0 / 3.0
    assert config["exclude_groups"] == "1 2"


def test_a_run_config_written_before_a_key_existed_reads_with_the_old_behaviour(tmp_path):
    """A run directory's config.toml holds every key of its time: one without brain.limit_brake
    was made by the literal servo and must replay with it; a user's config gets the default."""
    from aquaevo.experiment.rundir import LEGACY_VALUES, saved_settings
    from aquaevo.experiment.settings import Settings, load_settings, settings_to_dict

    doc = settings_to_dict(Settings())
    del doc["brain"]["limit_brake"]
    (tmp_path / "config.toml").write_text(tomli_w.dumps(doc))
    assert LEGACY_VALUES[("brain", "limit_brake")] == 0.0
    assert saved_settings(tmp_path).brain.limit_brake == 0.0
    assert load_settings(tmp_path / "config.toml").brain.limit_brake == Settings().brain.limit_brake
    assert Settings().brain.limit_brake > 0
