"""Issue 18: the shipped Foxglove layout names only topics and fields a recorded run has.

The layout (aj_bringup/config/foxglove/aj_layout.json) is walked for every string that starts
with '/': topic names (the 3D panel's topic keys, RawMessages' topicPath) and message paths
('/aj/velocity.twist.linear.x', a topic then a field path). A short real graph run is
recorded; every topic must be in its bag with messages, and every field path must resolve on a
message of that topic as the bag decodes it. The bag also holds /tf (map -> base_link at every
odom pose), which the 3D panel needs for the base_link range beams.
"""

import json
from pathlib import Path

import pytest

from graphkit import aj

ROOT = Path(__file__).resolve().parents[1]
#: The env's volatile topics, each published with every odom message (aj_sim.ros.env_node).
VOLATILE = ('/aj/scan', '/aj/velocity', '/aj/battery', '/aj/recharge', '/tf', '/clock')
LAYOUT = ROOT / 'ros2_ws' / 'src' / 'aj_bringup' / 'config' / 'foxglove' / 'aj_layout.json'
INSTALLED = (ROOT / 'ros2_ws' / 'install' / 'aj_bringup' / 'share' / 'aj_bringup' / 'config'
             / 'foxglove' / 'aj_layout.json')


def layout_paths(node) -> set:
    """Every string of a JSON value (dict keys included) that starts with '/'."""
    found = set()
    if isinstance(node, dict):
        for key, value in node.items():
            found |= layout_paths(key) | layout_paths(value)
    elif isinstance(node, list):
        for value in node:
            found |= layout_paths(value)
    elif isinstance(node, str) and node.startswith('/'):
        found.add(node)
    return found


def split_path(path: str) -> tuple:
    """('/aj/odom', ('pose', 'pose', 'position', 'x')) from a message path (topic names have no
    dots, so the first dot ends the topic)."""
    topic, _, fields = path.partition('.')
    return topic, tuple(fields.split('.')) if fields else ()


def load_layout() -> dict:
    with open(LAYOUT) as f:
        return json.load(f)


def test_layout_is_a_foxglove_layout():
    layout = load_layout()
    panels = layout['configById']
    kinds = {name.split('!')[0] for name in panels}
    assert {'3D', 'Plot', 'RawMessages'} <= kinds
    assert all('!' in name for name in panels)

    def leaves(tree):  # every panel id the layout tree places
        if isinstance(tree, str):
            return [tree]
        assert tree['direction'] in ('row', 'column')
        return leaves(tree['first']) + leaves(tree['second'])

    placed = leaves(layout['layout'])
    assert sorted(placed) == sorted(panels), 'each panel placed exactly once'
    scene = next(c for n, c in panels.items() if n.startswith('3D!'))
    assert scene['followTf'] == 'map'
    assert {'/aj/world', '/aj/odom', '/aj/scan'} <= set(scene['topics'])
    assert INSTALLED.exists(), 'not installed: rebuild aj_bringup (scripts/bootstrap.sh)'


@pytest.mark.graph
def test_every_layout_topic_is_in_a_recorded_run(tmp_path, ros_domain):
    from aj_bag.bag import bag_info, read_bag

    wanted = {}
    for path in layout_paths(load_layout()):
        topic, fields = split_path(path)
        wanted.setdefault(topic, set()).add(fields)
    assert {'/aj/world', '/aj/odom', '/aj/scan', '/aj/velocity', '/aj/battery',
            '/aj/tactician/verdict'} <= set(wanted)

    run = aj('run', 'shrl', '--episodes', '1', '--max-steps', '50', '--seed', '3',
             '--out', tmp_path / 'run', timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    bag = tmp_path / 'run' / 'bag'
    topics = bag_info(bag).topics
    missing = sorted(t for t in wanted if t not in topics or topics[t].count == 0)
    assert not missing, f'layout topics not in the bag: {missing} (bag has {sorted(topics)})'
    # The env publishes its volatile topics with each odom (transient local: the recorder gets
    # its history however late it matched), and waits for its known readers before tick 0:
    # so the bag holds every one of them, from the first tick on.
    counts = {t: topics[t].count if t in topics else 0 for t in VOLATILE}
    assert counts == dict.fromkeys(VOLATILE, topics['/aj/odom'].count), counts

    first = {}
    for msg in read_bag(bag, topics=wanted):
        first.setdefault(msg.topic, msg.message)
        if len(first) == len(wanted):
            break
    for topic, paths in wanted.items():
        for fields in paths:
            value = first[topic]
            for name in fields:
                assert hasattr(value, name), f'{topic}: no field {".".join(fields)}'
                value = getattr(value, name)

    # The 3D panel places the base_link beams in map through /tf: the env's pose, one
    # transform map -> base_link per odom message, at the same stamp and position.
    assert '/tf' in topics and topics['/tf'].count > 0, sorted(topics)
    poses, transforms = {}, {}
    for msg in read_bag(bag, topics={'/tf', '/aj/odom'}):
        if msg.topic == '/aj/odom':
            stamp = msg.message.header.stamp
            p = msg.message.pose.pose.position
            poses.setdefault((stamp.sec, stamp.nanosec), []).append((p.x, p.y))
        else:
            for t in msg.message.transforms:
                assert (t.header.frame_id, t.child_frame_id) == ('map', 'base_link')
                assert (t.transform.rotation.w, t.transform.translation.z) == (1.0, 0.0)
                transforms.setdefault((t.header.stamp.sec, t.header.stamp.nanosec), []).append(
                    (t.transform.translation.x, t.transform.translation.y))
    assert transforms.keys() == poses.keys()
    for stamp, positions in transforms.items():
        assert sorted(positions) == sorted(poses[stamp]), stamp
