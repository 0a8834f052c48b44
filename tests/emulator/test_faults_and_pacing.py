import pytest

from allibot_cli.emulator.faults import FaultInjector, FaultSpec, RadioPacketiser
from allibot_cli.emulator.paced_line import PacedLine
from allibot_cli.errors import UsageError
from allibot_cli.link.protocol import FrameDecoder, Hello, JointTargets, Stop, encode


def test_fault_spec_parses_the_documented_form():
    spec = FaultSpec.parse("drop=0.05, dup=0.05,corrupt=0.01,delay=0.02,delay_ms=80")
    assert (spec.drop, spec.dup, spec.corrupt, spec.delay, spec.delay_ms) == (
        0.05,
        0.05,
        0.01,
        0.02,
        80.0,
    )
    assert FaultSpec.parse("") == FaultSpec.parse("none") == FaultSpec()
    assert not FaultSpec().any and spec.any


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (
            "lose=0.1",
            "unknown fault 'lose'; allowed: drop, dup, corrupt, delay, delay_ms, camera_dropout",
        ),
        ("drop=1.5", "drop=1.5 is not a probability in [0, 1]"),
        ("drop", "'drop' is not name=value"),
        ("dup=lots", "dup='lots' is not a number"),
        ("delay_ms=0", "delay_ms=0 must be in (0, 10000]"),
    ],
)
def test_bad_fault_specs_name_what_is_wrong(text, fragment):
    with pytest.raises(UsageError) as err:
        FaultSpec.parse(text)
    assert fragment in str(err.value) and str(err.value).startswith("--faults: ")


def test_injection_is_seeded_and_hits_the_configured_rates():
    spec = FaultSpec.parse("drop=0.05,dup=0.05,corrupt=0.01,delay=0.02")
    frame = encode(JointTargets(1, (0,) * 12))

    def run(seed):
        inj = FaultInjector(spec, seed)
        return [inj.apply(frame, 0.0) for _ in range(20000)], inj.counts

    out_a, counts = run(3)
    out_b, _ = run(3)
    assert out_a == out_b  # same seed, same faults
    assert run(4)[0] != out_a
    n = counts.packets
    assert abs(counts.dropped / n - 0.05) < 0.01 and abs(counts.duplicated / n - 0.05 * 0.95) < 0.01
    assert abs(counts.corrupted / n - 0.01 * 0.95) < 0.004
    delivered = [p for result in out_a for _, p in result]
    corrupted = [p for p in delivered if p != frame]
    assert len(corrupted) >= 0.9 * counts.corrupted  # each differs from the original
    assert all(FrameDecoder().feed(p) == [] for p in corrupted)  # and the CRC catches it


def test_delayed_frames_arrive_late():
    inj = FaultInjector(FaultSpec(delay=1.0, delay_ms=80), seed=0)
    ((at, packet),) = inj.apply(b"\xa5abc", 10.0)
    assert at == pytest.approx(10.08) and packet == b"\xa5abc"


def test_packetiser_cuts_at_frame_ends_whatever_the_reads():
    frames = [encode(Hello(1)), encode(JointTargets(2, (5,) * 12)), encode(Stop(3))]
    stream = b"\x00\x01" + b"".join(frames)
    p = RadioPacketiser()
    packets = [pkt for i in range(0, len(stream), 5) for pkt in p.feed(stream[i : i + 5])]
    assert packets == [b"\x00\x01", *frames] and not p.pending
    assert p.feed(b"\xa5\x01") == [] and p.flush() == [b"\xa5\x01"]


def test_paced_line_delivers_no_faster_than_the_baud():
    line = PacedLine(9600)  # 1.0417 ms per byte
    line.push(b"x" * 32, at_s=0.0)
    line.push(b"y" * 8, at_s=0.0)  # queued behind the first
    assert line.pop_due(0.010) == b"x" * 9
    assert line.next_due_s() == pytest.approx(32 * 10 / 9600)
    assert line.pop_due(0.0334) == b"x" * 23
    assert line.next_due_s() == pytest.approx(40 * 10 / 9600)
    assert line.pop_due(0.0416) == b"y" * 7 and line.pop_due(0.0417) == b"y"
    assert line.next_due_s() is None
    line.push(b"z", at_s=1.0)  # an idle line starts when the byte is sent
    assert line.pop_due(1.0010) == b"" and line.pop_due(1.0011) == b"z"
