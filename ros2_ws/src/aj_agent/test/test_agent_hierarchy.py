"""Tactician / strategist / root handlers and the HierarchicalAgent protocol, on fakes."""

import numpy as np
import pytest

from agent_fakes import BoxEnv, Obs, Step, run_episodes
from aj_agent.configs import (FlatConfig, HierarchyConfig, RootConfig, StrategistConfig,
                              TacticianConfig)
from aj_agent.flat_agent import FlatAgent
from aj_agent.hierarchy import FlatController, HierarchicalAgent, RandomController
from aj_agent.options import (EXPLORE, LEVEL_STRATEGIST, LEVEL_TACTICIAN, REASON_EPISODE_END,
                              REASON_HANDBACK, REASON_NONE, REASON_STEP_CAP, REASON_SUBGOAL,
                              RECHARGE_OPTION, Termination)
from aj_agent.root import Root
from aj_agent.sarsa import SarsaConfig
from aj_agent.strategist import Strategist
from aj_agent.tactician import Tactician, recharge_action
from aj_judge.judge import JudgeConfig
from aj_judge.level import LevelJudge
from aj_vocab.directions import DOWN, LEFT, NO_OPTION, RECHARGE, RIGHT, UP
from aj_vocab.records import Verdict

FAR = Obs((5.0, 5.0, 5.0, 5.0), (0.0, 0.0))


def tactician(**kw):
    kw.setdefault('range_thresholds', (0.5, 2.0))
    kw.setdefault('velocity_magnitudes', (0.25, 1.5))
    kw.setdefault('subgoal_reward', 0.0)
    kw.setdefault('frame', 'world')  # hand-computed keys and tests of the world frame and
    kw.setdefault('stationary_along', False)  # the full-stop subgoal (test_agent_frames: the rest)
    kw.setdefault('end_value', 'none')  # a strategy's updates within itself (the rest: below)
    cfg = TacticianConfig(sarsa=SarsaConfig(alpha=0.2, gamma=0.9, epsilon=0.05), **kw)
    return Tactician(cfg, np.random.default_rng(0), report_gamma=0.9)


def started(t, strategy=UP, obs=FAR):
    first = t.observe(0, 0, obs, Step(0))
    assert (first.option, first.reason, first.level) == (NO_OPTION, REASON_NONE,
                                                          LEVEL_TACTICIAN)
    t.start(strategy, 0)
    return t.propose(obs, 0, 0)


def test_strategy_subgoal_needs_critical_range_in_its_direction_and_low_speed():
    t = tactician()
    p = started(t, UP)
    assert p.option == UP and p.state_key == 'S0|F,F,F,F|0,0' and p.action in range(4)
    # Critical to the right, but the strategy is UP: go on.
    assert t.observe(1, 0, Obs((5.0, 0.2, 5.0, 5.0), (0.0, 0.0)), Step(1, reward=-1)) is None
    t.propose(FAR, 1, 0)
    # Critical above but speed 0.3 m/s is not below the 0.3 threshold.
    assert t.observe(2, 0, Obs((0.2, 5, 5, 5), (0.0, 0.3)), Step(2, reward=-1)) is None
    t.propose(FAR, 2, 0)
    # 0.5 m is Close, not Critical.
    assert t.observe(3, 0, Obs((0.5, 5, 5, 5), (0.0, 0.0)), Step(3, reward=-1)) is None
    t.propose(FAR, 3, 0)
    end = t.observe(4, 0, Obs((0.49, 5, 5, 5), (0.2, -0.2)), Step(4, reward=-10))
    assert end.reason == REASON_SUBGOAL and end.option == UP and end.duration == 4
    assert end.discounted_reward == pytest.approx(-1 - 0.9 - 0.81 - 0.729 * 10)
    assert t.strategy == NO_OPTION


