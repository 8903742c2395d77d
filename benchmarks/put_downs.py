"""Benchmark of put-down places: ARPlace against FIXED on the side-table example, and the put-down
model's calibration in the full projection.

Run as `python3 benchmarks/put_downs.py [--model M] [--seeds 20] [--calibration N] [--workers 2]`.
`--seeds K` projects examples/side-table.rpl (two mugs carried together to a side table, then a
third fetched) on seeds 0..K-1 with ARPlace and, as the baseline in the same run, with FIXED, and
counts the put-downs that succeeded. `--calibration N` projects N situations of the pipeline
experiment (`rpl.evaluation.pipeline`: a table, a walled kitchen's deep counter or a table in a
room, the mug anywhere on it, the robot 2-4 m away, four noise levels) in which the robot
fetches the mug and puts it down at a target drawn on the same table as the mug was (anywhere,
near an edge or a corner, its handle turned at random): the P of the put-down's place (its
at-location's last `location-resolved`) against whether the put-down succeeded, per bin.
Fetches that fail, and put-downs that ARPlace had no place for (FIXED stood in), are counted
apart.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from rpl.evaluation import pipeline, stats  # noqa: E402
from rpl.sexp import List, Symbol, read_all, to_text  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLE = os.path.join(ROOT, "examples", "side-table.rpl")

PLAN = """
(def-plan fetch-and-place ()
  (with-designators ((?mug (an object (type cup) (name mug)))
                     (?place (a location (pose {x:.4f} {y:.4f} {yaw:.4f}))))
    (achieve (entity-picked-up ?mug {arm}))
    (achieve (entity-put-down ?mug {arm} ?place))))

(def-goal (achieve (entity-picked-up ?obj ?arm))
  (perceive ?obj)
  (at-location ((a location (to pick-up) (the object ?obj) (arm ?arm)))
    (perform (an action (type pick-up) (object ?obj) (arm ?arm)))))

(def-goal (achieve (entity-put-down ?obj ?arm ?place))
  (at-location ((a location (to put-down) (the location ?place) (arm ?arm)))
    (perform (an action (type put-down) (object ?obj) (arm ?arm) (location ?place)))))
"""


def head(term) -> str | None:
    """The name of a term's first symbol."""
    return term[0].name if isinstance(term, List) and term and isinstance(term[0], Symbol) else None


def put_down_outcomes(trace) -> list[tuple[str, float | None, str]]:
    """Per put-down at-location of a trace: its outcome (done, failed), the P of its last
    resolution (None for FIXED), and the strategy."""
    out = []
    for task in trace.tasks.values():
        text = to_text(task.goal)
        if head(task.goal) != "at-location" or "(to put-down)" not in text:
            continue
        resolved = [e.term for e in trace.events if head(e.term) == "location-resolved" and e.term[1] == task.id]
        p = resolved[-1][3] if resolved else None
        p = float(p) if isinstance(p, (int, float)) and not isinstance(p, bool) else None
        strategy = resolved[-1][4].name if resolved else "none"
        out.append((task.statuses[-1][0], p, strategy))
    return out


def side_table(seed: int, strategy: str, model: str | None) -> list[tuple[str, float | None, str]]:
    """The put-downs of the side-table example projected on one seed."""
    from rpl.runs import load_plan_in_world, location_strategy, run_plan

    loaded = load_plan_in_world(EXAMPLE)
    with run_plan(loaded.program, loaded.spec, seed, resolvers=location_strategy(strategy, model)) as run:
        return put_down_outcomes(run.trace)


