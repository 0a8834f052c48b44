"""The ``hw`` backend: Alli-bot on the real rig (overhead camera + ZigBee serial link).

``HwBackend().create_plant(terrain, serial=PATH, calibration=CAL, ...)`` builds a
:class:`~allibot_cli.backends.hw.plant.HwPlant`. Options (all picklable, so a tune worker
process can build its own plant):

==================  =====================================================================
``serial``          the robot's serial port or pyserial URL (required)
``baud``            line speed, default 57600
``source``          camera: device index, http/rtsp URL (default: the rig's)
``operator``        ``prompt`` (default), ``auto`` or ``command:CMD`` (see :mod:`.operator`)
``calibration``     a stored calibration as a dict (``FloorCalibration.model_dump()``, as
                    the CLI resolves ``--calibration ID`` or the newest one), or a YAML file
``command_rate_hz`` joint-target stream rate, default the terrain's control rate
``rig``             rig name or YAML file, default ``default``
``ready_timeout_s`` how long reset waits for the robot to be back, default 120
==================  =====================================================================

The backend does not read the trial database itself (backends never import the store).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from allibot_cli.core.plant import Backend, Plant
from allibot_cli.errors import UsageError

__all__ = ["OPTIONS", "HwBackend"]

OPTIONS = (
    "serial",
    "baud",
    "source",
    "operator",
    "calibration",
    "command_rate_hz",
    "rig",
    "ready_timeout_s",
)


class HwBackend(Backend):
    name = "hw"
    description = "The real Alli-bot: overhead camera + ZigBee (XBee) serial link"

    def create_plant(self, terrain: Any, **options: Any) -> Plant:
        from allibot_cli.backends.hw.plant import HwPlant

        return HwPlant(terrain, **self.plant_arguments(terrain, **options))

    @staticmethod
    def plant_arguments(terrain: Any, **options: Any) -> dict[str, Any]:
        """The options checked and resolved into :class:`HwPlant`'s keyword arguments."""
        from allibot_cli.backends.hw.operator import Operator
        from allibot_cli.backends.hw.plant import READY_TIMEOUT_S
        from allibot_cli.vision.calibration import FloorCalibration, load_calibration_file
        from allibot_cli.vision.rig import load_rig

        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise UsageError(
                f"hw backend: unknown option {unknown[0]!r}; allowed: {', '.join(OPTIONS)}"
            )
        serial = options.get("serial")
        if not serial:
            raise UsageError(
                "--backend hw needs --serial PATH: the robot's radio (e.g. /dev/ttyUSB0) or "
                "the pty that `allibot emulate` prints"
            )
        rig = load_rig(str(options.get("rig") or "default"))
        operator = Operator.parse(str(options.get("operator") or "prompt"))
        operator.check_usable()
        given = options.get("calibration")
        calibration_file = None
        if given is None:
            raise UsageError(
                "--backend hw needs a calibration: run `allibot calibrate` first, or give "
                "--calibration ID|FILE.yaml"
            )
        if isinstance(given, FloorCalibration):
            calibration = given
        elif isinstance(given, dict):
            calibration = FloorCalibration.model_validate(given)
        else:
            calibration_file = str(given)
            calibration = load_calibration_file(Path(calibration_file))
        rate = options.get("command_rate_hz")
        control = float(terrain.evaluation.control_rate_hz)
        rate = control if rate is None else float(rate)
        if rate < control:
            raise UsageError(
                f"--command-rate-hz {rate:g} is below terrain {terrain.name!r}'s control rate "
                f"{control:g} Hz (evaluation.control_rate_hz): every tick sends its command; "
                f"allowed: {control:g} Hz or more"
            )
        baud = options.get("baud")
        return dict(
            serial=str(serial),
            baud=57600 if baud is None else int(baud),
            source=str(options.get("source") or rig.camera.source),
            operator=operator,
            calibration=calibration,
            calibration_file=calibration_file,
            command_rate_hz=rate,
            rig=rig,
            ready_timeout_s=float(options.get("ready_timeout_s") or READY_TIMEOUT_S),
            log=_log_to_stderr,
        )


def _log_to_stderr(text: str) -> None:
    import sys

    print(f"hw: {text}", file=sys.stderr)
