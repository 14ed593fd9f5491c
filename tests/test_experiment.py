"""Issue 7: `aj experiment` gives the same numbers whatever the number of workers, keeps the
finished trials of an interrupted experiment and resumes it without redoing them."""

import filecmp
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from aj_bringup.experiment import run_experiment

ROOT = Path(__file__).resolve().parents[1]
SMALL = dict(episodes=4, trials=2, seed=21, max_steps=300, report=False, quiet=True)
FILES = ('episodes.csv', 'collisions.csv', 'judge.csv')


def trial_folders(out: Path) -> dict:
    return {p.parent.relative_to(out): p.parent for p in out.rglob('run.json')}


def test_same_numbers_with_one_or_two_workers(tmp_path):
    one, two = tmp_path / 'one', tmp_path / 'two'
    assert run_experiment('table2', workers=1, out=str(one), **SMALL) == 0
    assert run_experiment('table2', workers=2, out=str(two), **SMALL) == 0
    a, b = trial_folders(one), trial_folders(two)
    assert set(a) == set(b) and len(a) == 1 + 3 * 2  # random once, flat/hrl/shrl twice
    for name in a:
        for f in FILES:
            assert filecmp.cmp(a[name] / f, b[name] / f, shallow=False), (name, f)
    # different seeds really give different runs (the comparison above can fail)
    flat = [(a[Path('flat') / f'trial_{k}'] / 'episodes.csv').read_text() for k in (1, 2)]
    assert flat[0] != flat[1]


def test_interrupted_experiment_keeps_finished_trials_and_resumes(tmp_path):
    out = tmp_path / 'exp'
    args = [sys.executable, '-m', 'aj_bringup.cli', 'experiment', 'hrl', '--trials', '6',
            '--episodes', '3', '--max-steps', '2000', '--seed', '5', '--workers', '1',
            '--out', str(out)]
    # SIGINT as a terminal's Ctrl-C delivers it: the child starts with the default action even
    # when this test runs in a background job, whose children inherit SIGINT ignored
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out / 'trial_2' / 'run.json').exists():
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'interrupted:' in err and 'run the same command again to resume' in err
    assert 'Traceback' not in err
    kept = sorted(p.name for p in out.iterdir() if (p / 'run.json').exists())
    assert 2 <= len(kept) < 6, kept
    assert not [p for p in out.iterdir() if p.name.endswith('.partial')
                and (p / 'run.json').exists()]  # no half-written trial counts as done
    stamps = {name: os.stat(out / name / 'episodes.csv').st_mtime_ns for name in kept}
    again = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f'({len(kept)} already done)' in again.stderr
    for name, stamp in stamps.items():  # finished trials were not redone
        assert os.stat(out / name / 'episodes.csv').st_mtime_ns == stamp, name
    assert sorted(p.name for p in out.iterdir() if (p / 'run.json').exists()) == \
        [f'trial_{k}' for k in range(1, 7)]
    # the resumed experiment equals one run straight through
    straight = tmp_path / 'straight'
    assert run_experiment('hrl', episodes=3, trials=6, seed=5, max_steps=2000, workers=2,
                          out=str(straight), report=False, quiet=True) == 0
    for k in range(1, 7):
        assert filecmp.cmp(out / f'trial_{k}' / 'episodes.csv',
                           straight / f'trial_{k}' / 'episodes.csv', shallow=False), k


def test_resuming_with_other_settings_is_refused(tmp_path):
    out = tmp_path / 'exp'
    kw = dict(trials=2, seed=3, max_steps=200, workers=1, report=False, quiet=True)
    assert run_experiment('flat', episodes=2, out=str(out), **kw) == 0
    args = [sys.executable, '-m', 'aj_bringup.cli', 'experiment', 'flat', '--trials', '2',
            '--seed', '3', '--max-steps', '200', '--episodes', '3', '--out', str(out)]
    refused = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2, refused.stderr
    line = refused.stderr.strip().splitlines()[-1]
    assert line.startswith('error: ') and 'trial_1: holds a trial run with episodes 2' in line
    assert 'asks for 3' in line and 'Traceback' not in refused.stderr
    assert run_experiment('flat', episodes=2, out=str(out), **kw) == 0  # same flags: resumes


