"""The "Gymnasium" page (docs/gymnasium.md) is true: its code block runs and prints what the page
says, and its CliffWalking table is what its command prints."""

import contextlib
import io
import pathlib
import re

import pytest

GYMNASIUM = pathlib.Path(__file__).resolve().parents[1] / 'docs' / 'gymnasium.md'


def section() -> str:
    return GYMNASIUM.read_text()  # the whole page is the section


def test_the_code_block_runs_and_prints_what_the_readme_says():
    text = section()
    code = re.search(r'```python\n(.*?)```', text, re.S).group(1)
    claimed = re.search(r'```\nprints `([^`]*)`', text).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, 'docs/gymnasium.md', 'exec'), {'__name__': 'readme'})
    assert out.getvalue().strip() == claimed


@pytest.mark.slow
def test_the_cliffwalking_table_is_the_commands_output():
    from aj_bringup import gym_demo
    text = section()
    block = re.search(r'```\n\$ python -m aj_bringup.gym_demo\n(.*?)```', text, re.S).group(1)
    assert block.strip() == gym_demo.cliff_table()