def test_a_bounce_ends_no_strategy_at_its_subgoal_unless_bounce_subgoal():
    """A rebound off the wall ahead (Critical, slow toward it) is not "stationary near a wall"
    with bounce_subgoal false: the strategy goes on, and ends at the next quiet interval."""
    rebound = Obs((0.4, 5, 5, 5), (0.0, -0.2))  # Critical above, moving away slowly
    bounced = Step(1, reward=-10, collision=True, collisions=1)
    t = tactician(bounce_subgoal=True)
    started(t, UP)
    assert t.observe(1, 0, rebound, bounced).reason == REASON_SUBGOAL  # the old rule
    t = tactician()  # the default
    started(t, UP)
    assert t.observe(1, 0, rebound, bounced) is None
    t.propose(rebound, 1, 0)
    end = t.observe(2, 0, rebound, Step(2, reward=-1))
    assert end.reason == REASON_SUBGOAL and end.duration == 2
    with pytest.raises(ValueError, match='bounce_subgoal'):
        TacticianConfig(bounce_subgoal=1).validate()


def test_three_step_option_reports_discounted_reward_and_strategist_smdp_update():
    t = tactician()
    strategist = Strategist(StrategistConfig(sarsa=SarsaConfig(alpha=0.5, gamma=0.9),
                                             history=1), np.random.default_rng(1))
    first = t.observe(0, 0, FAR, Step(0))
    assert strategist.on_strategy_end(first).reason == REASON_NONE
    strategist.start_option(EXPLORE, 0)
    choice = strategist.propose(FAR, 0, 0)
    s_a = strategist.discretiser.index(FAR, NO_OPTION)
    t.start(choice.action, 0)
    wall = Obs((0.1, 0.1, 0.1, 0.1), (0.0, 0.0))  # critical in every direction, stationary
    rewards = [-1.0, -10.0, -1.0]
    for k, r in enumerate(rewards, start=1):
        t.propose(FAR, k - 1, 0) if k > 1 else None
        end = t.observe(k, 0, wall if k == 3 else FAR, Step(k, reward=r))
    assert end is not None and end.duration == 3 and end.reason == REASON_SUBGOAL
    assert end.discounted_reward == pytest.approx(-10.81)
    assert strategist.on_strategy_end(end) is None  # no battery model: no hand-back
    strategist.table.q[strategist.discretiser.index(wall, choice.action)] = 4.0
    nxt = strategist.propose(wall, 3, 0)
    # Q(s, o) = 0 + 0.5 * (-10.81 + 0.9 ** 3 * 4.0 - 0) = -3.947
    assert strategist.table.q[s_a, choice.action] == pytest.approx(-3.947)
    assert nxt.state_key.startswith(f'P{choice.action}|')


def test_step_cap_and_episode_end():
    t = tactician(step_cap=30)
    started(t, RIGHT)
    for k in range(1, 30):
        assert t.observe(k, 0, FAR, Step(k, reward=-1)) is None
        t.propose(FAR, k, 0)
    end = t.observe(30, 0, FAR, Step(30, reward=-1))
    assert (end.reason, end.duration, end.option) == (REASON_STEP_CAP, 30, RIGHT)
    t.start(LEFT, 30)
    t.propose(FAR, 30, 0)
    end = t.observe(31, 0, FAR, Step(31, reward=0.0, done=True, goal_reached=True))
    assert (end.reason, end.duration, end.option) == (REASON_EPISODE_END, 1, LEFT)


def test_tactician_sarsa_and_half_reward_for_the_overruled_proposal():
    t = tactician()
    p0 = started(t, UP)
    s0 = t.discretiser.index(FAR)
    backup = (p0.action + 2) % 4
    t.on_verdict(Verdict(p0.action, backup, True, 0.95, p0.state_key, True, 1))
    mid = Obs((3.0, 5.0, 5.0, 5.0), (0.0, 0.6))
    s1 = t.discretiser.index(mid)
    assert t.observe(1, 0, mid, Step(1, reward=-1.0)) is None
    t.tables[UP].q[s1] = 1.0  # every next action has Q = 1
    p1 = t.propose(mid, 1, 0)
    q = t.tables[UP].q
    assert q[s0, backup] == pytest.approx(0.2 * (-1.0 + 0.9 * 1.0))       # executed: r
    assert q[s0, p0.action] == pytest.approx(0.2 * (-0.5 + 0.9 * 1.0))    # proposed: 0.5 r
    assert t.last_verdict.judged == backup
    # Subgoal at tick 2: terminal, plain update of the unjudged action.
    end = t.observe(2, 0, Obs((0.2, 5, 5, 5), (0.0, 0.0)), Step(2, reward=-10.0))
    assert end.reason == REASON_SUBGOAL
    assert q[s1, p1.action] == pytest.approx(1.0 + 0.2 * (-10.0 - 1.0))
    with pytest.raises(ValueError, match='verdict'):
        t2 = tactician()
        p = started(t2, UP)
        t2.on_verdict(Verdict((p.action + 1) % 4, 0, False, 0.5, '', True, 0))