def _children(pid: int) -> list:
    """Pids of the multiprocessing pool workers whose parent is `pid` (from /proc)."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
            cmdline = (entry / 'cmdline').read_bytes().decode(errors='replace')
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        if ppid == pid and 'spawn_main' in cmdline and 'resource_tracker' not in cmdline:
            found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGKILL])
def test_no_pool_worker_outlives_a_killed_experiment(sig):
    """The local pool's workers die with the process that started them (a killed `aj
    experiment` or `aj sweep` leaves no trial computing on; resume redoes it). Linux, as the
    project: the kernel's parent-death signal."""
    code = ('import time\nfrom aj_bringup.backends import run_unordered\n'
            'list(run_unordered(time.sleep, [120, 120], 2))\n')
    # stderr: the killed pool's resource tracker warns of the semaphores it cleans up
    proc = subprocess.Popen([sys.executable, '-c', code], cwd=ROOT, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = _children(proc.pid)
    assert len(workers) == 2, workers
    time.sleep(1.0)  # the workers have run their initializer
    proc.send_signal(sig)
    proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.2)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, f'pool workers {left} outlived their parent ({sig.name})'


def test_the_setting_section_is_written_from_what_the_experiment_ran_with(tmp_path):
    """REPORT.md's differences of setting name the experiment's own world and physics and the
    learners' current defaults, not a fixed text."""
    from aj_agent.configs import FlatConfig, StrategistConfig, TacticianConfig
    from aj_analysis.reporting import setting_notes
    default = setting_notes({})
    assert "world is `calibrated`" in default and 'linear air drag 0.198 1/s' in default
    flat, strat = FlatConfig().sarsa, StrategistConfig().sarsa
    assert f'Flat SARSA {flat.alpha:g} / {flat.gamma:g} / {flat.q_init:g}' in default
    assert f'Strategist {strat.alpha:g} / {strat.gamma:g} / {strat.q_init:g}' in default
    tact = TacticianConfig().sarsa
    assert f'Tactician {tact.alpha:g} / {tact.gamma:g} / {tact.q_init:g}' in default
    assert "bootstraps on the strategist's value where it ended" in default
    # experiment.json's sim_config: the --sim-config file's fields
    hall = setting_notes({'world': 'hall', 'sim_config': {'restitution': 0.3}, 'judge_row': 8})
    assert "world is `hall`" in hall and 'no drag' in hall
    assert 'restitution 0.3' in hall and 'Table 3 row 8 (j0' in hall


def test_the_setting_section_names_the_judges_options_the_trials_ran_with(tmp_path):
    """REPORT.md says what counted as unsafe and what the backup was, from the trials' run.json,
    so a report of a run with other judge options (or an older default) does not describe
    today's."""
    base, other = tmp_path / 'base', tmp_path / 'other'
    small = dict(episodes=1, trials=1, seed=5, max_steps=60, workers=1, quiet=True)
    assert run_experiment('shrl', out=str(base), **small) == 0
    config = tmp_path / 'judge.yaml'
    config.write_text('tactician: {unsafe_speed: 0.0, backup: opposite_option, state: ranges}\n')
    assert run_experiment('shrl', out=str(other), judge_config=str(config), **small) == 0
    text = (base / 'REPORT.md').read_text()
    assert ('tactician judge keyed on the proposal\'s full state (strategy, range bins, velocity '
            'bins), unsafe: a bounce at an impact speed of 2.5 m/s or more, backup: brake') \
        in text.lower(), text
    assert 'punishes the state even when the backup was executed' in text
    text = (other / 'REPORT.md').read_text()
    assert ('tactician judge keyed on the range bins alone, unsafe: every bounce, backup: '
            'thrust against the active strategy') in text.lower(), text
    from aj_analysis.reporting import judges_ran
    assert judges_ran(str(tmp_path / 'nothing')) == {}


def test_the_setting_section_gives_the_experiment_s_own_random_agent_figures(tmp_path):
    from aj_analysis.reporting import random_agent_figures
    out = tmp_path / 'exp'
    assert run_experiment('random', episodes=2, trials=2, seed=3, max_steps=200, workers=1,
                          out=str(out), report=False, quiet=True) == 0
    steps, bounces = [], []
    for k in (1, 2):
        rows = (out / f'trial_{k}' / 'episodes.csv').read_text().splitlines()[1:]
        steps.append(sum(int(r.split(',')[1]) for r in rows))
        bounces.append(sum(int(r.split(',')[3]) for r in rows))
    text = random_agent_figures(str(out))
    assert f'{sum(steps) / 4:,.0f} ± ' in text, text  # 2 trials x 2 episodes
    assert f'{(bounces[0] / steps[0] + bounces[1] / steps[1]) / 2:.4f} ± ' in text, text
    assert random_agent_figures(str(tmp_path)) == ''  # no experiment, no figures
