"""SimConfig: defaults (paper Table 1), validation naming the field, the YAML defaults file."""

import dataclasses
from pathlib import Path

import pytest

from aj_sim.config import FIELD_RANGES, SimConfig, field_docs, load_overrides, load_sim_config

SIM_YAML = Path(__file__).resolve().parent.parent / 'config' / 'sim.yaml'


def test_paper_defaults():
    c = SimConfig()
    assert (c.mass, c.force, c.v_max, c.command_interval, c.v_safe) == (0.42, 0.25, 3.0, 1.0,
                                                                         2.5)
    assert c.acceleration == pytest.approx(0.5952, abs=1e-4)
    assert c.substeps_per_interval == 100 and c.dt == pytest.approx(0.01)
    assert (c.reward_step, c.reward_unsafe, c.reward_goal) == (-1.0, -10.0, 0.0)
    assert c.battery is False and c.battery_lower_bound == 10.0 and c.max_steps == 10000


def test_sim_yaml_matches_defaults():
    assert load_sim_config(SIM_YAML) == SimConfig()


def test_every_field_documented_with_a_unit_and_a_range():
    docs = field_docs()
    for f in dataclasses.fields(SimConfig):
        assert f.name in FIELD_RANGES
        assert '[' in docs[f.name] and docs[f.name].rstrip().endswith('.'), f.name


@pytest.mark.parametrize('field,value,problem', [
    ('mass', 0.0, 'must be in (0, 1000]'),
    ('v_max', -1.0, 'must be in'),
    ('restitution', 1.5, 'must be in [0, 1]'),
    ('restitution', -0.1, 'must be in [0, 1]'),
    ('contact_speed', -0.01, 'must be in [0, 100]'),
    ('drag', -0.2, 'must be in [0, 100]'),
    ('drag', 'fast', 'expected a number'),
    ('integrator', 'rk4', 'must be one of substep, exact'),
    ('battery', 1, 'expected true or false'),
    ('max_steps', 2.5, 'expected a whole number'),
    ('max_steps', 0, 'must be in [1, '),
    ('physics_rate', float('nan'), 'must be finite'),
    ('body_radius', 'big', 'expected a number'),
    ('battery_lower_bound', 100.0, 'must be in [0, 100)'),
])
def test_out_of_range_names_the_field(field, value, problem):
    with pytest.raises(ValueError) as err:
        SimConfig(**{field: value})
    assert str(err.value).startswith(f'SimConfig.{field}: ')
    assert problem in str(err.value)


def test_cross_field_checks():
    with pytest.raises(ValueError, match='SimConfig.physics_rate: .*whole number'):
        SimConfig(physics_rate=15.5)
    with pytest.raises(ValueError, match="SimConfig.drag: the 'exact' integrator"):
        SimConfig(integrator='exact', drag=0.1)
    with pytest.raises(ValueError, match='SimConfig.battery_initial'):
        SimConfig(battery_initial=5.0)
    with pytest.raises(ValueError, match='SimConfig.v_safe'):
        SimConfig(v_safe=4.0)


def test_frozen_and_from_dict():
    c = SimConfig.from_dict({'physics_rate': 50, 'battery': True})
    assert c.physics_rate == 50.0 and isinstance(c.physics_rate, float) and c.battery
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.mass = 1.0
    with pytest.raises(ValueError, match='^x.yaml: masss: unknown SimConfig field'):
        SimConfig.from_dict({'masss': 1.0}, source='x.yaml')
    assert SimConfig.from_dict(SimConfig().to_dict()) == SimConfig()


def test_plain_yaml(tmp_path):
    p = tmp_path / 'c.yaml'
    p.write_text('restitution: 0.8\nintegrator: exact\n')
    assert load_sim_config(p) == SimConfig(restitution=0.8, integrator='exact')
    p.write_text('restitution: 2.0\n')
    with pytest.raises(ValueError, match=f'^{p}: SimConfig.restitution'):
        load_sim_config(p)


def test_drag_larger_than_one_per_substep_is_refused():
    assert SimConfig(drag=100.0).drag == 100.0           # drag * dt = 1: still monotone
    with pytest.raises(ValueError, match=r'^SimConfig.drag: drag \* substep'):
        SimConfig(drag=2.0, physics_rate=1.0)


def test_overrides_file_gives_only_its_keys_typed(tmp_path):
    p = tmp_path / 's.yaml'
    p.write_text('{drag: 0, restitution: 1, contact_speed: 0.3}\n')
    values = load_overrides(p)
    assert values == {'drag': 0.0, 'restitution': 1.0, 'contact_speed': 0.3}
    assert all(type(v) is float for v in values.values())  # ROS double parameters
    p.write_text('')
    assert load_overrides(p) == {}


@pytest.mark.parametrize('text,problem', [
    ('restitution: 1.5\n', 'SimConfig.restitution: must be in [0, 1], got 1.5'),
    ('dragg: 0.1\n', 'dragg: unknown SimConfig field'),
    ('drag: 0.1\nintegrator: exact\n', "SimConfig.drag: the 'exact' integrator needs drag"),
    ('[drag, 0.1]\n', 'expected a mapping of SimConfig fields'),
    ('drag: [1\n', 'invalid YAML'),
])
def test_bad_overrides_file_is_one_line_naming_file_and_key(tmp_path, text, problem):
    p = tmp_path / 's.yaml'
    p.write_text(text)
    with pytest.raises(ValueError) as err:
        load_overrides(p)
    message = str(err.value)
    assert message.startswith(f'{p}: ') and problem in message and '\n' not in message
