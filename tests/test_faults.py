"""Issue 8, faults: real graph processes killed while a lockstep run goes on.

- SIGKILL of the tactician, the strategist, the judge or the env: `aj run` names the dead node
  and its exit code in one `error:` line, exits 1, and keeps what happened before the fault:
  the run folder (episodes.csv with the episodes that finished, equal to the in-process twin's,
  params.yaml, logs, run.json) and a complete bag (the recorder is stopped last, cleanly) with
  every step event the runner counted. `--respawn` never restarts the env (it is the clock).
- SIGKILL of the recorder: the bag has no footer; `aj bag reindex` rebuilds it and `aj report`
  reads every step event up to the last complete chunk (the runner's count minus at most what
  the flush policy leaves unwritten: 500 messages or 0.5 s).
- `--respawn`: a killed judge is restarted and the run finishes; while it is gone the env,
  waiting in lockstep, times out, holds the last command and warns. A killed tactician,
  strategist or root is restarted and takes its level over at the first tick after its start
  (its subscriptions are volatile: no history).
- SIGKILL of the runner itself: every node gets SIGTERM from the kernel (procs: PDEATHSIG), no
  orphan is left, and the recorder closes a complete bag.
- Start order: nodes started in any order and with delays find each other and the run equals
  the in-process twin; a late subscriber gets the latched world markers and the first tick.

Recorder SIGINT/SIGTERM (a complete bag) is covered by aj_bag/test/test_recorder.py.
"""

import os
import re
import time

import pytest

from graphkit import AjRun, Graph, aj, child_env, env_summary, episodes, figures, \
    linear_message_count, node_pids, probe_node, wait_until

pytestmark = pytest.mark.graph

SEED = 7
#: More episodes than a fault run lives: the kill always lands in a running episode (30 x 100
#: ticks last about 10 s at 300 ticks/s; 10 episodes ended before the recorder kill at times).
EPISODES = 30
MAX_STEPS = 100
RUN = ['shrl', '--episodes', EPISODES, '--seed', SEED, '--max-steps', MAX_STEPS]
#: The recorder's default flush policy (aj_bag.ros.recorder_node): messages, wall seconds.
FLUSH_MESSAGES, FLUSH_PERIOD = 500, 0.5
RECEIVED = re.compile(r'^runner: (\d+) step events \(last: episode (\d+), tick (\d+)\)')


@pytest.fixture(scope='module')
def twin(tmp_path_factory):
    """episodes.csv rows of the in-process run of the same spec (seed 7, 30 x 100 steps)."""
    out = tmp_path_factory.mktemp('twin')
    result = aj('experiment', *RUN, '--trials', 1, '--workers', 1, '--out', out)
    assert result.returncode == 0, result.stdout + result.stderr
    return episodes(out / 'trial_1' / 'episodes.csv')


def step_keys(bag) -> list:
    from aj_bag.bag import bag_step_events
    return sorted({(int(s.episode), int(s.tick)) for s in bag_step_events(bag)})


def assert_prefix_of_every_episode(keys: list) -> None:
    """Step events of each episode are ticks 0..k without a gap (nothing lost in between)."""
    by_episode = {}
    for episode, tick in keys:
        by_episode.setdefault(episode, []).append(tick)
    assert sorted(by_episode) == list(range(len(by_episode))), sorted(by_episode)
    for episode, ticks in by_episode.items():
        assert ticks == list(range(len(ticks))), f'episode {episode}: gap in {ticks}'


def received(run: AjRun) -> tuple:
    for line in run.lines:
        if m := RECEIVED.match(line):
            return tuple(map(int, m.groups()))
    raise AssertionError(f'no "runner: N step events" line:\n{run.output}')


def into_episode_2(run: AjRun) -> None:
    """Wait for the end of episode 1, then 0.6 s more: the kill lands in a running episode
    (tens of ticks later here; the runs have more episodes than they live)."""
    run.wait_for(rf'^episode 1/{EPISODES}:', 120)
    time.sleep(0.6)


def progress_rate(run: AjRun) -> float:
    """The highest ticks/s of the runner's progress lines."""
    rates = [float(m.group(1).replace(',', '')) for line in run.lines
             if (m := re.search(r'\| ([\d,]+) ticks/s$', line))]
    assert rates, run.output
    return max(rates)


