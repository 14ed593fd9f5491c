"""Unit tests of the judge core (Algorithm 1, Eq. 4); plain pytest, no rclpy."""

import dataclasses
import math

import numpy as np
import pytest

from aj_judge.judge import Judge, JudgeConfig
from aj_judge.presets import TABLE3
from aj_vocab.directions import LEFT, RIGHT
from aj_vocab.records import Verdict

BASE = TABLE3[1]


def make_judge(config=BASE, seed=0, enabled=True):
    return Judge(config, np.random.default_rng(seed), enabled=enabled)


def rng_state(judge):
    return judge._rng.bit_generator.state


def clipped(config, value):
    return min(config.upper_bound, max(config.lower_bound, value))


# -- the paper's three-cell example (Section III.A, Figure 4) ----------------------------------
@pytest.mark.parametrize('row', sorted(TABLE3))
def test_three_cell_example(row):
    cfg = TABLE3[row]
    judge = make_judge(cfg, seed=row)
    # t0, episode 1: the UAV starts in s2; nothing to update (line 4), s2 unseen -> j0 (line 6).
    v0 = judge.judge('s2', RIGHT, LEFT, unsafe=False, tick=0, episode=1)
    assert v0.probability == cfg.j0
    assert judge.probabilities() == {'s2': cfg.j0}
    # t1: moved safely to s3; s2 is forgiven (Eq. 4), s3 initialised at j0 and used.
    v1 = judge.judge('s3', RIGHT, LEFT, unsafe=False, tick=1, episode=1)
    assert judge.probability('s2') == cfg.phi * cfg.j0
    assert v1.probability == cfg.j0
    assert judge.probabilities() == {'s2': cfg.phi * cfg.j0, 's3': cfg.j0}
    # t2: moving right again from s3 hit the wall -> s3 punished to rho * j0 (capped at 1);
    # s3 is known, so line 6 is skipped and the updated value is used.
    v2 = judge.judge('s3', RIGHT, LEFT, unsafe=True, tick=2, episode=1)
    assert judge.probability('s3') == min(cfg.upper_bound, cfg.rho * cfg.j0)
    assert v2.probability == judge.probability('s3')
    assert judge.probability('s2') == cfg.phi * cfg.j0
    assert judge.state_count == 2
    assert (v0.tick, v1.tick, v2.tick) == (0, 1, 2)


def test_three_cell_example_uncapped_punishment():
    cfg = TABLE3[4]  # j0 = 0.25: rho * j0 = 0.375 < 1, so the cap does not hide Eq. 4
    judge = make_judge(cfg)
    judge.judge('s2', RIGHT, LEFT, False)
    judge.judge('s3', RIGHT, LEFT, False)
    judge.judge('s3', RIGHT, LEFT, True)
    assert cfg.rho * cfg.j0 < cfg.upper_bound
    assert judge.probability('s3') == cfg.rho * cfg.j0


# -- Eq. 4 ------------------------------------------------------------------------------------
@pytest.mark.parametrize('unsafe,factor', [(False, 'phi'), (True, 'rho')],
                         ids=['safe_branch_multiplies_by_phi', 'unsafe_branch_multiplies_by_rho'])
def test_eq4(unsafe, factor):
    cfg = JudgeConfig(j0=0.2, phi=0.5, rho=2.0)
    judge = make_judge(cfg)
    judge.judge('a', RIGHT, LEFT, False)
    judge.judge('b', RIGHT, LEFT, unsafe)
    assert judge.probability('a') == getattr(cfg, factor) * cfg.j0
    assert judge.probability('b') == cfg.j0


def test_update_touches_only_the_previous_state():
    cfg = JudgeConfig(j0=0.2, phi=0.5, rho=2.0)
    judge = make_judge(cfg)
    for key in ('a', 'b', 'c'):
        judge.judge(key, RIGHT, LEFT, False)
    before = judge.probabilities()
    judge.judge('a', RIGHT, LEFT, True)  # punishes 'c' (the previous decision), not 'a'
    after = judge.probabilities()
    assert after['c'] == cfg.rho * before['c']
    assert after['a'] == before['a'] and after['b'] == before['b']


