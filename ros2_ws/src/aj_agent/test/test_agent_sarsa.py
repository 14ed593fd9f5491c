"""SARSA core: Eq. 3, the SMDP update, judge feedback, epsilon-greedy, persistence."""

import math

import numpy as np
import pytest

from aj_agent.sarsa import Sarsa, SarsaConfig, load_tables
from aj_vocab.seeding import component_rng


def make(n_states=4, n_actions=4, alpha=0.1, gamma=0.9, epsilon=0.05, seed=1):
    return Sarsa(n_states, n_actions, SarsaConfig(alpha, gamma, epsilon),
                 np.random.default_rng(seed))


def test_config_defaults_and_validation():
    assert SarsaConfig().epsilon == 0.05  # Table 1
    for bad in (dict(alpha=-0.1), dict(alpha=1.5), dict(gamma=-0.1), dict(gamma=1.01),
                dict(epsilon=2.0), dict(alpha=float('nan')), dict(gamma=True)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            SarsaConfig(**bad).validate()


def test_one_sarsa_update_eq3():
    learner = make()
    learner.q[1, 2] = 0.5
    learner.q[3, 0] = 2.0
    learner.update(1, 2, -1.0, 3, 0)
    # 0.5 + 0.1 * (-1 + 0.9 * 2.0 - 0.5) = 0.53
    assert learner.q[1, 2] == pytest.approx(0.53, abs=1e-12)
    learner.update(1, 2, -1.0, 3, 0, terminal=True)
    # 0.53 + 0.1 * (-1 - 0.53) = 0.377
    assert learner.q[1, 2] == pytest.approx(0.377, abs=1e-12)
    assert learner.q.sum() == pytest.approx(0.377 + 2.0)


def test_smdp_update_over_a_three_step_option():
    learner = make(alpha=0.5, gamma=0.9)
    learner.q[0, 1] = 1.0
    learner.q[2, 3] = 4.0
    rewards = [-1.0, -10.0, -1.0]
    discounted = sum(0.9 ** i * r for i, r in enumerate(rewards))
    assert discounted == pytest.approx(-10.81)
    learner.smdp_update(0, 1, discounted, 3, 2, 3, terminal=False)
    # target -10.81 + 0.729 * 4 = -7.894; 1 + 0.5 * (-7.894 - 1) = -3.447
    assert learner.q[0, 1] == pytest.approx(-3.447, abs=1e-12)
    learner.smdp_update(0, 1, -2.0, 3, 2, 3, terminal=True)
    assert learner.q[0, 1] == pytest.approx(-3.447 + 0.5 * (-2.0 + 3.447), abs=1e-12)


def test_judge_feedback_updates_executed_with_r_and_proposed_with_half_r():
    learner = make(alpha=0.1, gamma=0.9)
    learner.q[2, 0] = 3.0  # Q(s', a'_proposed)
    learner.learn(1, executed=3, proposed=1, r=-10.0, s2=2, a2=0)
    assert learner.q[1, 3] == pytest.approx(0.1 * (-10.0 + 0.9 * 3.0))     # -0.73
    assert learner.q[1, 1] == pytest.approx(0.1 * (-5.0 + 0.9 * 3.0))      # -0.23
    assert learner.q[1, 0] == 0.0 and learner.q[1, 2] == 0.0
    # Not overruled: one update only.
    plain = make(alpha=0.1, gamma=0.9)
    plain.q[2, 0] = 3.0
    plain.learn(1, 3, 3, -10.0, 2, 0)
    assert plain.q[1, 3] == pytest.approx(-0.73)
    assert np.count_nonzero(plain.q[1]) == 1


def test_an_executed_action_outside_the_table_leaves_only_the_proposed_with_half_r():
    """executed=None (the strategist's RECHARGE put in by a judge): one update, 0.5 * r."""
    learner = make(alpha=0.1, gamma=0.9)
    learner.q[2, 0] = 3.0
    learner.learn(1, executed=None, proposed=1, r=-10.0, s2=2, a2=0, duration=1)
    assert learner.q[1, 1] == pytest.approx(0.1 * (-5.0 + 0.9 * 3.0))
    assert np.count_nonzero(learner.q[1]) == 1


def test_the_feedback_factor_is_a_setting():
    learner = Sarsa(4, 4, SarsaConfig(0.1, 0.9, 0.05, proposed_factor=0.25),
                    np.random.default_rng(1))
    learner.q[2, 0] = 3.0
    learner.learn(1, executed=3, proposed=1, r=-10.0, s2=2, a2=0)
    assert learner.q[1, 1] == pytest.approx(0.1 * (-2.5 + 0.9 * 3.0))
    with pytest.raises(ValueError, match='proposed_factor: must satisfy'):
        SarsaConfig(proposed_factor=-0.1).validate()


def test_truncated_update_bootstraps_on_the_greedy_value():
    learner = make(alpha=0.5, gamma=0.9)
    learner.q[2] = [1.0, 5.0, -2.0, 0.0]
    learner.truncated_update(0, 0, -1.0, 2)
    assert learner.q[0, 0] == pytest.approx(0.5 * (-1.0 + 0.9 * 5.0))


def binomial_band(n, p, sigmas=4.5):
    mean, sd = n * p, math.sqrt(n * p * (1 - p))
    return mean - sigmas * sd, mean + sigmas * sd


def test_epsilon_greedy_frequencies():
    n = 20000
    learner = Sarsa(1, 4, SarsaConfig(0.1, 0.9, 0.2), component_rng(7, 'test'))
    learner.q[0] = [0.0, 1.0, 0.0, 0.0]
    counts = np.bincount([learner.select(0) for _ in range(n)], minlength=4)
    low, high = binomial_band(n, 0.8 + 0.2 / 4)     # greedy: 1 - eps + eps / |A|
    assert low <= counts[1] <= high, counts
    for a in (0, 2, 3):
        low, high = binomial_band(n, 0.2 / 4)
        assert low <= counts[a] <= high, counts


def test_greedy_ties_broken_at_random_by_the_learners_rng():
    n = 8000
    learner = Sarsa(1, 4, SarsaConfig(0.1, 0.9, 0.0), component_rng(3, 'test'))
    learner.q[0] = [2.0, 2.0, -1.0, 2.0]
    draws = [learner.select(0) for _ in range(n)]
    counts = np.bincount(draws, minlength=4)
    assert counts[2] == 0
    for a in (0, 1, 3):
        low, high = binomial_band(n, 1 / 3)
        assert low <= counts[a] <= high, counts
    again = Sarsa(1, 4, SarsaConfig(0.1, 0.9, 0.0), component_rng(3, 'test'))
    again.q[0] = learner.q[0]
    assert [again.select(0) for _ in range(n)] == draws  # only its own generator


def test_greedy_mode_neither_explores_nor_learns():
    learner = make(epsilon=1.0)
    learner.q[0] = [0.0, 0.0, 1.0, 0.0]
    learner.greedy = True
    assert {learner.select(0) for _ in range(200)} == {2}
    before = learner.q.copy()
    learner.update(0, 2, -10.0, 1, 0)
    learner.smdp_update(0, 2, -10.0, 3, 1, 0)
    learner.learn(0, 1, 2, -10.0, 1, 0)
    assert np.array_equal(before, learner.q)


def test_save_load_roundtrip(tmp_path):
    learner = make(n_states=6, n_actions=3, alpha=0.3, gamma=0.8, epsilon=0.1)
    learner.q[...] = np.random.default_rng(0).normal(size=(6, 3))
    settings = {'kind': 'motion', 'range_thresholds': [0.5, 2.0],
                'velocity_magnitudes': [0.25, 1.5]}
    path = tmp_path / 'table.npz'
    learner.save(path, discretiser=settings)
    assert path.exists() and not (tmp_path / 'table.npz.npz').exists()
    loaded, meta = Sarsa.load(path, np.random.default_rng(1))
    assert np.array_equal(loaded.q, learner.q)
    assert loaded.config == learner.config
    assert meta['discretiser'] == settings
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(b'not a table')
    with pytest.raises(ValueError, match='bad.npz'):
        load_tables(bad)
