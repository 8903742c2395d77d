"""Benchmark of the projection layer: speed against the reference implementation, success maps,
two grasps from one base, and the example plans over many seeds.

    python3 benchmarks/projection.py                 # speed: whole process and reused world
    python3 benchmarks/projection.py --map [--show]  # success maps, right and left arm
    python3 benchmarks/projection.py --two-grasps    # two mugs from one base pose, 0.1-0.4 m apart
    python3 benchmarks/projection.py --seeds 40      # examples/two-cups.rpl and hold-and-place.rpl

Speed is measured as simulated seconds per wall second (and per CPU second, steadier on a
shared machine), interleaving the current projection with its reference implementation
(`World(..., fast=False)`: the robot's visual meshes loaded, the floor grid of the whole map
rebuilt cell by cell, free-space arm motions stepped in the physics, at Bullet's default step of
1/240 s) in one run. One core. Whole processes run with the project's bytecode compiled first
(as `pip install .` leaves it, or any earlier run where Python may write its cache); compiling
the project's modules at every start (PYTHONDONTWRITEBYTECODE set, no cache) adds about 0.1 s.
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402

PLAN_A = os.path.join(ROOT, "examples", "two-cups.rpl")
HOLD_AND_PLACE = os.path.join(ROOT, "examples", "hold-and-place.rpl")
CODES = {"success": "#", "collision": "C", "unreachable": ".", "blocked": "b", "missed": "m",
         "slipped": "s"}
MAP_X = np.linspace(-1.05, -0.25, 11)     # edge-frame base dx_rob
MAP_Y = np.linspace(-0.8, 1.2, 17)        # edge-frame base dy_rob for the right arm (mirrored for the left)
MAP_PSI = (-1.0, 0.0, 1.0)
PAIR_X = np.linspace(-1.05, -0.25, 9)     # two grasps: base dx_rob in front of table-1's edge
PAIR_Y = np.linspace(-1.0, 1.0, 21)

log = logging.getLogger("benchmarks.projection")


# -- one projection, as `rpl project` does it ------------------------------------------------

def run_once(plan_file: str, seed: int, fast: bool) -> None:
    """Project a plan file in a new world (fast or the reference) and print one line: what
    `rpl project` does, for timing whole processes."""
    from projection.world import World
    from projection.worldfile import load_world, used_world
    from rpl.program import program_from_forms
    from rpl.runs import run_plan
    from rpl.sexp import read_file

    forms = read_file(plan_file)
    program = program_from_forms(forms)
    spec = load_world(used_world(forms))
    with World(spec, seed, fast=fast) as world:
        run = run_plan(program, spec, seed, world=world)
        print(f"{'done' if run.result.success else 'FAILED'}: {run.duration:.1f} s simulated")


def _child(command: list[str]) -> tuple[float, float, float]:
    """(wall s, CPU s, simulated s) of one child process that prints '... X s simulated'."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run(command, capture_output=True, text=True, check=True, cwd=ROOT).stdout
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    simulated = float(out.split(" s simulated")[0].split()[-1])
    return wall, cpu, simulated


PACKAGES = ("rpl", "projection", "reasoning", "arplace", "rules")


def whole_process(repeats: int, seed: int) -> dict[str, list[tuple[float, float, float]]]:
    """Interleaved whole-process runs of Plan A: `rpl project` and this module's runner with the
    fast and the reference world, the project's bytecode compiled first (as `pip install .`
    leaves it, and as any earlier run leaves it where Python may write its cache)."""
    import compileall

    for package in PACKAGES:
        compileall.compile_dir(os.path.join(ROOT, package), quiet=1)
    rpl = os.path.join(os.path.dirname(sys.executable), "rpl")
    project = [rpl, "project", PLAN_A, "--seed", str(seed)]
    commands = {
        "rpl project (current)": project,
        "current": [sys.executable, __file__, "--run-once", str(seed)],
        "reference": [sys.executable, __file__, "--run-once", str(seed), "--reference"],
    }
    results: dict[str, list] = {k: [] for k in commands}
    for _ in range(repeats):
        for name, command in commands.items():
            results[name].append(_child(command))
    return results


