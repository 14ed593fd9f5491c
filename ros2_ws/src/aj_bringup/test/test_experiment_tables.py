"""`aj experiment --save-tables`: each trial keeps its final Q tables and judge tables, and
they load back into a fresh learner that then acts as the trained one did."""

import json
import os
import subprocess
import sys

import numpy as np

from aj_bringup.batch import make_controller, run_batch
from aj_bringup.experiment import judge_table_name, run_experiment
from aj_bringup.presets import RunSpec

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..', '..', '..'))
EPISODES, MAX_STEPS, SEED = 3, 300, 2  # enough steps for a few states with one best action


def trained(preset: str):
    """The controller of trial 1 of `preset`, trained as the experiment trains it."""
    spec = RunSpec(preset=preset, episodes=EPISODES, seed=SEED, max_steps=MAX_STEPS).validate()
    controller = make_controller(spec)
    run_batch(spec, controller=controller)
    return spec, controller


def tables(controller) -> dict:
    """{name: Sarsa} of every Q table of a controller."""
    if hasattr(controller, 'learners'):
        out = {}
        for level, learner in controller.learners.items():
            found = getattr(learner, 'tables', None) or (learner.table,)
            out.update({f'{level}{i}': table for i, table in enumerate(found)})
        return out
    return {'flat0': controller.agent.table}


def assert_same_greedy_actions(a, b) -> None:
    """Equal tables, and equal greedy actions in states the run visited (a unique maximum, so
    no tie draw is involved)."""
    ta, tb = tables(a), tables(b)
    assert ta.keys() == tb.keys()
    checked = 0
    for name, table in ta.items():
        np.testing.assert_array_equal(table.q, tb[name].q, err_msg=name)
        rows = [s for s in range(table.q.shape[0])
                if np.ptp(table.q[s]) > 0 and np.sum(table.q[s] == table.q[s].max()) == 1]
        for s in rows[:5]:
            assert tb[name].greedy_action(s) == table.greedy_action(s), (name, s)
            checked += 1
    assert checked >= 3, 'the run should have learnt something'


def test_shrl_trial_keeps_q_and_judge_tables(tmp_path):
    out = tmp_path / 'exp'
    assert run_experiment('shrl', episodes=EPISODES, trials=1, seed=SEED, max_steps=MAX_STEPS,
                          workers=1, out=str(out), report=False, quiet=True,
                          save_tables=True) == 0
    folder = out / 'trial_1'
    names = ['q_tactician.npz', 'q_strategist.npz', 'q_root.npz', judge_table_name('tactician')]
    for name in names:
        assert (folder / name).is_file(), name
    meta = json.loads((folder / 'run.json').read_text())
    assert sorted(meta['tables']) == sorted(names)

    spec, learnt = trained('shrl')
    fresh = make_controller(spec)
    fresh.load(folder)
    assert_same_greedy_actions(learnt, fresh)
    judge = fresh.judges['tactician'].judge
    judge.load(folder / judge_table_name('tactician'))
    assert judge.to_dict() == learnt.judges['tactician'].judge.to_dict()


def test_flat_via_the_command_line(tmp_path):
    out = tmp_path / 'exp'
    run = subprocess.run([sys.executable, '-m', 'aj_bringup.cli', 'experiment', 'flat',
                          '--episodes', str(EPISODES), '--trials', '1', '--seed', str(SEED),
                          '--max-steps', str(MAX_STEPS), '--workers', '1', '--out', str(out),
                          '--save-tables'], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    folder = out / 'trial_1'
    assert json.loads((folder / 'run.json').read_text())['tables'] == ['q_flat.npz']
    spec, learnt = trained('flat')
    fresh = make_controller(spec)
    fresh.load(folder)
    assert_same_greedy_actions(learnt, fresh)


def test_without_the_flag_no_tables(tmp_path):
    out = tmp_path / 'exp'
    assert run_experiment('flat', episodes=1, trials=1, seed=SEED, max_steps=20, workers=1,
                          out=str(out), report=False, quiet=True) == 0
    names = os.listdir(out / 'trial_1')
    assert not [n for n in names if n.endswith('.npz')]
    assert 'tables' not in json.loads((out / 'trial_1' / 'run.json').read_text())