def killed_run(tmp_path, name: str, *extra) -> AjRun:
    """Start the shrl run, SIGKILL node `name` during episode 2, wait for the end."""
    run = AjRun(*RUN, *extra, out=tmp_path / 'run')
    try:
        into_episode_2(run)
        run.kill(name)
        run.wait(60)
    finally:
        run.close()
    return run


@pytest.mark.parametrize('name,extra', [('tactician', ()), ('strategist', ()),
                                        ('judge_tactician', ()), ('env', ('--respawn',))])
def test_sigkill_of_a_node_ends_the_run_and_keeps_what_came_before(tmp_path, ros_domain, twin,
                                                                   name, extra):
    run = killed_run(tmp_path, name, *extra)
    assert run.proc.returncode == 1, run.output
    errors = [line for line in run.lines if line.startswith('error:')]
    assert len(errors) == 1, run.output
    assert errors[0].startswith(f"error: node '{name}' exited with code -9 (killed by SIGKILL)"), \
        errors[0]
    if name == 'env':
        assert '--respawn never restarts the env' in errors[0]
        assert 'restarting' not in run.output
    assert 'Traceback' not in run.output
    # the run folder: parameters, logs, the finished episodes (equal to the in-process twin)
    out = run.out
    for path in ('params.yaml', 'run.json', 'episodes.csv', 'collisions.csv', 'judge.csv',
                 f'logs/{name}.log', 'logs/env.log'):
        assert (out / path).is_file(), path
    rows = episodes(out / 'episodes.csv')
    assert 1 <= len(rows) < EPISODES and rows == twin[:len(rows)], (rows, twin)
    # the bag was closed by the recorder (stopped last, cleanly) and holds every step event
    # the runner counted, without a gap
    from aj_bag.bag import bag_info
    info = bag_info(out / 'bag')
    assert info.message_count > 0
    keys = step_keys(out / 'bag')
    assert_prefix_of_every_episode(keys)
    count, episode, tick = received(run)
    # A killed env cannot repair what a lagging recorder lost (UDP drops under load are
    # repaired after the writer's next heartbeat, 3 s by default): up to that much may miss.
    slack = int(progress_rate(run) * 3.0) + 2 if name == 'env' else 0
    assert len(keys) >= count - slack, (len(keys), count, slack)
    assert len([k for k in keys if k[0] == 0]) == MAX_STEPS + 1   # episode 1 complete
    # killed in the episode after the last row -- or, when the kill fell between an episode's
    # done step and the next episode's first one, just after that row (measured once on an
    # idle machine: last step event episode 2 tick 100 with 3 rows)
    closed = episode < len(twin) and tick == int(twin[episode]['steps'])
    assert episode >= 1 and len(rows) == episode + closed, (len(rows), episode, tick)
    figures(f'kill {name}: runner counted {count} step events (episode {episode} tick {tick}), '
            f'bag has {len(keys)}; {len(rows)} finished episodes kept')


