"""`aj bench sweep` runs end to end on both backends and prints its figures (it asserts
nothing about speed: only that every line is there)."""

import subprocess
import sys


def test_bench_sweep_prints_its_lines():
    out = subprocess.run([sys.executable, '-m', 'aj_bringup.cli', 'bench', 'sweep',
                          '--repeats', '1', '--trials', '2'], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    for start in ('sweep   pool 2 local workers, trials/min: min ',
                  'sweep   dask local:2, trials/min: min ', 'ratio   dask / pool trials/min',
                  'phases  pool seconds', 'phases  dask seconds',
                  'overhead dask - pool wall per trial', 'empty   2 empty tasks'):
        assert any(line.startswith(start) for line in lines), (start, out.stdout)


def test_bench_help_names_sweep_and_trials():
    out = subprocess.run([sys.executable, '-m', 'aj_bringup.cli', 'bench', '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    assert 'sweep' in out.stdout and '--trials' in out.stdout
