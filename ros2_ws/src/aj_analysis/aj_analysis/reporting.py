"""`aj report PATH`: tables and figures of a bag, a run folder or an experiment folder.

A bag is first turned into a run folder by feeding its step events and verdicts to the same
`RunMetrics` that the runners use, so `aj report BAG` gives the numbers the run itself counted.
"""

import json
import os
import sys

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
    """The map of the env's `world` markers (aj_sim.convert.world_markers) as run.json's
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
    notes = setting_notes() + experiment_settings(exp_dir)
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


def experiment_settings(exp_dir: str) -> str:
    """The world, agent and physics settings an experiment ran with, when not the defaults (its
    experiment.json), as lines for the differences section."""
    try:
        with open(os.path.join(exp_dir, 'experiment.json')) as f:
            meta = json.load(f)
    except (OSError, ValueError):
        return ''
    lines = []
    if meta.get('world'):
        lines.append(f'- **World of this experiment:** `{os.path.basename(meta["world"])}` '
                     f'(not the default building).')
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


def setting_notes() -> str:
    """How our setting differs from the paper's (for the REPORT.md section on it)."""
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.join(here, 'setting_notes.md')
    with open(path) as f:
        return f.read()


def report_path(path: str, out: str | None = None, stream=None) -> int:
    """Dispatch `aj report PATH` on what PATH is."""
    stream = sys.stdout if stream is None else stream
    from aj_analysis.sweep_report import is_sweep, write_sweep_report
    if is_sweep(path):
        paths = write_sweep_report(path, out)
    elif is_bag(path):
        paths = report_bag(path, out, stream)
    elif is_run_folder(path):
        paths = report_run(path, out, stream)
    elif is_experiment(path):
        paths = report_experiment(path, stream=stream, out=out)
    else:
        raise ValueError(f'{path}: not a bag (metadata.yaml / .mcap), a run folder '
                         f'(episodes.csv), an experiment folder (experiment.json) or a sweep '
                         f'folder (sweep.json)')
    for p in paths:
        stream.write(f'wrote {p}\n')
    return 0
