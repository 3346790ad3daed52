"""``redundancy sweep``: many runs of a scenario with fields varied (grid, random samples,
random scenes), on a Dask cluster, resumable; see docs/sweep.md.

Modules: ``spec`` (the sweep file), ``plan`` (run dicts), ``runner`` (execution),
``store`` (finished chunks on disk), ``report`` (runs.parquet, summary.md, plots),
``command`` (the CLI subcommand).
"""
