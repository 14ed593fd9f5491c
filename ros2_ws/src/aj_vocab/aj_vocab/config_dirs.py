"""Where a package's shipped config files are found, from a source tree or an install."""

import os
import sys
from pathlib import Path


def config_dirs(package_dir, package: str, *parts: str) -> list:
    """Folders searched for `config/<parts>` of `package`: the one beside `package_dir` (the
    package's Python folder, in the source tree or the build), then each ament prefix's and
    the interpreter's `share/<package>/config/<parts>`."""
    dirs = [Path(package_dir).resolve().parent / 'config' / Path(*parts)]
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]:
        if prefix:
            dirs.append(Path(prefix) / 'share' / package / 'config' / Path(*parts))
    return dirs
