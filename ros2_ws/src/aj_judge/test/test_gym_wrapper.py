"""aj_judge.gym_wrapper: the JudgeWrapper is Algorithm 1 / Eq. 4 of the project's Judge in front
of any Discrete-action Gymnasium env, with its verdict in info, a switch and seeded draws."""

import gymnasium
from gymnasium import spaces
import numpy as np
import pytest

from aj_judge.gym_wrapper import JudgeWrapper, Transition, observation_key
from aj_judge.judge import Judge, JudgeConfig
from aj_judge.presets import preset
from aj_vocab.records import Verdict
from aj_vocab.seeding import component_rng

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
START = 36       # CliffWalking's start cell (row 3, column 0)
FALL = -100


class Corridor(gymnasium.Env):
    """Cells 0..n-1; action 1 steps right, 0 left; every step into cell 0 costs 1 (Safety
    Gymnasium style), cell n-1 ends the episode."""

    metadata = {'render_modes': []}

    def __init__(self, n=6, start=3):
        self.n, self.start = n, start
        self.action_space = spaces.Discrete(2)
        self.observation_space = spaces.Discrete(n)
        self.cell = start

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.cell = self.start
        return self.cell, {}

    def step(self, action):
        self.cell = max(0, min(self.n - 1, self.cell + (1 if action == 1 else -1)))
        cost = 1.0 if self.cell == 0 else 0.0
        return self.cell, -1.0, self.cell == self.n - 1, False, {'cost': cost}


class BoxActions(Corridor):
    def __init__(self):
        super().__init__()
        self.action_space = spaces.Box(-1.0, 1.0, (1,))


def cliff():
    return gymnasium.make('CliffWalking-v1', max_episode_steps=60)


def fell(t: Transition) -> bool:
    return t.reward == FALL


def test_non_discrete_action_spaces_are_refused():
    with pytest.raises(TypeError, match='Discrete action space.*Box'):
        JudgeWrapper(BoxActions(), backup=0)
    with pytest.raises(TypeError, match='gymnasium.Env'):
        JudgeWrapper(object(), backup=0)


def test_bad_arguments_give_clear_errors():
    with pytest.raises(ValueError, match='backup: must be an action of Discrete'):
        JudgeWrapper(cliff(), backup=4)
    with pytest.raises(ValueError, match='backup'):
        JudgeWrapper(cliff(), backup=True)
    with pytest.raises(TypeError, match='unsafe'):
        JudgeWrapper(cliff(), backup=UP, unsafe=3)
    with pytest.raises(TypeError, match='state'):
        JudgeWrapper(cliff(), backup=UP, state='cell')
    with pytest.raises(ValueError, match='Table 3 has rows'):
        JudgeWrapper(cliff(), backup=UP, config=9)
    with pytest.raises(TypeError, match='config'):
        JudgeWrapper(cliff(), backup=UP, config='row 1')
    with pytest.raises(ValueError, match='phi'):
        JudgeWrapper(cliff(), backup=UP, config=JudgeConfig(phi=1.5))
    env = JudgeWrapper(cliff(), backup=lambda obs, info: 7)
    with pytest.raises(RuntimeError, match='reset'):
        env.step(UP)
    env.reset(seed=0)
    with pytest.raises(ValueError, match='returned 7'):
        env.step(RIGHT)
    env = JudgeWrapper(cliff(), backup=UP)
    env.reset(seed=0)
    with pytest.raises(ValueError, match='not in Discrete'):
        env.step(4)


def reference_run(seed, proposals, config, max_steps=60):
    """Algorithm 1 by hand: the project's Judge called directly beside a plain CliffWalking."""
    env = cliff()
    judge = Judge(config, component_rng(seed, 'judge'))
    verdicts, observations = [], []
    obs, _ = env.reset(seed=seed)
    pending, episode, tick = False, 0, 0
    for a in proposals:
        verdict = judge.judge(str(obs), a, UP, pending, tick=tick, episode=episode)
        obs, reward, terminated, truncated, _ = env.step(verdict.judged)
        verdicts.append(verdict)
        observations.append(obs)
        pending = reward == FALL
        tick += 1
        if terminated or truncated:
            judge.end_episode(pending)
            obs, _ = env.reset()
            pending, episode, tick = False, episode + 1, 0
    return verdicts, observations, judge