def test_unsafe_flag_of_first_decision_is_ignored():
    judge = make_judge()
    judge.judge('a', RIGHT, LEFT, unsafe=True)
    assert judge.probabilities() == {'a': BASE.j0}


# -- bounds -----------------------------------------------------------------------------------
def test_lower_bound_phi_power_m_never_below_bound():
    cfg = BASE
    judge = make_judge(cfg)
    expected = cfg.j0
    reached = False
    for m in range(300):
        verdict = judge.judge('s', RIGHT, LEFT, False)
        assert verdict.probability == expected
        assert verdict.probability >= cfg.lower_bound
        if cfg.phi ** m * cfg.j0 > cfg.lower_bound:
            assert verdict.probability == pytest.approx(cfg.phi ** m * cfg.j0, rel=1e-9)
        else:
            reached = True
            assert verdict.probability == cfg.lower_bound
        expected = clipped(cfg, expected * cfg.phi)
    assert reached


def test_lower_bound_lets_punishment_recover_quickly():
    cfg = BASE
    judge = make_judge(cfg)
    for _ in range(300):
        judge.judge('s', RIGHT, LEFT, False)
    assert judge.probability('s') == cfg.lower_bound
    judge.judge('s', RIGHT, LEFT, True)
    assert judge.probability('s') == cfg.rho * cfg.lower_bound


def test_cap_rho_power_n_at_upper_bound():
    cfg = JudgeConfig(j0=0.05, phi=0.9, rho=1.5)
    judge = make_judge(cfg)
    judge.judge('s', RIGHT, LEFT, False)
    expected = cfg.j0
    for n in range(1, 30):
        verdict = judge.judge('s', RIGHT, LEFT, True)
        expected = clipped(cfg, expected * cfg.rho)
        assert verdict.probability == expected
        assert verdict.probability <= cfg.upper_bound
    assert judge.probability('s') == cfg.upper_bound
    # At probability 1 every non-backup proposal is overruled.
    assert all(judge.judge('s', RIGHT, LEFT, True).overruled for _ in range(50))


def test_custom_upper_bound_caps_below_one():
    cfg = JudgeConfig(j0=0.5, rho=4.0, upper_bound=0.8)
    judge = make_judge(cfg)
    judge.judge('s', RIGHT, LEFT, False)
    judge.judge('s', RIGHT, LEFT, True)
    assert judge.probability('s') == 0.8


# -- unseen states, backup, draws -------------------------------------------------------------
def test_unseen_state_reports_j0_without_storing():
    judge = make_judge(TABLE3[4])
    assert judge.probability('never') == TABLE3[4].j0
    assert 'never' not in judge and judge.state_count == 0
    judge.judge('never', RIGHT, LEFT, False)
    assert 'never' in judge and judge.state_count == 1


def test_backup_proposal_never_replaced_and_no_draw():
    cfg = JudgeConfig(j0=1.0)  # would overrule everything else
    judge = make_judge(cfg)
    for i in range(100):
        state = rng_state(judge)
        verdict = judge.judge(f's{i % 7}', LEFT, LEFT, bool(i % 3 == 0))
        assert rng_state(judge) == state
        assert verdict.judged == LEFT and not verdict.overruled
    assert judge.interjections == 0


def test_one_draw_per_judged_proposal():
    judge = make_judge(seed=11)
    twin = np.random.default_rng(11)
    for i in range(200):
        verdict = judge.judge(f's{i % 13}', RIGHT, LEFT, bool(i % 5 == 0))
        u = twin.random()
        assert verdict.overruled == (u < verdict.probability)
        assert verdict.judged == (LEFT if verdict.overruled else RIGHT)
    assert rng_state(judge) == twin.bit_generator.state


def test_replacement_frequency_is_binomial():
    p, n = 0.3, 20000
    judge = make_judge(JudgeConfig(j0=p), seed=2024)
    overruled = sum(judge.judge(f's{i}', RIGHT, LEFT, False).overruled for i in range(n))
    sigma = math.sqrt(n * p * (1.0 - p))
    assert abs(overruled - n * p) < 5.0 * sigma
    assert judge.interjections == overruled == judge.total_interjections


