"""Run folders and what is read from them: the format, writer and reader (`run_folder`, and
`metrics`, which counts a run as it goes and writes its folder), measures, anatomy, findings,
statistics, the paper's published numbers (`paper`), figures and plots, markdown, and the
reports of runs, bags, experiments and sweeps (`report`, `reporting`, `sweep_report`).
Plain Python, numpy and matplotlib: no rclpy."""
