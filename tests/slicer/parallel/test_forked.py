"""The forked pool: results in order whatever the number of workers, errors come back."""

from __future__ import annotations

import os

import pytest

from slicer.parallel import forked_map


def _square(x: int) -> int:
    return x * x


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_results_come_in_order_for_any_number_of_workers(workers):
    assert list(forked_map(_square, range(20), workers=workers)) == [x * x for x in range(20)]


def test_the_work_is_done_in_other_processes():
    pids = set(forked_map(lambda _: os.getpid(), range(8), workers=2))
    assert os.getpid() not in pids and len(pids) == 2


def test_unpicklable_state_is_inherited_not_sent():
    table = {"f": lambda x: x + 1}  # a lambda in a dict: pickle would refuse it
    assert list(forked_map(lambda x: table["f"](x), range(6), workers=2)) == list(range(1, 7))


def test_an_error_in_a_worker_is_raised_in_the_reader():
    def boom(x: int) -> int:
        if x == 5:
            raise ValueError("layer 5 failed")
        return x

    with pytest.raises(ValueError, match="layer 5 failed"):
        list(forked_map(boom, range(10), workers=2))


def test_encode_and_decode_carry_the_results():
    out = forked_map(_square, range(6), workers=2, encode=str, decode=int)
    assert list(out) == [0, 1, 4, 9, 16, 25]


def test_too_few_items_are_done_here():
    pids = set(forked_map(lambda _: os.getpid(), range(3), workers=2))
    assert pids == {os.getpid()}


def test_closing_early_stops_the_workers():
    it = forked_map(_square, range(1000), workers=2)
    assert next(it) == 0
    it.close()  # must return promptly, with no process left behind
    import multiprocessing

    assert not [p for p in multiprocessing.active_children() if p.is_alive()]
