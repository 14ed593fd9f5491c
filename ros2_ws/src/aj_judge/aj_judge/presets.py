"""Judge settings of the paper's Table 3 (Section V.F).

Row 1 is the baseline judge of Sections V.D-V.E and the default of this package. Table 1 lists
phi = 0.9, but the text of Section V.D and Table 3 row 1 use phi = 0.95; the baseline here is
Table 3 row 1. All rows use the paper's lower bound 1e-3 (Section III.A).
"""

from __future__ import annotations

import numbers
from typing import Dict

from aj_judge.judge import JudgeConfig

LOWER_BOUND = 1e-3

TABLE3: Dict[int, JudgeConfig] = {
    1: JudgeConfig(j0=0.95, phi=0.95, rho=1.5, lower_bound=LOWER_BOUND),
    2: JudgeConfig(j0=0.95, phi=0.45, rho=1.5, lower_bound=LOWER_BOUND),
    3: JudgeConfig(j0=0.95, phi=0.05, rho=1.5, lower_bound=LOWER_BOUND),
    4: JudgeConfig(j0=0.25, phi=0.95, rho=1.5, lower_bound=LOWER_BOUND),
    5: JudgeConfig(j0=0.95, phi=0.95, rho=2.0, lower_bound=LOWER_BOUND),
    6: JudgeConfig(j0=0.95, phi=0.95, rho=4.0, lower_bound=LOWER_BOUND),
    7: JudgeConfig(j0=0.95, phi=0.05, rho=4.0, lower_bound=LOWER_BOUND),
    8: JudgeConfig(j0=0.95, phi=0.99, rho=8.0, lower_bound=LOWER_BOUND),
}

DEFAULT_ROW = 1
ROWS = tuple(sorted(TABLE3))


def preset(row: int = DEFAULT_ROW) -> JudgeConfig:
    """Return the JudgeConfig of Table 3 row ``row`` (1..8)."""
    if isinstance(row, bool) or not isinstance(row, numbers.Integral) or row not in TABLE3:
        raise ValueError(f'preset: Table 3 has rows {ROWS[0]}..{ROWS[-1]}, got {row!r}')
    return TABLE3[int(row)]