def explore_strategist(battery=True, max_strategies=5, history=1):
    s = Strategist(StrategistConfig(sarsa=SarsaConfig(0.5, 0.9), max_strategies=max_strategies,
                                    history=history),
                   np.random.default_rng(2), battery=battery)
    back = s.on_strategy_end(Termination(LEVEL_TACTICIAN, NO_OPTION, 0, 0))
    assert (back.level, back.option, back.reason) == (LEVEL_STRATEGIST, NO_OPTION, REASON_NONE)
    s.start_option(EXPLORE, 0)
    return s


def test_five_strategy_hand_back_with_the_battery_model():
    s = explore_strategist(battery=True)
    durations, rewards, tick = (2, 3, 1, 4, 2), (-2.0, -3.0, -1.0, -4.0, -2.0), 0
    for i, (d, r) in enumerate(zip(durations, rewards)):
        o = s.propose(FAR, tick, 0).action
        tick += d
        back = s.on_strategy_end(Termination(LEVEL_TACTICIAN, o, tick, 0, '', True,
                                             REASON_SUBGOAL, d, r))
        assert (back is None) == (i < 4)
    assert (back.option, back.reason, back.duration, back.tick) == (EXPLORE, REASON_HANDBACK,
                                                                    12, 12)
    # -2 + 0.9^2 * -3 + 0.9^5 * -1 + 0.9^6 * -4 + 0.9^10 * -2
    assert back.discounted_reward == pytest.approx(-7.8436108802)


def test_without_battery_the_strategist_never_hands_back():
    s = explore_strategist(battery=False)
    for k in range(1, 40):
        o = s.propose(FAR, k - 1, 0).action
        assert s.on_strategy_end(Termination(LEVEL_TACTICIAN, o, k, 0, '', True,
                                             REASON_SUBGOAL, 1, -1.0)) is None
    o = s.propose(FAR, 40, 0).action
    back = s.on_strategy_end(Termination(LEVEL_TACTICIAN, o, 41, 0, '', True,
                                         REASON_EPISODE_END, 1, 0.0))
    assert back.reason == REASON_EPISODE_END


def test_strategist_history_keys_its_state_on_the_last_strategies_of_the_episode():
    s = explore_strategist(battery=False, history=2)
    assert s.propose(FAR, 0, 0).state_key.startswith('P-,-|')
    for k, (done, key) in enumerate(((UP, 'P0,-|'), (RIGHT, 'P1,0|'), (DOWN, 'P2,1|')), 1):
        s.on_strategy_end(Termination(LEVEL_TACTICIAN, done, k, 0, '', True, REASON_SUBGOAL,
                                      1, -1.0))
        assert s.propose(FAR, k, 0).state_key.startswith(key)
    s.on_strategy_end(Termination(LEVEL_TACTICIAN, DOWN, 9, 0, '', True, REASON_EPISODE_END,
                                  1, 0.0))
    s.end_episode()
    s.start_option(EXPLORE, 0)
    assert s.propose(FAR, 0, 1).state_key.startswith('P-,-|')  # a new episode forgets them
    with pytest.raises(ValueError, match='history'):
        StrategistConfig(history=4).validate()


