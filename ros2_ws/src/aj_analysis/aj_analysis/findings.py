"""The paper's qualitative findings, checked on the settings of an experiment.

:func:`findings` runs every check of :data:`CHECKS` whose settings are present and returns one
:class:`Finding` each: whether the paper's ordering holds for the means over trials, whether
the 95 % CIs are apart, and a verdict (:data:`VERDICTS`) with the numbers behind it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, List, Mapping, Optional, Tuple, Union

from aj_analysis import paper
from aj_analysis.measures import (MEASURE, Results, SettingResult, find_setting, load_experiment,
                                 table3_results)
from aj_analysis.run_folder import PathLike
from aj_analysis.stats import MeanCI

#: "Far more": flat RL must collide at least this many times as often as HRL (paper: 12.6x).
FAR_MORE_FACTOR = 2.0
#: What the verdicts of a finding mean (REPORT.md prints it under the findings table).
VERDICTS = ('PASS: the ordering holds for the means over trials and their 95 % CIs are apart; '
            'WEAK: it holds for the means, but the CIs overlap; FAIL: it does not hold.')


@dataclass(frozen=True)
class Finding:
    """One of the paper's qualitative findings, checked on our data."""

    name: str
    #: The paper's ordering holds for the means over trials.
    holds: bool
    detail: str
    #: The 95 % CIs of every pair compared are apart.
    separate: bool = True

    @property
    def verdict(self) -> str:
        """'PASS', 'WEAK' (holds for the means, CIs overlap) or 'FAIL' (see VERDICTS)."""
        if not self.holds:
            return 'FAIL'
        return 'PASS' if self.separate else 'WEAK'


def _compare(a: MeanCI, b: MeanCI) -> Tuple[str, bool]:
    """The detail's note on two intervals, and whether they are apart."""
    apart = not a.overlaps(b)
    return ('; 95 % CIs separate' if apart else '; 95 % CIs overlap'), apart


def _change(new: float, old: float) -> str:
    """Signed relative change, e.g. '-36%'."""
    return f'{new / old - 1:+.0%}' if old > 0 else 'n/a'


def _said(result: SettingResult, key: str) -> str:
    return f'{result.name} {result.stats[key].format(MEASURE[key].digits)}'


def _check_flat_vs_hrl(results: Results) -> Optional[Finding]:
    flat, hrl = find_setting(results, 'flat'), find_setting(results, 'hrl')
    if not (flat and hrl):
        return None
    f, h = flat.stats['collisions'].mean, hrl.stats['collisions'].mean
    factor = f / h if h > 0 else math.inf
    p = paper.TABLE2
    note, apart = _compare(flat.stats['collisions'], hrl.stats['collisions'])
    return Finding(
        'Flat RL collides far more than HRL', factor >= FAR_MORE_FACTOR,
        f'{_said(flat, "collisions")} vs {_said(hrl, "collisions")} collisions per trial: '
        f'{factor:.1f}x, HRL {_change(h, f)} vs flat (needs >= '
        f'{FAR_MORE_FACTOR:g}x; paper {p["flat"].values["collisions"]:g} vs '
        f'{p["hrl"].values["collisions"]:g}, '
        f'{p["flat"].values["collisions"] / p["hrl"].values["collisions"]:.1f}x, '
        f'"over {paper.HRL_VS_FLAT_REDUCTION:.0%}" fewer)' + note, apart)


def _check_judge_vs_hrl(results: Results) -> Optional[Finding]:
    shrl, hrl = find_setting(results, 'shrl', 'row1'), find_setting(results, 'hrl')
    if not (shrl and hrl):
        return None
    parts, holds, separate = [], True, True
    for key in ('collisions', 'fast_collisions'):
        s, h = shrl.stats[key], hrl.stats[key]
        note, apart = _compare(s, h)
        holds &= s.mean < h.mean
        separate &= apart
        parts.append(f'{key}: {_said(shrl, key)} vs {_said(hrl, key)} '
                     f'(paper {paper.TABLE2["shrl"].values[key]:g} vs '
                     f'{paper.TABLE2["hrl"].values[key]:g}){note}')
    s, h = shrl.stats['collisions'].mean, hrl.stats['collisions'].mean
    parts.append(f'collisions {_change(s, h)} vs HRL (paper: "almost 30 %" fewer, '
                 f'-{paper.SHRL_VS_HRL_REDUCTION:.0%})')
    return Finding('The judge lowers total and fast collisions below HRL', bool(holds),
                   '; '.join(parts), bool(separate))


def _check_row8(results: Results, key: str, safest: bool) -> Optional[Finding]:
    rows = table3_results(results)
    if 8 not in rows or len(rows) < 2:
        return None
    means = {k: r.stats[key].mean for k, r in rows.items()}
    others = {k: v for k, v in means.items() if k != 8}
    pick = min if safest else max
    rival = pick(others, key=others.get)
    holds = means[8] <= others[rival] if safest else means[8] >= others[rival]
    published = {k: paper.TABLE3[k].values[key] for k in rows}
    paper_best = pick(published, key=published.get)
    name = ('Table 3 row 8 (high phi, high rho) is safest (fewest fast collisions)' if safest
            else 'Table 3 row 8 interjects most')
    note, apart = _compare(rows[8].stats[key], rows[rival].stats[key])
    return Finding(name, bool(holds),
                   f'{key} per trial: row 8 {rows[8].stats[key].format(1)}, '
                   f'{"lowest" if safest else "highest"} other: row {rival} '
                   f'{rows[rival].stats[key].format(1)} (rows compared: '
                   f'{", ".join(map(str, rows))}; paper: row {paper_best} with '
                   f'{published[paper_best]:g})' + note, apart)


def _check_battery(results: Results) -> Optional[Finding]:
    off, on = find_setting(results, 'battery-off'), find_setting(results, 'battery-on')
    if not (off and on):
        return None
    key = 'battery_depletions'
    note, apart = _compare(on.stats[key], off.stats[key])
    return Finding('The root-level judge lowers battery depletions',
                   bool(on.stats[key].mean < off.stats[key].mean),
                   f'depletions per trial: {_said(on, key)} vs {_said(off, key)} '
                   f'(paper: {paper.FIGURE15_CLAIM}){note}', apart)


CHECKS: Tuple[Callable[[Results], Optional[Finding]], ...] = (
    _check_flat_vs_hrl,
    _check_judge_vs_hrl,
    lambda results: _check_row8(results, 'fast_collisions', safest=True),
    lambda results: _check_row8(results, 'interjections', safest=False),
    _check_battery,
)


def findings(exp: Union[PathLike, Results], study: str = '') -> List[Finding]:
    """The paper's findings checked on an experiment folder (or loaded results).

    Only checks whose settings are present are returned: flat vs hrl (flat >= 2x hrl
    collisions); shrl (or row1) below hrl in total and fast collisions; Table 3 row 8 fewest
    fast collisions and most interjections among the rows present (needs row8 + another row);
    battery-on fewer depletions than battery-off. ``holds`` compares the means over trials;
    ``separate`` says whether the 95 % CIs are apart, and ``verdict`` combines both.
    """
    results = exp if isinstance(exp, Mapping) else load_experiment(exp, study)
    return [f for f in (check(results) for check in CHECKS) if f is not None]
