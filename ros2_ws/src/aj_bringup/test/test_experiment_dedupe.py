"""`aj experiment` runs equal RunSpecs once and copies the trial (issue 7), in every study."""

import filecmp
import json
import os

from aj_bringup.experiment import plan, run_experiment
from aj_bringup.presets import RunSpec

FILES = ('episodes.csv', 'collisions.csv', 'judge.csv')


def test_all_runs_table3_row1_once_and_lists_it_in_both_studies(tmp_path):
    out = str(tmp_path / 'all')
    assert run_experiment('all', episodes=2, trials=1, max_steps=30, workers=1, out=out,
                          report=False, quiet=True) == 0
    shrl = os.path.join(out, 'table2', 'shrl', 'trial_1')
    row1 = os.path.join(out, 'table3', 'row1', 'trial_1')
    for name in FILES:
        assert filecmp.cmp(os.path.join(shrl, name), os.path.join(row1, name), shallow=False)
    with open(os.path.join(row1, 'run.json')) as f:
        meta = json.load(f)
    assert (meta['study'], meta['setting'], meta['trial']) == ('table3', 'row1', 1)
    assert os.path.normpath(os.path.join(row1, meta['same_run_as'])) == os.path.normpath(shrl)
    # the copy is what running row 1 on its own writes
    alone = str(tmp_path / 'table3')
    assert run_experiment('table3', episodes=2, trials=1, max_steps=30, workers=1, out=alone,
                          report=False, quiet=True) == 0
    for name in FILES:
        assert filecmp.cmp(os.path.join(alone, 'row1', 'trial_1', name),
                           os.path.join(row1, name), shallow=False)


def test_resume_copies_from_a_source_finished_earlier(tmp_path):
    out = str(tmp_path / 'all')
    args = dict(episodes=1, trials=1, max_steps=20, workers=1, out=out, report=False,
                quiet=True)
    assert run_experiment('all', **args) == 0
    row1 = os.path.join(out, 'table3', 'row1', 'trial_1')
    before = open(os.path.join(row1, 'episodes.csv')).read()
    os.remove(os.path.join(row1, 'run.json'))  # as if interrupted before the copy
    assert run_experiment('all', **args) == 0
    assert open(os.path.join(row1, 'episodes.csv')).read() == before
    assert os.path.isfile(os.path.join(row1, 'run.json'))


def test_only_equal_specs_share_a_trial():
    tasks = plan('all', RunSpec(episodes=3, max_steps=50), 2, '/x')
    specs = [t.spec for t in tasks]
    assert len(tasks) == 1 + 3 * 2 + 8 * 2 + 2 * 2
    assert len(set(specs)) == len(specs) - 2  # table2 shrl == table3 row1, two trials


def test_reuse_skips_folders_being_written_and_nothing_else(tmp_path):
    """reusable_trials skips a run.json inside a write_whole temporary (`*.partial`) folder,
    and only there: a --reuse folder whose own name holds '.partial' is searched."""
    from aj_bringup.experiment import Task, reusable_trials
    spec = RunSpec(preset='flat', episodes=2, seed=7, max_steps=30).validate()
    task = Task('table2', 'flat', 1, spec, str(tmp_path / 'new' / 'trial_1'))

    def finished(folder):
        os.makedirs(folder)
        with open(os.path.join(folder, 'run.json'), 'w') as f:
            json.dump(spec.meta(), f)
        return str(folder)

    writing = tmp_path / 'busy'
    finished(writing / 'trial_1.0123456789ab.partial')
    assert reusable_trials([task], [str(writing)]) == []
    named = tmp_path / 'runs.partial-copy'
    source = finished(named / 'flat' / 'trial_1')
    assert reusable_trials([task], [str(named)]) == [(source, task)]


