"""Reading a YAML settings, spec or world file, with one-line errors that name it."""

from pathlib import Path

import yaml


def read_yaml(path, error=ValueError, where=('', '')):
    """The data of the YAML file `path`. When it cannot be read or parsed: `error` with one
    line, `<path>: <where>cannot read: <reason>` or `<path>: <where>invalid YAML (line N):
    <problem>` (`where`: the two prefixes, e.g. a world's `<file>: ` and `<yaml>: `)."""
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise error(f'{path}: {where[0]}cannot read: {exc.strerror or exc}') from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' (line {mark.line + 1})' if mark is not None else ''
        problem = getattr(exc, 'problem', None)
        raise error(f'{path}: {where[1]}invalid YAML{at}' + (f': {problem}' if problem else '')
                    ) from None