def test_recharge_option_runs_the_recharge_strategy_until_it_ends():
    s = explore_strategist(battery=True)
    s.start_option(RECHARGE_OPTION, 0)
    assert s.propose(FAR, 0, 0).action == RECHARGE
    back = s.on_strategy_end(Termination(LEVEL_TACTICIAN, RECHARGE, 50, 0, '', True,
                                         REASON_SUBGOAL, 50, -50.0))
    assert (back.option, back.reason, back.duration) == (RECHARGE_OPTION, REASON_SUBGOAL, 50)
    t = tactician(full_battery=99.0)
    started(t, RECHARGE, Obs(battery=50.0))
    assert t.observe(1, 0, Obs(battery=98.9), Step(1, reward=-1)) is None
    t.propose(Obs(battery=98.9), 1, 0)
    assert t.observe(2, 0, Obs(battery=99.0), Step(2, reward=-1)).reason == REASON_SUBGOAL


def test_recharge_policy_thrusts_toward_the_point_and_brakes():
    assert recharge_action(Obs(recharge=(8.0, 2.0))) == RIGHT
    assert recharge_action(Obs(recharge=(-1.0, -9.0))) == DOWN
    # Close to the point, moving fast toward it: brake.
    assert recharge_action(Obs(velocity=(1.8, 0.0), recharge=(1.0, 0.0))) == LEFT
    # A wall right ahead: thrust away from it.
    assert recharge_action(Obs(ranges=(5.0, 0.3, 5.0, 5.0), recharge=(8.0, 0.0))) == LEFT


def test_root_learns_only_with_the_battery_model():
    cfg = RootConfig(sarsa=SarsaConfig(0.5, 0.9))
    rng = np.random.default_rng(5)
    off = Root(cfg, rng, battery=False)
    state = rng.bit_generator.state
    assert all(off.propose(Obs(battery=15.0), k, 0).action == EXPLORE for k in range(20))
    assert rng.bit_generator.state == state and not off.table.q.any()
    on = Root(cfg, np.random.default_rng(5), battery=True)
    on.on_option_end(Termination(LEVEL_STRATEGIST, NO_OPTION, 0, 0))
    low = Obs(battery=20.0, recharge=(1.0, 1.0))
    first = on.propose(low, 0, 0)
    on.on_option_end(Termination(LEVEL_STRATEGIST, first.action, 7, 0, '', True,
                                 REASON_HANDBACK, 7, -6.0))
    on.table.q[on.discretiser.index(low)] = 2.0
    on.propose(low, 7, 0)
    assert on.table.q[on.discretiser.index(low), first.action] == pytest.approx(
        2.0 + 0.5 * (-6.0 + 0.9 ** 7 * 2.0 - 2.0))


class RecordingJudge:
    """Passes proposals through, logging the order of on_step / decide calls."""

    def __init__(self, level, log):
        self.level, self.log = level, log

    def on_step(self, step):
        self.log.append(('step', self.level, step.tick))

    def decide(self, p):
        self.log.append(('decide', self.level, p.tick))
        return Verdict(p.action, p.action, False, 0.5, p.state_key, True, 0, p.tick, p.episode,
                       self.level)


def test_protocol_order_judges_see_the_step_before_any_decision():
    log = []
    judges = {lv: RecordingJudge(lv, log) for lv in ('tactician', 'strategist', 'root')}
    agent = HierarchicalAgent(HierarchyConfig(), seed=3, judges=judges, battery=False)
    command, verdicts = agent.act(0, 0, FAR, Step(0))
    assert command in range(4)
    assert [v.level for v in verdicts] == ['root', 'strategist', 'tactician']
    assert log == [('step', 'tactician', 0), ('step', 'strategist', 0), ('step', 'root', 0),
                   ('decide', 'root', 0), ('decide', 'strategist', 0),
                   ('decide', 'tactician', 0)]
    log.clear()
    agent.act(1, 0, FAR, Step(1, reward=-1))
    assert log == [('step', 'tactician', 1), ('step', 'strategist', 1), ('step', 'root', 1),
                   ('decide', 'tactician', 1)]
    log.clear()
    assert agent.act(2, 0, FAR, Step(2, reward=0.0, done=True, goal_reached=True)) == (None,
                                                                                        [])
    assert [e[0] for e in log] == ['step'] * 3
    assert agent.last_handback.reason == REASON_EPISODE_END


