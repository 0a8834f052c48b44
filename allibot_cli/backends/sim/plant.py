"""``SimPlant``: the Alli-bot in PyBullet (DIRECT mode), one physics client per plant.

Time advances in physics steps of 1/240 s; a control tick of ``dt`` is ``round(dt * 240)``
steps. Each ``reset(seed)`` rebuilds the world from scratch (``resetSimulation``), so nothing
leaks from one repeat into the next and a seed replays bit for bit. Everything random comes
from a ``numpy`` Generator seeded with the repeat's seed, drawn in a fixed order: start
position and heading jitter, friction jitter at reset, then marker noise at every observation.

Servos are HK 15328D: position control with the no-load speed as the velocity limit and a
torque limit (PyBullet's default is 100000 N) on the DC motor's torque-speed line, from the
stall torque at rest down to zero at the no-load speed, updated with every command. An
optional command latency (the terrain's ``noise.command_latency_s``) delays every command by
whole physics steps.
"""

from __future__ import annotations

import math
import tempfile
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from allibot_cli.backends.sim.hydro import Hydrodynamics
from allibot_cli.backends.sim.joint_map import RobotDescription, resolve
from allibot_cli.backends.sim.world import Ground
from allibot_cli.core.plant import Observation, Plant
from allibot_cli.errors import BackendError, UsageError
from allibot_cli.robot import SERVO_SPEED_RAD_S, SERVO_TORQUE_NM

PHYSICS_HZ = 240
# Time the robot is given to settle onto the floor (or float up) before the clock starts.
SETTLE_S = 0.3
# Position gain of the servo model (a 0-1 fraction in PyBullet, scaled by 1/dt): stiff enough
# to track a 3 s trot within a few degrees, below what makes the contact solver jitter.
POSITION_GAIN = 0.3
SPAWN_CLEARANCE_M = 0.002
SPAWN_FOOTPRINT_M = 0.35  # half-side of the square the robot may stand on at the start
# The torque-speed line of the servo model never drops below this fraction of stall torque,
# so a joint that overshoots its speed limit can still be braked.
MIN_TORQUE_FRACTION = 0.1


def import_pybullet():
    """Import pybullet without its build-time banner, which it prints on standard error (a
    user error must stay one line there)."""
    import os
    import sys

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


