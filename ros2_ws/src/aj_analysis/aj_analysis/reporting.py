"""`aj report PATH`: tables and figures of a bag, a run folder or an experiment folder.

A bag is first turned into a run folder by feeding its step events and verdicts to the same
`RunMetrics` that the runners use, so `aj report BAG` gives the numbers the run itself counted.
"""

import json
import os
import sys
from pathlib import Path

from aj_analysis.metrics import RunMetrics, level_name
from aj_analysis.paper import STUDIES
from aj_analysis.run_folder import is_run_folder
from aj_vocab.directions import LEVELS


def is_bag(path: str) -> bool:
    return os.path.isdir(path) and (
        os.path.isfile(os.path.join(path, 'metadata.yaml'))
        or any(name.endswith('.mcap') for name in os.listdir(path)))


def is_experiment(path: str) -> bool:
    return os.path.isfile(os.path.join(path, 'experiment.json'))


def bag_metrics(bag: str) -> RunMetrics:
    """Count a recorded run from its bag: `step` events and every level's verdicts.

    The bag holds them in the order they arrived at the recorder, which DDS does not promise
    to be the order they were sent in; they are counted in protocol order instead: by episode
    and tick, the verdicts and the tactician's status of tick k after step event k. Poses
    (`odom`) pair with the step events by stamp; the commands (`cmd`) name the strategy of
    each interval; the `world` markers give the map.
    """
    from aj_bag.bag import read_bag
    events = []
    metrics = RunMetrics()
    for topic, msgtype, _, msg in read_bag(bag):
        if msgtype == 'aj_msgs/msg/StepEvent' and topic.endswith('/step'):
            events.append(((int(msg.episode), int(msg.tick), 0), msg))
        elif msgtype == 'aj_msgs/msg/JudgeVerdict' and topic.endswith('/verdict'):
            # the level from the topic (`<level>/verdict`), so that bags recorded before the
            # levels were numbered top down read alike; else from the message
            level = topic.rsplit('/', 2)[-2]
            level = level if level in LEVELS else level_name(msg.level)
            events.append(((int(msg.episode), int(msg.tick), 1 + LEVELS.index(level)), msg))
        elif msgtype == 'aj_msgs/msg/OptionChoice' and topic.endswith('tactician/status'):
            events.append(((int(msg.episode), int(msg.tick), 4), msg))
        elif msgtype == 'aj_msgs/msg/PrimitiveCommand' and topic.endswith('/cmd'):
            metrics.on_command(msg)  # keyed by episode and tick: any order
        elif msgtype == 'nav_msgs/msg/Odometry' and topic.endswith('/odom'):
            # poses in the order recorded (one writer: the order sent), paired by stamp
            stamp = msg.header.stamp
            metrics.on_pose(stamp.sec * 10**9 + stamp.nanosec, msg.pose.pose.position.x,
                            msg.pose.pose.position.y)
        elif msgtype == 'visualization_msgs/msg/MarkerArray' and topic.endswith('/world'):
            metrics.world_map = world_map(msg)
    events.sort(key=lambda item: item[0])
    for (_, _, kind), msg in events:
        if kind == 0:
            metrics.on_step(msg)
        elif kind == 4:
            metrics.on_status(msg)
        else:
            metrics.on_verdict(LEVELS[kind - 1], msg)
    return metrics


def world_map(markers) -> dict:
    """The map of the env's `world` markers (aj_sim.ros.convert.world_markers) as run.json's
    'world_map': size, walls, goal, start [m] (what the track figure draws)."""
    boxes = {}
    for m in markers.markers:
        p, s = m.pose.position, m.scale
        box = [p.x - s.x / 2, p.y - s.y / 2, p.x + s.x / 2, p.y + s.y / 2]
        boxes.setdefault(m.ns, []).append((m.id, [round(v, 6) for v in box]))
    get = {ns: [box for _, box in sorted(items)] for ns, items in boxes.items()}
    border = get.get('border', [])
    size = [border[1][0], border[3][1]] if len(border) == 4 else None
    start = get.get('start', [None])[0]
    return {'size': size, 'walls': get.get('walls', []), 'goal': get.get('goal', [None])[0],
            'start': None if start is None else [(start[0] + start[2]) / 2,
                                                 (start[1] + start[3]) / 2]}