def test_same_seed_same_run_and_judged_runs_work_end_to_end():
    def run(seed, judged, battery):
        judges = None
        if judged:
            judges = {'tactician': LevelJudge.for_level('tactician', JudgeConfig(), seed),
                      'root': LevelJudge.for_level('root', JudgeConfig(), seed)}
        agent = HierarchicalAgent(HierarchyConfig(), seed=seed, judges=judges, battery=battery)
        env = BoxEnv(battery=battery)
        return run_episodes(agent, env, 4), agent

    a, agent = run(11, True, True)
    b, _ = run(11, True, True)
    c, _ = run(12, True, True)
    assert a == b and a != c
    assert agent.tactician.tables[UP].q.any() and agent.root.table.q.any()
    d, _ = run(11, False, False)
    assert len(d) == 4


def test_flat_and_random_controllers_run_and_flat_learns_from_judged_actions():
    judge = LevelJudge.for_level('tactician', JudgeConfig(), 4, backup='constant',
                                 backup_action=DOWN)
    flat = FlatController(FlatConfig(), seed=4, judge=judge)
    results = run_episodes(flat, BoxEnv(), 3)
    assert len(results) == 3 and flat.agent.table.q.any()
    assert judge.judge.total_interjections > 0
    rnd = RandomController(seed=4)
    assert run_episodes(rnd, BoxEnv(max_steps=50), 2) == run_episodes(
        RandomController(seed=4), BoxEnv(max_steps=50), 2)


def test_flat_agent_terminal_and_truncated_updates():
    agent = FlatAgent(FlatConfig(sarsa=SarsaConfig(0.5, 0.9)), np.random.default_rng(0))
    agent.observe(0, 0, FAR, Step(0))
    p = agent.propose(FAR, 0, 0)
    s = agent.discretiser.index(FAR)
    agent.table.q[agent.discretiser.index(Obs((5, 5, 5, 0.1)))] = 3.0
    agent.observe(1, 0, Obs((5, 5, 5, 0.1)), Step(1, reward=-1.0, done=True, truncated=True))
    assert agent.table.q[s, p.action] == pytest.approx(0.5 * (-1.0 + 0.9 * 3.0))


def test_save_load_all_levels(tmp_path):
    agent = HierarchicalAgent(HierarchyConfig(), seed=8, battery=True)
    run_episodes(agent, BoxEnv(battery=True), 2)
    agent.save(tmp_path)
    other = HierarchicalAgent(HierarchyConfig(), seed=9, battery=True)
    other.load(tmp_path)
    for level, learner in agent.learners.items():
        mine = other.learners[level]
        tables = getattr(learner, 'tables', None) or (learner.table,)
        theirs = getattr(mine, 'tables', None) or (mine.table,)
        for x, y in zip(tables, theirs):
            assert np.array_equal(x.q, y.q)
    wrong = HierarchicalAgent(HierarchyConfig(tactician=TacticianConfig(
        range_thresholds=(0.4, 2.0))), seed=9)
    with pytest.raises(ValueError, match='discretiser'):
        wrong.load(tmp_path)


def test_hierarchy_config_requires_shared_option_gamma():
    with pytest.raises(ValueError, match='gamma'):
        HierarchyConfig(root=RootConfig(sarsa=SarsaConfig(gamma=0.5))).validate()


def test_strategist_offers_only_strategies_whose_subgoal_does_not_hold():
    s = explore_strategist(battery=False)
    corner = Obs((0.2, 5.0, 5.0, 0.3), (0.0, 0.1))  # stationary in the upper-left corner
    assert s.available(corner) == (RIGHT, DOWN)
    # moving up at 0.5 m/s: UP has not stopped; LEFT has (its along-the-wall test ignores the
    # upward drift, the default); with the full-stop test nothing is masked
    assert s.available(Obs((0.2, 5.0, 5.0, 0.3), (0.0, 0.5))) == (UP, RIGHT, DOWN)
    full_stop = Strategist(StrategistConfig(stationary_along=False), np.random.default_rng(0))
    assert full_stop.available(Obs((0.2, 5.0, 5.0, 0.3), (0.0, 0.5))) is None
    chosen = {s.propose(corner, k, 0).action for k in range(200)}
    assert chosen == {RIGHT, DOWN}
    unmasked = Strategist(StrategistConfig(mask_satisfied=False), np.random.default_rng(0))
    assert unmasked.available(corner) is None