def reused_world(repeats: int, seed: int) -> dict[str, list[tuple[float, float, float]]]:
    """Interleaved projections of Plan A in already-built worlds, fast and reference."""
    from projection.world import World
    from projection.worldfile import load_world, used_world
    from rpl.program import program_from_forms
    from rpl.runs import run_plan
    from rpl.sexp import read_file

    forms = read_file(PLAN_A)
    program = program_from_forms(forms)
    spec = load_world(used_world(forms))
    worlds = {"current": World(spec, seed), "reference": World(spec, seed, fast=False)}
    results: dict[str, list] = {k: [] for k in worlds}
    try:
        for world in worlds.values():
            run_plan(program, spec, seed, world=world)    # first-use costs (grid, OMPL import)
        for _ in range(repeats):
            for name, world in worlds.items():
                start, cpu = time.perf_counter(), time.process_time()
                run = run_plan(program, spec, seed, world=world)
                results[name].append((time.perf_counter() - start, time.process_time() - cpu, run.duration))
    finally:
        for world in worlds.values():
            world.close()
    return results


def _report(title: str, results: dict[str, list[tuple[float, float, float]]]) -> None:
    print(title)
    for name, runs in results.items():
        wall = statistics.median(r[0] for r in runs)
        cpu = statistics.median(r[1] for r in runs)
        sim = runs[0][2]
        print(f"  {name:24s} simulated {sim:5.1f} s, wall {wall:.3f} s ({sim / wall:4.0f}x), "
              f"CPU {cpu:.3f} s ({sim / cpu:4.0f}x)   "
              f"[median of {len(runs)}; wall min {min(r[0] for r in runs):.3f}]")


# -- success maps ------------------------------------------------------------------------------

def success_maps(solver_iterations: int | None = None) -> dict[tuple[str, float, int, int], str]:
    """Outcome of a noiseless trial at every base cell, both arms, every Δψ of MAP_PSI (Δx_obj 0.15).
    The left arm's grid is the mirror image of the right arm's (dy -> -dy)."""
    from projection.pickup_trials import run_trial
    from projection.world import SOLVER_ITERATIONS, World
    from projection.worlds import single_mug

    out = {}
    for dpsi in MAP_PSI:
        for arm, sign in (("right", 1.0), ("left", -1.0)):
            spec = single_mug(0.15, dpsi)
            with World(spec, 0, solver_iterations=solver_iterations or SOLVER_ITERATIONS) as world:
                mug = spec.objects[0].pose
                for i, x in enumerate(MAP_X):
                    for j, y in enumerate(MAP_Y):
                        outcome = run_trial(world, (x, sign * y, 0.0), mug, arm)
                        out[(arm, dpsi, i, j)] = outcome.reason or "success"
    return out


