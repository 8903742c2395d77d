"""The memory of every command at the largest accepted values of the options that scale it.

Run as `python3 benchmarks/memory.py [NAME...]` (names: the rows below; default all, about 15
minutes on two cores). Each command runs in a process limited to 4 GiB of address space
(`prlimit --as`, as RLIMIT_AS: an allocation past it fails), and its peak memory is measured
as the largest resident size of the whole process tree (the command and its worker
processes), sampled every 0.1 s. Options that only scale the time (the number of trials,
seeds, distances, runs: each trial's data is a few hundred bytes, and trials are submitted a
window at a time, `rpl.evaluation.physical_trials.IN_FLIGHT`) are kept small, the others at
their largest values. `learn` and `accuracy` label their base positions by the synthetic success
region (`arplace.acquisition.synthetic`) instead of the physics, which for 320,000 and 20,000
positions would take hours; their learning, SVMs, models and plots are real.
Prints one markdown row per command: exit code, peak of the tree, wall time; then what one
trial of an experiment keeps until its table is made (its inputs, its result, the model's
prediction), measured on 100,000 of them, and so what the largest trial counts add.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import psutil

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIMIT = 4 << 30
"""The address-space limit of each command (4 GiB)."""

EXAMPLE = os.path.join(ROOT, "examples", "two-cups.rpl")
SIGMAS = ",".join(f"{0.1 * k:.1f}" for k in range(1, 11))  # ten levels, the largest 1.0

LEFT_RECURSION = "(<- (p ?x) (p ?y) (q ?y ?x))\n(<- (q 1 2))\n"

SYNTHETIC = """
import contextlib, sys
from concurrent.futures import ThreadPoolExecutor
from arplace.acquisition import acquire
from arplace.acquisition.executors import ExecutorChoice
from tests.rpl.test_learn_place import synthetic_cells

@contextlib.contextmanager
def threads(self):
    with ThreadPoolExecutor(1) as ex:
        yield ex