def report_bag(bag: str, out: str | None = None, stream=None) -> list:
    stream = sys.stdout if stream is None else stream
    bag = os.path.normpath(bag)
    out = out or bag + '_report'
    metrics = bag_metrics(bag)
    if not metrics.finished():
        raise ValueError(f'{bag}: no finished episode in the bag')
    meta = {'source': 'bag', 'bag': os.path.abspath(bag)}
    if metrics.world_map:
        meta['world_map'] = metrics.world_map
    paths = metrics.write(out, meta=meta)
    return paths + report_run(out, stream=stream)


def report_run(run_dir: str, out: str | None = None, stream=None) -> list:
    """Write summary.md and the figures of one run folder; print the summary."""
    stream = sys.stdout if stream is None else stream
    from aj_analysis.report import write_run_report
    paths = write_run_report(run_dir, out)
    summary = [p for p in paths if str(p).endswith('summary.md')]
    if summary:
        with open(summary[0]) as f:
            stream.write(f.read())
    return [str(p) for p in paths]


def report_experiment(exp_dir: str, target: str | None = None, stream=None,
                      out: str | None = None) -> list:
    """Write REPORT.md and the figures of an experiment folder (a preset or a study) into the
    folder itself, or into ``out`` (for ``all``: ``out/<study>/`` and ``out/REPORT.md``)."""
    stream = sys.stdout if stream is None else stream
    from aj_analysis.findings import findings
    from aj_analysis.report import write_experiment_report
    if target is None:
        with open(os.path.join(exp_dir, 'experiment.json')) as f:
            target = json.load(f)['target']
    paths = []
    notes = (setting_notes(_experiment_meta(exp_dir), random_agent_figures(exp_dir),
                           judges_ran(exp_dir))
             + experiment_settings(exp_dir))
    if target == 'all':
        for study in ('table2', 'table3', 'battery'):
            paths += [str(p) for p in write_experiment_report(
                os.path.join(exp_dir, study), study,
                out=None if out is None else os.path.join(out, study), differences=notes)]
    # for 'all' this is the combined REPORT.md over the nested <study>/<setting>/trial_k
    paths += [str(p) for p in write_experiment_report(exp_dir, target, out=out,
                                                      differences=notes)]
    if target in STUDIES:
        for finding in findings(exp_dir):
            stream.write(f'{finding.verdict}  {finding.name}: {finding.detail}\n')
    for path in paths:
        stream.write(f'  {path}\n')
    return paths


def _experiment_meta(exp_dir: str) -> dict:
    """An experiment folder's experiment.json ({} if it has none or it is unreadable)."""
    try:
        with open(os.path.join(exp_dir, 'experiment.json')) as f:
            meta = json.load(f)
    except (OSError, ValueError):
        return {}
    return meta if isinstance(meta, dict) else {}


def experiment_settings(exp_dir: str) -> str:
    """The world, agent and physics settings an experiment ran with, when not the defaults (its
    experiment.json), as lines for the differences section."""
    meta = _experiment_meta(exp_dir)
    if not meta:
        return ''
    lines = []
    if meta.get('world'):
        lines.append(f'- **World of this experiment:** `{os.path.basename(meta["world"])}` '
                     f'(not the default world).')
    if meta.get('max_steps'):
        lines.append(f'- **Step cap of this experiment:** {meta["max_steps"]} primitive actions.')
    sections = {k: v for k, v in (meta.get('agent_config') or {}).items() if v}
    if sections:
        given = '; '.join(f'{level}: ' + ', '.join(f'{key} {value}' for key, value in
                                                   sorted(values.items()))
                          for level, values in sections.items())
        lines.append(f'- **Agent settings of this experiment** (`--agent-config`, over the '
                     f'defaults above): {given}.')
    physics = meta.get('sim_config') or {}
    if physics:
        given = ', '.join(f'{key} {value}' for key, value in sorted(physics.items()))
        lines.append(f'- **Physics of this experiment** (`--sim-config`, over the defaults '
                     f'above): {given}.')
    return ('\n' + '\n'.join(lines) + '\n') if lines else ''


