"""The paper's experiments (section 6), the least-commitment example and the calibration
test, on the projection; what `rpl evaluate` runs.

Every experiment returns a `results.Result` (name, run info, rows, table, report section,
pictures, JSON form):

- `pipeline`: the whole pipeline's calibration: sampled fetches projected with ARPlace, the
  promised P of each place the robot went to against the outcome, and the fallbacks.
- `robustness`: ARPLACE against FIXED and FIXED-BEST under growing uncertainty (section 6.2,
  figure 19), with χ² tests.
- `accuracy_curve`: SVM accuracy against training-set size, with and without the capability map
  (section 6.1, figure 18), on a separate test set: on all its positions and on the executed ones.
- `calibration`: predicted against observed success at object poses off the training grid.
- `plan_ab`: Plan A against Plan B over the distance between two cups (section 6.3), decided on
  the planner's seeds and reported on held-out ones.
- `least_commitment`: where the robot decides to stand, look by look (section 1.1, figure 2).

What they share:

- `results`: the `Result` protocol, `RunInfo` (how a result was made), markdown tables, the files
  of --out DIR.
- `physical_trials`: the runner of physical trials on worker processes, and the seeding of every
  random choice from (seed, experiment, condition, trial index).
- `decisions`: a decision trial: the true object pose, what the robot perceives of it, where it
  arrives when it commands a base pose; and what it believes when it grasps.
- `strategies`: where the robot decides to stand: ARPLACE (the best cell of the ARPlace of the
  perceived object), FIXED (the paper's fixed offset from it) or FIXED-BEST (the best constant
  offset read off the training data), and which arm it uses.
- `stats`: χ² on 2x2 tables, binomial intervals, reliability tables, Brier scores.

Nothing is imported here, so that `rpl --help` does not load numpy.
"""
