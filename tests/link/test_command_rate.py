import pytest

from allibot_cli.errors import UsageError
from allibot_cli.link.protocol import JOINT_TARGETS_FRAME_LEN, JointTargets, encode
from allibot_cli.link.serial_link import check_command_rate, max_command_rate_hz


def test_twelve_joints_at_50_hz_do_not_fit_9600_baud_and_the_error_says_what_to_do():
    with pytest.raises(UsageError) as err:
        check_command_rate(9600, 50)
    msg = str(err.value)
    assert "12 joints at 50 Hz needs 1,600 bytes/s" in msg
    assert "more than 9600 baud carries (960 bytes/s" in msg
    assert "lower --command-rate-hz to ≤ 27" in msg and "raise --baud to ≥ 19200" in msg
    assert "\n" not in msg
    assert err.value.exit_code == 2


@pytest.mark.parametrize(("baud", "rate"), [(9600, 27), (57600, 50), (57600, 162), (115200, 300)])
def test_rates_that_fit_pass(baud, rate):
    check_command_rate(baud, rate)


def test_the_suggested_rate_really_fits_and_one_more_does_not():
    for baud in (9600, 57600, 115200):
        best = max_command_rate_hz(baud)
        check_command_rate(baud, best)
        with pytest.raises(UsageError):
            check_command_rate(baud, best + 1)


def test_the_check_uses_the_real_frame_size():
    assert len(encode(JointTargets(0, (0,) * 12))) == JOINT_TARGETS_FRAME_LEN == 32


@pytest.mark.parametrize(
    ("baud", "rate", "fragment"),
    [(9600, 1, "watchdog"), (9600, 0, "positive"), (0, 30, "--baud"), (9600, float("nan"), "Hz")],
)
def test_nonsense_rates_and_bauds_are_refused(baud, rate, fragment):
    with pytest.raises(UsageError, match=fragment):
        check_command_rate(baud, rate)
