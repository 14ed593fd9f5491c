"""Issue 8, isolation: two graph runs at the same time on different ROS_DOMAIN_IDs.

Both runs use the same preset, topics and node names, with different seeds, so any message of
one heard by the other would change its run (a command of another tick is counted stale or
kept as a future one, a step event of another run changes the agents' decisions). Each must
write the episodes.csv of its in-process twin byte for byte, and each env must have taken
every command in time (0 stale, 0 rejected, 0 held).
"""

import pytest

from graphkit import AjRun, aj, child_env, env_summary, figures

pytestmark = pytest.mark.graph

EPISODES, MAX_STEPS = 2, 150


def test_two_runs_on_two_domains_at_once_equal_each_alone(tmp_path, ros_domain):
    # conftest hands out domains 7 apart, so ros_domain + 3 is used by no other test of this run
    domains = {3: ros_domain, 4: ros_domain + 3}
    runs = {}
    try:
        for seed, domain in domains.items():
            runs[seed] = AjRun('shrl', '--episodes', EPISODES, '--seed', seed, '--max-steps',
                               MAX_STEPS, '--no-record', out=tmp_path / f'graph_{seed}',
                               env=child_env(ROS_DOMAIN_ID=domain))
        for seed in domains:
            # the in-process twins run meanwhile (they use no DDS)
            twin = aj('experiment', 'shrl', '--episodes', EPISODES, '--seed', seed,
                      '--max-steps', MAX_STEPS, '--trials', 1, '--workers', 1,
                      '--out', tmp_path / f'batch_{seed}')
            assert twin.returncode == 0, twin.stderr
        codes = {seed: run.wait(240) for seed, run in runs.items()}
    finally:
        for run in runs.values():
            run.close()
    for seed, run in runs.items():
        assert codes[seed] == 0, run.output
        graph = (tmp_path / f'graph_{seed}' / 'episodes.csv').read_text()
        batch = (tmp_path / f'batch_{seed}' / 'trial_1' / 'episodes.csv').read_text()
        assert graph == batch, f'seed {seed}: the concurrent run differs:\n{graph}---\n{batch}'
        summary = env_summary(run.log('env'))
        assert summary == {'episodes': EPISODES, 'step_events': summary['step_events'],
                           'stale': 0, 'rejected': 0, 'held': 0}, summary
        assert summary['step_events'] == sum(int(line.split(',')[1]) + 1
                                             for line in graph.splitlines()[1:])
    a, b = ((tmp_path / f'graph_{s}' / 'episodes.csv').read_text() for s in domains)
    assert a != b, 'two seeds gave one run: the check could not see crosstalk'
    figures(f'isolation: seeds 3 and 4 on domains {ros_domain} and {ros_domain + 3} at once, '
            f'each == its in-process twin')