def map_report(maps: dict, show: bool) -> None:
    """Counts per arm and Δψ, and the cells where the left arm is not the mirror of the right."""
    for arm in ("right", "left"):
        for dpsi in MAP_PSI:
            counts: dict[str, int] = {}
            for i in range(len(MAP_X)):
                for j in range(len(MAP_Y)):
                    r = maps[(arm, dpsi, i, j)]
                    counts[r] = counts.get(r, 0) + 1
            print(f"  {arm:5s} dpsi {dpsi:+.0f}: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
            if show:
                for i, x in enumerate(MAP_X):
                    row = "".join(CODES.get(maps[(arm, dpsi, i, j)], "?") for j in range(len(MAP_Y)))
                    print(f"      dx={x:+.2f} |{row}|")
    mismatch: dict[tuple[str, str], int] = {}
    for dpsi in MAP_PSI:
        for i in range(len(MAP_X)):
            for j in range(len(MAP_Y)):
                a, b = maps[("right", dpsi, i, j)], maps[("left", -dpsi, i, j)]
                if a != b:
                    mismatch[(a, b)] = mismatch.get((a, b), 0) + 1
    total = len(MAP_PSI) * len(MAP_X) * len(MAP_Y)
    print(f"  left/right mirror mismatch: {sum(mismatch.values())} of {total} cells "
          f"({', '.join(f'{a} right / {b} left: {n}' for (a, b), n in sorted(mismatch.items())) or 'none'})")


# -- two grasps from one base pose -----------------------------------------------------------------

def two_grasps(separation: float, show: bool) -> dict[str, int]:
    """Left arm picks cup-1, then the right arm cup-2, from each base cell (handles facing the
    robot, exact beliefs); counts of 'both' and of the first failure by arm and reason."""
    from projection import navigation
    from projection.arm.manipulation import LIFTED_HEIGHT, pick_up
    from projection.world import World
    from projection.worlds import two_cups

    spec = two_cups(separation, 0.0)
    counts: dict[str, int] = {}
    with World(spec, 0) as world:
        for x in PAIR_X:
            row = ""
            for y in PAIR_Y:
                world.reset()
                base = (0.6 + x, y, 0.0)
                navigation.teleport(world, base)
                world.beliefs.arrive(base)
                result = "both"
                for cup, arm in (("cup-1", "left"), ("cup-2", "right")):
                    outcome = pick_up(world, cup, arm, spec.object(cup).pose)
                    if not outcome.success:
                        result = f"{arm} {outcome.reason}"
                        break
                if result == "both" and world.object_height_above_table("cup-1") <= LIFTED_HEIGHT:
                    result = "left dropped"
                counts[result] = counts.get(result, 0) + 1
                row += "#" if result == "both" else CODES.get(result.split()[1], "?")
            if show:
                print(f"      dx={x:+.2f} |{row}|")
    return counts


# -- example plans over seeds ----------------------------------------------------------------------

def seeds(plan_file: str, n: int) -> None:
    """Project a plan for seeds 0..n-1: how many are done, and each failure."""
    from projection.worldfile import load_world, used_world
    from rpl.program import program_from_forms
    from rpl.runs import run_plan
    from rpl.sexp import read_file

    forms = read_file(plan_file)
    program = program_from_forms(forms)
    spec = load_world(used_world(forms))
    done, failures = 0, []
    for seed in range(n):
        with run_plan(program, spec, seed) as run:
            if run.result.success:
                done += 1
            else:
                failures.append(f"seed {seed}: {run.result.why_failed()}")
    print(f"  {os.path.relpath(plan_file, ROOT)}, seeds 0-{n - 1}: {done} of {n} done")
    for f in failures:
        print(f"    {f}")


def main() -> None:
    """Run the chosen parts of the benchmark and print their numbers."""
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5,
                        help="interleaved repeats of each speed measurement")
    parser.add_argument("--map", action="store_true",
                        help="success maps of both arms and their mirror mismatch")
    parser.add_argument("--solver-iterations", type=int, help="physics solver iterations for --map")
    parser.add_argument("--two-grasps", action="store_true",
                        help="two grasps from one base, mugs 0.1-0.4 m apart")
    parser.add_argument("--seeds", type=int, metavar="N", help="project the example plans for seeds 0..N-1")
    parser.add_argument("--show", action="store_true", help="print the maps as ASCII")
    parser.add_argument("--run-once", type=int, metavar="SEED", help=argparse.SUPPRESS)
    parser.add_argument("--reference", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.run_once is not None:
        run_once(PLAN_A, args.run_once, fast=not args.reference)
        return
    if args.map:
        start = time.perf_counter()
        maps = success_maps(args.solver_iterations)
        print(f"success maps, dx_obj 0.15, base dx_rob {MAP_X[0]}..{MAP_X[-1]} "
              f"x dy_rob {MAP_Y[0]}..{MAP_Y[-1]} "
              f"(mirrored for the left arm), {len(maps)} trials in {time.perf_counter() - start:.0f} s:")
        map_report(maps, args.show)
    if args.two_grasps:
        print(f"two grasps from one base (left then right), handles facing the robot, "
              f"{len(PAIR_X)} x {len(PAIR_Y)} base cells:")
        for separation in (0.1, 0.2, 0.3, 0.4):
            counts = two_grasps(separation, args.show)
            print(f"  {separation:.1f} m apart: both grasps in {counts.get('both', 0)} cells; "
                  + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()) if k != "both"))
    if args.seeds:
        print("example plans over seeds:")
        seeds(PLAN_A, args.seeds)
        seeds(HOLD_AND_PLACE, args.seeds)
    if not (args.map or args.two_grasps or args.seeds):
        _report("Plan A (examples/two-cups.rpl), whole process:", whole_process(args.repeats, 0))
        _report("Plan A in an already-built world (what the planner does per candidate):",
                reused_world(args.repeats, 0))


if __name__ == "__main__":
    main()