acquire.evaluate_cells = synthetic_cells
ExecutorChoice.open = threads
from rpl.cli import main
sys.exit(main(sys.argv[1:]))
"""

COMMANDS = {  # name: (arguments of `python -m rpl`, or of a script with "-c"; what is at its largest)
    "place": (["place", "--object", "0.2,1.5", "--obj-sigma", "1,1,3.14159", "--rob-sigma", "1",
               "--samples", "100000", "--png", "{tmp}/p.png"],
              "--samples 100,000, every sigma at its largest"),
    "robustness": (["evaluate", "robustness", "--sigmas", SIGMAS, "--trials", "2", "--workers", "2",
                    "--out", "{tmp}/rob"],
                   "10 sigmas up to 1.0 (30 bars), 2 trials per bar"),
    "calibration": (["evaluate", "calibration", "--poses", "1000", "--trials-per-pose", "1", "--workers", "2"],
                    "--poses 1,000 (2 ARPlaces each), 1 trial per pose"),
    "calibration-sigmas": (["evaluate", "calibration", "--poses", "20", "--trials-per-pose", "1",
                            "--obj-sigma", "1,1,3.14159", "--rob-sigma", "1", "--workers", "2"],
                           "every sigma at its largest (a second an ARPlace), 20 poses"),
    "accuracy": (["-c", SYNTHETIC, "evaluate", "accuracy", "--train", "10000", "--test", "10000",
                  "--repeats", "1", "--sizes", "10000", "--workers", "1"],
                 "--train 10,000 --test 10,000 (SVMs on 10,000 positions), synthetic labels"),
    "pipeline": (["evaluate", "pipeline", "--runs", "4", "--workers", "2"], "4 runs (a run keeps a few KB)"),
    "plan-ab": (["evaluate", "plan-ab", "--distances", "0.4:0.4:0.1", "--seeds", "50",
                 "--held-out", "50"], "--seeds 50 --held-out 50 (every trace kept), one distance"),
    "transform": (["transform", EXAMPLE, "--seeds", "50", "--iterations", "20", "-o", "{tmp}/b.rpl",
                   "--html", "{tmp}/b.html"], "--seeds 50 --iterations 20"),
    "project-video": (["project", EXAMPLE, "--video", "{tmp}/v.gif", "--video-fps", "30",
                       "--html", "{tmp}/r.html"], "--video-fps 30 as GIF (frames kept until written)"),
    "query": (["query", "--memory-limit", "3072", "-f", "{tmp}/left.rpl", "(p ?x)"],
              "--memory-limit 3072 against a runaway left recursion"),
    "learn": (["-c", SYNTHETIC, "learn", "--arm", "right", "--poses", "10x10", "--grid", "40x40",
               "--workers", "1", "--tolerance-configs", "0", "--db", "{tmp}/d.sqlite", "-o",
               "{tmp}/m.npz", "--plots", "{tmp}/plots"],
              "--poses 10x10 --grid 40x40 (160,000 cells), synthetic labels"),
}


def tree_rss(process: psutil.Process) -> int:
    """Resident bytes of `process` and all its descendants."""
    total = 0
    for p in [process, *process.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.Error:
            pass
    return total


def measure(args: list[str], tmp: str) -> tuple[int, int, float]:
    """Exit code, peak resident bytes of the process tree, wall seconds."""
    words = [a.replace("{tmp}", tmp) for a in args]
    command = [sys.executable, *(words if words[0] == "-c" else ["-m", "rpl", *words])]
    env = {**os.environ, "PYTHONPATH": ROOT}
    started = time.perf_counter()
    with open(os.path.join(tmp, "out.txt"), "w") as out:
        child = subprocess.Popen(["prlimit", f"--as={LIMIT}", *command], stdout=out,
                                 stderr=subprocess.STDOUT, env=env, cwd=tmp)
        process, peak = psutil.Process(child.pid), 0
        while child.poll() is None:
            peak = max(peak, tree_rss(process))
            time.sleep(0.1)
    return child.returncode, peak, time.perf_counter() - started


def trial_bytes(n: int = 100_000) -> float:
    """Resident bytes that one physical trial of an experiment keeps until its table is made."""
    sys.path.insert(0, ROOT)
    from rpl.evaluation.physical_trials import PhysicalTrial, TrialResult

    def resident() -> int:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

    before = resident()
    kept = [(PhysicalTrial("right", (0.1 * i, 0.2, 0.3), (0.4, 0.5 * i, 0.6), (0.7, 0.8, 0.9 * i),
                           (1.0 * i, 1.1, 1.2)), TrialResult(i % 2 == 0, "", 1.0 * i, 0.01 * i), 0.5 * i)
            for i in range(n)]
    per_trial = (resident() - before) / len(kept)
    return per_trial


def main(names: list[str]) -> None:
    print("| command | at its largest | exit | peak memory (MB) | wall (s) |")
    print("|---|---|---|---|---|")
    for name in names or COMMANDS:
        args, what = COMMANDS[name]
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(tmp, "left.rpl"), "w") as f:
                f.write(LEFT_RECURSION)
            code, peak, wall = measure(args, tmp)
            if code not in (0, 1):
                with open(os.path.join(tmp, "out.txt")) as f:
                    print(f.read()[-800:], file=sys.stderr)
        print(f"| {name} | {what} | {code} | {peak / 1e6:,.0f} | {wall:.0f} |", flush=True)
    per_trial = trial_bytes()
    print(f"\na trial kept until its table is made: {per_trial:.0f} bytes; robustness at 10 sigmas and "
          f"10,000 trials per bar (900,000 trials) keeps {900_000 * per_trial / 1e6:,.0f} MB of them, "
          f"calibration at 1,000 poses x 100 trials {101_000 * per_trial / 1e6:,.0f} MB")


if __name__ == "__main__":
    main(sys.argv[1:])
