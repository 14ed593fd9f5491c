"""Run folders -> the paper's measures, tables, findings and figures (Section V): the entry point.

* :func:`write_run_report` writes ``summary.md`` and figures (a)-(f) of one run folder.
* :func:`write_experiment_report` aggregates an experiment folder's trials per setting and
  writes ``REPORT.md`` and its figures (Figures 10-15 style).

The work is done by one module each: :mod:`run_folder` reads the files, :mod:`measures`
computes the numbers, :mod:`findings` checks the paper's findings, :mod:`figures` (drawn by
:mod:`plots`) makes the figures and :mod:`markdown` the text. No rclpy; numpy + matplotlib.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional, Sequence

from aj_analysis.figures import experiment_figures, run_figures
from aj_analysis.findings import findings
from aj_analysis.markdown import report_markdown, summary_markdown
from aj_analysis.measures import load_experiment
from aj_analysis.run_folder import PathLike, load_run


def write_run_report(run_dir: PathLike, out_dir: Optional[PathLike] = None) -> List[Path]:
    """Write summary.md and the figures (a)-(f) of one run; return the paths written."""
    run = load_run(run_dir)
    out = Path(out_dir) if out_dir is not None else run.path
    out.mkdir(parents=True, exist_ok=True)
    figures = run_figures(run, out)
    summary = out / 'summary.md'
    summary.write_text(summary_markdown(run, [f.name for f in figures]))
    return [summary, *figures]


def write_experiment_report(exp_dir: PathLike, study: str = '', out: Optional[PathLike] = None,
                            differences: Optional[str] = None) -> List[Path]:
    """Aggregate an experiment folder; write REPORT.md and figures; return the paths.

    ``study`` names the study or preset (title; the setting name of a ``trial_<k>/`` layout).
    ``differences`` is the experiment runner's "differences of setting" text, placed between
    :data:`~aj_analysis.markdown.DIFFERENCES_BEGIN` and
    :data:`~aj_analysis.markdown.DIFFERENCES_END`.
    """
    if out is not None and '\n' in str(out):
        raise ValueError('write_experiment_report: out is a folder; pass the differences of '
                         'setting text as differences=...')
    exp_dir = Path(exp_dir)
    out_dir = Path(out) if out is not None else exp_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    results = load_experiment(exp_dir, study)
    figures = experiment_figures(results, out_dir)
    report = out_dir / 'REPORT.md'
    report.write_text(report_markdown(results, study, exp_dir, figures, differences, out_dir))
    return [report, *figures]


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m aj_analysis.report run <run_dir> | experiment <exp_dir> [study]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2 or args[0] not in ('run', 'experiment'):
        print(main.__doc__, file=sys.stderr)
        return 2
    if args[0] == 'run':
        paths = write_run_report(args[1])
    else:
        paths = write_experiment_report(args[1], args[2] if len(args) > 2 else '')
        for f in findings(args[1], args[2] if len(args) > 2 else ''):
            print(f'{f.verdict}  {f.name}: {f.detail}')
    print('\n'.join(map(str, paths)))
    return 0


if __name__ == '__main__':
    sys.exit(main())
