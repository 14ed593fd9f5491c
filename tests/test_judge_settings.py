"""Judge settings files (--judge-config, issue 15): every choice of a judge that the paper
leaves open is a key, the same in-process and in the node graph.

Per judged level: the JudgeConfig fields (j0, phi, rho, bounds, unsafe_after_backup) over the
Table 3 row, and the level's options: what is unsafe (`unsafe`; `unsafe_speed`, the impact speed
from which a bounce counts), and the backup (`backup`, `backup_action`). A lockstep graph run
with a non-default file writes the same files as its in-process twin and differs from a run
without it; a bad file is one `error:` line naming the file and the key, status 2.
"""

import json

import pytest

from graphkit import graph_equals_batch, refuses_settings_file

SETTINGS = ('tactician: {backup: opposite_option, unsafe_speed: 1.0, phi: 0.5, '
            'unsafe_after_backup: hold, state: ranges_velocity}\n')


@pytest.mark.graph
def test_lockstep_graph_with_a_judge_settings_file_equals_in_process(tmp_path, ros_domain):
    settings = tmp_path / 'judge.yaml'
    settings.write_text(SETTINGS)
    graph_equals_batch(tmp_path, '--judge-config', str(settings), 'judge.csv')
    params = (tmp_path / 'graph' / 'params.yaml').read_text()
    for text in ('backup: opposite_option', 'unsafe_speed: 1.0', 'phi: 0.5',
                 'unsafe_after_backup: hold', 'state: ranges_velocity'):
        assert text in params, text
    meta = json.loads((tmp_path / 'graph' / 'run.json').read_text())
    assert meta['judges']['tactician']['backup'] == 'opposite_option'


def test_the_unsafe_speed_counts_only_hard_bounces():
    from types import SimpleNamespace
    from aj_judge.judge import JudgeConfig
    from aj_judge.level import LevelJudge

    def step(tick, speed, done=False):
        return SimpleNamespace(tick=tick, episode=0, done=done, collision=speed is not None,
                               impact_speed=float('nan') if speed is None else speed,
                               velocity_x=0.0, velocity_y=0.0)
    for limit, unsafe in ((0.0, True), (1.0, True), (2.0, False)):
        judge = LevelJudge.for_level('tactician', JudgeConfig(), 1, unsafe_speed=limit)
        judge.on_step(step(0, None))
        judge.on_step(step(1, 1.5))
        assert judge._accumulated is unsafe, limit
    with pytest.raises(ValueError, match='unsafe_speed: only with unsafe collision'):
        LevelJudge.for_level('root', JudgeConfig(), 1, unsafe_speed=1.0)


def test_the_judge_state_keys_on_the_chosen_part_of_the_proposal_key():
    from aj_judge.judge import JudgeConfig
    from aj_vocab.records import Proposal
    from aj_judge.level import LevelJudge, judge_key
    key = 'S1|X,C,F,F|0,+'
    assert judge_key(key, 'full') == key
    assert judge_key(key, 'ranges') == 'X,C,F,F'
    assert judge_key(key, 'ranges_velocity') == 'X,C,F,F|0,+'
    assert judge_key(key, 'strategy_ranges') == 'S1|X,C,F,F'
    assert judge_key('X,C,F,F|0,+', 'ranges') == 'X,C,F,F'  # a flat actor's key
    with pytest.raises(ValueError, match='no ranges'):
        judge_key('B1', 'ranges')
    # Two proposals that differ only in the strategy share one state when keyed on the ranges.
    for state, states in (('full', 2), ('ranges', 1)):
        judge = LevelJudge.for_level('tactician', JudgeConfig(), 1, state=state)
        for tick, strategy in enumerate((0, 1)):
            judge.decide(Proposal(0, f'S{strategy}|X,C,F,F|0,+', strategy, tick, 0))
        assert len(judge.judge.to_dict()['probabilities']) == states, state
    with pytest.raises(ValueError, match='tactician level only'):
        LevelJudge.for_level('root', JudgeConfig(), 1, state='ranges')
    with pytest.raises(ValueError, match='state: must be one of'):
        LevelJudge.for_level('tactician', JudgeConfig(), 1, state='cells')


@pytest.mark.parametrize('command', ['run', 'experiment'])
@pytest.mark.parametrize('text,needle', [
    ('tactician: {phi: 1.5}\n', 'judge.tactician.phi'),
    ('tactician: {colour: red}\n', 'judge.tactician.colour: unknown'),
    ('root: {phi: 0.5}\n', 'judge.root.phi: the run has no judge at the root level'),
    ('tactician: {backup: sideways}\n', 'judge.tactician.backup: must be one of'),
    ('tactician: {unsafe_speed: -1}\n', 'judge.tactician.unsafe_speed: must be a number >= 0 and <= 100'),
    ('ground: {phi: 0.5}\n', "unknown level 'ground'"),
    ('tactician: {state: map}\n', 'judge.tactician.state: must be one of'),
    ('tactician: [1, 2\n', 'invalid YAML (line 2)'),
])
def test_a_bad_judge_settings_file_is_one_error_line(tmp_path, command, text, needle):
    line = refuses_settings_file(tmp_path, command, '--judge-config', text, needle)
    assert line.startswith(f'error: {tmp_path / "settings.yaml"}: '), line


def test_an_experiment_resumes_only_with_the_judge_settings_it_ran_with(tmp_path):
    """The judge settings define a trial: resuming without them (or with others) is refused."""
    from aj_bringup.experiment import run_experiment
    settings = tmp_path / 'judge.yaml'
    settings.write_text(SETTINGS)
    common = dict(episodes=1, trials=1, workers=1, max_steps=20, out=str(tmp_path / 'exp'),
                  report=False, quiet=True)
    assert run_experiment('shrl', judge_config=str(settings), **common) == 0
    assert run_experiment('shrl', judge_config=str(settings), **common) == 0  # resumes
    with pytest.raises(ValueError, match='holds a trial run with judge_config'):
        run_experiment('shrl', **common)
