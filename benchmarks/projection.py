"""Benchmark of the projection layer: trial cost, memory growth, Plan A's simulated/wall ratio.

Run as `python3 benchmarks/projection.py [--trials N] [--map] [--two-cups]`; prints numbers.
One process, one core.
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from projection import grasping, manipulation  # noqa: E402
from projection.locations import fixed_base_pose  # noqa: E402
from projection.trials import reset_world, run_trial  # noqa: E402
from projection.world import World  # noqa: E402
from projection.worlds import TWO_CUPS_BASE, single_mug, two_cups  # noqa: E402

log = logging.getLogger("benchmarks.projection")

CODES = {"": "#", "collision": "C", "unreachable": ".", "blocked": "b", "missed": "m", "slipped": "s"}
GRID_X = np.linspace(-1.05, -0.25, 11)
GRID_Y = np.linspace(-0.8, 1.2, 17)


def rss_mb() -> float:
    """Current resident set size in MB (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def success_map(world: World, arm: str = "right") -> tuple[list[str], dict[str, float]]:
    """ASCII map of trial outcomes over the 11 x 17 grid of base poses (edge frame)."""
    mug = world.spec.objects[0].pose
    ys = GRID_Y if arm == "right" else -GRID_Y[::-1]
    rows, counts = [], {}
    planning = [0.0]
    original = grasping.plan_cartesian

    def timed(*args, **kwargs):
        t = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            planning[0] += time.perf_counter() - t

    manipulation.grasping.plan_cartesian = timed
    steps0 = world.profile["steps"]
    start = time.perf_counter()
    try:
        for x in GRID_X:
            row = ""
            for y in ys:
                outcome = run_trial(world, (x, y, 0.0), mug, arm)
                row += CODES.get(outcome.reason, "?")
                counts[outcome.reason or "success"] = counts.get(outcome.reason or "success", 0) + 1
            rows.append(f"  x={x:+.2f} |{row}|")
    finally:
        manipulation.grasping.plan_cartesian = original
    wall = time.perf_counter() - start
    n = len(GRID_X) * len(GRID_Y)
    stats = {"wall_per_trial_ms": 1e3 * wall / n, "planning_per_trial_ms": 1e3 * planning[0] / n,
             "steps_per_trial": (world.profile["steps"] - steps0) / n, **counts}
    return rows, stats


def step_cost_us(world: World, n: int = 480) -> float:
    """Wall microseconds per physics step with the robot idle."""
    reset_world(world)
    start = time.perf_counter()
    world.step(n)
    return 1e6 * (time.perf_counter() - start) / n


def memory_growth(world: World, trials: int) -> tuple[float, float, float]:
    """(RSS growth MB, trials/s, mean wall ms) over `trials` trials on varied base poses."""
    mug = world.spec.objects[0].pose
    rng = np.random.default_rng(7)
    bases = np.column_stack([rng.uniform(-0.9, -0.3, trials), rng.uniform(-0.4, 1.0, trials)])
    for b in bases[:20]:
        run_trial(world, (b[0], b[1], 0.0), mug, "right")
    before = rss_mb()
    start = time.perf_counter()
    for b in bases:
        run_trial(world, (b[0], b[1], 0.0), mug, "right")
    wall = time.perf_counter() - start
    return rss_mb() - before, trials / wall, 1e3 * wall / trials


def plan_a(seed: int) -> tuple[float, float, list[tuple[str, bool, str]]]:
    """Perceive cup-1, navigate (FIXED), pick up left; the same for cup-2 with the right arm."""
    spec = two_cups()
    with World(spec, seed) as world:
        world.planning  # noqa: B018 (build the planning scene outside the timed run)
        steps = []
        start = time.perf_counter()
        for cup, arm in (("cup-1", "left"), ("cup-2", "right")):
            seen = world.perceive(cup)
            steps.append(("perceive " + cup, seen.success, seen.reason))
            if not seen.success:
                continue
            goal = fixed_base_pose(spec, seen.belief.mean, arm, "table-1")
            nav = world.navigate(goal)
            steps.append(("navigate", nav.success, nav.reason))
            picked = world.pick_up(cup, arm)
            steps.append((f"pick-up {cup} {arm}", picked.success, picked.reason))
        wall = time.perf_counter() - start
        return world.time, wall, steps


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLAN_FILE = os.path.join(ROOT, "examples", "two-cups.rpl")


def plan_a_interpreted(seed: int) -> tuple[float, float, float, bool]:
    """examples/two-cups.rpl through the plan interpreter, as `rpl project` runs it.

    Returns (simulated s, wall s of the run, wall s including building the world, success).
    """
    from projection.worldfile import load_world, used_world
    from rpl.program import load_program
    from rpl.projector import project
    from rpl.sexp import read_file

    program = load_program([PLAN_FILE])
    spec = load_world(used_world(read_file(PLAN_FILE)))
    start = time.perf_counter()
    with World(spec, seed) as world:
        world.planning  # noqa: B018 (built on first use; counted in the total, not in the run)
        run = project(program, spec, seed, world=world)
    return run.duration, run.wall_time, time.perf_counter() - start, run.result.success


def reset_versus_reload(trials: int) -> tuple[float, float]:
    """Wall seconds per trial with saveState/restoreState (ours) and with a fresh world (baseline)."""
    spec = single_mug(0.15, 0.0)
    base = (-0.6, 0.35, 0.0)
    mug = spec.objects[0].pose
    with World(spec, 0) as world:
        start = time.perf_counter()
        for _ in range(trials):
            run_trial(world, base, mug, "right")
        reset = (time.perf_counter() - start) / trials
    start = time.perf_counter()
    for _ in range(trials):
        with World(spec, 0) as fresh:
            run_trial(fresh, base, mug, "right")
    return reset, (time.perf_counter() - start) / trials


def two_cups_from_one_base(separation: float, turn: float, base: tuple[float, float, float]) -> str:
    """Pick cup-1 (left) then cup-2 (right) from one base pose, exact beliefs; 'OK' or the failure."""
    spec = two_cups(separation, turn)
    with World(spec, 0) as world:
        reset_world(world)
        from projection import navigation

        navigation.teleport(world, base)
        world.robot_belief = base
        for cup, arm in (("cup-1", "left"), ("cup-2", "right")):
            pose = spec.object(cup).pose
            outcome = world.pick_up(cup, arm, pose)
            if not outcome.success:
                return f"{arm}:{outcome.reason}"
        if world.object_height_above_table("cup-1") <= manipulation.LIFTED_HEIGHT:
            return "cup-1 dropped"
        return "OK"


def determinism(seed_a: int, seed_b: int) -> tuple[bool, bool]:
    """(same seed gives identical logs, different seeds give different perception noise)."""
    def run(seed: int) -> list:
        spec = two_cups()
        with World(spec, seed) as world:
            for cup, arm in (("cup-1", "left"), ("cup-2", "right")):
                seen = world.perceive(cup)
                world.navigate(fixed_base_pose(spec, seen.belief.mean, arm, "table-1"))
                world.pick_up(cup, arm)
            return [(r.time, r.kind, r.data) for r in world.log]

    a1, a2, b = run(seed_a), run(seed_a), run(seed_b)
    return a1 == a2, a1 != b


def main() -> None:
    """Run the benchmark and print its numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=1000, help="trials for the memory test")
    parser.add_argument("--map", action="store_true", help="print the 11 x 17 success map")
    parser.add_argument("--two-cups", action="store_true", help="check the two-cup base pose")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)

    world = World(single_mug(0.15, 0.0), 0)
    print(f"physics step, robot idle: {step_cost_us(world):.0f} us")
    rows, stats = success_map(world)
    if args.map:
        print("success map, right arm, mug at dx_obj=0.15 m, dpsi_obj=0 (handle to the robot);")
        print("rows: base dx_rob -1.05..-0.25 m, columns: base dy_rob -0.80..+1.20 m (0.125 m)")
        print("'#' success, 'C' collision, '.' unreachable (no IK), 'b' blocked (IK only in collision)")
        print("\n".join(rows))
    print("grid trials: " + ", ".join(f"{k}={v:.1f}" if isinstance(v, float) else f"{k}={v}"
                                      for k, v in stats.items()))
    growth, rate, mean_ms = memory_growth(world, args.trials)
    print(f"{args.trials} trials: {rate:.1f} trials/s on one core ({mean_ms:.1f} ms each), "
          f"RSS growth {growth:.1f} MB, peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3:.0f} MB")
    world.close()
    with World(single_mug(0.15, 0.0), 0, solver_iterations=20) as fast:
        _, fast_stats = success_map(fast)
        print(f"grid trials with solver_iterations=20: {fast_stats['wall_per_trial_ms']:.1f} ms each, "
              f"success={fast_stats.get('success', 0)}")

    for seed in (0, 3):
        sim, wall, steps = plan_a(seed)
        done = ", ".join(f"{name} {'ok' if ok else reason}" for name, ok, reason in steps)
        print(f"Plan A seed {seed}: simulated {sim:.1f} s, wall {wall:.2f} s, ratio {sim / wall:.0f}x ({done})")

    for seed in (0, 3):
        sim, wall, total, ok = plan_a_interpreted(seed)
        print(f"Plan A through the interpreter (examples/two-cups.rpl) seed {seed}: "
              f"{'done' if ok else 'failed'}, simulated {sim:.1f} s, wall {wall:.2f} s, ratio {sim / wall:.0f}x; "
              f"with building the world {total:.2f} s, ratio {sim / total:.0f}x")

    reset, reload = reset_versus_reload(20)
    print(f"trial with saveState/restoreState {reset * 1e3:.0f} ms, with a fresh world (baseline) "
          f"{reload * 1e3:.0f} ms: {reload / reset:.1f}x faster")

    same, different = determinism(0, 1)
    print(f"determinism: same seed identical log {same}, different seeds differ {different}")
    if args.two_cups:
        for sep in (0.3, 0.4, 0.5):
            print(f"two cups {sep} m apart, handles turned 0.5 rad, base {TWO_CUPS_BASE}: "
                  f"{two_cups_from_one_base(sep, 0.5, TWO_CUPS_BASE)}")


if __name__ == "__main__":
    main()