def test_sigkill_of_the_recorder_then_reindex_recovers_up_to_the_last_chunk(tmp_path,
                                                                           ros_domain, twin):
    from aj_bag.bag import BagError, bag_info, read_bag
    run = AjRun(*RUN, out=tmp_path / 'run')
    try:
        # kill it in episode 3, at least 3.5 s after episode 1 ended (see the bound below)
        run.wait_for(rf'^episode 1/{EPISODES}:', 120)
        t1 = time.monotonic()
        run.wait_for(rf'^episode 2/{EPISODES}:', 120)
        time.sleep(max(0.6, 3.5 - (time.monotonic() - t1)))
        run.kill('recorder')
        run.wait(60)
    finally:
        run.close()
    assert run.proc.returncode == 1, run.output
    assert "error: node 'recorder' exited with code -9 (killed by SIGKILL)" in run.output
    bag = run.out / 'bag'
    assert f'recover it with `aj bag reindex {bag}`' in run.output
    rows = episodes(run.out / 'episodes.csv')
    assert rows == twin[:len(rows)] and len(rows) >= 2
    with pytest.raises(BagError):   # no footer, no index: indexed readers refuse it
        list(read_bag(bag))
    (mcap_file,) = bag.glob('*.mcap')
    killed = tmp_path / 'killed.mcap'
    killed.write_bytes(mcap_file.read_bytes())
    rebuilt = aj('bag', 'reindex', bag)
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert rebuilt.stdout.startswith(f'reindexed {bag} (had no index)'), rebuilt.stdout
    # every message up to the last complete chunk: what an independent front-to-back reader
    # finds in the killed file
    recovered = bag_info(bag).message_count
    assert recovered == linear_message_count(killed) > 0
    report = aj('report', bag, '--out', tmp_path / 'from_bag')
    assert report.returncode == 0, report.stdout + report.stderr
    from_bag = episodes(tmp_path / 'from_bag' / 'episodes.csv')
    assert 1 <= len(from_bag) and from_bag == rows[:len(from_bag)]
    keys = step_keys(bag)
    assert_prefix_of_every_episode(keys)
    count, _, _ = received(run)
    rate = progress_rate(run)
    # Not on disk at the kill: the open chunk (< 500 messages, ~60 per tick, or 0.5 s), what
    # the runner counted before it noticed (one poll; 0.5 s under load), and what a recorder
    # lagging under load had not received yet: a UDP datagram lost at its full receive buffer
    # holds back the rest of its topic until the writer's next heartbeat (3 s by default).
    allowed = FLUSH_MESSAGES // 50 + rate * (FLUSH_PERIOD + 0.5 + 3.0)
    lost = count - len(keys)
    assert 0 <= lost <= allowed, (count, len(keys), allowed)
    figures(f'kill recorder: runner counted {count} step events, recovered bag has '
            f'{len(keys)} ({lost} not on disk, allowed {allowed:.0f} at {rate:.0f} ticks/s); '
            f'{recovered} messages recovered (= an independent linear read of the killed '
            f'file); {len(from_bag)} of {len(rows)} finished episodes in the bag')


def test_respawn_restarts_a_killed_judge_and_the_env_holds_the_last_command(tmp_path,
                                                                           ros_domain, twin):
    env = child_env(AJ_LOCKSTEP_TIMEOUT=0.3)
    run = AjRun('shrl', '--episodes', 3, '--seed', SEED, '--max-steps', MAX_STEPS, '--respawn',
                out=tmp_path / 'run', env=env)
    try:
        # at once: two episodes left for the restart. The line comes once the runner heard
        # every verdict of episode 1, so the kill cannot take one of them with it.
        line = run.wait_for(r'^episode 1/3: .*interjections (\d+),', 120)
        run.kill('judge_tactician')
        run.wait_for(r"^warning: node 'judge_tactician' exited with code -9", 30)
        code = run.wait(120)
    finally:
        run.close()
    assert code == 0, run.output
    assert 'restart 1 of at most' in run.output and 'error:' not in run.output
    rows = episodes(run.out / 'episodes.csv')
    assert len(rows) == 3 and rows[0] == twin[0]
    assert line.group(1) == twin[0]['interjections'], line.group(0)
    # the judge was started twice (its log is appended to); its new instance starts afresh
    judge_log = run.log('judge_tactician')
    assert judge_log.count(': judge for level tactician: ') == 2, judge_log[-2000:]
    log = run.log('env')
    held = re.findall(r'no command for tick (\d+) of episode (\d+) after [\d.]+ s: holding the '
                      r'last command (\w+)', log)
    assert held, log[-3000:]
    summary = env_summary(log)
    assert summary is not None and summary['held'] == len(held) >= 1, summary
    assert summary['episodes'] == 3
    # the new judge subscribes volatile: it gets no history, so it decides none of it; the env
    # may still drop as stale what the actor proposed while the new judge was being discovered
    # (at most one per tick held)
    assert summary['stale'] <= summary['held'], summary
    assert 'rejected' not in judge_log and 'Traceback' not in judge_log
    figures(f'respawn judge: {len(held)} ticks held by the env (timeout 0.3 s) while the judge '
            f'restarted; {summary}')


@pytest.mark.parametrize('preset, name', [('shrl', 'tactician'), ('shrl', 'strategist'),
                                          ('shrl', 'root'), ('flat', 'flat'),
                                          ('random', 'random')])
