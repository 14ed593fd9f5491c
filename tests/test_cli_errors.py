"""Issue 8, bad input at the command line: one `error:` line, exit status 2, no traceback."""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def aj(*args):
    return subprocess.run([sys.executable, '-m', 'aj_bringup.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize('args,needle', [
    (['run', 'turbo'], "invalid choice: 'turbo'"),
    (['run', 'shrl', '--episodes', '0'], 'expected a positive integer'),
    (['run', 'shrl', '--episodes', 'ten'], "expected a positive integer, got 'ten'"),
    (['run', 'shrl', '--seed', '-4'], 'expected a non-negative integer'),
    (['run', 'shrl', '--judge', 'pilot=on'], 'expected LEVEL=on|off'),
    (['run', 'shrl', '--judge', 'root=maybe'], 'expected LEVEL=on|off'),
    (['run', 'shrl', '--judge-preset', '9'], 'Table 3 has rows 1 to 8'),
    (['run', 'shrl', '--mode', 'fast'], "invalid choice: 'fast'"),
    (['run', 'shrl', '--rtf', '0'], 'expected a positive number'),
    (['run', 'shrl', '--rtf', 'nan'], 'expected a positive number'),
    (['run', 'shrl', '--world', '/no/such/world.yaml'], 'no such file: /no/such/world.yaml'),
    (['run', 'flat', '--judge', 'root=on'], 'has no hierarchy levels to judge'),
    (['experiment', 'table9'], "unknown study or preset 'table9'"),
    (['experiment', 'table2', '--trials', '-1'], 'expected a positive integer'),
    (['report', '/no/such/run'], 'no such file or directory: /no/such/run'),
    (['replay', '/no/such/bag'], 'no such file or directory'),
    (['bag', 'reindex'], 'the following arguments are required: BAG'),
    (['bench', 'gpu'], "invalid choice: 'gpu'"),
    (['fly'], "invalid choice: 'fly'"),
    ([], 'the following arguments are required: COMMAND'),
])
def test_user_mistake_is_one_error_line_and_status_2(args, needle):
    out = aj(*args)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith('error: ') and needle in lines[0], lines[0]
    assert 'Traceback' not in out.stderr


def test_report_of_a_folder_that_is_no_run(tmp_path):
    out = aj('report', str(tmp_path))
    assert out.returncode == 2
    assert out.stderr.startswith('error: ') and 'not a bag' in out.stderr


def test_malformed_world_names_file_and_key(tmp_path):
    world = tmp_path / 'bad.yaml'
    world.write_text('name: bad\nsize: [25, 25]\nwalls: []\nstart: [2, 2]\n'
                     'goal: [22, 1, 24, 3]\n')  # no recharge key
    out = aj('experiment', 'flat', '--trials', '1', '--episodes', '1', '--world', str(world),
             '--out', str(tmp_path / 'x'))
    assert out.returncode == 2, out.stderr
    assert out.stderr.count('\n') == 1 and str(world) in out.stderr and 'recharge' in out.stderr
