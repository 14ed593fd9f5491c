"""Graph test: the agent nodes as real processes against the real env node (and judge nodes).

Each case starts ``install/aj_sim/lib/aj_sim/env`` and the actor's executables from
``install/aj_agent/lib/aj_agent/`` (plus ``install/aj_judge/lib/aj_judge/judge`` where a level
is judged) in namespace ``/aj``, with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a
``ROS_DOMAIN_ID`` of this run's own, for a few short lockstep episodes on a small world. It
checks that commands flow and every episode finishes, and that the episodes (steps, return,
collisions) are the ones the in-process batch runner gives for the same seed: the nodes drive
the same cores in the same order.

Needs a built, activated workspace (``make build``; ``. ros2_ws/activate.sh``); without it
every test fails and says what is missing.
"""

import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from aj_vocab.directions import DOWN

ROOT = Path(__file__).resolve().parents[4]
INSTALL = ROOT / 'ros2_ws' / 'install'
WORLD = ROOT / 'ros2_ws' / 'src' / 'aj_sim' / 'config' / 'worlds' / 'open_room.yaml'
EPISODES = 3
MAX_STEPS = 150
TIMEOUT = 90.0
EPISODE_LINE = re.compile(r'episode (\d+): (\d+) steps, return (-?[\d.e+-]+), collisions (\d+)')

EXECUTABLES = [INSTALL / 'aj_agent' / 'lib' / 'aj_agent' / name
               for name in ('random', 'flat', 'tactician', 'strategist', 'root')] + [
    INSTALL / 'aj_sim' / 'lib' / 'aj_sim' / 'env',
    INSTALL / 'aj_judge' / 'lib' / 'aj_judge' / 'judge']
# a missing executable or a workspace not activated fails these tests, never skips them (the
# root conftest's `built`)
pytestmark = pytest.mark.usefixtures('built')


CONSUMER = {'tactician': 'cmd', 'strategist': 'strategy', 'root': 'root_option'}
CASES = {
    'random': ('random', (), False),
    'flat': ('flat', (), False),
    'hrl': ('hrl', (), False),
    'shrl-battery': ('hrl', ('tactician', 'root'), True),
    # the strategist's value reaches the tactician through the strategist's judge node, and
    # the tactician's judge overrules some of the proposals whose updates it enters
    'end-value': ('hrl', ('tactician', 'strategist'), False),
}
#: Tactician parameters of a case, and the ones whose episodes its own must differ from (so
#: that the graph really applied them).
TACTICIAN = {'end-value': ({'end_value': 'strategist'}, {'end_value': 'none'})}
#: Seeds other than 4: one on which end_value changes the first episode already.
SEEDS = {'end-value': 7}
#: Judge parameters beyond the defaults, per judged level.
JUDGE = {'strategist': {'backup_action': DOWN}}


def batch_episodes(agent, judged, battery, seed, tactician=None):
    """(steps, return, collisions) per episode from the in-process protocol."""
    from aj_agent.configs import HierarchyConfig, TacticianConfig
    from aj_agent.hierarchy import FlatController, HierarchicalAgent, RandomController
    from aj_judge.judge import JudgeConfig
    from aj_judge.level import LevelJudge
    from aj_sim.config import SimConfig
    from aj_sim.env import UavEnv
    from aj_sim.world import load_world
    env = UavEnv(load_world(str(WORLD)), SimConfig(max_steps=MAX_STEPS, battery=battery))
    judges = {level: LevelJudge.for_level(level, JudgeConfig(), seed, **JUDGE.get(level, {}))
              for level in judged}
    controller = {'random': lambda: RandomController(seed=seed),
                  'flat': lambda: FlatController(seed=seed),
                  'hrl': lambda: HierarchicalAgent(
                      HierarchyConfig(tactician=TacticianConfig(**(tactician or {}))),
                      seed=seed, judges=judges, battery=battery)}[agent]()
    out = []
    for episode in range(EPISODES):
        obs, info = env.reset(seed=seed if episode == 0 else None)
        step, total, collisions = info['step'], 0.0, 0
        while not step.done:
            command, _ = controller.act(step.tick, step.episode, obs, step)
            obs, reward, _, _, info = env.step(command)
            step = info['step']
            total += reward
            collisions += step.collisions
        controller.end_episode(step.tick, step.episode, obs, step)
        out.append((step.tick, total, collisions))
    return out