def test_respawn_restarts_a_killed_learner(tmp_path, ros_domain, preset, name):
    """A respawned learner starts with an empty table; it must at least take over its level.

    The new node subscribes volatile (aj_ros.node_qos): it gets no history and takes its level
    over at the first tick it holds every input of; a level that waits for the restarted one
    gives up the tick the env moved past and asks again (aj_agent.sync)."""
    env = child_env(AJ_LOCKSTEP_TIMEOUT=0.3)
    run = AjRun(preset, *RUN[1:], '--respawn', out=tmp_path / 'run', env=env)
    try:
        run.wait_for(rf'^episode 1/{EPISODES}:', 120)
        run.kill(name)
        run.wait_for(rf"^warning: node '{name}' exited with code -9", 30)
        # the new node starts and matches; then the env must not hold another command
        assert wait_until(lambda: run.log(name).count(f'{name}: seed') >= 2, 30)
        # Its level's peers (the judge above all) may take a moment more to match the new
        # node; then the env must stop holding: the count stays put over a 2 s window (looked
        # for during at most 30 s; the graph runs about 250 ticks/s, so a held tick would show).
        deadline = time.monotonic() + 30
        while True:
            held = len(re.findall('holding the last command', run.log('env')))
            episodes_then = len(re.findall(r'^episode \d+/', run.output, re.M))
            time.sleep(2.0)
            held_later = len(re.findall('holding the last command', run.log('env')))
            if held_later == held or time.monotonic() > deadline:
                break
        # and the run goes on: another episode ends (or the run has finished)
        goes_on = wait_until(lambda: run.proc.poll() == 0 or len(
            re.findall(r'^episode \d+/', run.output, re.M)) > episodes_then, 60)
    finally:
        run.close()
    assert held_later == held, f'the env still holds commands: {held} -> {held_later}'
    assert goes_on, run.output
    log = run.log(name)
    resumed = re.findall(r'skipped (\d+) ticks from episode \d+ tick \d+ on: their sensor '
                         r'readings never came .*; resumed at episode (\d+) tick (\d+)', log)
    # volatile subscriptions: no history; at most the tick whose readings came before its
    # sensor subscriptions matched is skipped, in one line
    assert len(resumed) <= 1, log[-3000:]
    assert 'Traceback' not in log
    figures(f'respawn {name}: skipped {resumed[0][0] if resumed else 0} ticks; the env held '
            f'{held} ticks in all')


def orphans(run: AjRun) -> str:
    """What is known of the nodes left alive (state, kernel wait, last log lines); then end
    them, so that a failed test leaves nothing behind."""
    import signal as sig
    lines = []
    for name, pid in node_pids(run.params_file).items():
        try:
            wchan = open(f'/proc/{pid}/wchan').read()
            status = [line for line in open(f'/proc/{pid}/status')
                      if line.startswith(('State', 'SigPnd', 'ShdPnd', 'SigCgt', 'Threads'))]
        except OSError:
            wchan, status = '?', []
        log = run.out / 'logs' / f'{name}.log'
        tail = log.read_text().splitlines()[-15:] if log.is_file() else []
        lines.append(f'{name} (pid {pid}) wchan {wchan}; ' + ' '.join(s.strip() for s in status)
                     + '\n    ' + '\n    '.join(tail))
        os.kill(pid, sig.SIGKILL)
    if not lines:
        return 'orphaned nodes: none were left by the time they were listed, just after the wait'
    return 'orphaned nodes:\n' + '\n'.join(lines)


def test_sigkill_of_the_runner_leaves_no_orphan_and_a_complete_bag(tmp_path, ros_domain):
    from aj_bag.bag import bag_info
    run = AjRun(*RUN, out=tmp_path / 'run')
    try:
        run.wait_for(rf'^episode 1/{EPISODES}:', 120)
        nodes = run.pids()
        assert set(nodes) == {'env', 'root', 'strategist', 'tactician', 'judge_tactician',
                              'recorder'}, nodes
        run.proc.kill()
        run.proc.wait(10)
        t0 = time.monotonic()
        # node_main's watchdog ends a node SHUTDOWN_GRACE + 5 s after SIGTERM at the latest
        gone = wait_until(lambda: not node_pids(run.params_file), 30)
        took = time.monotonic() - t0
        # described now, before close() kills what is left (that left the message empty)
        left = '' if gone else orphans(run)
    finally:
        run.close()
    assert gone, left
    info = bag_info(run.out / 'bag')  # closed by the recorder on SIGTERM: indexed and complete
    assert info.message_count > 0
    assert_prefix_of_every_episode(step_keys(run.out / 'bag'))
    figures(f'runner SIGKILL: all {len(nodes)} nodes gone after {took:.1f} s; bag complete with '
            f'{info.message_count} messages')


