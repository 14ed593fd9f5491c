"""Bin edges of the discretisers, tested exactly at the thresholds."""

import math

import pytest

from agent_fakes import Obs
from aj_agent.discretise import (MotionDiscretiser, RootDiscretiser, SignedBins,
                                 StrategistDiscretiser, from_settings, range_bins,
                                 recharge_direction)


def test_range_bins_closed_below():
    bins = range_bins((0.5, 2.0))  # Critical < 0.5 <= Close < 2.0 <= Far
    cases = {0.0: 'X', 0.4999: 'X', 0.5: 'C', 1.9999: 'C', 2.0: 'F', 30.0: 'F'}
    for r, label in cases.items():
        assert bins.labels[bins.bin(r)] == label, r
    default = range_bins()  # Critical < 1.0 <= Close < 2.5 <= Far
    cases = {0.9999: 'X', 1.0: 'C', 2.4999: 'C', 2.5: 'F'}
    for r, label in cases.items():
        assert default.labels[default.bin(r)] == label, r
    assert range_bins((1.0, 2.0, 4.0)).labels == ('0', '1', '2', '3')


def test_velocity_bins_symmetric():
    bins = SignedBins((0.25, 1.5))
    cases = {0.0: '0', 0.2499: '0', -0.2499: '0', 0.25: '+', -0.25: '-', 1.4999: '+',
             -1.4999: '-', 1.5: '++', -1.5: '--', 3.0: '++', -3.0: '--'}
    for v, label in cases.items():
        assert bins.labels[bins.bin(v)] == label, v
    # The speeds one tick of thrust produces (0.25 N / 0.42 kg * 1 s = 0.595 m/s per tick).
    dv = 0.25 / 0.42
    assert [bins.labels[bins.bin(k * dv)] for k in range(6)] == ['0', '+', '+', '++', '++',
                                                                  '++']
    default = SignedBins()  # still < 0.3 <= slow < 0.9 <= fast
    cases = {0.2999: '0', -0.2999: '0', 0.3: '+', -0.3: '-', 0.8999: '+', 0.9: '++',
             -0.9: '--'}
    for v, label in cases.items():
        assert default.labels[default.bin(v)] == label, v
    assert [default.labels[default.bin(-k * dv)] for k in range(4)] == ['0', '-', '--', '--']


def test_motion_index_and_key():
    assert MotionDiscretiser().encode(Obs((0.3, 2.0, 1.0, 5.0), (0.0, 0.6)))[1] == \
        'X,C,C,F|0,+'
    d = MotionDiscretiser((0.5, 2.0), (0.25, 1.5))
    assert d.n_states == 3 ** 4 * 25 == 2025
    assert d.encode(Obs((0.1, 0.1, 0.1, 0.1), (-3.0, -3.0))) == (0, 'X,X,X,X|--,--')
    assert d.encode(Obs((9.0, 9.0, 9.0, 9.0), (3.0, 3.0))) == (2024, 'F,F,F,F|++,++')
    index, key = d.encode(Obs((0.3, 2.0, 1.0, 5.0), (0.0, 0.6)))
    assert key == 'X,F,C,F|0,+'
    assert index == (((0 * 3 + 2) * 3 + 1) * 3 + 2) * 25 + 2 * 5 + 3
    seen = {d.index(Obs((u, r, dn, lf), (vx, vy)))
            for u in (0.1, 1, 3) for r in (0.1, 1, 3) for dn in (0.1, 1, 3)
            for lf in (0.1, 1, 3) for vx in (-2, -1, 0, 1, 2) for vy in (-2, -1, 0, 1, 2)}
    assert seen == set(range(2025))


def test_strategist_state_has_previous_strategy():
    d = StrategistDiscretiser((1.5, 4.0, 8.0))
    assert d.n_states == 4 ** 4 * 6
    i_up, key_up = d.encode(Obs((0.2, 4.0, 7.99, 8.0)), 0)
    assert key_up == 'P0|0,2,2,3'
    i_none, key_none = d.encode(Obs((0.2, 4.0, 7.99, 8.0)), 255)
    assert key_none == 'P-|0,2,2,3' and i_none == i_up + 5
    assert d.encode(Obs((0.2, 4.0, 7.99, 8.0)), 4)[1] == 'P4|0,2,2,3'
    assert len({d.index(Obs((a, b, 1, 1)), p) for a in (1, 2, 5, 9) for b in (1, 2, 5, 9)
                for p in (0, 1, 2, 3, 4, 255)}) == 16 * 6


