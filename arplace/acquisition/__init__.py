"""Acquiring labelled trials in the simulator (the projection), stored in SQLite (section 3.1).

- `acquire`: `acquire(grid, db)` runs a grid of trials, resumable; `load_dataset` reads them.
- `grid`: `TrialGrid`, the grid of object poses and base positions, split into cells.
- `cells`: one cell of trials on one worker's world, and the conditions of a trial.
- `prefilter`: the kinematic pre-filters that label a trial without simulating it.
- `store`: `TrialStore`, the SQLite file of an acquisition's runs and results.
- `executors`: local worker processes or a dask.distributed cluster, and the progress bar.
- `dataset`: `Dataset`, the labelled trials of one arm (what learning learns from).
- `synthetic`: a dataset of a known region, without the simulator (for tests and benchmarks).

Nothing is imported here; the simulator is loaded by the modules that run trials.
"""