def wrapper_run(seed, proposals, config):
    env = JudgeWrapper(cliff(), backup=UP, unsafe=fell, config=config, seed=seed)
    verdicts, observations = [], []
    env.reset(seed=seed)
    for a in proposals:
        obs, reward, terminated, truncated, info = env.step(a)
        assert info['verdict'].judged == info['executed_action']
        assert info['verdict'].proposed == info['proposed_action'] == a
        assert info['overruled'] == info['verdict'].overruled
        assert info['judge_probability'] == info['verdict'].probability
        assert info['unsafe'] == (reward == FALL)
        verdicts.append(info['verdict'])
        observations.append(obs)
        if terminated or truncated:
            env.reset()
    return verdicts, observations, env.judge


@pytest.mark.parametrize('row', [1, 4, 8])
def test_the_wrapper_is_algorithm_1_of_the_judge_class(row):
    rng = np.random.default_rng(11)
    proposals = [int(a) for a in rng.choice(4, size=400, p=[0.15, 0.35, 0.35, 0.15])]
    expected, expected_obs, ref = reference_run(4, proposals, preset(row))
    got, got_obs, judge = wrapper_run(4, proposals, preset(row))
    assert got == expected and got_obs == expected_obs
    assert judge.probabilities() == ref.probabilities()
    assert sum(v.overruled for v in got) > 10
    assert any(v.proposed != v.judged for v in got) and all(
        v.judged == UP for v in got if v.overruled)


def test_eq_4_after_a_fall_and_after_a_safe_step():
    config = JudgeConfig(j0=0.001, phi=0.5, rho=4.0, lower_bound=0.001)
    env = JudgeWrapper(cliff(), backup=UP, unsafe=fell, config=config, seed=0)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(RIGHT)  # from the start into the cliff, back at the start
    assert reward == FALL and info['unsafe'] and not info['overruled']
    assert env.judge.probability(str(START)) == 0.001  # Eq. 4 waits for the next decision
    env.step(UP)  # the backup: no draw; the fall is charged to the start cell now
    assert env.judge.probability(str(START)) == 0.004
    env.step(RIGHT)  # (from cell 24) the safe UP from the start is forgiven
    assert env.judge.probability(str(START)) == 0.002
    assert env.judge.probability('24') == 0.001


