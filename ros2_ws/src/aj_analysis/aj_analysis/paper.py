"""The paper's published numbers (Section V) as data, for the reports to put beside ours.

Every number is copied from the paper (The Actor-Judge Method, Section V). Measure keys
are those of :mod:`aj_analysis.measures` (``MEASURES``):

* ``return``: average return per episode, averaged over trials;
* ``collisions``, ``fast_collisions``: total (fast: v >= v_safe = 2.5 m/s) per trial, averaged
  over trials ("average amount of collisions");
* ``ratio``: fast / total collisions computed per episode, averaged over the episodes, then over
  the trials (Section V.E: explicitly *not* average fast / average total);
* ``interjections``: judge interjections per trial, averaged over trials (Table 3; the paper
  does not say per trial or per episode, the magnitudes fit a per-trial total);
* ``actions``: primitive actions per episode.

Where the paper contradicts itself, :data:`NOTES` says so and the tables keep both numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Dict, Mapping, Optional

from aj_judge.presets import preset as judge_row

#: Collisions at or above this impact speed are "fast" (Table 1, Section V.E) [m/s].
V_SAFE = 2.5
#: Episodes per trial (Section V.A) [-].
EPISODES = 150
#: Trials per setting (Section IV.C); the random agent ran once [-].
TRIALS = 3
#: The paper's studies (`aj experiment STUDY`): Table 2, Table 3, the battery study, all three.
STUDIES = ('table2', 'table3', 'battery', 'all')


@dataclass(frozen=True)
class PaperSetting:
    """One setting of the paper with its published averages (keys as in MEASURES)."""

    #: Short name used for run folders, e.g. 'flat', 'row8'.
    name: str
    #: Label used in tables and figure legends.
    label: str
    #: Where the numbers come from, e.g. 'Table 2', 'Section V.A'.
    source: str
    #: Figure of the paper that shows this setting (0 when none).
    figure: int
    #: Published averages over trials, by measure key.
    values: Mapping[str, float] = field(default_factory=dict)
    #: Numbers of the best trial (fewest collisions) quoted in the text, by measure key.
    best: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Table3Row:
    """One row of Table 3: the judge's initial conditions and the averages over 3 trials."""

    row: int
    j0: float
    phi: float
    rho: float
    values: Mapping[str, float]

    @property
    def conditions(self) -> str:
        return f'j0 = {self.j0}, phi = {self.phi}, rho = {self.rho:g}'


#: The random agent (Section V.A, Figure 10): one trial of 150 episodes, each run to the goal.
RANDOM = PaperSetting('random', 'Random', 'Section V.A', 10,
                      {'collisions': 71602.0, 'actions': 3278.0})
#: Trials of the random agent (Section IV.C: it runs once) [-].
RANDOM_TRIALS = 1
#: The random agent's collisions per primitive action, derived from Section V.A's two numbers
#: (71602 collisions in 150 episodes of about 3278 actions: about 0.146) [-].
RANDOM_COLLISIONS_PER_ACTION = (RANDOM.values['collisions']
                                / (EPISODES * RANDOM.values['actions']))

#: Table 2 (Section V.E), with the best trials quoted in Sections V.B (Figure 11d).
TABLE2: Dict[str, PaperSetting] = {
    'flat': PaperSetting('flat', 'Flat RL', 'Table 2', 11,
                         {'return': -379.2, 'collisions': 4380.0,
                          'fast_collisions': 845.3, 'ratio': 0.22},
                         {'collisions': 3956.0, 'fast_collisions': 724.0}),
    'hrl': PaperSetting('hrl', 'HRL', 'Table 2', 12,
                        {'return': -151.5, 'collisions': 348.3,
                         'fast_collisions': 70.0, 'ratio': 0.13}),
    'shrl': PaperSetting('shrl', 'SHRL', 'Table 2', 13,
                         {'return': -176.3, 'collisions': 250.3,
                          'fast_collisions': 66.7, 'ratio': 0.11}),
}


def _row(row, collisions, fast, ret, interjections) -> Table3Row:
    """A Table 3 row: the judge setting from aj_judge.presets (the one copy of j0, phi, rho),
    the outcomes from here."""
    judge = judge_row(row)
    return Table3Row(row, judge.j0, judge.phi, judge.rho,
                     {'collisions': collisions, 'fast_collisions': fast, 'return': ret,
                      'interjections': interjections})


#: Table 3 (Section V.F): averages over three trials per judge setting.
TABLE3: Dict[int, Table3Row] = {r.row: r for r in (
    _row(1, 250.33, 156.0, -176.27, 43.67),
    _row(2, 247.33, 184.67, -152.83, 54.0),
    _row(3, 191.0, 113.3, -127.2, 25.0),
    _row(4, 222.67, 140.3, -173.67, 138.67),
    _row(5, 177.3, 38.3, -144.9, 163.7),
    _row(6, 192.33, 61.0, -163.83, 221.33),
    _row(7, 348.33, 238.33, -151.55, 31.33),
    _row(8, 76.33, 10.7, -224.88, 606.0),
)}

