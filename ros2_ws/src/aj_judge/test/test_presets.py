"""Table 3 presets (paper Section V.F)."""

import pytest

from aj_judge.judge import JudgeConfig
from aj_judge.presets import DEFAULT_ROW, TABLE3, preset

# (j0, phi, rho) as printed in the paper's Table 3.
PAPER_TABLE3 = {
    1: (0.95, 0.95, 1.5), 2: (0.95, 0.45, 1.5), 3: (0.95, 0.05, 1.5), 4: (0.25, 0.95, 1.5),
    5: (0.95, 0.95, 2.0), 6: (0.95, 0.95, 4.0), 7: (0.95, 0.05, 4.0), 8: (0.95, 0.99, 8.0),
}


@pytest.mark.parametrize('row', sorted(PAPER_TABLE3))
def test_rows_match_paper(row):
    config = preset(row)
    assert (config.j0, config.phi, config.rho) == PAPER_TABLE3[row]
    assert config.lower_bound == 1e-3 and config.upper_bound == 1.0
    assert config is TABLE3[row]
    config.validate()


def test_row1_is_default_and_baseline():
    assert DEFAULT_ROW == 1
    assert preset() == TABLE3[1] == JudgeConfig()
    assert preset().phi == 0.95  # Table 3 / text, not Table 1's 0.9


def test_table_has_rows_1_to_8():
    assert sorted(TABLE3) == list(range(1, 9))


@pytest.mark.parametrize('row', [0, 9, -1, '1', 1.0, True, None])
def test_bad_row(row):
    with pytest.raises(ValueError, match=r'preset: Table 3 has rows 1\.\.8'):
        preset(row)
