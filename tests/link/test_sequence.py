from hypothesis import given
from hypothesis import strategies as st

from allibot_cli.link.sequence import SequenceFilter, seq_newer, seq_next

seqs = st.integers(0, 65535)


def test_next_wraps():
    assert seq_next(65535) == 0 and seq_next(0) == 1


@given(seqs, seqs)
def test_newer_is_antisymmetric_and_never_reflexive(a, b):
    assert not (seq_newer(a, b) and seq_newer(b, a))
    assert not seq_newer(a, a)


@given(seqs, st.integers(1, 32767))
def test_anything_up_to_half_the_circle_ahead_is_newer_across_the_wrap(a, ahead):
    assert seq_newer((a + ahead) % 65536, a)
    assert not seq_newer((a - ahead) % 65536, a)


def test_filter_accepts_a_run_across_the_wrap_and_rejects_replays():
    f = SequenceFilter()
    for seq in (65533, 65534, 65535, 0, 1):
        assert f.accept(seq)
    assert f.classify(1) == "duplicate" and not f.accept(1)
    assert f.classify(65535) == "stale" and not f.accept(65535)
    assert f.accept(2) and f.last == 2
