"""The paper's experiments (sections 6.1 and 6.2) and issue 10's calibration test, on the projection.

- `trials`: the shared runner of physical trials on worker processes, and the seeding of every
  random choice from (seed, experiment, condition, trial index).
- `decisions`: a decision trial: the true object pose, what the robot perceives of it, where it
  arrives when it commands a base pose; and what it believes when it grasps.
- `strategies`: where the robot decides to stand: ARPLACE (the best cell of the ARPlace of the
  perceived object) or FIXED (a fixed offset from it), and which arm it uses.
- `robustness`: ARPLACE against FIXED under growing uncertainty (figure 19), with χ² tests.
- `accuracy_curve`: SVM accuracy against training-set size, with and without the capability map
  (figure 18), on a separate test set.
- `calibration`: predicted against observed success at object poses off the training grid.
- `stats`: χ² on 2x2 tables, binomial intervals, reliability tables, Brier scores.
- `figures`: the pictures; `report`: tables, fragments of DIR/report.md, files in --out DIR.

Nothing is imported here, so that `rpl --help` does not load numpy.
"""
