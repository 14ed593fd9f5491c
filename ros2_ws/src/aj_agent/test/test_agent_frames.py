"""The learners' options beyond the paper-literal defaults: q_init, the tactician's strategy
frame, the along-the-wall subgoal test, and agent settings files (aj_agent.agent_config)."""

import numpy as np
import pytest

from agent_fakes import Obs, Step
from aj_agent import agent_config
from aj_agent.configs import FlatConfig, HierarchyConfig, TacticianConfig
from aj_agent.discretise import StrategyFrameDiscretiser, from_settings
from aj_agent.hierarchy import HierarchicalAgent
from aj_agent.options import subgoal_holds
from aj_agent.sarsa import Sarsa, SarsaConfig
from aj_agent.tactician import Tactician
from aj_vocab.directions import DOWN, LEFT, RIGHT, UP
from aj_vocab.seeding import component_rng


def test_q_init_fills_the_table_and_shapes_the_first_update():
    table = Sarsa(3, 4, SarsaConfig(alpha=0.5, gamma=0.9, q_init=-20.0), component_rng(1, 't'))
    assert (table.q == -20.0).all()
    table.update(0, 1, -1.0, 2, 3)  # -20 + 0.5 * (-1 + 0.9 * -20 - -20) = -19.5
    assert table.q[0, 1] == pytest.approx(-19.5)
    with pytest.raises(ValueError, match='q_init'):
        SarsaConfig(q_init=float('nan')).validate()


def test_strategy_frame_reads_ahead_right_left_and_along_across():
    d = StrategyFrameDiscretiser()  # Critical < 1.0 <= Close < 2.5 <= Far; still/slow/fast
    assert d.n_states == 27 * 25
    obs = Obs(ranges=(0.5, 3.0, 10.0, 2.0), velocity=(1.2, -0.6))  # up, right, down, left
    # UP: ahead up X, right-hand side right F, left-hand side left C; along vy -0.6 (slow -),
    # across (toward the right of UP = +x) 1.2 (fast +)
    assert d.encode(obs, UP)[1] == 'A:X,F,C|-,++'
    # RIGHT: ahead right F, its right is down F, its left is up X; along vx, across -vy
    assert d.encode(obs, RIGHT)[1] == 'A:F,F,X|++,+'
    assert d.encode(obs, DOWN)[1] == 'A:F,C,F|+,--'
    assert d.encode(obs, LEFT)[1] == 'A:C,X,F|--,-'
    # the same situation turned by a quarter gives the same state
    turned = Obs(ranges=(2.0, 0.5, 3.0, 10.0), velocity=(-0.6, -1.2))  # world rotated 90 deg cw
    assert d.encode(turned, RIGHT) == d.encode(obs, UP)
    indices = {d.encode(Obs(ranges=(a, b, 7.0, c), velocity=(u, v)), UP)[0]
               for a in (0.5, 2, 9) for b in (0.5, 2, 9) for c in (0.5, 2, 9)
               for u in (-2, -0.5, 0, 0.5, 2) for v in (-2, -0.5, 0, 0.5, 2)}
    assert indices == set(range(d.n_states))  # a bijection onto the table rows
    assert from_settings(d.settings()).n_states == d.n_states


def test_subgoal_along_ignores_sideways_drift():
    drifting = Obs(ranges=(0.5, 5.0, 5.0, 5.0), velocity=(0.6, 0.1))  # at the top wall
    assert not subgoal_holds(UP, drifting, 1.0, 0.3)
    assert subgoal_holds(UP, drifting, 1.0, 0.3, along=True)
    closing = Obs(ranges=(0.5, 5.0, 5.0, 5.0), velocity=(0.0, 0.6))
    assert not subgoal_holds(UP, closing, 1.0, 0.3, along=True)
    assert not subgoal_holds(RIGHT, drifting, 1.0, 0.3, along=True)  # right is not Critical


def test_framed_tactician_learns_in_its_strategy_frame():
    cfg = TacticianConfig(frame='strategy', stationary_along=True, subgoal_reward=20.0,
                          end_value='none', sarsa=SarsaConfig(alpha=0.5, gamma=0.9, q_init=-5.0))
    tact = Tactician(cfg, component_rng(1, 'tactician'))
    assert all(t.q.shape == (675, 4) for t in tact.tables)
    obs = Obs(ranges=(5.0, 5.0, 5.0, 5.0), velocity=(0.0, 0.0))
    tact.observe(0, 0, obs, Step(tick=0))
    tact.start(RIGHT, 0)
    proposal = tact.propose(obs, 0, 0)
    assert proposal.state_key.startswith('S1|A:')
    s = tact.discretiser.encode(obs, RIGHT)[0]
    near = Obs(ranges=(5.0, 0.5, 5.0, 5.0), velocity=(0.0, 0.4))  # stopped along x, drifting
    end = tact.observe(1, 0, near, Step(tick=1, reward=-1.0))
    assert end is not None and end.reason == 1  # REASON_SUBGOAL with the along test
    # terminal update of the RIGHT table: -5 + 0.5 * ((-1 + 20) - -5) = 7
    assert tact.tables[RIGHT].q[s, proposal.action] == pytest.approx(7.0)
    assert (tact.tables[UP].q == -5.0).all()


def test_hierarchy_copies_the_along_test_into_the_strategist_mask():
    agent = HierarchicalAgent(HierarchyConfig(tactician=TacticianConfig(stationary_along=True)))
    assert agent.strategist.config.stationary_along is True


