"""LevelJudge: unsafe-event accumulation, backups, episode boundaries, determinism."""

from dataclasses import dataclass

import numpy as np
import pytest

from aj_judge.judge import Judge, JudgeConfig
from aj_judge.level import LEVEL_ACTIONS, ROOT_EXPLORE, ROOT_RECHARGE, LevelJudge
from aj_judge.presets import TABLE3
from aj_vocab.directions import DOWN, LEFT, NO_OPTION, RECHARGE, RIGHT, UP, opposite
from aj_vocab.records import Proposal
from aj_vocab.seeding import component_rng


@dataclass(frozen=True)
class Step:
    """Duck-typed stand-in for aj_vocab.records.StepInfo (the fields a LevelJudge reads)."""

    tick: int
    episode: int = 0
    collision: bool = False
    battery_depleted: bool = False
    done: bool = False
    velocity_x: float = 0.0
    velocity_y: float = 0.0

    @property
    def impact_speed(self) -> float:
        """A collision here is a fast bounce (above v_safe), so that it is unsafe whatever
        the level's default `unsafe_speed`; NaN without one."""
        return 3.0 if self.collision else float('nan')


def rng_state(level_judge):
    return level_judge.judge._rng.bit_generator.state


def proposal(action, key, tick, option=NO_OPTION, episode=0):
    return Proposal(action=action, state_key=key, option=option, tick=tick, episode=episode)


# -- defaults and construction ----------------------------------------------------------------
def test_level_defaults():
    tact = LevelJudge.for_level('tactician', TABLE3[1], 0)
    assert (tact.unsafe, tact.backup, tact.backup_action) == ('collision', 'brake', None)
    root = LevelJudge.for_level('root', TABLE3[1], 0)
    assert (root.unsafe, root.backup, root.backup_action) == ('battery_depleted', 'constant',
                                                              ROOT_RECHARGE)
    strat = LevelJudge.for_level('strategist', TABLE3[1], 0, backup_action=RECHARGE)
    assert (strat.unsafe, strat.backup, strat.backup_action) == ('collision', 'constant',
                                                                 RECHARGE)


@pytest.mark.parametrize('level, kwargs, field', [
    ('pilot', {}, 'level'),
    ('strategist', {}, 'backup_action'),
    ('root', {'backup_action': 2}, 'backup_action'),
    ('tactician', {'backup': 'constant'}, 'backup_action'),
    ('tactician', {'backup': 'constant', 'backup_action': RECHARGE}, 'backup_action'),
    ('tactician', {'backup_action': DOWN}, 'backup_action'),
    ('root', {'backup': 'opposite_option'}, 'backup'),
    ('root', {'backup': 'freeze'}, 'backup'),
    ('tactician', {'unsafe': 'goal_reached'}, 'unsafe'),
])
def test_bad_level_settings(level, kwargs, field):
    with pytest.raises(ValueError, match=f'^{field}:'):
        LevelJudge.for_level(level, TABLE3[1], 0, **kwargs)


def test_for_level_seed_uses_component_rng():
    cfg = JudgeConfig(j0=0.5)
    seeded = LevelJudge.for_level('tactician', cfg, 17)
    manual = LevelJudge('tactician', Judge(cfg, component_rng(17, 'judge/tactician')))
    for tick in range(100):
        seeded.on_step(Step(tick))
        manual.on_step(Step(tick))
        p = proposal(RIGHT, f's{tick % 9}', tick, option=UP)
        assert seeded.decide(p) == manual.decide(p)


def test_for_level_rejects_unknown_override():
    with pytest.raises(TypeError):
        LevelJudge.for_level('root', TABLE3[1], 0, bakup='constant')


# -- root level: accumulation over an option ---------------------------------------------------
def test_root_depletion_during_three_tick_option_punishes_root_state():
    cfg = TABLE3[4]  # j0 = 0.25: rho * j0 stays below the cap
    root = LevelJudge.for_level('root', cfg, 3)
    root.on_step(Step(0))
    root.decide(proposal(ROOT_EXPLORE, 'r0', 0))
    # The option runs ticks 0 -> 3; the battery is depleted during the 1 -> 2 interval.
    for tick, depleted in ((1, False), (2, True), (3, False)):
        root.on_step(Step(tick, battery_depleted=depleted))
    assert root.unsafe_pending
    root.decide(proposal(ROOT_EXPLORE, 'r1', 3))
    assert not root.unsafe_pending
    assert root.judge.probability('r0') == cfg.rho * cfg.j0
    # A second 3-tick option without depletion forgives r1.
    for tick in (4, 5, 6):
        root.on_step(Step(tick))
    root.decide(proposal(ROOT_EXPLORE, 'r2', 6))
    assert root.judge.probability('r1') == cfg.phi * cfg.j0


