"""Issue 8, load: soak runs of at least 20,000 ticks.

- realtime at a high real-time factor, recorded: the resident size (VmRSS) of every node (env,
  actor, recorder), sampled every second, stays flat: growth from the median of the first
  third of the samples to the median of the last third is below 30 MB and below 25 %.
- lockstep: no command is dropped: the env's final line says 0 stale, 0 rejected, 0 held, its
  step events equal the runner's and the in-process twin's, and episodes.csv is the twin's.

Both use the `random` preset (the lightest actor: the soak is of the env, DDS and the node
plumbing) and the env's sensor_rate at 1 Hz (one reading per command tick, which is all the
agents use; the 10 Hz default triples the wall time on two cores). The parameter file is
`aj run`'s (graph.graph_params) with those edits. The agents are also set to realtime mode in
the realtime soak: graph_params does not pass `mode` to them (reported in the issue).
Measured figures are printed (`pytest -s`).
"""

import pytest

from graphkit import Graph, MemoryLog, aj, env_summary, figures

pytestmark = [pytest.mark.graph, pytest.mark.slow]

TICKS = 20_000
RTF = 1000.0
MAX_GROWTH_MB, MAX_GROWTH_PCT = 30.0, 25.0


def _edit(mode):
    def edit(params):
        params['env']['sensor_rate'] = 1.0
        for name, section in params.items():
            if name != 'env' and 'seed' in section:
                section.setdefault('mode', mode)
        if mode == 'realtime':
            params['env']['episodes'] = 0   # unlimited: the test stops it at TICKS
    return edit


def _assert_flat(memory: MemoryLog) -> None:
    for name in memory.samples:
        assert len(memory.samples[name]) >= 10, (name, memory.samples[name])
        first, last, mb, pct = memory.growth(name)
        assert mb < MAX_GROWTH_MB and pct < MAX_GROWTH_PCT, \
            f'{name}: resident size grew {first:.1f} -> {last:.1f} MB ({pct:+.1f} %)'


def test_realtime_soak_keeps_memory_flat(tmp_path, ros_domain):
    from aj_bringup.presets import RunSpec
    spec = RunSpec(preset='random', episodes=10 ** 6, seed=11, max_steps=1000,
                   mode='realtime', rtf=RTF)
    graph = Graph(spec, tmp_path / 'run', record=True, edit=_edit('realtime'))
    try:
        graph.start()
        memory = MemoryLog(graph.pids())
        took = graph.run(240, every=lambda: graph.runner.ticks and memory.sample(),
                         until=lambda: graph.runner.ticks >= TICKS)
        ticks = graph.runner.ticks
    finally:
        graph.close()
    rate = ticks / took
    env_log = graph.log('env')
    stale = env_log.count('stale command')
    figures(f'realtime soak (rtf {RTF:g}, random, sensors 1 Hz): {ticks} ticks in {took:.1f} s '
            f'= {rate:.0f} ticks/s ({ticks / took / RTF:.2f} of the rtf), '
            f'{len(graph.runner.metrics.finished())} episodes; RSS {memory.report()}; '
            f'"cannot keep up" warnings: {env_log.count("cannot keep up")}, stale-command '
            f'warnings: {stale}')
    assert ticks >= TICKS
    _assert_flat(memory)
    for name in graph.names:
        assert 'Traceback' not in graph.log(name), name


def test_lockstep_soak_drops_no_command(tmp_path, ros_domain):
    from aj_bringup.presets import RunSpec
    # The in-process twin tells how many episodes of at most 1000 steps give TICKS step
    # events for this seed; the graph runs that many and must write the twin's first rows.
    seed, max_steps = 3, 1000
    twin = aj('experiment', 'random', '--episodes', 2 * TICKS // max_steps, '--seed', seed,
              '--max-steps', max_steps, '--trials', 1, '--workers', 1, '--out', tmp_path / 'batch')
    assert twin.returncode == 0, twin.stderr
    rows = (tmp_path / 'batch' / 'trial_1' / 'episodes.csv').read_text().splitlines()
    ticks, episodes = 0, 0
    while ticks < TICKS:
        episodes += 1
        ticks += int(rows[episodes].split(',')[1]) + 1   # tick 0 and every step
    expected = '\n'.join(rows[:episodes + 1]) + '\n'
    spec = RunSpec(preset='random', episodes=episodes, seed=seed, max_steps=max_steps)
    graph = Graph(spec, tmp_path / 'run', record=False, edit=_edit('lockstep'))
    try:
        graph.start()
        memory = MemoryLog(graph.pids())
        took = graph.run(240, every=lambda: graph.runner.ticks and memory.sample())
        graph.finish()
    finally:
        graph.close()
    summary = env_summary(graph.log('env'))
    figures(f'lockstep soak (random, sensors 1 Hz): {ticks} ticks ({episodes} episodes) in '
            f'{took:.1f} s = {ticks / took:.0f} ticks/s; env: {summary}; RSS {memory.report()}')
    assert summary == {'episodes': episodes, 'step_events': ticks, 'stale': 0, 'rejected': 0,
                       'held': 0}, summary
    events = sum(row.steps + 1 for row in graph.runner.metrics.episodes.values())
    assert events == ticks >= TICKS
    assert (tmp_path / 'run' / 'episodes.csv').read_text() == expected
    _assert_flat(memory)
