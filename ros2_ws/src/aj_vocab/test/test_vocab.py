"""The shared vocabulary's contract: direction numbers and vectors, the seeded generators, the
records' fields (plain pytest; the package imports neither rclpy nor messages)."""

import dataclasses
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from aj_vocab import directions  # noqa: E402
from aj_vocab.directions import DOWN, LEFT, NO_OPTION, RECHARGE, RIGHT, UP, opposite  # noqa: E402
from aj_vocab.float32 import f32  # noqa: E402
from aj_vocab.records import NO_COMMAND, Observation, Proposal, StepInfo, Verdict  # noqa: E402
from aj_vocab.seeding import component_rng  # noqa: E402


def test_directions_match_the_messages_and_the_map_frame():
    assert (UP, RIGHT, DOWN, LEFT, RECHARGE, NO_OPTION, NO_COMMAND) == (0, 1, 2, 3, 4, 255, 255)
    assert directions.VECTORS == ((0.0, 1.0), (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))
    assert [opposite(d) for d in directions.DIRECTIONS] == [DOWN, LEFT, UP, RIGHT]
    assert directions.LEVELS == ('tactician', 'strategist', 'root')
    assert [directions.name(d) for d in (UP, RECHARGE, 9)] == ['UP', 'RECHARGE', '<9>']
    with pytest.raises(ValueError, match='direction must be one of 0..3'):
        opposite(RECHARGE)


def test_a_components_stream_depends_only_on_seed_and_name():
    a, b = component_rng(3, 'judge/root'), component_rng(3, 'judge/root')
    assert np.array_equal(a.random(5), b.random(5))
    assert not np.array_equal(component_rng(3, 'root').random(5),
                              component_rng(4, 'root').random(5))
    for bad in (-1, 1.5, True, '3'):
        with pytest.raises(ValueError, match='seed must be a non-negative integer'):
            component_rng(bad, 'root')


def test_f32_rounds_to_float32():
    assert f32(0.1) == float(np.float32(0.1)) and f32(1e300) == float('inf')


def test_records_are_frozen_with_the_fields_of_their_messages():
    assert [f.name for f in dataclasses.fields(Observation)] == [
        'ranges', 'velocity', 'battery', 'recharge']
    assert [f.name for f in dataclasses.fields(Proposal)] == [
        'action', 'state_key', 'option', 'tick', 'episode', 'value']
    assert [f.name for f in dataclasses.fields(Verdict)][-3:] == ['tick', 'episode', 'level']
    assert 'impact_walls' in {f.name for f in dataclasses.fields(StepInfo)}
    proposal = Proposal(action=UP, state_key='s', option=NO_OPTION, tick=0, episode=0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        proposal.action = DOWN
