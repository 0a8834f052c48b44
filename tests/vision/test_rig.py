"""The rig configuration: the built-in default loads, and a bad file is one clear line."""

from __future__ import annotations

import pytest

from allibot_cli.errors import ConfigError
from allibot_cli.vision.rig import builtin_rig_names, load_rig


def test_default_rig_has_red_on_both_sides_of_hue_zero():
    rig = load_rig("default")
    assert "default" in builtin_rig_names()
    hues = [r.h for r in rig.markers.front.hsv]
    assert any(lo == 0 for lo, _ in hues) and any(hi == 179 for _, hi in hues)
    assert rig.markers.goal is not None and rig.markers.goal.height_m == 0.0


def test_bad_rig_files_name_file_field_and_allowed_values(tmp_path):
    bad = tmp_path / "rig.yaml"
    bad.write_text(
        "name: mine\nmarkers:\n  front: {hsv: [{h: [170, 200]}]}\n  rear: {hsv: [{h: [40, 80]}]}\n"
    )
    with pytest.raises(ConfigError) as exc:
        load_rig(str(bad))
    msg = str(exc.value)
    assert "rig.yaml" in msg and "markers.front.hsv.0" in msg and "179" in msg

    bad.write_text("name: mine\nmarkers: {front: {hsv: [{h: [0, 10]}]}}\ncamera: {fps: 30}\n")
    with pytest.raises(ConfigError) as exc:
        load_rig(str(bad))
    assert "markers.rear" in str(exc.value) and "camera.fps" in str(exc.value)

    with pytest.raises(ConfigError, match="unknown rig 'nope'"):
        load_rig("nope")
