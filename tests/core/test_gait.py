"""The gait as a user exports it: `allibot gait --csv` at 1 kHz for every built-in terrain."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from allibot_cli.config import builtin_terrain_names, load_terrain
from allibot_cli.core.gait import cycloid, joint_angles, max_joint_speed
from allibot_cli.core.params import GaitParams
from allibot_cli.robot import (
    ALLI_BOT,
    BODY_IDX,
    BODY_LIMIT_DEG,
    HIP_IDX,
    JOINT_NAMES,
    KNEE_IDX,
    KNEE_LIMIT_DEG,
)

RATE_HZ = 1000.0


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return header, data[:, 0], data[:, 1:]


@pytest.fixture(scope="module", params=builtin_terrain_names())
def exported(request, tmp_path_factory):
    from tests.conftest import run_allibot

    name = request.param
    out = tmp_path_factory.mktemp(name) / "gait.csv"
    terrain = load_terrain(name)
    period = terrain.gait_point()["T"]
    proc = run_allibot(
        "gait",
        "--terrain",
        name,
        "--rate",
        str(RATE_HZ),
        "--duration",
        str(2 * period),
        "--csv",
        str(out),
    )
    assert proc.returncode == 0, proc.stderr
    header, t, deg = read_csv(out)
    return name, terrain, header, t, deg


def test_header_names_every_joint(exported):
    _, _, header, _, deg = exported
    assert header == ["t_s", *(f"{n}_deg" for n in JOINT_NAMES)]
    assert deg.shape[1] == 12


def test_paths_are_continuous_and_c1(exported):
    _, terrain, _, t, deg = exported
    params = GaitParams.from_symbols(terrain.gait_point())
    dt = t[1] - t[0]
    steps = np.abs(np.diff(deg, axis=0))
    vmax = np.degrees(max_joint_speed(params))
    # Continuity: no sample-to-sample step beyond what the steepest slope allows.
    assert np.all(steps <= vmax * dt * 1.001 + 1e-6)
    # C1: the slope itself changes by no more than the steepest second derivative allows:
    # the cycloid's is 2*pi*(6/T)^2 per unit of ramp height, the sine's (2*pi/T)^2.
    slope = np.diff(deg, axis=0) / dt
    accel_max = np.degrees(
        np.maximum(
            2
            * np.pi
            * (6 / params.period_s) ** 2
            * max(2 * params.hip_amplitude_rad, params.knee_amplitude_rad),
            (2 * np.pi / params.period_s) ** 2 * params.body_amplitude_rad,
        )
    )
    assert np.all(np.abs(np.diff(slope, axis=0)) <= accel_max * dt * 1.01 + 1e-3)


def test_periodic(exported):
    _, terrain, _, _t, deg = exported
    n = round(terrain.gait_point()["T"] * RATE_HZ)
    np.testing.assert_allclose(deg[:n], deg[n : 2 * n], atol=1e-6)


def test_amplitudes_within_limits(exported):
    _, terrain, _, _, deg = exported
    point = terrain.gait_point()
    assert np.all(np.abs(deg[:, KNEE_IDX]) <= min(point["A_K"], KNEE_LIMIT_DEG) + 1e-6)
    assert np.all(np.abs(deg[:, BODY_IDX]) <= min(point["A_B"], BODY_LIMIT_DEG) + 1e-6)
    assert np.all(np.abs(deg[:, HIP_IDX]) <= point["A_H"] + 1e-6)


def test_diagonal_legs_in_phase(exported):
    """In the shared physical sense (servo angle x direction) legs 1 and 4, 2 and 3 agree."""
    _, _, _, _, deg = exported
    physical = deg * np.asarray(ALLI_BOT.servo_direction)
    for a, b in ((1, 4), (2, 3)):
        for kind in ("hip", "knee"):
            ia, ib = JOINT_NAMES.index(f"{kind}_{a}"), JOINT_NAMES.index(f"{kind}_{b}")
            np.testing.assert_allclose(physical[:, ia], physical[:, ib], atol=1e-9)
    # ...and the two pairs in antiphase on the hips.
    np.testing.assert_allclose(physical[:, HIP_IDX[0]], -physical[:, HIP_IDX[1]], atol=1e-9)


def test_swim_legs_held_still(exported):
    _name, terrain, _, _, deg = exported
    if not terrain.is_swimming:
        pytest.skip("land terrain")
    assert np.all(deg[:, HIP_IDX] == 0.0)
    assert np.all(deg[:, KNEE_IDX] == 0.0)
    assert np.ptp(deg[:, BODY_IDX]) > 1.0  # the body still undulates


def test_cycloid_ends_flat():
    eps = 1e-6
    assert cycloid(np.array(0.0)) == 0.0 and cycloid(np.array(1.0)) == 1.0
    assert (cycloid(np.array(eps)) - 0.0) / eps < 1e-9
    assert (1.0 - cycloid(np.array(1 - eps))) / eps < 1e-9


def test_body_wave_travels_head_to_tail():
    """N_dphi = 1: one full wave on the body, each joint a quarter cycle behind the one ahead."""
    p = GaitParams.from_symbols({"A_H": 0, "A_K": 0, "A_B": 30, "T": 2, "N_dphi": 1.0})
    t = np.linspace(0, 2, 2001)
    q = joint_angles(t, p)[:, BODY_IDX]
    peaks = [t[np.argmax(q[:, i])] for i in range(4)]
    assert np.allclose(np.mod(np.diff(peaks), 2.0), 0.5, atol=1e-2)  # T/4 later per joint


@settings(max_examples=200, deadline=None)
@given(
    t=st.floats(-100, 100),
    a_h=st.floats(0, 45),
    a_k=st.floats(0, 35),
    a_b=st.floats(0, 40),
    period=st.floats(0.2, 10),
    gb=st.floats(-3, 3),
    gl=st.floats(-3, 3),
)
def test_never_exceeds_limits(t, a_h, a_k, a_b, period, gb, gl):
    p = GaitParams.from_symbols({"A_H": a_h, "A_K": a_k, "A_B": a_b, "T": period, "N_dphi": 1})
    q = joint_angles(t, p, gb, gl)
    assert np.all(np.abs(q) <= ALLI_BOT.limit_rad + 1e-12)