def start_graph(tmp_path, agent, judged, battery, seed, domain, episodes=EPISODES,
                tactician=None):
    levels = ('root', 'strategist', 'tactician') if agent == 'hrl' else (agent,)
    common = {'use_sim_time': True, 'seed': seed}
    params = {'env': {'world': str(WORLD), 'episodes': episodes, 'mode': 'lockstep',
                      'seed': seed, 'max_steps': MAX_STEPS, 'battery': battery,
                      'start_subscribers': len(levels) + len(judged),
                      'lockstep_timeout': 20.0}}
    for level in levels:
        topic_level = 'tactician' if level in ('random', 'flat') else level
        params[level] = dict(common, judged=topic_level in judged)
        if agent == 'hrl':
            params[level]['battery'] = battery
    if tactician:
        params['tactician'].update(tactician)
    for level in judged:
        params[f'judge_{level}'] = dict(common, level=level, **JUDGE.get(level, {}))
    params_file = tmp_path / 'params.yaml'
    params_file.write_text(yaml.safe_dump(
        {f'/aj/{name}': {'ros__parameters': values} for name, values in params.items()}))
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=domain,
               PYTHONUNBUFFERED='1')
    base = ['--ros-args', '-r', '__ns:=/aj', '--params-file', str(params_file)]
    commands = {'env': [str(INSTALL / 'aj_sim' / 'lib' / 'aj_sim' / 'env')] + base}
    for level in levels:
        topic_level = 'tactician' if level in ('random', 'flat') else level
        remap = [] if topic_level in judged else [
            '-r', f'{topic_level}/proposed:={CONSUMER[topic_level]}']
        commands[level] = [str(INSTALL / 'aj_agent' / 'lib' / 'aj_agent' / level)] + base + remap
    for level in judged:
        commands[f'judge_{level}'] = (
            [str(INSTALL / 'aj_judge' / 'lib' / 'aj_judge' / 'judge')] + base
            + ['-r', f'__node:=judge_{level}', '-r', f'proposed:={level}/proposed',
               '-r', f'output:={CONSUMER[level]}', '-r', f'verdict:={level}/verdict'])
    procs = {}
    for name, cmd in commands.items():
        log = open(tmp_path / f'{name}.log', 'w')
        procs[name] = (subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                        start_new_session=True), log)
    return procs