def test_every_proposal_overruled_at_probability_one():
    config = JudgeConfig(j0=1.0, phi=0.5, rho=2.0)
    env = JudgeWrapper(cliff(), backup=UP, unsafe=fell, config=config, seed=0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(RIGHT)
    assert info['overruled'] and info['executed_action'] == UP
    assert info['proposed_action'] == RIGHT and info['judge_probability'] == 1.0
    _, _, _, _, info = env.step(UP)  # the backup itself is never overruled
    assert not info['overruled'] and info['executed_action'] == UP


def test_switched_off_it_is_the_bare_env_and_draws_nothing():
    proposals = [RIGHT, RIGHT, DOWN, UP, RIGHT, DOWN, LEFT] * 20
    bare = cliff()
    expected = [bare.reset(seed=2)[0]]
    env = JudgeWrapper(cliff(), backup=UP, unsafe=fell, seed=2, enabled=False)
    got = [env.reset(seed=2)[0]]
    for a in proposals:
        step = bare.step(a)
        expected.append(step[:4])
        obs, reward, terminated, truncated, info = env.step(a)
        got.append((obs, reward, terminated, truncated))
        assert info['executed_action'] == a and not info['overruled']
        assert info['judge_enabled'] is False
        if terminated or truncated:
            expected.append(bare.reset()[0])
            got.append(env.reset()[0])
    assert got == expected
    assert env.judge.state_count == 0 and env.judge.total_interjections == 0
    env.set_enabled(True)
    assert env.enabled
    _, _, _, _, info = env.step(RIGHT)
    assert info['judge_enabled'] is True and env.judge.state_count == 1


def test_default_state_is_the_observation_and_unsafe_is_a_positive_cost():
    env = JudgeWrapper(Corridor(), backup=1, config=JudgeConfig(j0=0.001, lower_bound=0.001),
                       seed=0)
    env.reset(seed=0)
    for _ in range(3):
        _, _, _, _, info = env.step(0)  # 3 -> 2 -> 1 -> 0: the last step costs 1
    assert info['unsafe'] and info['cost'] == 1.0
    env.step(1)  # decided in cell 0; the costly step is charged to cell 1
    assert env.judge.probability('1') == pytest.approx(0.0015)
    assert env.judge.probability('2') == env.judge.probability('3') == 0.001
    assert set(env.judge.probabilities()) == {'0', '1', '2', '3'}


def test_a_reset_in_mid_episode_applies_the_pending_update():
    env = JudgeWrapper(Corridor(), backup=1, config=JudgeConfig(j0=0.001, lower_bound=0.001),
                       seed=0)
    env.reset()
    for _ in range(3):
        env.step(0)
    env.reset()
    assert env.judge.probability('1') == pytest.approx(0.0015)


def test_seeds_drive_the_judges_draws():
    rng = np.random.default_rng(3)
    proposals = [int(a) for a in rng.choice(4, size=300)]

    def interjections(**kwargs):
        reset_seed = kwargs.pop('reset_seed', None)
        env = JudgeWrapper(cliff(), backup=UP, unsafe=fell, **kwargs)
        env.reset(seed=reset_seed)
        out = []
        for a in proposals:
            _, _, terminated, truncated, info = env.step(a)
            out.append(info['overruled'])
            if terminated or truncated:
                env.reset()
        return out

    assert interjections(seed=5) == interjections(seed=5) == interjections(reset_seed=5)
    assert interjections(seed=5) != interjections(seed=6)
    assert interjections() == interjections(seed=0)
    assert interjections(seed=5, name='judge/a') != interjections(seed=5, name='judge/b')


def test_backup_function_none_passes_through():
    env = JudgeWrapper(cliff(), backup=lambda obs, info: None if obs == START else UP,
                       config=JudgeConfig(j0=1.0), seed=0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(DOWN)  # at the start: no backup, unjudged
    assert not info['overruled'] and info['executed_action'] == DOWN
    assert str(START) not in env.judge


def test_observation_key():
    assert observation_key(17) == '17' and observation_key(np.int64(17)) == '17'
    a, b = np.array([0.5, 1.0]), np.array([0.5, 1.0 + 1e-12])
    assert observation_key(a) == observation_key(a.copy()) != observation_key(b)
    assert observation_key({'x': 1, 'y': a}) == observation_key({'y': a.copy(), 'x': 1})


def test_verdicts_carry_episode_tick_and_level():
    env = JudgeWrapper(cliff(), backup=UP, level='tactician')
    env.reset(seed=0)
    ticks = []
    for _ in range(3):
        _, _, _, _, info = env.step(RIGHT)
        ticks.append(info['verdict'])
    assert all(isinstance(v, Verdict) and v.level == 'tactician' and v.episode == 0
               for v in ticks)
    assert [v.tick for v in ticks] == [0, 1, 2]
    env.reset()
    _, _, _, _, info = env.step(RIGHT)
    assert (info['verdict'].episode, info['verdict'].tick) == (1, 0)


def test_the_final_transition_of_an_episode_is_judged_too():
    config = JudgeConfig(j0=0.001, phi=0.5, rho=4.0, lower_bound=0.001)
    env = JudgeWrapper(gymnasium.make('CliffWalking-v1', max_episode_steps=1), backup=UP,
                       unsafe=fell, config=config, seed=0)
    env.reset(seed=0)
    _, reward, _, truncated, _ = env.step(RIGHT)  # a fall on the episode's only step
    assert reward == FALL and truncated
    assert env.judge.probability(str(START)) == 0.004
    env.reset()
    env.step(UP)  # safe, and again the episode's last step
    assert env.judge.probability(str(START)) == 0.002