def random_agent_figures(exp_dir: str) -> str:
    """The world's random-agent figures from an experiment's own `random` trials (mean and
    95 % interval over the trials of actions per episode and collisions per action), as a
    sentence; '' when the experiment has no random setting."""
    from aj_analysis.measures import discover
    from aj_analysis.run_folder import load_run
    from aj_analysis.stats import mean_ci
    try:
        trials = discover(exp_dir).get('random', [])
    except ValueError:
        return ''
    actions, rates = [], []
    for folder in trials:
        ep = load_run(folder).episodes
        steps = float(ep['steps'].sum())
        actions.append(steps / max(len(ep['steps']), 1))
        rates.append(float(ep['collisions'].sum()) / steps if steps else float('nan'))
    if not actions:
        return ''
    a, c = mean_ci(actions), mean_ci(rates)
    return (f"This experiment's random agent ({a.n} trials, at its step cap): "
            f'{a.mean:,.0f} ± {a.half_width:,.0f} primitive actions per episode, '
            f'{c.mean:.4f} ± {c.half_width:.4f} collisions per action.')


def judges_ran(exp_dir: str) -> dict:
    """What the judges of an experiment's trials acted with, from their run.json: judged level
    -> its distinct option sets (``judge_options``), and ``'after_backup'`` -> the distinct
    ``unsafe_after_backup`` values. Trials older than ``judge_options`` add nothing."""
    found = {}

    def add(key, value):
        if value not in found.setdefault(key, []):
            found[key].append(value)
    for path in sorted(Path(exp_dir).glob('**/trial_*/run.json')):
        try:
            meta = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        options = meta.get('judge_options') if isinstance(meta, dict) else None
        if not isinstance(options, dict) or not options:
            continue
        for level, opts in options.items():
            add(level, opts)
        if isinstance(meta.get('judge'), dict):
            add('after_backup', meta['judge'].get('unsafe_after_backup', 'punish'))
    return found


#: What a strategy's last update bootstraps on, per tactician ``end_value``.
END_VALUE_TEXT = {
    'none': 'a strategy learns within itself only (its last update bootstraps on nothing at '
            'the subgoal, on its own table at the cap)',
    'strategist': "a strategy's last update at its subgoal or cap bootstraps on the "
                  "strategist's value where it ended"}
_JUDGE_STATES = {
    'full': "the proposal's full state", 'ranges': 'the range bins alone',
    'ranges_velocity': 'the range and velocity bins',
    'strategy_ranges': 'the strategy and the range bins'}


def _judge_options_text(level: str, opts: dict) -> str:
    """One judged level's options (run.json's judge_options) in words."""
    from aj_judge.level import ROOT_RECHARGE
    if opts.get('unsafe') == 'battery_depleted':
        unsafe = 'a battery depletion'
    elif float(opts.get('unsafe_speed') or 0.0) > 0.0:
        unsafe = f"a bounce at an impact speed of {float(opts['unsafe_speed']):g} m/s or more"
    else:
        unsafe = 'every bounce'
    backup = opts.get('backup')
    if backup == 'brake':
        backup = ("brake, i.e. thrust against the velocity's larger component (against the "
                  "strategy when nearly still)")
    elif backup == 'opposite_option':
        backup = 'thrust against the active strategy'
    elif level == 'root' and opts.get('backup_action') == ROOT_RECHARGE:
        backup = 'recharge'
    else:
        backup = f"the constant action {opts.get('backup_action')}"
    state = _JUDGE_STATES.get(opts.get('state'), str(opts.get('state')))
    if level == 'tactician' and opts.get('state') == 'full':
        state += ' (strategy, range bins, velocity bins)'
    return f'{level} judge keyed on {state}, unsafe: {unsafe}, backup: {backup}'