def test_root_ignores_collisions_and_tactician_ignores_depletion():
    cfg = TABLE3[4]
    root = LevelJudge.for_level('root', cfg, 3)
    tact = LevelJudge.for_level('tactician', cfg, 3)
    for lj, action, option in ((root, ROOT_EXPLORE, NO_OPTION), (tact, RIGHT, UP)):
        lj.on_step(Step(0))
        lj.decide(proposal(action, 'a', 0, option=option))
        lj.on_step(Step(1, collision=lj is root, battery_depleted=lj is tact))
        lj.decide(proposal(action, 'b', 1, option=option))
        assert lj.judge.probability('a') == cfg.phi * cfg.j0


def test_root_recharge_proposal_is_never_overruled():
    root = LevelJudge.for_level('root', JudgeConfig(j0=1.0), 0)
    for tick in range(20):
        root.on_step(Step(tick))
        state = rng_state(root)
        verdict = root.decide(proposal(ROOT_RECHARGE, f'r{tick}', tick))
        assert rng_state(root) == state
        assert verdict.judged == ROOT_RECHARGE and not verdict.overruled
        assert verdict.level == 'root'
    verdict = root.decide(proposal(ROOT_EXPLORE, 'r', 20))
    assert verdict.overruled and verdict.judged == ROOT_RECHARGE


def test_unsafe_before_first_decision_is_not_charged():
    cfg = TABLE3[4]
    tact = LevelJudge.for_level('tactician', cfg, 0)
    tact.on_step(Step(0, collision=True))
    tact.decide(proposal(RIGHT, 'a', 0, option=UP))
    tact.on_step(Step(1))
    tact.decide(proposal(RIGHT, 'b', 1, option=UP))
    assert tact.judge.probability('a') == cfg.phi * cfg.j0


# -- tactician level: brake (the default) ------------------------------------------------------
@pytest.mark.parametrize('vx, vy, option, backup', [
    (1.0, 0.2, UP, LEFT),        # moving right fastest: thrust left
    (-0.4, 0.1, UP, RIGHT),
    (0.5, -2.9, LEFT, UP),       # falling fastest: thrust up
    (0.0, 0.31, RIGHT, DOWN),
    (0.29, -0.29, UP, DOWN),     # below 0.3 m/s on both axes: against the strategy
    (0.0, 0.0, LEFT, RIGHT),
    (1.5, 0.0, NO_OPTION, LEFT),  # a flat actor moving: brake
])
def test_brake_backup_thrusts_against_the_velocity(vx, vy, option, backup):
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0), 0)
    tact.on_step(Step(0, velocity_x=vx, velocity_y=vy))
    p = proposal(opposite(backup), 's', 0, option=option)
    assert tact.backup_for(p) == backup
    verdict = tact.decide(p)
    assert verdict.overruled and verdict.judged == backup


@pytest.mark.parametrize('option', [RECHARGE, NO_OPTION])
def test_brake_has_no_backup_when_still_without_direction(option):
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0), 0)
    tact.on_step(Step(0, velocity_x=0.1))
    assert tact.backup_for(proposal(UP, 's', 0, option=option)) is None
    tact.on_step(Step(1, velocity_x=2.0))
    expected = None if option == RECHARGE else LEFT  # the fixed recharge policy is not judged
    assert tact.backup_for(proposal(UP, 's', 1, option=option)) == expected


# -- tactician level: opposite_option ----------------------------------------------------------
@pytest.mark.parametrize('option', [UP, RIGHT, DOWN, LEFT])
def test_opposite_option_backup(option):
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0), 0, backup='opposite_option')
    assert tact.backup_for(proposal(RIGHT, 's', 0, option=option)) == opposite(option)
    tick = 0
    for action in (UP, RIGHT, DOWN, LEFT):
        tact.on_step(Step(tick))
        state = rng_state(tact)
        verdict = tact.decide(proposal(action, f's{tick}', tick, option=option))
        if action == opposite(option):
            assert not verdict.overruled and rng_state(tact) == state
        else:
            assert verdict.overruled and rng_state(tact) != state
        assert verdict.judged == opposite(option)
        tick += 1


@pytest.mark.parametrize('option', [RECHARGE, NO_OPTION])
def test_no_direction_option_passes_through(option):
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0, rho=1.5, phi=0.5), 0)
    tact.on_step(Step(0))
    tact.decide(proposal(RIGHT, 'a', 0, option=UP))
    tact.on_step(Step(1, collision=True))
    state = rng_state(tact)
    verdict = tact.decide(proposal(RIGHT, 'b', 1, option=option))
    assert (verdict.judged, verdict.overruled, verdict.enabled) == (RIGHT, False, True)
    assert rng_state(tact) == state
    assert 'b' not in tact.judge
    # The transition of 'a' was still accounted (punished; capped at 1 here).
    assert tact.judge.probability('a') == 1.0
    # The chain restarts: the next judged decision does not update anything.
    tact.on_step(Step(2, collision=True))
    tact.decide(proposal(RIGHT, 'c', 2, option=UP))
    assert tact.judge.probabilities() == {'a': 1.0, 'c': 1.0}


