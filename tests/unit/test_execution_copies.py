"""The transfer's copies joined where rows continue in both blocks (execution.py)."""

from __future__ import annotations

import numpy as np

from railcosim.orchestrator.cosim.execution import _copier, merged_pieces


class Block:
    """What a copy uses of a ValueBlock: its values."""

    def __init__(self, n: int) -> None:
        self.values = np.zeros(n)


def test_rows_that_continue_in_both_blocks_are_one_copy():
    a, b, c = Block(12), Block(12), Block(4)
    pieces = [(a, 0, b, 3, 4), (a, 4, b, 7, 2),  # continue in both: joined
              (a, 6, b, 9, 1),                    # continues too
              (a, 8, b, 11, 1),                   # a gap in the destination
              (c, 0, b, 0, 2), (c, 2, a, 2, 2)]   # another source
    assert merged_pieces(pieces) == [(a, 0, b, 3, 7), (a, 8, b, 11, 1), (c, 0, b, 0, 2),
                                     (c, 2, a, 2, 2)]


def test_a_shorter_destination_row_is_not_joined_to_the_next():
    """A 7-value source row copied into a 4-value input (min of both) leaves the source
    3 values ahead: the next row is a copy of its own."""
    dst, src = Block(8), Block(14)
    assert merged_pieces([(dst, 0, src, 0, 4), (dst, 4, src, 7, 4)]) == [
        (dst, 0, src, 0, 4), (dst, 4, src, 7, 4)]


def test_the_joined_copy_moves_the_same_values():
    src, dst = Block(10), Block(10)
    src.values[:] = np.arange(10.0) + 0.5
    pieces = [(dst, 1, src, 2, 3), (dst, 4, src, 5, 2), (dst, 8, src, 0, 2)]
    expected = np.zeros(10)
    for _, d0, _, s0, n in pieces:
        expected[d0:d0 + n] = src.values[s0:s0 + n]
    _copier(pieces)()
    assert np.array_equal(dst.values, expected)