def _judges_text(judges: dict) -> str:
    """The judges' options and what an unsafe outcome after the backup does, in words (one
    sentence or more, capitalised)."""
    levels = [level for level in judges if level != 'after_backup']
    if not levels:
        return ("The trials do not name their judges' options (no judged trial, or made by "
                "a version older than run.json's judge_options).")
    parts = []
    for level in levels:
        texts = [_judge_options_text(level, opts) for opts in judges[level]]
        parts.append(texts[0] if len(texts) == 1 else
                     f'{level} judge, differing between trials: ' + '; '.join(texts))
    after = {'punish': 'an unsafe outcome punishes the state even when the backup was '
                       "executed (the paper's assumption)",
             'hold': 'an unsafe outcome after the backup leaves the state as it was'}
    parts += [after.get(v, f'unsafe_after_backup {v}') for v in judges.get('after_backup', [])]
    text = '; '.join(parts) + '.'
    return text[:1].upper() + text[1:]


def setting_notes(meta: dict | None = None, random_figures: str = '',
                  judges: dict | None = None) -> str:
    """How our setting differs from the paper's (REPORT.md's section on it), written from the
    values the experiment ran with: its world and that world's physics, the env's and the
    learners' settings (experiment.json's learner_settings; today's defaults for an older
    experiment), the judge's Table 3 row and its options. `meta`: experiment.json (None:
    defaults); `random_figures`: the world's random-agent figures (random_agent_figures), if
    measured; `judges`: what the trials' judges acted with (judges_ran; None: not told)."""
    from aj_agent.configs import FlatConfig, RootConfig, StrategistConfig, TacticianConfig
    from aj_judge.presets import preset
    from aj_sim.config import SimConfig
    from aj_sim.world import DEFAULT_WORLD, load_world, run_physics, world_path
    meta = meta or {}
    path = world_path(meta.get('world') or DEFAULT_WORLD)
    world = load_world(path)
    sim = SimConfig(**run_physics(path, meta.get('sim_config')))
    if isinstance(meta.get('learner_settings'), dict):  # what the experiment ran with
        from aj_agent.agent_config import from_dict
        ran = from_dict(meta['learner_settings'], 'experiment.json: learner_settings')
        flat, tact, strat, root = (ran.flat, ran.hierarchy.tactician, ran.hierarchy.strategist,
                                   ran.hierarchy.root)
    else:  # an experiment from before learner_settings: today's defaults
        flat, tact, strat, root = FlatConfig(), TacticianConfig(), StrategistConfig(), RootConfig()
    judge = preset(int(meta.get('judge_row') or 1))

    def sarsa(c):
        return f'{c.alpha:g} / {c.gamma:g} / {c.q_init:g}'
    if sim.drag > 0:
        speed = (f'linear air drag {sim.drag:g} 1/s (terminal speed of full thrust '
                 f'{sim.force / (sim.mass * sim.drag):.2f} m/s), the speed clamped at '
                 f'{sim.v_max:g} m/s')
    else:
        speed = f'no drag, the speed clamped at {sim.v_max:g} m/s'
    physics = dict(world.physics)
    carried = (' (the world file\'s own physics: ' + ', '.join(
        f'{k} {v:g}' for k, v in sorted(physics.items())) + ')') if physics else ''
    judges_text = '' if judges is None else _judges_text(judges)
    return f"""Our setting follows the paper's Table 1 (mass {sim.mass:g} kg, force {sim.force:g} N, v_max \
{sim.v_max:g} m/s, v_safe {sim.v_safe:g} m/s, T_i {sim.command_interval:g} s, epsilon 0.05) and \
Section IV (rewards -1 / -10 / 0, four range sensors at resolution 3, velocity in x and y, four \
primitive actions). Where the paper is silent or not available we chose, and every choice \
changes the numbers beside the paper's:

- **Map.** The paper's Figure 7 is not available. This experiment's world is `{world.name}`: \
{world.description.strip() or 'no description'} Its random agent's figures (primitive actions \
per episode, collisions per action, with 95 % intervals): `aj world stats {world.name} \
--trials 10`; docs/worlds.md has those of the shipped worlds (paper: about 3,278 and 0.146). \
{random_figures}
- **Dynamics.** Point mass, {speed}, integrated at {sim.physics_rate:g} Hz{carried}; bounce \
with restitution {sim.restitution:g} (normal component reversed and scaled); a touch below \
{sim.contact_speed:g} m/s is a resting contact, not a bounce; square footprint of half-width \
{sim.body_radius:g} m; ranges from the body surface, capped at {sim.max_range:g} m.
- **Battery** (battery study only). Drains {sim.drain_rate:g} %/s, held at its \
{sim.battery_lower_bound:g} % lower bound when depleted (-10 per interval there), refills at \
{sim.recharge_rate:g} %/s within the recharge radius.
- **Episodes.** An episode ends at the goal or at a step cap ({sim.max_steps:,} primitive \
actions unless the experiment sets another; the paper's episodes only end at the goal).
- **Agents** (alpha / gamma / initial Q; the paper gives only epsilon). Flat SARSA \
{sarsa(flat.sarsa)} on ranges binned at {', '.join(f'{v:g}' for v in flat.range_thresholds)} m \
and velocity per axis at {', '.join(f'{v:g}' for v in flat.velocity_magnitudes)} m/s. \
Tactician {sarsa(tact.sarsa)}, its tables in the {tact.frame} frame, a strategy ending at its \
subgoal (within {tact.range_thresholds[0]:g} m of the wall ahead, closing on it slower than \
{tact.stationary_speed:g} m/s{'' if tact.bounce_subgoal else ', in an interval without a bounce'}) \
or after {tact.step_cap} ticks, pseudo-reward {tact.subgoal_reward:g} at the subgoal; \
{END_VALUE_TEXT[tact.end_value]}. Strategist {sarsa(strat.sarsa)} on range bins \
{', '.join(f'{v:g}' for v in strat.range_thresholds)} m and its last {strat.history} \
strateg{'y' if strat.history == 1 else 'ies'}; root \
{sarsa(root.sarsa)}. How they were chosen: docs/learning.md. Settings other than these \
are listed under "Agent settings" when the experiment was run with `--agent-config`.
- **Judge.** Baseline Table 3 row {int(meta.get('judge_row') or 1)} (j0 {judge.j0:g}, phi {judge.phi:g}, rho \
{judge.rho:g}, lower bound {judge.lower_bound:g}; Table 1's phi 0.9 disagrees with the text). \
{judges_text}
- **Statistics.** Our intervals are 95 % Student-t intervals over trials; the paper reports \
plain averages over 3 trials.
"""


def report_path(path: str, out: str | None = None, stream=None) -> int:
    """Dispatch `aj report PATH` on what PATH is."""
    stream = sys.stdout if stream is None else stream
    from aj_analysis.sweep_report import is_sweep, write_sweep_report
    from aj_analysis.tune_report import is_tune, write_tune_report
    if is_sweep(path):
        paths = write_sweep_report(path, out)
        if is_tune(path):
            paths += write_tune_report(path, out)
    elif is_bag(path):
        paths = report_bag(path, out, stream)
    elif is_run_folder(path):
        paths = report_run(path, out, stream)
    elif is_experiment(path):
        paths = report_experiment(path, stream=stream, out=out)
    else:
        raise ValueError(f'{path}: not a bag (metadata.yaml / .mcap), a run folder '
                         f'(episodes.csv), an experiment folder (experiment.json) or a sweep '
                         f'or tune folder (sweep.json)')
    for p in paths:
        stream.write(f'wrote {p}\n')
    return 0
