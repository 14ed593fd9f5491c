"""Issue 7: the paper's findings on a reduced study with fixed seeds (in-process, no DDS).

The same `aj experiment` machinery and `findings()` checks as the full study, on 2 trials of
30 episodes (step cap 1500), in the `building` without drag (the default world until the
calibrated one, where these orderings were measured; the calibrated world's own findings are
reported in docs/results.md, whatever they are). Asserted: the orderings that hold on our
setting (the judge lowers total and fast collisions below HRL; Table 3 row 8 has more
interjections than row 1). Row 8's fast collisions against row 1's and the root-level judge's
effect on battery depletions are checked and reported with their numbers (small studies fall
either way). The paper's "flat RL
collides far more than HRL" does not hold on our map (docs/results.md): the test asserts that
the check reports it as not holding, with its numbers, rather than pretending.
"""

import os

import pytest

from aj_analysis.findings import findings
from aj_analysis.measures import load_experiment
from aj_bringup.experiment import run_experiment
from aj_sim.world import world_path

SMALL = dict(episodes=30, trials=2, seed=11, workers=2, max_steps=1500, report=False,
             quiet=True, world=str(world_path('building')))


@pytest.fixture(scope='module')
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp('study')
    assert run_experiment('table2', out=str(out / 'table2'), **SMALL) == 0
    assert run_experiment('battery', out=str(out / 'battery'), **SMALL) == 0
    # Table 3 rows 1 and 8 only, as presets with a judge row
    for row in (1, 8):
        assert run_experiment('shrl', judge_row=row, out=str(out / 'table3' / f'row{row}'),
                              **SMALL) == 0
    return out


def totals(folder, column):
    values = []
    for trial in sorted(t for t in os.listdir(folder) if t.startswith('trial_')):
        with open(os.path.join(folder, trial, 'episodes.csv')) as f:
            header = f.readline().strip().split(',')
            index = header.index(column)
            values.append(sum(float(line.split(',')[index]) for line in f))
    return sum(values) / len(values)


def test_judge_lowers_total_and_fast_collisions_below_hrl(study):
    for column in ('collisions', 'fast_collisions'):
        shrl, hrl = totals(study / 'table2' / 'shrl', column), totals(study / 'table2' / 'hrl',
                                                                       column)
        assert shrl < hrl, (column, shrl, hrl)
    assert totals(study / 'table2' / 'shrl', 'fast_collisions') < \
        0.5 * totals(study / 'table2' / 'hrl', 'fast_collisions')


def test_row8_interjects_most_and_its_safety_is_checked_with_its_numbers(study):
    """Row 8 (phi 0.99, rho 8) overrules more than row 1 whatever the judge counts as unsafe.
    Whether it is also the safest fell row 8's way with the every-bounce judge and does not with
    today's (a bounce unsafe from 2.5 m/s: 25.0 fast collisions per trial against row 1's 17.0
    here); two trials of 30 episodes decide nothing, so what is asserted is that the check is
    made and reported with both numbers (the full-size verdict is in docs/results.md)."""
    row1, row8 = study / 'table3' / 'row1', study / 'table3' / 'row8'
    assert totals(row8, 'interjections') > 1.3 * totals(row1, 'interjections')
    fast8, fast1 = totals(row8, 'fast_collisions'), totals(row1, 'fast_collisions')
    found = {f.name: f for f in findings(str(study / 'table3'))}
    safest = next(f for name, f in found.items() if 'is safest' in name)
    assert f'row 8 {fast8:.1f}' in safest.detail and f'row 1 {fast1:.1f}' in safest.detail
    assert safest.holds == (fast8 <= fast1)  # PASS exactly when it holds (the checker's rule)


def test_root_judge_finding_is_checked_with_its_numbers(study):
    """Measured at 3 trials x 80 episodes (docs/results.md): 251 +- 21 depletions with the
    root-level judge, 238 +- 38 without -- no difference. Small seeded studies fall either
    way, so what is asserted is that the check is made and reported with both numbers."""
    on = totals(study / 'battery' / 'battery-on', 'battery_depletions')
    off = totals(study / 'battery' / 'battery-off', 'battery_depletions')
    assert on > 0 and off > 0  # the battery runs down in both: there is something to compare
    found = {f.name: f for f in findings(str(study / 'battery'))}
    root = next(f for name, f in found.items() if 'battery depletions' in name)
    assert f'battery-on {on:.1f}' in root.detail and f'battery-off {off:.1f}' in root.detail
    assert root.holds == (on < off)  # PASS exactly when it holds (the checker's own rule)


def test_findings_report_what_holds_and_what_does_not(study):
    result = {f.name: f for f in findings(str(study / 'table2'))}
    judge = next(f for name, f in result.items() if 'judge lowers' in name)
    assert judge.holds, judge.detail
    flat = next(f for name, f in result.items() if 'Flat RL' in name)
    assert not flat.holds and 'vs hrl' in flat.detail  # reported honestly, with numbers
    assert set(load_experiment(str(study / 'table2'))) == {'random', 'flat', 'hrl', 'shrl'}