def test_a_judged_run_records_the_options_its_judge_acts_with(tmp_path):
    """run.json names each judged level's options with the defaults filled in: a judge asked
    for at its default state is the same run as one asked for by row, and a trial recorded
    without them (an older version, whose defaults may differ) is neither copied by --reuse
    nor taken on resume."""
    from aj_bringup.experiment import Task, check_resumable, reusable_trials
    from aj_judge.level import LEVEL_DEFAULTS, OPTIONS
    spec = RunSpec(preset='shrl', episodes=2, seed=7, max_steps=30).validate()
    options = spec.meta()['judge_options']
    assert options == {'tactician': {k: LEVEL_DEFAULTS['tactician'][k] for k in OPTIONS}}
    other = 'ranges' if LEVEL_DEFAULTS['tactician']['state'] != 'ranges' else 'full'
    assert RunSpec(preset='shrl', episodes=2, seed=7, max_steps=30,
                   judge_params=(('tactician', 'state', other),)).validate() \
        .meta()['judge_options']['tactician']['state'] == other
    assert 'judge_options' not in RunSpec(preset='hrl', episodes=2).validate().meta()

    old = dict(spec.meta())
    del old['judge_options']
    source = tmp_path / 'old' / 'trial_1'
    os.makedirs(source)
    (source / 'run.json').write_text(json.dumps(old))
    task = Task('table2', 'shrl', 1, spec, str(tmp_path / 'new' / 'trial_1'))
    assert reusable_trials([task], [str(tmp_path / 'old')]) == []
    (source / 'run.json').write_text(json.dumps(spec.meta()))
    assert reusable_trials([task], [str(tmp_path / 'old')]) == [(str(source), task)]

    (source / 'run.json').write_text(json.dumps(old))
    try:
        check_resumable(Task('table2', 'shrl', 1, spec, str(source)))
    except ValueError as exc:
        assert "does not name its judges' options" in str(exc) and str(source) in str(exc)
    else:
        raise AssertionError('a judged trial without its options was taken on resume')


def test_a_run_records_its_learners_settings_with_the_defaults_filled_in(tmp_path):
    """run.json holds every setting of the agent's learners, so a trial made when the defaults
    were others (as the hierarchy's before round 7) is neither copied by --reuse nor taken on
    resume, though both asked for the defaults."""
    from aj_agent.configs import TacticianConfig
    from aj_bringup.experiment import Task, check_resumable, reusable_trials
    spec = RunSpec(preset='hrl', episodes=2, seed=7, max_steps=30).validate()
    learners = spec.meta()['learners']
    assert set(learners) == {'tactician', 'strategist', 'root'}
    assert learners['tactician']['end_value'] == TacticianConfig().end_value
    assert learners['tactician']['q_init'] == TacticianConfig().sarsa.q_init
    assert set(RunSpec(preset='flat', episodes=2).validate().meta()['learners']) == {'flat'}
    assert 'learners' not in RunSpec(preset='random', episodes=2).validate().meta()

    older = dict(spec.meta(), learners=dict(learners, tactician=dict(
        learners['tactician'], end_value='none', q_init=-30.0, gamma=0.98)))
    unrecorded = {k: v for k, v in spec.meta().items() if k != 'learners'}
    source = tmp_path / 'old' / 'trial_1'
    os.makedirs(source)
    task = Task('table2', 'hrl', 1, spec, str(tmp_path / 'new' / 'trial_1'))
    for meta in (older, unrecorded):
        (source / 'run.json').write_text(json.dumps(meta))
        assert reusable_trials([task], [str(tmp_path / 'old')]) == []
    (source / 'run.json').write_text(json.dumps(spec.meta()))
    assert reusable_trials([task], [str(tmp_path / 'old')]) == [(str(source), task)]

    for meta, message in ((older, 'holds a trial run with learners'),
                          (unrecorded, "does not name its learners' settings")):
        (source / 'run.json').write_text(json.dumps(meta))
        try:
            check_resumable(Task('table2', 'hrl', 1, spec, str(source)))
        except ValueError as exc:
            assert message in str(exc) and str(source) in str(exc), exc
        else:
            raise AssertionError('a trial with other learner settings was taken on resume')
