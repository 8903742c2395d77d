"""The paper's experiments (section 6), the least-commitment example and the calibration
test, on the projection; what `rpl evaluate` runs.

Every experiment returns a `results.Result` (name, run info, rows, table, report section,
pictures, JSON form):

- `robustness`: ARPLACE against FIXED under growing uncertainty (section 6.2, figure 19), with
  χ² tests.
- `accuracy_curve`: SVM accuracy against training-set size, with and without the capability map
  (section 6.1, figure 18), on a separate test set.
- `calibration`: predicted against observed success at object poses off the training grid.
- `plan_ab`: Plan A against Plan B over the distance between two cups (section 6.3).
- `least_commitment`: where the robot decides to stand, look by look (section 1.1, figure 2).

What they share:

- `results`: the `Result` protocol, `RunInfo` (how a result was made), markdown tables, the files
  of --out DIR.
- `physical_trials`: the runner of physical trials on worker processes, and the seeding of every
  random choice from (seed, experiment, condition, trial index).
- `decisions`: a decision trial: the true object pose, what the robot perceives of it, where it
  arrives when it commands a base pose; and what it believes when it grasps.
- `strategies`: where the robot decides to stand: ARPLACE (the best cell of the ARPlace of the
  perceived object) or FIXED (a fixed offset from it), and which arm it uses.
- `stats`: χ² on 2x2 tables, binomial intervals, reliability tables, Brier scores.

Nothing is imported here, so that `rpl --help` does not load numpy.
"""