def situation(seed: int, index: int, model: str | None) -> dict:
    """One fetch-and-place of the calibration: the fetch's success and the put-down's outcome."""
    from rpl.evaluation.physical_trials import trial_rng
    from rpl.program import program_from_forms
    from rpl.runs import location_strategy, run_plan

    case = pipeline.sample_situation(seed, index)
    rng = trial_rng(seed, "put-down-calibration", case.layout, index)
    mug = case.spec.objects[0]
    target = None
    for _ in range(50):
        _, spot = pipeline.mug_on(rng, case.spec.table(mug.table))
        if (spot.x - mug.x) ** 2 + (spot.y - mug.y) ** 2 >= 0.15 ** 2:
            target = spot
            break
    if target is None:
        return {"index": index, "level": case.level, "fetched": False, "puts": [], "why": "no target"}
    text = PLAN.format(x=target.x, y=target.y, yaw=target.yaw, arm=case.arm)
    program = program_from_forms(read_all(text, "<put-down calibration>"))
    try:
        with run_plan(program, case.spec, case.seed, resolvers=location_strategy("arplace", model)) as run:
            picks = [t for t in run.trace.tasks.values() if pipeline.is_pick_up_task(t.goal)]
            fetched = bool(picks) and picks[-1].statuses[-1][0] == "done"
            return {"index": index, "level": case.level, "fetched": fetched,
                    "puts": put_down_outcomes(run.trace), "why": "" if run.result.success else run.result.why_failed()}
    except Exception as e:  # noqa: BLE001 - one broken projection must not end the others
        return {"index": index, "level": case.level, "fetched": False, "puts": [], "why": f"error: {e}"}


def compare(seeds: int, model: str | None, workers: int) -> None:
    """ARPlace against FIXED on the side-table example."""
    for strategy in ("arplace", "fixed"):
        started = time.perf_counter()
        with ProcessPoolExecutor(workers) as pool:
            runs = list(pool.map(side_table, range(seeds), [strategy] * seeds, [model] * seeds))
        done = sum(1 for r in runs for o, _, _ in r if o == "done")
        first = sum(1 for r in runs if r and r[0][0] == "done")
        fallback = sum(1 for r in runs for _, _, s in r if s == "fixed") if strategy == "arplace" else 0
        print(f"side-table, {strategy:7s}: put-downs done {done}/{2 * seeds} planned "
              f"(first put-down {first}/{seeds}; {fallback} stood at FIXED's offset), "
              f"{time.perf_counter() - started:.0f} s wall", flush=True)


def calibration(n: int, seed: int, model: str | None, workers: int) -> None:
    """The put-down model's promised P against the outcome, per bin."""
    started = time.perf_counter()
    with ProcessPoolExecutor(workers) as pool:
        cases = list(pool.map(situation, [seed] * n, range(n), [model] * n))
    fetched = [c for c in cases if c["fetched"]]
    rated = [(p, o == "done") for c in fetched for o, p, s in c["puts"] if p is not None and s == "arplace"]
    fell_back = sum(1 for c in fetched for _, p, s in c["puts"] if s != "arplace")
    print(f"calibration: {n} situations, {len(fetched)} fetched, "
          f"{len(rated)} put-downs with a P, {fell_back} without (FIXED), "
          f"{time.perf_counter() - started:.0f} s wall")
    if not rated:
        return
    bins = stats.reliability_table([p for p, _ in rated], [y for _, y in rated], pipeline.BINS)
    print("| P | put-downs | mean P | observed | 95 % interval |")
    print("|---|---|---|---|---|")
    for b in bins:
        print(f"| {b.label} | {b.count} | {b.mean_predicted:.3f} | {b.observed:.3f} | "
              f"{b.ci_low:.2f}-{b.ci_high:.2f} |")
    mean_p = sum(p for p, _ in rated) / len(rated)
    print(f"mean P {mean_p:.3f}, observed {sum(y for _, y in rated) / len(rated):.3f}")


def main() -> None:
    """Parse the options and run the parts asked for."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", help="model file with put-down models (default: the shipped one)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds of the side-table comparison (0: none)")
    parser.add_argument("--calibration", type=int, default=0, metavar="N", help="situations of the calibration")
    parser.add_argument("--seed", type=int, default=0, help="seed of the calibration's situations")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.seeds:
        compare(args.seeds, args.model, args.workers)
    if args.calibration:
        calibration(args.calibration, args.seed, args.model, args.workers)


if __name__ == "__main__":
    main()
