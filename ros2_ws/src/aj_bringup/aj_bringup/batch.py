"""The in-process runner: the env core and the same agent and judge classes as the nodes, no DDS.

`run_batch(spec)` plays `spec.episodes` episodes and returns the run's `RunMetrics`. It drives
the components in the order of the graph's tick protocol (docs/ARCHITECTURE.md; the protocol
itself is `aj_agent.tick`, composed by `aj_agent.hierarchy`), each component with its own generator
`component_rng(spec.seed, name)`, so a lockstep graph run of the same spec gives the same
episodes, step for step.
"""

import time

from aj_analysis.metrics import RunMetrics, stamp_ns
from aj_bringup.presets import RunSpec


def make_env(spec: RunSpec):
    """The env core of a run: the spec's world and SimConfig (`RunSpec.sim`)."""
    from aj_sim.env import UavEnv
    from aj_sim.world import load_world
    config = spec.sim
    return UavEnv(load_world(spec.world_path, body_radius=config.body_radius), config)


def make_judges(spec: RunSpec) -> dict:
    """One LevelJudge per judged level (RunSpec.level_judge), each with generator
    'judge/<level>' of the seed."""
    return {level: spec.level_judge(level, spec.seed, frozen=spec.freeze)
            for level in spec.judged_levels}


def check_tables(spec: RunSpec) -> None:
    """With spec.tables: load every file once into a scratch controller, so a table that its
    core refuses (another preset, shape or discretiser) is one ValueError naming the file
    before any node or trial starts. Nothing without tables."""
    if spec.tables is not None:
        make_controller(spec)


def make_controller(spec: RunSpec):
    """The actor of a preset, with the act(tick, episode, obs, step) interface; with
    spec.tables it starts from that folder's tables (aj_bringup.tables.load_into)."""
    from aj_agent import hierarchy
    if spec.agent == 'random':
        return hierarchy.RandomController(seed=spec.seed)
    settings = spec.agent_settings
    if spec.agent == 'flat':
        controller = hierarchy.FlatController(settings.flat, seed=spec.seed)
    else:
        controller = hierarchy.HierarchicalAgent(settings.hierarchy, seed=spec.seed,
                                                 judges=make_judges(spec),
                                                 battery=spec.battery_on)
    if spec.tables is not None:
        from aj_bringup.tables import load_into
        load_into(controller, spec)
    return controller


def run_batch(spec: RunSpec, progress=None, controller=None) -> RunMetrics:
    """Run `spec` in-process; `progress(row)` is called after each episode. `controller`: the
    actor to run (from `make_controller(spec)`, so the caller keeps what it learnt); None:
    a new one."""
    spec.validate()
    env = make_env(spec)
    controller = make_controller(spec) if controller is None else controller
    metrics = RunMetrics(v_safe=env.config.v_safe)
    for episode in range(spec.episodes):
        obs, info = env.reset(seed=spec.seed if episode == 0 else None)
        step = info['step']
        while True:
            metrics.on_pose(stamp_ns(step), *env.position)  # the graph's odom, before step
            metrics.on_step(step)
            if step.done:
                controller.end_episode(step.tick, step.episode, obs, step)
                _strategy_end(metrics, controller)
                break
            command, verdicts = controller.act(step.tick, step.episode, obs, step)
            _strategy_end(metrics, controller)
            if controller.last_proposal is not None:  # the graph's cmd: its strategy
                metrics.on_command(controller.last_proposal)
            for verdict in verdicts:
                metrics.on_verdict(verdict.level, verdict)
            obs, _, _, _, info = env.step(command)
            step = info['step']
        if progress is not None:
            progress(metrics.episodes[step.episode])
    return metrics


def _strategy_end(metrics: RunMetrics, controller) -> None:
    """The hierarchy's termination of this tick (its `tactician/status`), if any."""
    termination = getattr(controller, 'last_termination', None)
    if termination is not None:
        metrics.on_status(termination)


def timed_batch(spec: RunSpec, controller=None):
    """Run `spec` (with `controller` as in run_batch) and return (metrics, primitive steps,
    wall seconds)."""
    start = time.perf_counter()
    metrics = run_batch(spec, controller=controller)
    seconds = time.perf_counter() - start
    return metrics, sum(row.steps for row in metrics.finished()), seconds