#: Best trial of Table 3 row 8 (Section V.F, Figure 14): 19 collisions, 5 of them fast.
ROW8_BEST = {'collisions': 19.0, 'fast_collisions': 5.0}

#: Text claims of Sections V.C-V.D: HRL has "over 92 %" fewer collisions than flat RL; the
#: judge "almost 30 %" fewer than HRL (250 vs 348).
HRL_VS_FLAT_REDUCTION = 0.92
SHRL_VS_HRL_REDUCTION = 0.28

#: Figure 15's claim (Section V.G), qualitative only: the paper gives no numbers.
FIGURE15_CLAIM = ('the number of battery depletions decreases when the root-level judge can '
                  'overrule the agent (Figure 15b vs 15a)')

#: Where the paper contradicts itself or leaves a unit open.
NOTES = (
    'Table 2 gives SHRL 66.7 collisions at v >= v_safe, Table 3 row 1 (the same judge, '
    'j0 = 0.95, phi = 0.95, rho = 1.5) gives 156; Section V.F\'s "roughly 60 %" of 250 fits '
    '156. Both are kept: Table 2 for setting shrl, Table 3 for row1.',
    'Section V.E calls 4380 "collisions per episode"; Section V.B says "total collisions per '
    'trial", which is what the magnitudes show. Collisions are per-trial totals here.',
    'Table 1 lists phi = 0.9; Section V.D and Table 3 row 1 use phi = 0.95 (the baseline here).',
    'Table 3\'s header says v > 2.5 m/s, Table 2 says v >= v_safe; the run folders count '
    'v >= 2.5 m/s.',
    'Table 3 does not say whether interjections are per trial or per episode; they are read as '
    'per-trial totals (averaged over the trials), like the collisions beside them.',
)

SETTING_LABELS = {
    'random': 'Random', 'flat': 'Flat RL', 'hrl': 'HRL', 'shrl': 'SHRL',
    'battery-off': 'Root judge off', 'battery-on': 'Root judge on',
}
_ROW_NAME = re.compile(r'(?:table3[-_]?)?row[-_]?([1-8])')


def table3_row(name: str) -> Optional[int]:
    """Row number of a setting named like 'row8' (or 'table3-row8'), else None."""
    match = _ROW_NAME.fullmatch(name.lower())
    return int(match.group(1)) if match else None


def label(name: str) -> str:
    """Human label of a setting name ('flat' -> 'Flat RL', 'row8' -> 'Table 3 row 8')."""
    row = table3_row(name)
    if row is not None:
        return f'Table 3 row {row}'
    return SETTING_LABELS.get(name.lower(), name)


def paper_values(name: str) -> Dict[str, float]:
    """The paper's averages for a setting name, by measure key ({} when it has none)."""
    key = name.lower()
    row = table3_row(key)
    if row is not None:
        return dict(TABLE3[row].values)
    if key == 'random':
        return dict(RANDOM.values)
    if key == 'shrl':  # Table 3 row 1 is the SHRL judge of Table 2 (Section V.F)
        return {'interjections': TABLE3[1].values['interjections'], **TABLE2[key].values}
    if key in TABLE2:
        return dict(TABLE2[key].values)
    return {}


#: What a bounce adds to an interval's reward: -10 instead of the step's -1 (Section IV.A) [-].
BOUNCE_EXTRA = 9.0


def implied_rates(name: str) -> Dict[str, float]:
    """The per-episode and per-action figures that a setting's published numbers imply.

    Collisions per episode are the per-trial total over EPISODES. Actions per episode: the
    published number when there is one (the random agent), else from the return, as
    return = -actions - BOUNCE_EXTRA x (intervals with a bounce), taking every collision as an
    interval of its own (so the actions are a lower bound when intervals hold several). Keys:
    'actions', 'collisions_per_episode' and, per primitive action, 'collisions_per_action',
    'fast_per_action', 'interjections_per_action' (those the numbers allow; {} for none).
    """
    values = paper_values(name)
    if 'collisions' not in values:
        return {}
    per_episode = values['collisions'] / EPISODES
    if 'actions' in values:
        actions = values['actions']
    elif 'return' in values:
        actions = -values['return'] - BOUNCE_EXTRA * per_episode
    else:
        return {}
    rates = {'actions': actions, 'collisions_per_episode': per_episode,
             'collisions_per_action': per_episode / actions}
    for key, rate in (('fast_collisions', 'fast_per_action'),
                      ('interjections', 'interjections_per_action')):
        if key in values:
            rates[rate] = values[key] / EPISODES / actions
    return rates


def paper_source(name: str) -> str:
    """Which table or section :func:`paper_values` comes from ('' when none)."""
    key = name.lower()
    if table3_row(key) is not None:
        return 'Table 3'
    if key == 'random':
        return RANDOM.source
    if key == 'shrl':
        return 'Table 2; interjections Table 3 row 1'
    return TABLE2[key].source if key in TABLE2 else ''