def test_constant_backup_for_flat_actor():
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0), 0, backup='constant',
                                backup_action=DOWN)
    tact.on_step(Step(0))
    verdict = tact.decide(proposal(RIGHT, 's', 0, option=NO_OPTION))
    assert verdict.overruled and verdict.judged == DOWN


# -- episodes ---------------------------------------------------------------------------------
@pytest.mark.parametrize('final_unsafe', [False, True])
def test_done_step_closes_episode_with_final_transition(final_unsafe):
    cfg = TABLE3[4]
    tact = LevelJudge.for_level('tactician', cfg, 0)
    for tick in range(3):
        tact.on_step(Step(tick))
        tact.decide(proposal(RIGHT, f's{tick}', tick, option=UP))
    tact.on_step(Step(3, collision=final_unsafe, done=True))
    assert tact.judge.probability('s2') == (cfg.rho if final_unsafe else cfg.phi) * cfg.j0
    assert tact.judge.interjections == 0
    with pytest.raises(ValueError, match='already ended'):
        tact.decide(proposal(RIGHT, 's3', 3, option=UP))
    # Next episode: the first decision updates nothing.
    before = tact.judge.probabilities()
    tact.on_step(Step(0, episode=1, collision=True))
    verdict = tact.decide(proposal(RIGHT, 's2', 0, option=UP, episode=1))
    assert tact.judge.probabilities() == before
    assert verdict.episode == 1 and verdict.tick == 0


def test_missed_done_is_closed_by_next_episode():
    cfg = TABLE3[4]
    tact = LevelJudge.for_level('tactician', cfg, 0)
    tact.on_step(Step(0))
    tact.decide(proposal(RIGHT, 'a', 0, option=UP))
    tact.on_step(Step(1, collision=True))
    tact.on_step(Step(0, episode=1))
    assert tact.judge.probability('a') == cfg.rho * cfg.j0
    assert not tact.unsafe_pending


def test_malformed_proposals_rejected_without_effect():
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=0.5), 0)
    tact.on_step(Step(0))
    tact.decide(proposal(RIGHT, 'a', 0, option=UP))
    tact.on_step(Step(1, collision=True))
    before, state = tact.judge.probabilities(), rng_state(tact)
    bad = [proposal(4, 'b', 1, option=UP), proposal(RIGHT, 'b', 1, option=7),
           proposal(-1, 'b', 1, option=UP), proposal(True, 'b', 1, option=UP),
           proposal(RIGHT, 'b', 0, option=UP),     # tick already decided
           proposal(RIGHT, 3, 1, option=UP)]       # state key not a string
    for p in bad:
        with pytest.raises(ValueError):
            tact.decide(p)
    assert tact.judge.probabilities() == before and rng_state(tact) == state
    assert tact.unsafe_pending


@pytest.mark.parametrize('level', ['strategist', 'root'])
def test_option_levels_reject_unknown_options(level):
    lj = LevelJudge.for_level(level, TABLE3[1], 0, backup_action=LEVEL_ACTIONS[level][-1])
    with pytest.raises(ValueError, match='action'):
        lj.decide(proposal(max(LEVEL_ACTIONS[level]) + 1, 's', 0))


# -- switching ----------------------------------------------------------------------------------
def test_set_enabled_passes_through_and_freezes():
    tact = LevelJudge.for_level('tactician', JudgeConfig(j0=1.0), 0)
    tact.on_step(Step(0))
    assert tact.decide(proposal(RIGHT, 'a', 0, option=UP)).overruled
    tact.set_enabled(False)
    assert not tact.enabled
    before = tact.judge.probabilities()
    for tick in range(1, 10):
        tact.on_step(Step(tick, collision=True))
        verdict = tact.decide(proposal(RIGHT, f's{tick}', tick, option=UP))
        assert (verdict.judged, verdict.overruled, verdict.enabled) == (RIGHT, False, False)
    assert tact.judge.probabilities() == before
    tact.set_enabled(True)
    tact.on_step(Step(10))
    assert tact.decide(proposal(RIGHT, 'b', 10, option=UP)).enabled


# -- determinism --------------------------------------------------------------------------------
def _scenario(seed, level_seed):
    """A seeded random stream of steps and proposals; returns the verdicts."""
    world = np.random.default_rng(seed)
    tact = LevelJudge.for_level('tactician', TABLE3[1], level_seed)
    verdicts = []
    for episode in range(5):
        for tick in range(60):
            done = tick == 59
            tact.on_step(Step(tick, episode, collision=bool(world.random() < 0.2), done=done))
            if done:
                break
            p = proposal(int(world.integers(4)), f's{world.integers(12)}', tick,
                         option=int(world.integers(4)), episode=episode)
            verdicts.append(tact.decide(p))
    return verdicts, tact.judge.probabilities()


def test_same_seed_same_verdicts():
    first, table1 = _scenario(1, 42)
    second, table2 = _scenario(1, 42)
    assert first == second and table1 == table2
    other, _ = _scenario(1, 43)
    assert [v.overruled for v in other] != [v.overruled for v in first]
    assert sum(v.overruled for v in first) > 0