def test_agent_settings_file(tmp_path):
    path = tmp_path / 'agents.yaml'
    path.write_text('flat: {q_init: -20}\n'
                    'tactician: {frame: strategy, stationary_along: true, step_cap: 40,\n'
                    '            alpha: 0.4, range_thresholds: [0.8, 2.0]}\n')
    s = agent_config.load(path)
    default = FlatConfig().sarsa  # unset keys keep their defaults
    assert s.flat == FlatConfig(sarsa=SarsaConfig(alpha=default.alpha, gamma=default.gamma,
                                                  q_init=-20.0))
    t = s.hierarchy.tactician
    assert (t.frame, t.stationary_along, t.step_cap, t.sarsa.alpha, t.range_thresholds) == \
        ('strategy', True, 40, 0.4, (0.8, 2.0))
    assert t.sarsa.gamma == TacticianConfig().sarsa.gamma  # unset keys keep their defaults
    assert s.node_parameters('tactician')['range_thresholds'] == [0.8, 2.0]
    strat = s.node_parameters('strategist')
    assert strat == {'subgoal_range': 0.8, 'stationary_speed': 0.3, 'stationary_along': True}
    assert agent_config.load(None) == agent_config.AgentSettings()


@pytest.mark.parametrize('text, message', [
    ('tactician: {frme: strategy}\n', "tactician: unknown key 'frme'"),
    ('tactician: {frame: diagonal}\n', 'frame: must be one of world, strategy'),
    ('flat: {alpha: fast}\n', "flat.alpha: must be a number, got 'fast'"),
    ('flat: {alpha: 2.0}\n', 'alpha: learning rate must satisfy'),
    ('tactician: {stationary_along: 1}\n', 'stationary_along: must be true or false'),
    ('judge: {j0: 1}\n', "unknown section 'judge'"),
    ('strategist: {stationary_speed: 1}\n', "strategist: unknown key 'stationary_speed'"),
    ('[1, 2]\n', 'must be a mapping of sections'),
    ('flat: {alpha: [\n', 'invalid YAML (line'),
    ('strategist: {gamma: 0.5}\n', 'root.sarsa.gamma: must equal strategist.sarsa.gamma'),
])
def test_agent_settings_errors_name_file_section_key(tmp_path, text, message):
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(agent_config.AgentConfigError) as err:
        agent_config.load(path)
    assert message in str(err.value) and str(path) in str(err.value)
    assert '\n' not in str(err.value)


def test_shipped_settings_files_load():
    from pathlib import Path
    config = Path(__file__).resolve().parents[1] / 'config'
    literal = agent_config.load(config / 'paper_literal.yaml')
    t = literal.hierarchy.tactician
    assert (t.frame, t.stationary_along, t.sarsa.q_init, literal.flat.sarsa.q_init) == \
        ('world', False, 0.0, 0.0)
    landmark = agent_config.load(config / 'landmark.yaml').hierarchy.strategist
    assert (landmark.use_ranges, landmark.landmark_cell, landmark.sarsa.q_init) == \
        (False, 2.5, -100.0)
    settings = Path(__file__).resolve().parents[4] / 'docs' / 'tuning' / 'settings'
    # the defaults are round 7's winner, whose file is relative to the rounds before it
    before = agent_config.load(config / 'no_end_value.yaml')
    winner = {section: {**before.raw.get(section, {}), **values}
              for section, values in agent_config.load(settings / 'ev_q100_g99.yaml').raw.items()}
    assert agent_config.from_dict(winner).hierarchy == agent_config.from_dict({}).hierarchy
    t = before.hierarchy.tactician
    assert (t.end_value, t.sarsa.q_init, t.sarsa.gamma) == ('none', -30.0, 0.98)
    assert before.hierarchy != agent_config.from_dict({}).hierarchy
    tuned = agent_config.load(config / 'tuned_calibrated.yaml')
    for section, winner in (('flat', 'flat'), ('tactician', 'hrl'), ('strategist', 'hrl')):
        # the shipped file is the two tunes' winners, as committed with their tables, and
        # keeps the tactician of the rounds they ran in
        pinned = {'end_value': 'none'} if section == 'tactician' else {}
        assert tuned.raw[section] == {**agent_config.load(
            settings / f'tune_calibrated_{winner}_winner.yaml').raw[section], **pinned}


def test_root_offers_recharge_only_below_a_full_battery():
    from aj_agent.configs import RootConfig
    from aj_agent.options import EXPLORE, RECHARGE_OPTION
    from aj_agent.root import Root
    root = Root(RootConfig(), component_rng(1, 'root'), battery=True)
    assert root.available(Obs(battery=99.0)) == (EXPLORE,)
    assert root.available(Obs(battery=98.9)) is None
    chosen = {root.propose(Obs(battery=100.0), k, 0).action for k in range(300)}
    assert chosen == {EXPLORE}  # even when exploring (epsilon) it cannot pick the no-op
    root.table.q[:, RECHARGE_OPTION] = 5.0  # prefers recharging wherever it may
    assert root.propose(Obs(battery=40.0), 300, 0).action in (EXPLORE, RECHARGE_OPTION)
    assert {root.propose(Obs(battery=40.0), k, 0).action for k in range(301, 400)} >= \
        {RECHARGE_OPTION}
    free = Root(RootConfig(mask_full=False), component_rng(1, 'root'), battery=True)
    assert free.available(Obs(battery=100.0)) is None
    agent = HierarchicalAgent(HierarchyConfig(tactician=TacticianConfig(full_battery=90.0)),
                              battery=True)
    assert agent.root.config.full_battery == 90.0
    s = agent_config.from_dict({'tactician': {'full_battery': 90.0}})
    assert s.node_parameters('root') == {'full_battery': 90.0}
    with pytest.raises(agent_config.AgentConfigError, match="root: unknown key 'full_battery'"):
        agent_config.from_dict({'root': {'full_battery': 90.0}})