class SimPlant(Plant):
    """A simulated robot on one terrain; see the module docstring."""

    def __init__(self, terrain: Any, description: RobotDescription | None = None):
        pybullet = import_pybullet()
        self._p = pybullet
        self._terrain = terrain
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        if description is None:
            from allibot_cli.backends.sim import model
            from allibot_cli.backends.sim.joint_map import builtin_description

            self._tmp = tempfile.TemporaryDirectory(prefix="allibot-sim-")
            description = builtin_description(model.write_urdf(Path(self._tmp.name)))
        self._desc = description
        self._dt = 1.0 / PHYSICS_HZ
        self._ground = Ground(terrain.surface)
        self._cid = pybullet.connect(pybullet.DIRECT)
        if self._cid < 0:
            raise BackendError("cannot start a PyBullet physics client")
        self._directions = np.asarray(description.directions, dtype=float)
        self._queue: deque[tuple[int, np.ndarray]] = deque()
        self._latency_steps = round(terrain.noise.command_latency_s * PHYSICS_HZ)
        self._step = 0
        self.physics_steps = 0  # every step this plant has taken, settling included
        self._seed: int | None = None
        self._rng = np.random.default_rng(0)
        self._friction = terrain.surface.friction
        self._start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._hydro: Hydrodynamics | None = None
        self._closed = False
        self._build()  # also checks the URDF and the joint map, before any run starts

    # -- world ------------------------------------------------------------------------------

    def _build(self) -> None:
        p, cid = self._p, self._cid
        p.resetSimulation(physicsClientId=cid)
        p.setPhysicsEngineParameter(
            fixedTimeStep=self._dt, deterministicOverlappingPairs=1, physicsClientId=cid
        )
        self._ground.build(p, cid)
        flags = (
            p.URDF_USE_SELF_COLLISION
            | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
            | p.URDF_USE_INERTIA_FROM_FILE
        )
        try:
            self._body = p.loadURDF(
                str(self._desc.urdf_path),
                basePosition=(0, 0, 1),
                flags=flags,
                physicsClientId=cid,
            )
        except p.error as exc:
            raise UsageError(f"cannot load URDF {self._desc.urdf_path}: {exc}") from None
        self._joints, links = resolve(p, cid, self._body, self._desc)
        self._front_link = links[self._desc.front_marker_link]
        self._rear_link = links[self._desc.rear_marker_link]
        self._tilt_link = -1 if self._desc.tilt_link is None else links[self._desc.tilt_link]
        self._n_links = p.getNumJoints(self._body, physicsClientId=cid) + 1
        leg_joints = set(self._joints[4:])
        self._leg_links = np.array(
            [False]
            + [
                j in leg_joints or self._parent_is_leg(j, leg_joints)
                for j in range(self._n_links - 1)
            ]
        )

    def _parent_is_leg(self, link: int, leg_joints: set[int]) -> bool:
        parent = self._p.getJointInfo(self._body, link, physicsClientId=self._cid)[16]
        while parent >= 0:
            if parent in leg_joints:
                return True
            parent = self._p.getJointInfo(self._body, parent, physicsClientId=self._cid)[16]
        return False

    def _place(self, x: float, y: float, yaw: float) -> None:
        """Centroid of the markers at (x, y), heading ``yaw``, lowest point just off the floor."""
        p, cid, body = self._p, self._cid, self._body
        for j in self._joints:
            p.resetJointState(body, j, 0.0, 0.0, physicsClientId=cid)
        p.resetBasePositionAndOrientation(body, (0, 0, 1), (0, 0, 0, 1), physicsClientId=cid)
        p.performCollisionDetection(physicsClientId=cid)  # AABBs of the pose just set
        # Link boxes for the hydrodynamics, read at rest and unrotated: the AABB then is the
        # link-frame box (exact for the built-in model's axis-aligned links).
        self._rest_extents = np.array(
            [
                np.subtract(*p.getAABB(body, link, physicsClientId=cid)[::-1])
                for link in range(-1, self._n_links - 1)
            ]
        )
        orn = p.getQuaternionFromEuler((0.0, 0.0, yaw))
        p.resetBasePositionAndOrientation(body, (0, 0, 1), orn, physicsClientId=cid)
        p.performCollisionDetection(physicsClientId=cid)
        front = self._link_xy(self._front_link, kinematics=True)
        rear = self._link_xy(self._rear_link, kinematics=True)
        cx, cy = 0.5 * (front + rear)
        lowest = min(
            p.getAABB(body, link, physicsClientId=cid)[0][2]
            for link in range(-1, self._n_links - 1)
        )
        water = self._terrain.surface.water
        if water is not None:
            # Start floating: body centre at the surface, about where buoyancy holds it.
            base_z, _ = p.getBasePositionAndOrientation(body, physicsClientId=cid)
            dz = water.surface_height_m - base_z[2]
        else:
            # Just above the highest bump under the robot, so no foot starts inside the ground.
            ground = self._ground.max_height_near(x, y, SPAWN_FOOTPRINT_M)
            dz = ground + SPAWN_CLEARANCE_M - lowest
        p.resetBasePositionAndOrientation(
            body, (x - cx, y - cy, 1.0 + dz), orn, physicsClientId=cid
        )

    def _link_xy(self, link: int, kinematics: bool = False) -> np.ndarray:
        """A link's centre of mass on the floor; ``kinematics`` after a teleport (the cached
        link poses are those of the last physics step)."""
        if link < 0:
            pos = self._p.getBasePositionAndOrientation(self._body, physicsClientId=self._cid)[0]
        else:
            pos = self._p.getLinkState(
                self._body,
                link,
                computeForwardKinematics=int(kinematics),
                physicsClientId=self._cid,
            )[0]
        return np.array(pos[:2])

    def _setup_hydro(self) -> None:
        water = self._terrain.surface.water
        if water is None:
            self._hydro = None
            return
        p, cid, body = self._p, self._cid, self._body
        masses, inertia = [], []
        for link in range(-1, self._n_links - 1):
            info = p.getDynamicsInfo(body, link, physicsClientId=cid)
            masses.append(info[0])
            inertia.append(info[2])
        ext = self._rest_extents
        self._hydro = Hydrodynamics(
            p,
            cid,
            body,
            water,
            ext,
            np.asarray(masses),
            np.asarray(inertia),
            self._leg_links,
            self._dt,
        )

    # -- Plant ------------------------------------------------------------------------------

    def reset(self, seed: int) -> None:
        self._check_open()
        p, cid = self._p, self._cid
        rng = np.random.default_rng(seed)
        noise, course = self._terrain.noise, self._terrain.course
        dx, dy = rng.normal(0.0, noise.start_position_m, 2) if noise.start_position_m else (0, 0)
        dyaw = rng.normal(0.0, noise.start_heading_deg) if noise.start_heading_deg else 0.0
        jitter = rng.standard_normal() * noise.friction_rel if noise.friction_rel else 0.0
        self._friction = self._terrain.surface.friction * max(0.05, 1.0 + jitter)
        self._rng = rng
        self._seed = seed

        self._build()
        body = self._body
        for link in range(-1, self._n_links - 1):
            p.changeDynamics(
                body, link, lateralFriction=self._friction, restitution=0.0, physicsClientId=cid
            )
        for j in self._joints:
            # maxVelocity is only settable here and persists for later array commands.
            p.setJointMotorControl2(
                body,
                j,
                p.POSITION_CONTROL,
                targetPosition=0.0,
                force=SERVO_TORQUE_NM,
                maxVelocity=SERVO_SPEED_RAD_S,
                positionGain=POSITION_GAIN,
                physicsClientId=cid,
            )
        yaw = math.radians(course.start_heading_deg + dyaw)
        x0 = course.start_xy_m[0] + float(dx)
        y0 = course.start_xy_m[1] + float(dy)
        self._start_pose = (x0, y0, yaw)
        self._place(x0, y0, yaw)
        self._setup_hydro()
        self._queue.clear()
        self._gains = [POSITION_GAIN] * len(self._joints)
        for _ in range(round(SETTLE_S * PHYSICS_HZ)):
            self._physics_step()
        self._step = 0

    def observe(self) -> Observation:
        self._check_open()
        sigma = self._terrain.noise.marker_position_m
        front = self._link_xy(self._front_link)
        rear = self._link_xy(self._rear_link)
        if sigma > 0:
            front = front + self._rng.normal(0.0, sigma, 2)
            rear = rear + self._rng.normal(0.0, sigma, 2)
        if self._tilt_link < 0:
            orn = self._p.getBasePositionAndOrientation(self._body, physicsClientId=self._cid)[1]
        else:
            orn = self._p.getLinkState(self._body, self._tilt_link, physicsClientId=self._cid)[1]
        roll, pitch, _ = self._p.getEulerFromQuaternion(orn)
        return Observation(
            time_s=self._step * self._dt, front_xy=front, rear_xy=rear, tilt_rad=(roll, pitch)
        )

    def actuate(self, joint_targets_rad: np.ndarray) -> None:
        self._check_open()
        targets = self.joint_map.clamp(np.asarray(joint_targets_rad, dtype=float))
        targets = targets * self._directions
        if self._latency_steps == 0:
            self._send(targets)
        else:
            self._queue.append((self._step + self._latency_steps, targets))

    def advance(self, dt_s: float) -> None:
        self._check_open()
        for _ in range(max(1, round(dt_s * PHYSICS_HZ))):
            while self._queue and self._queue[0][0] <= self._step:
                self._send(self._queue.popleft()[1])
            self._physics_step()
            self._step += 1

    def stop(self) -> None:
        if self._closed:
            return
        self._queue.clear()
        states = self._p.getJointStates(self._body, self._joints, physicsClientId=self._cid)
        self._send(np.array([s[0] for s in states]))  # hold where it is

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._p.disconnect(physicsClientId=self._cid)
        finally:
            if self._tmp is not None:
                self._tmp.cleanup()

    def recording(self) -> dict[str, Any]:
        x0, y0, yaw = self._start_pose
        return {
            "backend": "sim",
            "seed": self._seed,
            "physics_hz": PHYSICS_HZ,
            "friction": self._friction,
            "start_xy_m": [x0, y0],
            "start_heading_deg": math.degrees(yaw),
            "command_latency_steps": self._latency_steps,
            "model": self._desc.source,
        }

    # -- internals --------------------------------------------------------------------------

    def _physics_step(self) -> None:
        if self._hydro is not None:
            self._hydro.apply()
        self._p.stepSimulation(self._cid)
        self.physics_steps += 1

    def _send(self, urdf_targets: np.ndarray) -> None:
        # A DC servo's torque falls linearly with its speed, from stall torque at rest to
        # zero at the no-load speed: the torque limit of this command follows the joints'
        # present speeds (so a fast stroke, or one against gravity uphill, is slower).
        states = self._p.getJointStates(self._body, self._joints, physicsClientId=self._cid)
        speed = np.abs([s[1] for s in states])
        forces = SERVO_TORQUE_NM * np.clip(
            1.0 - speed / SERVO_SPEED_RAD_S, MIN_TORQUE_FRACTION, 1.0
        )
        self._p.setJointMotorControlArray(
            self._body,
            self._joints,
            self._p.POSITION_CONTROL,
            targetPositions=urdf_targets.tolist(),
            forces=forces.tolist(),
            positionGains=self._gains,
            physicsClientId=self._cid,
        )

    def _check_open(self) -> None:
        if self._closed:
            raise BackendError("this simulated plant has been closed")
