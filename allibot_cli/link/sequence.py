"""16-bit sequence numbers with wrap-around (serial-number arithmetic, RFC 1982 style).

``a`` is *newer* than ``b`` when ``(a - b) mod 65536`` lies in ``1 .. 32767``; equal numbers
are a duplicate and a forward distance of ``32768 .. 65535`` means ``a`` is stale. The exact
half-way distance (32768) is undefined in RFC 1982; here it counts as stale, so every pair
has one answer and the rule is symmetric: ``newer(a, b)`` and ``newer(b, a)`` are never both
true.
"""

from __future__ import annotations

SEQ_BITS = 16
SEQ_MODULUS = 1 << SEQ_BITS
SEQ_MASK = SEQ_MODULUS - 1
SEQ_HALF = SEQ_MODULUS >> 1


def seq_next(seq: int) -> int:
    """The number after ``seq``: 65535 is followed by 0."""
    return (seq + 1) & SEQ_MASK


def seq_distance(a: int, b: int) -> int:
    """How far ``a`` is ahead of ``b``, counting forward with wrap-around (0 .. 65535)."""
    return (a - b) & SEQ_MASK


def seq_newer(a: int, b: int) -> bool:
    """Whether sequence number ``a`` is newer than ``b`` (see the module docstring)."""
    return 0 < seq_distance(a, b) < SEQ_HALF


class SequenceFilter:
    """Keeps the newest sequence number accepted so far and judges incoming ones.

    Until the first number is accepted (or after :meth:`forget`) any number is fresh.
    """

    def __init__(self) -> None:
        self.last: int | None = None

    def is_fresh(self, seq: int) -> bool:
        return self.last is None or seq_newer(seq, self.last)

    def accept(self, seq: int) -> bool:
        """Take ``seq`` if it is fresh; return whether it was taken."""
        if not self.is_fresh(seq):
            return False
        self.last = seq
        return True

    def reset(self, seq: int) -> None:
        """Start over from ``seq`` (a new session), whatever came before."""
        self.last = seq & SEQ_MASK

    def forget(self) -> None:
        self.last = None

    def classify(self, seq: int) -> str:
        """``"fresh"``, ``"duplicate"`` or ``"stale"``: for logs and counters."""
        if self.is_fresh(seq):
            return "fresh"
        return "duplicate" if seq == self.last else "stale"
