"""World files: the shipped worlds load; every kind of malformed world is refused with a message
'<file>: <key>: <problem>'."""

import copy

import pytest
import yaml

from aj_sim.world import World, WorldError, load_world, world_path

GOOD = {
    'name': 'good', 'size': [10.0, 10.0],
    'walls': [[5.0, 0.0, 5.2, 4.0], [5.0, 6.0, 5.2, 10.0]],   # a 2 m door at y 4..6
    'start': [2.0, 8.0], 'goal': [7.5, 0.5, 9.5, 2.5],
    'recharge': {'position': [3.0, 3.0], 'radius': 0.5},
}


def write(tmp_path, data, name='w.yaml'):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def changed(**changes):
    d = copy.deepcopy(GOOD)
    for key, value in changes.items():
        if value is KeyError:
            del d[key]
        else:
            d[key] = value
    return d


def refused(tmp_path, data, key, problem):
    path = write(tmp_path, data)
    with pytest.raises(WorldError) as err:
        load_world(path)
    msg = str(err.value)
    assert msg.startswith(f'{path}: {key}: '), msg
    assert problem in msg, msg
    assert isinstance(err.value, ValueError)
    return msg


@pytest.mark.parametrize('name', ['building', 'open_room', 'calibrated'])
def test_shipped_worlds_load(name):
    world = load_world(name)
    assert world.name == name
    assert world.size[0] > 0 and world.in_goal(*world.goal[:2])
    assert world_path(name).is_file()


def test_building_is_the_paper_task():
    w = load_world('building')
    assert w.size == (25.0, 25.0)
    assert w.start[0] < 12.5 < w.start[1]                 # upper left
    assert w.goal[0] > 12.5 and w.goal[3] < 12.5          # lower right
    assert len(w.walls) >= 10


def test_good_world_round_trips(tmp_path):
    w = load_world(write(tmp_path, GOOD))
    assert World.from_dict(w.to_dict()) == World.from_dict(GOOD)
    assert w.walls[0] == (5.0, 0.0, 5.2, 4.0) and w.recharge_radius == 0.5


@pytest.mark.parametrize('key', ['name', 'size', 'walls', 'start', 'goal', 'recharge'])
def test_missing_key(tmp_path, key):
    refused(tmp_path, changed(**{key: KeyError}), key, 'missing key')


def test_missing_recharge_radius(tmp_path):
    refused(tmp_path, changed(recharge={'position': [3.0, 3.0]}), 'recharge.radius',
            'missing key')


def test_unknown_key(tmp_path):
    refused(tmp_path, changed(wall=[]), 'wall', 'unknown key')


@pytest.mark.parametrize('key,value,problem', [
    ('name', 3, 'expected a non-empty string'),
    ('size', [10.0], 'expected a list of 2 numbers'),
    ('size', 'big', 'expected a list of 2 numbers'),
    ('walls', {'a': 1}, 'expected a list'),
    ('start', [1.0, 'x'], 'expected a list of 2 numbers'),
    ('start', [True, 2.0], 'expected a list of 2 numbers'),
    ('goal', [1, 2, 3], 'expected a list of 4 numbers'),
    ('recharge', [3.0, 3.0], 'expected a mapping'),
])
def test_wrong_type(tmp_path, key, value, problem):
    refused(tmp_path, changed(**{key: value}), key, problem)


def test_wall_wrong_type(tmp_path):
    refused(tmp_path, changed(walls=[[1, 2, 3, 4], [1, 2, 3]]), 'walls[1]',
            'expected a list of 4 numbers')


def test_recharge_radius_wrong_type(tmp_path):
    refused(tmp_path, changed(recharge={'position': [3.0, 3.0], 'radius': 'r'}),
            'recharge.radius', 'expected a number')


def test_negative_size(tmp_path):
    refused(tmp_path, changed(size=[10.0, -1.0]), 'size', 'must be positive')


def test_wall_outside_map(tmp_path):
    refused(tmp_path, changed(walls=[[5.0, 0.0, 5.2, 4.0], [9.0, 6.0, 10.5, 7.0]]), 'walls[1]',
            'outside the map')


@pytest.mark.parametrize('wall', [[5.0, 1.0, 5.0, 3.0], [5.0, 3.0, 6.0, 1.0]])
def test_degenerate_wall(tmp_path, wall):
    refused(tmp_path, changed(walls=[wall]), 'walls[0]', 'degenerate wall')