def test_root_state_battery_and_distance():
    d = RootDiscretiser((25.0, 50.0, 75.0), (2.0, 6.0, 12.0))
    assert d.n_states == 16
    assert d.encode(Obs(battery=24.99, recharge=(0.0, 1.99))) == (0, 'B0|D0')
    assert d.encode(Obs(battery=25.0, recharge=(0.0, 2.0))) == (5, 'B1|D1')
    assert d.encode(Obs(battery=100.0, recharge=(6.0, 8.0))) == (3 * 4 + 2, 'B3|D2')
    assert d.encode(Obs(battery=75.0, recharge=(12.0, 0.0)))[1] == 'B3|D3'
    with_dir = RootDiscretiser(use_direction=True)
    assert with_dir.n_states == 64
    assert with_dir.encode(Obs(battery=10.0, recharge=(-3.0, 1.0)))[1] == 'B0|D1|R3'
    assert math.isclose(recharge_direction(0.0, -1.0), 2)
    assert recharge_direction(1.0, 1.0) == 1 and recharge_direction(0.0, 2.0) == 0


def test_settings_roundtrip_and_validation():
    for d in (MotionDiscretiser((0.4, 1.0, 3.0)), StrategistDiscretiser(),
              RootDiscretiser(use_direction=True)):
        assert from_settings(d.settings()).settings() == d.settings()
    for bad in ((2.0, 0.5), (0.0, 1.0), (), (0.5, float('nan'))):
        with pytest.raises(ValueError):
            MotionDiscretiser(bad)
    with pytest.raises(ValueError, match='100'):
        RootDiscretiser((25.0, 100.0))


def test_strategist_landmark_cells():
    d = StrategistDiscretiser((), landmark_cell=3.0, landmark_cells=2)
    assert d.n_states == 4 * 4 * 6
    assert d.encode(Obs(recharge=(0.0, -0.1)), 1) == ((2 * 4 + 1) * 6 + 1, 'P1|L0,-1')
    assert d.encode(Obs(recharge=(-2.9, 2.99)), 255)[1] == 'P-|L-1,0'
    assert d.encode(Obs(recharge=(30.0, -30.0)), 0)[1] == 'P0|L1,-2'  # clipped
    both = StrategistDiscretiser((4.0,), landmark_cell=5.0, landmark_cells=1)
    assert both.encode(Obs((5.0, 1.0, 1.0, 5.0), recharge=(1.0, -1.0)), 2)[1] == 'P2|1,0,0,1|L0,-1'
    assert len({both.index(Obs((a, b, 1, 1), recharge=(x, y)), p)
                for a in (1, 5) for b in (1, 5) for x in (-1, 1) for y in (-1, 1)
                for p in range(6)}) == 4 * 4 * 6


def test_strategist_history_keys_the_last_strategies_newest_first():
    d = StrategistDiscretiser((1.5, 4.0, 8.0), history=2)
    assert d.n_states == 4 ** 4 * 6 ** 2
    obs = Obs((0.2, 4.0, 7.99, 8.0))
    i_12, key_12 = d.encode(obs, (1, 2))
    assert key_12 == 'P1,2|0,2,2,3'
    i_21, key_21 = d.encode(obs, (2, 1))
    assert key_21 == 'P2,1|0,2,2,3' and i_21 != i_12
    # one known strategy: the older one counts as none; an int is the newest alone
    assert d.encode(obs, 1) == d.encode(obs, (1, 255)) and d.encode(obs, 1)[1] == 'P1,-|0,2,2,3'
    assert len({d.index(obs, (a, b)) for a in (0, 1, 2, 3, 4, 255)
                for b in (0, 1, 2, 3, 4, 255)}) == 36
    # the default (history 1) is the single previous strategy, as before
    assert StrategistDiscretiser((1.5, 4.0, 8.0)).encode(obs, (1, 2)) == \
        StrategistDiscretiser((1.5, 4.0, 8.0)).encode(obs, 1)
    for bad in (0, 4, 1.5, True):
        with pytest.raises(ValueError, match='history'):
            StrategistDiscretiser(history=bad)
