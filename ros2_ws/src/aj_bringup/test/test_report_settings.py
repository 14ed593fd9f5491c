"""REPORT.md's setting section states the learners' settings the experiment ran with (its
experiment.json), not the defaults of the code that redraws it."""

import json

from aj_agent.agent_config import from_dict, full_sections, load
from aj_analysis.reporting import report_path
from aj_bringup.experiment import run_experiment
from aj_sim.world import world_path


def test_full_sections_round_trip_whatever_the_defaults(tmp_path):
    path = tmp_path / 'agent.yaml'
    path.write_text('flat: {alpha: 0.37}\ntactician: {step_cap: 17}\nstrategist: {history: 3}\n')
    settings = load(path)
    again = from_dict(full_sections(settings))
    assert (again.flat, again.hierarchy) == (settings.flat, settings.hierarchy)


def test_report_states_the_settings_the_experiment_ran_with(tmp_path):
    agent = tmp_path / 'agent.yaml'
    agent.write_text('flat: {alpha: 0.37, gamma: 0.93}\n')
    out = tmp_path / 'exp'
    assert run_experiment('flat', episodes=2, trials=1, seed=1, workers=1, max_steps=100,
                          agent_config=str(agent), world=str(world_path('hall')), out=str(out), quiet=True) == 0
    meta = json.loads((out / 'experiment.json').read_text())
    assert meta['learner_settings']['flat']['alpha'] == 0.37
    # redrawn: the run's alpha 0.37 / gamma 0.93, not the defaults (0.1 / 0.995)
    assert report_path(str(out), out=str(tmp_path / 'redrawn'), stream=open('/dev/null', 'w')) == 0
    text = (tmp_path / 'redrawn' / 'REPORT.md').read_text()
    assert 'Flat SARSA 0.37 / 0.93 / -100' in text, text[:3000]