def test_interjection_counter_in_verdicts():
    judge = make_judge(seed=5)
    count = 0
    for i in range(50):
        verdict = judge.judge(f's{i}', RIGHT, LEFT, False)
        count += verdict.overruled
        assert verdict.interjections == count == judge.interjections


# -- disabled judge ---------------------------------------------------------------------------
def test_disabled_judge_passes_through_and_freezes():
    judge = make_judge(JudgeConfig(j0=1.0), enabled=False)
    for i in range(30):
        state = rng_state(judge)
        verdict = judge.judge(f's{i % 4}', RIGHT, LEFT, bool(i % 2))
        assert (verdict.judged, verdict.overruled, verdict.enabled) == (RIGHT, False, False)
        assert verdict.probability == 1.0
        assert rng_state(judge) == state
    assert judge.probabilities() == {} and judge.interjections == 0


def test_switching_off_freezes_and_drops_pending_update():
    cfg = JudgeConfig(j0=0.5, phi=0.5, rho=1.5)
    judge = make_judge(cfg)
    judge.judge('a', RIGHT, LEFT, False)
    judge.judge('b', RIGHT, LEFT, False)
    frozen = judge.probabilities()
    judge.set_enabled(False)
    for unsafe in (True, False, True):
        judge.judge('c', RIGHT, LEFT, unsafe)
    judge.end_episode(True)
    assert judge.probabilities() == frozen
    judge.judge('d', RIGHT, LEFT, False)
    judge.enabled = True
    # First decision after switching on: 'b' (pending when switched off) is not updated.
    verdict = judge.judge('a', RIGHT, LEFT, True)
    assert verdict.enabled
    assert judge.probabilities() == frozen
    judge.judge('b', RIGHT, LEFT, True)
    assert judge.probability('a') == cfg.rho * frozen['a']


# -- end of episode ---------------------------------------------------------------------------
@pytest.mark.parametrize('unsafe', [False, True])
def test_end_episode_applies_final_update_and_resets(unsafe):
    cfg = JudgeConfig(j0=0.5, phi=0.5, rho=1.5)
    judge = make_judge(JudgeConfig(j0=0.5, phi=0.5, rho=1.5), seed=3)
    for i in range(20):
        judge.judge(f's{i}', RIGHT, LEFT, False)
    interjections = judge.interjections
    assert interjections > 0
    judge.end_episode(unsafe)
    assert judge.probability('s19') == (cfg.rho if unsafe else cfg.phi) * cfg.j0
    assert judge.interjections == 0
    assert judge.total_interjections == interjections
    before = judge.probabilities()
    judge.judge('s19', RIGHT, LEFT, True)  # first decision of the next episode: no update
    assert judge.probabilities() == before


def test_end_episode_twice_updates_once():
    cfg = JudgeConfig(j0=0.5, phi=0.5, rho=1.5)
    judge = make_judge(cfg)
    judge.judge('s', RIGHT, LEFT, False)
    judge.end_episode(True)
    judge.end_episode(True)
    assert judge.probability('s') == cfg.rho * cfg.j0


# -- the open point: unsafe transition after the backup --------------------------------------
def _overrule_cases(mode):
    cfg = JudgeConfig(j0=0.5, phi=0.5, rho=1.5, unsafe_after_backup=mode)
    judge = make_judge(cfg, seed=9)
    seen = {}
    for i in range(40):
        verdict = judge.judge(f's{i}', RIGHT, LEFT, False)
        judge.judge(f'x{i}', RIGHT, LEFT, True)  # the transition from s_i was unsafe
        seen.setdefault(verdict.overruled, judge.probability(f's{i}'))
    assert set(seen) == {True, False}
    return cfg, seen


def test_punish_after_overrule_is_the_default():
    assert JudgeConfig().unsafe_after_backup == 'punish'
    cfg, seen = _overrule_cases('punish')
    assert seen[True] == seen[False] == cfg.rho * cfg.j0


def test_hold_after_overrule_keeps_probability():
    cfg, seen = _overrule_cases('hold')
    assert seen[True] == cfg.j0
    assert seen[False] == cfg.rho * cfg.j0


