"""The built-in robot description is what the URDF (and so the simulator) contains."""

from __future__ import annotations

import math

import pytest

from allibot_cli.backends import load_backend
from allibot_cli.backends.sim import model
from allibot_cli.config import load_terrain
from allibot_cli.core.guidance import centroid, heading
from allibot_cli.robot import JOINT_NAMES, SERVO_SPEED_RAD_S, SERVO_TORQUE_NM
from tests.backends.terrains import variant


def test_the_simulated_robot_has_the_documented_size_mass_and_joints():
    plant = load_backend("sim").create_plant(load_terrain("flat-high-friction"))
    try:
        plant.reset(0)
        p, cid, body = plant._p, plant._cid, plant._body
        links = range(-1, p.getNumJoints(body, physicsClientId=cid))
        mass = sum(p.getDynamicsInfo(body, link, physicsClientId=cid)[0] for link in links)
        assert mass == pytest.approx(model.total_mass_kg())
        assert 1.3 < mass < 1.7
        boxes = [p.getAABB(body, link, physicsClientId=cid) for link in links]
        length = max(hi[0] for _, hi in boxes) - min(lo[0] for lo, _ in boxes)
        assert 0.55 < length < 0.65
        names = {
            p.getJointInfo(body, j, physicsClientId=cid)[1].decode()
            for j in range(p.getNumJoints(body, physicsClientId=cid))
        }
        assert names == set(JOINT_NAMES)
        for j in plant._joints:
            info = p.getJointInfo(body, j, physicsClientId=cid)
            assert info[10:12] == pytest.approx((SERVO_TORQUE_NM, SERVO_SPEED_RAD_S), rel=1e-5)
        # Standing at rest, only the four feet touch the floor.
        touching = {c[3] for c in p.getContactPoints(bodyA=body, physicsClientId=cid)}
        assert touching == {plant._joints[i] for i in (5, 7, 9, 11)}
    finally:
        plant.close()


@pytest.mark.parametrize("heading_deg", [0.0, 90.0, -135.0])
def test_the_robot_starts_on_the_course_start_facing_the_course_heading(heading_deg):
    exact = {"start_position_m": 0, "start_heading_deg": 0, "marker_position_m": 0}
    terrain = variant(
        "slope+5",
        course={"start_xy_m": [0.3, -0.2], "start_heading_deg": heading_deg},
        noise=exact,
    )
    plant = load_backend("sim").create_plant(terrain)
    try:
        plant.reset(4)
        obs = plant.observe()
        assert centroid(obs.front_xy, obs.rear_xy) == pytest.approx([0.3, -0.2], abs=0.005)
        assert math.degrees(heading(obs.front_xy, obs.rear_xy)) == pytest.approx(
            heading_deg, abs=2.0
        )
        assert max(map(abs, obs.tilt_rad)) < math.radians(5)  # standing, not tipped over
    finally:
        plant.close()
