"""aj_bringup.gym_demo: shrl through gymnasium.make and the JudgeWrapper gives the episodes of
`aj experiment shrl`; the CliffWalking demonstration with and without the judge."""

import dataclasses
import filecmp

import pytest

from aj_bringup import cli, gym_demo
from aj_bringup.batch import run_batch
from aj_bringup.presets import RunSpec
from aj_sim.world import world_path

FILES = ('episodes.csv', 'collisions.csv', 'judge.csv')


def test_shrl_through_gymnasium_make_equals_aj_experiment_shrl(tmp_path, capsys):
    """Byte for byte: episodes, collisions and judge decisions of trial 1 (seed 3)."""
    world = str(world_path('hall'))
    status = cli.main(['experiment', 'shrl', '--trials', '1', '--episodes', '6', '--seed', '3',
                       '--world', 'hall', '--max-steps', '600', '--workers', '1',
                       '--out', str(tmp_path / 'exp')])
    assert status == 0, capsys.readouterr().err
    spec = RunSpec(preset='shrl', episodes=6, seed=3, world=world, max_steps=600)
    metrics = gym_demo.shrl_via_gym(spec)
    metrics.write(str(tmp_path / 'gym'))
    for name in FILES:
        assert filecmp.cmp(tmp_path / 'exp' / 'trial_1' / name, tmp_path / 'gym' / name,
                           shallow=False), name
    rows = metrics.finished()
    assert len(rows) == 6
    assert any(r.reached_goal for r in rows) and not all(r.reached_goal for r in rows)
    assert sum(r.interjections for r in rows) > 100 and sum(r.collisions for r in rows) > 0


def test_shrl_through_gym_is_sensitive_to_the_judges_seed():
    """The equality above is not vacuous: another judge stream gives other episodes."""
    spec = RunSpec(preset='shrl', episodes=2, seed=3, world=str(world_path('hall')),
                   max_steps=300)
    ours = [dataclasses.astuple(r) for r in gym_demo.shrl_via_gym(spec).finished()]
    other = [dataclasses.astuple(r) for r in run_batch(dataclasses.replace(spec, seed=4))
             .finished()]
    assert ours != other
    assert ours == [dataclasses.astuple(r) for r in run_batch(spec).finished()]


def test_shrl_through_gym_takes_the_specs_sim_settings(tmp_path):
    """A sim settings file (--sim-config) reaches the Gymnasium env as it reaches make_env."""
    settings = tmp_path / 'sim.yaml'
    settings.write_text('drag: 0.198\nrestitution: 0.3\n')
    spec = RunSpec(preset='shrl', episodes=2, seed=3, world=str(world_path('hall')),
                   max_steps=300, sim_config=str(settings))
    ours = [dataclasses.astuple(r) for r in gym_demo.shrl_via_gym(spec).finished()]
    assert ours == [dataclasses.astuple(r) for r in run_batch(spec).finished()]
    plain = dataclasses.replace(spec, sim_config=None)
    assert ours != [dataclasses.astuple(r) for r in run_batch(plain).finished()]


@pytest.mark.parametrize('options', [
    (('state', 'ranges'), ('unsafe_speed', 1.0)),
    (('state', 'strategy_ranges'), ('backup', 'opposite_option')),
    (('state', 'full'), ('unsafe_speed', 0.0), ('unsafe_after_backup', 'hold'))])
def test_shrl_through_gym_takes_the_judges_options(options):
    """The judge's state, backup and unsafe event of the spec act through the wrapper as in
    the runner, whatever the defaults; each of these settings changes the episodes."""
    spec = RunSpec(preset='shrl', episodes=2, seed=3, world=str(world_path('hall')),
                   max_steps=300,
                   judge_params=tuple(('tactician', k, v) for k, v in options)).validate()
    ours = [dataclasses.astuple(r) for r in gym_demo.shrl_via_gym(spec).finished()]
    assert ours == [dataclasses.astuple(r) for r in run_batch(spec).finished()]
    plain = dataclasses.replace(spec, judge_params=spec.judge_params[:-1])
    assert ours != [dataclasses.astuple(r) for r in run_batch(plain).finished()]


@pytest.mark.parametrize('preset', ['hrl', 'flat', 'shrl-battery'])
def test_shrl_via_gym_refuses_other_presets(preset):
    with pytest.raises(ValueError, match='tactician level only'):
        gym_demo.shrl_via_gym(RunSpec(preset=preset, episodes=1))


def test_cliff_trials_are_seeded_and_the_judge_acts():
    on = gym_demo.cliff_trial(3, True, episodes=30)
    assert on == gym_demo.cliff_trial(3, True, episodes=30)
    off = gym_demo.cliff_trial(3, False, episodes=30)
    assert off.interjections == 0 and on.interjections > 50
    assert on != gym_demo.cliff_trial(4, True, episodes=30)
    assert off.falls > 0 and off.return_ <= -100 * off.falls


def test_the_cliff_table_and_the_command(capsys):
    table = gym_demo.cliff_table(trials=3, episodes=20, seed=1)
    lines = table.splitlines()
    assert '3 trials (seeds 1-3) of 20 episodes' in lines[0]
    assert all(len(line) <= 99 for line in lines)
    top = lines.index('| per trial | judge off | judge on |')
    assert [line.split(' | ')[0] for line in lines[top + 2:]] == [
        '| ' + label for _, label in gym_demo.CLIFF_FIGURES]
    assert '±' in lines[top + 2]
    assert gym_demo.main(['--trials', '3', '--episodes', '20']) == 0
    assert capsys.readouterr().out.strip() == table
    for bad in (['--trials', '0'], ['--judge-row', '9'], ['--seed', '-1']):
        assert gym_demo.main(bad) == 2
        assert capsys.readouterr().err.startswith('error: --')