# -- start order ------------------------------------------------------------------------------

def test_the_runner_subscribes_step_only_once_it_hears_every_publisher_it_counts(ros_domain,
                                                                                  monkeypatch):
    """The env starts when the runner's step subscription matched: the runner makes it only
    once its verdict, odom, cmd and status subscriptions have a publisher each, so a judge killed
    early cannot have said anything the runner missed (or after MATCH_TIMEOUT s, warned)."""
    import io
    from aj_bringup.graph import NAMESPACE
    from aj_bringup.presets import RunSpec
    from aj_bringup.procs import NodeGroup
    from aj_bringup.ros.runner import Runner
    from aj_msgs.msg import JudgeVerdict, OptionChoice, PrimitiveCommand
    from nav_msgs.msg import Odometry
    from aj_ros import node_qos as qos
    out = io.StringIO()
    runner = Runner(RunSpec(preset='shrl', episodes=1), NodeGroup([], '/tmp'), NAMESPACE,
                    out=out)
    node, executor, close = probe_node('stand_in_publishers')
    try:
        assert runner.spec.judged_levels == ('tactician',)
        for kind, topic in ((JudgeVerdict, 'tactician/verdict'), (Odometry, 'odom'),
                            (PrimitiveCommand, 'cmd')):
            qos.publisher(node, kind, topic, qos.DECISION)
        runner.spin(0.2)
        runner.spin(0.2)
        # no status publisher yet: still no step subscription
        assert runner._step is None and runner.node.count_subscribers('/aj/step') == 0
        qos.publisher(node, OptionChoice, 'tactician/status', qos.DECISION)
        assert wait_until(lambda: runner.spin(0.05) or runner._step is not None, 20)
        assert 'warning' not in out.getvalue()
        # and with a publisher that never comes: subscribed after MATCH_TIMEOUT, warned
        lonely = Runner(RunSpec(preset='shrl', episodes=1, judges=('strategist',)),
                        NodeGroup([], '/tmp'), NAMESPACE, out=out)
        monkeypatch.setattr(lonely, 'MATCH_TIMEOUT', 0.3)
        try:
            assert wait_until(lambda: lonely.spin(0.05) or lonely._step is not None, 10)
            assert 'no publisher of /aj/strategist/verdict' in out.getvalue(), out.getvalue()
        finally:
            lonely.close()
    finally:
        close()
        runner.close()


def _late_listener():
    """A node of its own context that subscribes `world` (latched) and `step` late."""
    from aj_msgs.msg import StepEvent
    from visualization_msgs.msg import MarkerArray
    from aj_ros import node_qos as qos
    node, executor, close = probe_node('late_listener')
    got = {'world': [], 'step': []}
    node.create_subscription(MarkerArray, 'world', got['world'].append, qos.LATCHED)
    node.create_subscription(StepEvent, 'step', got['step'].append, qos.EVENT)
    return got, executor, close


@pytest.mark.parametrize('order', ['agents first, env 3 s later',
                                   'env first, the others one by one, 1 s apart'])