def test_start_inside_wall(tmp_path):
    refused(tmp_path, changed(start=[5.1, 2.0]), 'start', 'inside walls[0]')


def test_start_footprint_overlapping_wall(tmp_path):
    # The centre is free but the 0.2 m half-width footprint overlaps the wall.
    refused(tmp_path, changed(start=[4.9, 2.0]), 'start', 'inside walls[0]')


@pytest.mark.parametrize('start', [[11.0, 5.0], [0.1, 5.0]])
def test_start_outside_map(tmp_path, start):
    refused(tmp_path, changed(start=start), 'start', 'outside the map')


def test_goal_outside_map(tmp_path):
    refused(tmp_path, changed(goal=[8.0, 0.5, 10.5, 2.5]), 'goal', 'outside the map')


def test_goal_degenerate(tmp_path):
    refused(tmp_path, changed(goal=[8.0, 2.0, 9.0, 2.0]), 'goal', 'degenerate region')


def test_goal_unreachable(tmp_path):
    refused(tmp_path, changed(walls=[[5.0, 0.0, 5.2, 10.0]]), 'goal', 'unreachable from start')


def test_reachability_respects_the_body_size(tmp_path):
    # Door of 0.41 m: passable for a 0.4 m body, not for a 0.42 m one.
    d = changed(walls=[[5.0, 0.0, 5.2, 4.0], [5.0, 4.41, 5.2, 10.0]])
    load_world(write(tmp_path, d), body_radius=0.2)
    with pytest.raises(WorldError, match='goal: .*unreachable'):
        load_world(write(tmp_path, d), body_radius=0.21)


def test_recharge_inside_wall(tmp_path):
    refused(tmp_path, changed(recharge={'position': [5.1, 2.0], 'radius': 0.5}),
            'recharge.position', 'inside walls[0]')


def test_recharge_outside_map(tmp_path):
    refused(tmp_path, changed(recharge={'position': [12.0, 2.0], 'radius': 0.5}),
            'recharge.position', 'outside the map')


def test_recharge_unreachable(tmp_path):
    walls = [[0.0, 4.8, 5.0, 5.0], [4.8, 0.0, 5.0, 4.8]]   # boxes in the lower-left corner
    refused(tmp_path, changed(walls=walls), 'recharge', 'unreachable from start')


def test_not_a_mapping(tmp_path):
    refused(tmp_path, '- 1\n- 2\n', '<top level>', 'expected a mapping')


def test_invalid_yaml(tmp_path):
    refused(tmp_path, 'name: [unclosed\n', '<yaml>', 'invalid YAML')


def test_missing_file(tmp_path):
    path = tmp_path / 'nope.yaml'
    with pytest.raises(WorldError, match=f'^{path}: <file>: cannot read'):
        load_world(path)


def test_a_world_carries_its_own_physics(tmp_path):
    from aj_sim.world import world_physics
    path = write(tmp_path, changed(physics={'drag': 0.198, 'restitution': 0}))
    w = load_world(path)
    assert w.physics == (('drag', 0.198), ('restitution', 0.0))
    assert World.from_dict(w.to_dict()) == World.from_dict(changed(physics=dict(w.physics)))
    assert world_physics(path) == {'drag': 0.198, 'restitution': 0.0}
    assert load_world(write(tmp_path, GOOD, 'plain.yaml')).physics == ()
    assert world_physics(tmp_path / 'plain.yaml') == {}


@pytest.mark.parametrize('physics,key,problem', [
    ({'mass': 1.0}, 'physics.mass', 'unknown key (known: drag, restitution, contact_speed)'),
    ({'drag': 'fast'}, 'physics.drag', "expected a number, got 'fast'"),
    ({'drag': -0.1}, 'physics.drag', 'SimConfig.drag: must be in [0, 100]'),
    ({'restitution': 1.5}, 'physics.restitution', 'SimConfig.restitution: must be in [0, 1]'),
    ([0.198], 'physics', 'expected a mapping'),
])
def test_bad_physics_is_refused(tmp_path, physics, key, problem):
    from aj_sim.world import world_physics
    refused(tmp_path, changed(physics=physics), key, problem)
    with pytest.raises(WorldError, match=key.replace('.', r'\.')):
        world_physics(tmp_path / 'w.yaml')