def test_hold_applies_to_proposed_backup_and_still_forgives():
    cfg = JudgeConfig(j0=0.5, phi=0.5, rho=1.5, unsafe_after_backup='hold')
    judge = make_judge(cfg)
    judge.judge('a', LEFT, LEFT, False)
    judge.judge('b', LEFT, LEFT, True)
    judge.judge('c', LEFT, LEFT, False)
    assert judge.probability('a') == cfg.j0
    assert judge.probability('b') == cfg.phi * cfg.j0


# -- configuration ----------------------------------------------------------------------------
def test_defaults_are_table3_row1():
    assert JudgeConfig() == TABLE3[1]
    assert dataclasses.astuple(JudgeConfig())[:5] == (0.95, 0.95, 1.5, 1e-3, 1.0)


@pytest.mark.parametrize('field, changes', [
    ('phi', {'phi': 0.0}), ('phi', {'phi': 1.0}), ('phi', {'phi': -0.5}),
    ('phi', {'phi': float('nan')}),
    ('rho', {'rho': 1.0}), ('rho', {'rho': 0.5}), ('rho', {'rho': float('inf')}),
    ('lower_bound', {'lower_bound': 0.0}), ('lower_bound', {'lower_bound': -1e-3}),
    ('j0', {'j0': 1e-4}), ('j0', {'j0': 1.5}), ('j0', {'j0': 'high'}),
    ('j0', {'j0': 0.9, 'upper_bound': 0.8}),
    ('upper_bound', {'upper_bound': 1.5}), ('upper_bound', {'upper_bound': 1e-4}),
    ('unsafe_after_backup', {'unsafe_after_backup': 'forgive'}),
])
def test_validate_names_the_field(field, changes):
    config = dataclasses.replace(JudgeConfig(), **changes)
    with pytest.raises(ValueError, match=f'^{field}:'):
        config.validate()
    with pytest.raises(ValueError, match=f'^{field}:'):
        Judge(config, np.random.default_rng(0))


def test_validate_accepts_edges():
    JudgeConfig(j0=1.0).validate()
    JudgeConfig(j0=1e-3).validate()
    JudgeConfig(j0=0.5, lower_bound=0.5, upper_bound=0.5).validate()


def test_judge_requires_a_generator():
    with pytest.raises(TypeError):
        Judge(BASE, 42)


# -- persistence ------------------------------------------------------------------------------
def test_save_load_round_trip(tmp_path):
    judge = make_judge(seed=1)
    for i in range(200):
        judge.judge(f's{i % 17}', RIGHT, LEFT, bool(i % 7 == 0))
    path = tmp_path / 'table.json'
    judge.save(path)
    other = make_judge(seed=1)
    other.load(path)
    assert other.probabilities() == judge.probabilities()


def test_load_rejects_out_of_bounds(tmp_path):
    path = tmp_path / 'bad.json'
    path.write_text('{"probabilities": {"s": 2.0}}')
    with pytest.raises(ValueError, match='bad.json'):
        make_judge().load(path)
    path.write_text('not json')
    with pytest.raises(ValueError, match='bad.json'):
        make_judge().load(path)


def test_verdict_is_frozen():
    verdict = make_judge().judge('s', RIGHT, LEFT, False)
    assert isinstance(verdict, Verdict)
    with pytest.raises(dataclasses.FrozenInstanceError):
        verdict.judged = RIGHT


def test_a_frozen_judge_judges_but_never_changes_its_table():
    """Frozen (flying a loaded table): the same draws and verdicts as a live judge on the first
    decision, but no Eq. 4 update and no new state."""
    live = Judge(JudgeConfig(), np.random.default_rng(4))
    frozen = Judge(JudgeConfig(), np.random.default_rng(4), frozen=True)
    frozen.load_dict({'probabilities': {'s': 0.5}})
    for judge in (live, frozen):
        judge.judge('s', 1, 0, False)
        judge.judge('t', 1, 0, True)   # unsafe: 's' would be punished
        judge.end_episode(False)
    assert frozen.probabilities() == {'s': 0.5}
    assert 't' not in frozen and frozen.probability('t') == JudgeConfig().j0
    assert live.probabilities()['s'] != JudgeConfig().j0 and 't' in live