def test_subgoal_pseudo_reward_is_added_to_the_terminal_target():
    t = tactician(subgoal_reward=20.0)
    p0 = started(t, UP)
    s0 = t.discretiser.index(FAR)
    end = t.observe(1, 0, Obs((0.2, 5, 5, 5), (0.0, 0.0)), Step(1, reward=-1.0))
    assert end.reason == REASON_SUBGOAL
    assert t.tables[UP].q[s0, p0.action] == pytest.approx(0.2 * (-1.0 + 20.0))
    assert end.discounted_reward == -1.0  # the strategist sees the env's reward only


def test_bounce_penalty_enters_the_table_but_not_the_reported_reward():
    t = tactician(bounce_penalty=-40.0)
    p0 = started(t, UP)
    s0 = t.discretiser.index(FAR)
    # two bounces in the interval: the table learns -10 + 2 * -40; the strategist's sum -10
    assert t.observe(1, 0, FAR, Step(1, reward=-10.0, collision=True, collisions=2)) is None
    p1 = t.propose(FAR, 1, 0)
    # SARSA (Eq. 3), alpha 0.2, gamma 0.9, Q from 0: 0.2 * (-90 + 0.9 * 0 - 0)
    assert t.tables[UP].q[s0, p0.action] == pytest.approx(0.2 * -90.0)
    end = t.observe(2, 0, Obs((0.2, 5, 5, 5), (0.0, 0.0)), Step(2, reward=-1.0))
    assert end.reason == REASON_SUBGOAL
    assert end.discounted_reward == pytest.approx(-10.0 - 0.9 * 1.0)
    # the terminal update of tick 2 carries no penalty (no bounce): target -1
    q_old = -18.0 if p1.action == p0.action else 0.0
    assert t.tables[UP].q[s0, p1.action] == pytest.approx(q_old + 0.2 * (-1.0 - q_old))


@pytest.mark.parametrize('value', [1.0, float('nan'), True])
def test_bounce_penalty_must_be_a_non_positive_number(value):
    with pytest.raises(ValueError, match='bounce_penalty'):
        tactician(bounce_penalty=value)


def test_end_value_bootstraps_the_last_update_on_the_strategists_value_once_it_comes():
    t = tactician(subgoal_reward=20.0, end_value='strategist', step_cap=2)
    p0 = started(t, UP)
    s0 = t.discretiser.index(FAR)
    end = t.observe(1, 0, Obs((0.2, 5, 5, 5), (0.0, 0.0)), Step(1, reward=-1.0))
    assert end.reason == REASON_SUBGOAL
    assert t.tables[UP].q[s0, p0.action] == 0.0  # the update waits for the next choice
    t.start(RIGHT, 1, value=-50.0)
    # terminal target r + subgoal reward + gamma * value: 0.2 * (-1 + 20 + 0.9 * -50)
    assert t.tables[UP].q[s0, p0.action] == pytest.approx(0.2 * (-1.0 + 20.0 - 45.0))
    # at the step cap as well: no pseudo-reward, the value in place of the table's own
    t.propose(FAR, 1, 0)
    assert t.observe(2, 0, FAR, Step(2, reward=-1.0)) is None
    t.propose(FAR, 2, 0)
    before = t.tables[RIGHT].q.copy()
    assert t.observe(3, 0, FAR, Step(3, reward=-1.0)).reason == REASON_STEP_CAP
    t.start(LEFT, 3, value=-10.0)
    changed = np.argwhere(t.tables[RIGHT].q != before)
    assert len(changed) == 1
    assert t.tables[RIGHT].q[tuple(changed[0])] == pytest.approx(
        before[tuple(changed[0])] + 0.2 * (-1.0 - 9.0 - before[tuple(changed[0])]))


