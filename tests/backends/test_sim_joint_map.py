"""A user's own URDF plus a joint map, and what happens when the map is wrong."""

from __future__ import annotations

import pytest
import yaml

from allibot_cli.backends import load_backend
from allibot_cli.backends.sim import model
from allibot_cli.core.episode import run_episode
from allibot_cli.core.params import GaitParams
from allibot_cli.errors import UsageError
from allibot_cli.robot import ALLI_BOT, JOINT_NAMES
from tests.backends.terrains import variant


def write_map(path, rename=None, **extra):
    rename = rename or {}
    joints = {
        name: {"urdf": rename.get(name, name), "direction": d}
        for name, d in zip(JOINT_NAMES, ALLI_BOT.servo_direction, strict=True)
    }
    data = {
        "joints": joints,
        "front_marker_link": model.FRONT_MARKER_LINK,
        "rear_marker_link": model.REAR_MARKER_LINK,
        **extra,
    }
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.slow
def test_a_substituted_urdf_with_its_joint_map_drives_like_the_built_in(tmp_path):
    # The user's robot here is the built-in one with its joints renamed: the same physics
    # must come out, which shows the map (names, directions, markers) is what drives it.
    text = model.urdf_text()
    for name in JOINT_NAMES:
        text = text.replace(f'joint name="{name}"', f'joint name="my_{name}"')
    urdf = tmp_path / "mine.urdf"
    urdf.write_text(text)
    joint_map = write_map(tmp_path / "map.yaml", rename={n: f"my_{n}" for n in JOINT_NAMES})
    terrain = variant("flat-high-friction", course={"timeout_s": 3})
    params = GaitParams.from_symbols(terrain.gait_point({"A_K": 30, "A_B": 20, "T": 2.5}))
    sim = load_backend("sim")
    results = []
    for options in ({}, {"urdf": str(urdf), "joint_map": str(joint_map)}):
        plant = sim.create_plant(terrain, **options)
        try:
            results.append(run_episode(plant, terrain, params, 3))
        finally:
            plant.close()
    assert results[1].trajectory.max_deviation(results[0].trajectory) == 0.0
    assert results[1].progress_m > 0.05


def test_a_joint_missing_from_the_urdf_is_named(tmp_path):
    urdf = model.write_urdf(tmp_path)
    joint_map = write_map(tmp_path / "map.yaml", rename={"knee_3": "left_hind_knee"})
    terrain = variant("flat-high-friction")
    with pytest.raises(UsageError, match=r"joints\.knee_3 names URDF joint 'left_hind_knee'"):
        load_backend("sim").create_plant(terrain, urdf=str(urdf), joint_map=str(joint_map))


def test_a_marker_link_missing_from_the_urdf_is_named(tmp_path):
    urdf = model.write_urdf(tmp_path)
    joint_map = write_map(tmp_path / "map.yaml", front_marker_link="chest")
    with pytest.raises(UsageError, match=r"front_marker_link 'chest' is not a link"):
        load_backend("sim").create_plant(
            variant("flat-high-friction"), urdf=str(urdf), joint_map=str(joint_map)
        )


def test_a_joint_map_must_map_all_twelve_joints(tmp_path):
    urdf = model.write_urdf(tmp_path)
    path = write_map(tmp_path / "map.yaml")
    data = yaml.safe_load(path.read_text())
    del data["joints"]["tail_1"]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(UsageError, match="missing tail_1"):
        load_backend("sim").create_plant(
            variant("flat-high-friction"), urdf=str(urdf), joint_map=str(path)
        )


def test_unknown_options_and_a_urdf_without_a_map_are_refused(tmp_path):
    sim, terrain = load_backend("sim"), variant("flat-high-friction")
    with pytest.raises(UsageError, match="unknown option 'gui'"):
        sim.create_plant(terrain, gui="1")
    with pytest.raises(UsageError, match="urdf and joint_map go together"):
        sim.create_plant(terrain, urdf=str(model.write_urdf(tmp_path)))