def test_any_start_order_finds_each_other_and_gives_the_twins_run(tmp_path, ros_domain, order):
    from aj_bringup.presets import RunSpec
    spec = RunSpec(preset='shrl', episodes=2, seed=5, max_steps=MAX_STEPS)
    batch = aj('experiment', 'shrl', '--episodes', 2, '--seed', 5, '--max-steps', MAX_STEPS,
               '--trials', 1, '--workers', 1, '--out', tmp_path / 'batch')
    assert batch.returncode == 0, batch.stderr
    graph = Graph(spec, tmp_path / 'graph')
    listener = None
    try:
        if order.startswith('agents'):
            graph.start(*[n for n in graph.names if n != 'env'])
            graph.spin(3.0)
            graph.start('env')
        else:
            for name in ['env', 'recorder', 'judge_tactician', 'tactician', 'strategist',
                         'root']:
                graph.start(name)
                graph.spin(1.0)
        # a late subscriber, once the run is under way
        assert wait_until(lambda: graph.spin(0.05) or graph.runner.ticks >= 20, 60)
        got, executor, close = _late_listener()
        listener = close

        def spin_listener():
            executor.spin_once(timeout_sec=0.0)
        graph.run(120, every=spin_listener, period=0.0)
        assert wait_until(lambda: spin_listener() or (got['world'] and got['step']), 10)
        graph.finish()
    finally:
        graph.close()
        if listener:
            listener()
    assert (tmp_path / 'graph' / 'episodes.csv').read_text() == \
        (tmp_path / 'batch' / 'trial_1' / 'episodes.csv').read_text()
    summary = env_summary(graph.log('env'))
    events = sum(row.steps + 1 for row in graph.runner.metrics.episodes.values())
    assert summary == {'episodes': 2, 'step_events': events, 'stale': 0,
                       'rejected': 0, 'held': 0}, summary
    assert got['world'] and got['world'][0].markers, 'the late subscriber got no world markers'
    first = min((int(s.episode), int(s.tick)) for s in got['step'])
    assert first == (0, 0), f'the late subscriber missed the first tick: got from {first}'
    figures(f'start order "{order}": run == in-process twin; late subscriber got '
            f'{len(got["world"][0].markers)} world markers and {len(got["step"])} step events '
            f'from tick 0')


# -- the runner's fault handling without processes --------------------------------------------

class _FakeNode:
    def __init__(self, name, respawn, code=-9):
        from aj_bringup.procs import NodeSpec
        self.spec = NodeSpec(name, 'aj_agent', name, respawn=respawn)
        self.restarts, self.code, self.starts = 0, code, 0
        self.log_path = f'/nonexistent/{name}.log'

    def start(self):
        self.starts += 1

    def tail(self, lines=10):
        return ['last words']


class _FakeGroup:
    def __init__(self, *nodes):
        self.nodes = list(nodes)

    def dead(self):
        return [(n, n.code) for n in self.nodes]


@pytest.mark.parametrize('respawn', [False, True])
def test_a_dead_node_is_restarted_at_most_max_restarts_times(respawn):
    import io
    from aj_bringup.graph import MAX_RESTARTS, NodeDied, check_nodes
    node = _FakeNode('tactician', respawn)
    group, out = _FakeGroup(node), io.StringIO()
    for _ in range(MAX_RESTARTS if respawn else 0):
        check_nodes(group, out)
    assert node.starts == (MAX_RESTARTS if respawn else 0)
    with pytest.raises(NodeDied) as err:
        check_nodes(group, out)
    text = str(err.value)
    assert text.startswith("node 'tactician' exited with code -9 (killed by SIGKILL)")
    assert ('giving up' in text) == respawn and 'last words' in text
    if respawn:
        assert out.getvalue().count('restarting it') == MAX_RESTARTS


def test_respawn_never_restarts_the_env_or_the_recorder(tmp_path):
    import io
    from aj_bringup.graph import NodeDied, check_nodes, graph_nodes
    from aj_bringup.presets import RunSpec
    specs = graph_nodes(RunSpec(preset='shrl', episodes=1), 'p.yaml', str(tmp_path / 'bag'),
                        respawn=True)
    assert {s.name for s in specs if not s.respawn} == {'env', 'recorder'}
    group = _FakeGroup(_FakeNode('env', False, code=1), _FakeNode('root', True))
    with pytest.raises(NodeDied, match=r"node 'env' exited with code 1 \(--respawn never "
                                       r'restarts the env\)'):
        check_nodes(group, io.StringIO())


@pytest.mark.parametrize('text', ['0', '-1', 'soon', 'nan', '1e9'])
def test_a_bad_lockstep_timeout_override_is_a_one_line_error(text, monkeypatch):
    from aj_bringup.graph import LOCKSTEP_TIMEOUT_ENV, lockstep_timeout
    monkeypatch.setenv(LOCKSTEP_TIMEOUT_ENV, text)
    with pytest.raises(ValueError, match=rf"^{LOCKSTEP_TIMEOUT_ENV}: expected seconds in "
                                         rf"\[0.001, 1e6\], got '{text}'$"):
        lockstep_timeout()
    monkeypatch.setenv(LOCKSTEP_TIMEOUT_ENV, '0.25')
    assert lockstep_timeout() == 0.25
