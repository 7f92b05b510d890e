"""Sample-local work on two threads: the same numbers as one thread, errors as before."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import lepes_dyn.sample_blocks as sample_blocks
from lepes_dyn.errors import InputError
from lepes_dyn.motion import base_motion, base_pose
from lepes_dyn.motion.base_motion import base_rates, check_contacts
from lepes_dyn.sample_blocks import in_blocks


def test_blocks_cover_the_samples_in_order_on_two_threads():
    seen = set()

    def block(sl: slice) -> tuple[int, int]:
        seen.add(threading.get_ident())
        return sl.start, sl.stop

    got = in_blocks(block, 10_001, 1000)
    assert got == [(lo, min(10_001, lo + 1000)) for lo in range(0, 10_001, 1000)]
    assert in_blocks(block, 0, 1000) == []
    assert in_blocks(block, 5, 1000, threads=1) == [(0, 5)]


def test_an_error_in_a_block_reaches_the_caller():
    def block(sl: slice) -> None:
        if sl.start == 3000:
            raise ValueError("block 3")

    with pytest.raises(ValueError, match="block 3"):
        in_blocks(block, 10_000, 1000)


@pytest.fixture(scope="module")
def long_gait(lepes_model):
    """The built-in cycle, four times over with the base advancing: enough samples for many blocks."""
    from lepes_dyn.gait.joint import GaitOptions, generate_gait

    g = generate_gait(lepes_model, GaitOptions(samples=400))
    reps = 4
    q = np.tile(g.q, (reps, 1))
    q[:, 0] += np.repeat(np.arange(reps) * g.stride_length, len(g.q))
    return g, q, np.tile(g.v, (reps, 1)), np.tile(g.a, (reps, 1)), tuple(g.phases) * reps


def test_threads_give_the_numbers_of_one_thread(lepes_model, long_gait, monkeypatch):
    """Base rates and the contact check in small blocks on two threads are bit-identical to one thread
    in one block (each sample is computed on its own, whatever block it falls in)."""
    _, q, v, a, phases = long_gait
    kw = {"pitch_rates": (v[:, 2], a[:, 2])}
    one = base_rates(lepes_model, q, v[:, 3:], a[:, 3:], phases, **kw)
    check_one = check_contacts(lepes_model, q, phases)
    monkeypatch.setattr(base_motion, "RATES_CHUNK", 97)  # blocks that split phases mid-way
    monkeypatch.setattr(base_pose, "KINEMATICS_BLOCK", 101)
    monkeypatch.setattr(sample_blocks, "THREADS", 2)
    two = base_rates(lepes_model, q, v[:, 3:], a[:, 3:], phases, **kw)
    check_two = check_contacts(lepes_model, q, phases)
    for x, y in ((one.v, two.v), (one.a, two.a), (one.v_correction, two.v_correction)):
        assert np.array_equal(x, y)
    assert np.array_equal(check_one.residual, check_two.residual) and check_one.worst == check_two.worst
    assert np.abs(two.v - v).max() < 1e-10  # and they are right: the generator's own rates


def test_the_first_free_pitch_in_time_is_named_whatever_block_finds_one(lepes_model, long_gait, monkeypatch):
    _, q, v, a, phases = long_gait
    monkeypatch.setattr(base_motion, "RATES_CHUNK", 53)
    rows = np.arange(2, 2 + len(q))
    first = next(k for k, p in enumerate(phases) if p.name == "l:swing,r:toe")
    with pytest.raises(InputError, match=rf"^x\.csv, row {first + 2}: phase l:swing,r:toe: the contacts leave"):
        base_rates(lepes_model, q, v[:, 3:], a[:, 3:], phases, rows=rows, path="x.csv")