def test_end_value_scales_an_overruled_proposals_reward_but_not_the_strategists_value():
    t = tactician(subgoal_reward=20.0, end_value='strategist')
    p0 = started(t, UP)
    s0 = t.discretiser.index(FAR)
    backup = (p0.action + 2) % 4
    t.on_verdict(Verdict(p0.action, backup, True, 0.95, p0.state_key, True, 1))
    assert t.observe(1, 0, Obs((0.2, 5, 5, 5), (0.0, 0.0)),
                     Step(1, reward=-1.0)).reason == REASON_SUBGOAL
    t.start(RIGHT, 1, value=-100.0)
    q = t.tables[UP].q
    # Section III.A: the executed action gets r, the proposed one 0.5 * r; both then add the
    # discounted value of what follows, 0.9 * -100, unscaled
    assert q[s0, backup] == pytest.approx(0.2 * (-1.0 + 20.0 - 90.0))
    assert q[s0, p0.action] == pytest.approx(0.2 * (0.5 * (-1.0 + 20.0) - 90.0))


def test_end_value_without_a_value_is_the_plain_update_and_a_missed_choice_drops_it():
    plain, valued = tactician(subgoal_reward=20.0), tactician(subgoal_reward=20.0,
                                                              end_value='strategist')
    wall = Obs((0.2, 5, 5, 5), (0.0, 0.0))
    for t in (plain, valued):
        started(t, UP)
        assert t.observe(1, 0, wall, Step(1, reward=-1.0)).reason == REASON_SUBGOAL
        t.start(RIGHT, 1)  # no value given (a strategist that sends none)
    assert np.array_equal(plain.tables[UP].q, valued.tables[UP].q)
    assert plain.tables[UP].q.max() == pytest.approx(0.2 * 19.0)
    dropped = tactician(end_value='strategist')
    started(dropped, UP)
    assert dropped.observe(1, 0, wall, Step(1, reward=-1.0)).reason == REASON_SUBGOAL
    # no strategy came (a given-up wait): the next tick reports none active, and the update
    # of the ended strategy is not made later with another state's value
    assert dropped.observe(2, 0, FAR, Step(2, reward=-1.0)).option == NO_OPTION
    dropped.start(RIGHT, 2, value=-1000.0)
    assert not dropped.tables[UP].q.any()


def test_strategist_proposals_carry_its_value_over_the_strategies_it_may_choose():
    s = explore_strategist(battery=False)
    corner = Obs((0.2, 5.0, 5.0, 0.3), (0.0, 0.1))  # UP and LEFT masked (their subgoal holds)
    state = s.discretiser.index(corner, NO_OPTION)
    s.table.q[state] = (50.0, -3.0, -7.0, 40.0)
    assert s.propose(corner, 0, 0).value == -3.0
    open_space = FAR
    s.table.q[s.discretiser.index(open_space, s.recent[0])] = (-9.0, -8.0, -1.5, -4.0)
    assert s.propose(open_space, 1, 0).value == -1.5


def test_end_value_must_be_none_or_strategist():
    with pytest.raises(ValueError, match="end_value: must be one of none, strategist"):
        tactician(end_value='root')


def test_the_hierarchy_passes_the_strategists_value_to_the_tactician():
    from aj_agent.configs import TacticianConfig as TC
    valued, plain = (HierarchicalAgent(HierarchyConfig(tactician=TC(end_value=end)), seed=3)
                     for end in ('strategist', 'none'))
    starts = []
    original = valued.tactician.start

    def spy(strategy, tick, value=None):
        starts.append(value)
        original(strategy, tick, value)
    valued.tactician.start = spy
    # three episodes: on this seed the first strategy to end at its subgoal or cap with the
    # strategist's value in its target comes in the third
    run_episodes(valued, BoxEnv(), episodes=3)
    run_episodes(plain, BoxEnv(), episodes=3)
    assert starts and all(isinstance(v, float) for v in starts)
    assert not np.array_equal(np.stack([t.q for t in valued.tactician.tables]),
                              np.stack([t.q for t in plain.tactician.tables]))
