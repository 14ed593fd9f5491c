"""Learnt tables into a run: the files a run needs from a trial folder, their checks, the load.

`aj experiment --save-tables` keeps a trial's final tables in its folder: `q_<level>.npz` per
learner (aj_agent.persistence.save_path) and `judge_<level>.json` per judge. A run whose
`RunSpec.tables` names such a folder starts from them. In-process, `load_into` hands each file
to its level core's `load` (level, discretiser and shape checked by the core) and to its
`LevelJudge.load`; in the graph every node gets its own file as its `tables` parameter and
calls the same method at start-up. `check` (RunSpec.validate) checks the folder and its
files; `batch.check_tables` also makes the load once, on a scratch controller, before any
node or trial starts, so a table of another preset or shape is one ValueError naming the file.
"""

import os
from pathlib import Path

from aj_agent.persistence import save_path
from aj_analysis.run_folder import RUN_JSON, read_meta
from aj_vocab.directions import LEVELS

#: Learners with tables, per actor.
LEARNERS = {'random': (), 'flat': ('flat',), 'hrl': LEVELS}


def judge_table_name(level: str) -> str:
    """File name of a level judge's saved probability table inside a trial folder."""
    return f'judge_{level}.json'


def learner_files(spec) -> dict:
    """{level: path} of the Q table files the run of `spec` loads from spec.tables."""
    return {level: str(save_path(spec.tables, level)) for level in LEARNERS[spec.agent]}


def judge_files(spec) -> dict:
    """{level: path} of the judge tables the run of `spec` loads (its judged levels)."""
    return {level: os.path.join(spec.tables, judge_table_name(level))
            for level in spec.judged_levels}


def check(spec) -> None:
    """Raise ValueError (one line, naming the file) unless spec.tables holds the tables this
    run needs: a folder of the same preset (its run.json, if any) with every file the preset
    loads (whether each core accepts its file: batch.check_tables)."""
    folder = spec.tables
    if not os.path.isdir(folder):
        raise ValueError(f'--load-tables: not a folder: {folder}')
    if not LEARNERS[spec.agent]:
        raise ValueError(f'--load-tables: the {spec.preset} actor has no tables to load')
    run_json = Path(folder) / RUN_JSON
    if run_json.is_file():
        preset = read_meta(run_json).get('preset')  # RunFormatError (a ValueError) names it
        if preset != spec.preset:
            raise ValueError(f'{run_json}: tables of preset {preset!r}, this run is preset '
                             f'{spec.preset!r}')
    needed = [*learner_files(spec).values(), *judge_files(spec).values()]
    for path in needed:
        if not os.path.isfile(path):
            names = ', '.join(os.path.basename(p) for p in needed)
            raise ValueError(f'{path}: no such file; the {spec.preset} run loads {names}')


def load_into(controller, spec) -> None:
    """Load spec.tables into a controller of `spec` (batch.make_controller) and its judges,
    through the same core methods the nodes call; ValueError naming the file."""
    learners = getattr(controller, 'learners', None) or {'flat': controller.agent}
    for level, path in learner_files(spec).items():
        learners[level].load(path)
    for level, path in judge_files(spec).items():
        controller.judges[level].load(path)