def stop(procs):
    for proc, _ in procs.values():
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 5.0
    for proc, log in procs.values():
        try:
            proc.wait(max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def env_episodes(text):
    return [(int(m.group(2)), float(m.group(3)), int(m.group(4)))
            for m in EPISODE_LINE.finditer(text)]


@pytest.mark.parametrize('case', list(CASES))
def test_agent_nodes_run_episodes_like_the_batch_runner(tmp_path, case, ros_domain):
    agent, judged, battery = CASES[case]
    seed = SEEDS.get(case, 4)
    tactician, contrast = TACTICIAN.get(case, (None, None))
    procs = start_graph(tmp_path, agent, judged, battery, seed,
                        str(ros_domain), tactician=tactician)
    try:
        deadline = time.monotonic() + TIMEOUT
        text = ''
        while time.monotonic() < deadline:
            text = (tmp_path / 'env.log').read_text()
            if 'episodes done' in text:
                break
            dead = [n for n, (p, _) in procs.items() if p.poll() is not None]
            assert not dead, f'{dead} exited: ' + ' | '.join(
                (tmp_path / f'{n}.log').read_text()[-400:] for n in dead)
            time.sleep(0.2)
    finally:
        stop(procs)
    logs = {name: (tmp_path / f'{name}.log').read_text() for name in procs}
    assert 'episodes done' in text, f'the env did not finish: {logs}'
    assert ' 0 stale dropped, 0 rejected, 0 ticks held' in text, text  # every command in time
    graph = env_episodes(text)
    assert len(graph) == EPISODES and all(steps > 0 for steps, _, _ in graph)
    batch = batch_episodes(agent, judged, battery, seed, tactician)
    assert [(s, pytest.approx(r), c) for s, r, c in graph] == batch
    if contrast:  # the setting changes these episodes, so the graph applied it
        assert batch != batch_episodes(agent, judged, battery, seed, contrast)
    for name, log in logs.items():
        assert 'Traceback' not in log, f'{name}: {log[-2000:]}'


@pytest.mark.parametrize('signame', ['SIGINT', 'SIGTERM'])
def test_every_node_exits_cleanly_on_a_signal_mid_run(tmp_path, signame, ros_domain):
    """A stop signal while the messages flow (env, three learners, two judges; the agents on
    the EventsExecutor, the judges on the single-threaded one): every process exits with 0 and
    no traceback (rclpy's take_message used to fail now and then when a signal shut the
    context down under the executor)."""
    procs = start_graph(tmp_path, 'hrl', ('tactician', 'root'), True, 5,
                        str(ros_domain), episodes=0)
    try:
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline and len(env_episodes(
                (tmp_path / 'env.log').read_text())) < 1:
            dead = [n for n, (p, _) in procs.items() if p.poll() is not None]
            assert not dead, f'{dead} exited: ' + ' | '.join(
                (tmp_path / f'{n}.log').read_text()[-400:] for n in dead)
            time.sleep(0.1)
        assert env_episodes((tmp_path / 'env.log').read_text()), 'no episode finished'
        for proc, _ in procs.values():
            proc.send_signal(getattr(signal, signame))
        codes = {}
        for name, (proc, _) in procs.items():
            try:
                codes[name] = proc.wait(10.0)
            except subprocess.TimeoutExpired:
                codes[name] = 'still running 10 s after the signal'
    finally:
        stop(procs)
    logs = {name: (tmp_path / f'{name}.log').read_text() for name in procs}
    assert codes == {name: 0 for name in procs}, {n: logs[n][-1500:] for n in procs
                                                   if codes[n] != 0}
    for name, log in logs.items():
        assert 'Traceback' not in log, f'{name}: {log[-2000:]}'


@pytest.mark.parametrize('node, args, message', [
    ('flat', ['-p', 'alpha:=2.0'], "parameter 'alpha': must be in [0, 1], got 2.0"),
    ('flat', ['-p', 'alpha:=-0.5'], "parameter 'alpha': must be in [0, 1], got -0.5"),
    ('tactician', ['-p', 'range_thresholds:=[2.0, 0.5]'], 'must increase strictly'),
    ('tactician', ['-p', 'step_cap:=1.5'], "parameter 'step_cap': expected an integer"),
    ('tactician', ['-p', 'bounce_penalty:=5.0'],
     "parameter 'bounce_penalty': must be in [-1e+06, 0], got 5.0"),
    ('root', ['-p', 'mode:=fast'], "parameter 'mode': must be one of lockstep, realtime"),
    ('strategist', ['-p', 'seed:=-1'], "parameter 'seed': must be in [0, 2147483647]"),
])
def test_bad_parameter_is_one_error_line_and_exit_2(node, args, message, ros_domain):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(ros_domain))
    result = subprocess.run([str(INSTALL / 'aj_agent' / 'lib' / 'aj_agent' / node),
                             '--ros-args'] + args, env=env, capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 2
    errors = [line for line in (result.stdout + result.stderr).splitlines()
              if line.startswith('error:')]
    assert len(errors) == 1 and errors[0].startswith(f'error: {node}: parameter ') and \
        message in errors[0], result.stderr
