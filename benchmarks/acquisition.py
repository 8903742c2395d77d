"""Benchmark of ARPlace data acquisition: a full grid, its costs, and a check of its pre-filters.

Run as `python3 benchmarks/acquisition.py --db FILE [--arm both] [--poses 4x4] [--grid 11x17]
[--workers N | --scheduler tcp://HOST:PORT] [--check all|N] [--maps]`; prints the acquisition
report (trials run against total, wall and CPU time, outcomes per arm), per object pose the
successes and whether a success touches the border of the base grid, and, with --check, the
physics outcome of pre-filtered cells (false negatives of the pre-filters).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from arplace.acquisition.acquire import TrialGrid, acquire, check_prefilter, load_dataset  # noqa: E402

CODES = {"": "#", "collision": "C", "unreachable": ".", "blocked": "b", "missed": "m",
         "slipped": "s", "too-close": "T"}


def pose_lines(grid: TrialGrid, db: str, arm: str, config: str, maps: bool) -> list[str]:
    """Per object pose: successes, trials, border contact; with `maps` the ASCII outcome map."""
    data = load_dataset(db, arm, config)
    nx, ny = grid.bases
    lines = []
    for pose in data.object_poses():
        d = data.at_object_pose(pose)
        ok = d.success.reshape(nx, ny)
        border = ok[0].any() or ok[-1].any() or ok[:, 0].any() or ok[:, -1].any()
        lines.append(f"  {arm} pose ({pose[0]:.2f} m, {pose[1]:+.2f} rad): {int(ok.sum())} successes, "
                     f"{int((~d.prefiltered).sum())} trials run"
                     f"{', success on the grid border' if border else ''}")
        if maps:
            codes = np.array([("p" if pre and why == "unreachable" else CODES.get(why, "?"))
                              for why, pre in zip(d.reasons, d.prefiltered)]).reshape(nx, ny)
            xs = np.unique(d.bases[:, 0])
            lines += [f"    x={x:+.2f} |{''.join(row)}|" for x, row in zip(xs, codes)]
    return lines


def main() -> None:
    """Run the acquisition and print its numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--db", required=True, help="SQLite file (resumed if it exists)")
    parser.add_argument("--arm", default="both", choices=["left", "right", "both"])
    parser.add_argument("--poses", default="4x4")
    parser.add_argument("--grid", default="11x17")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--scheduler")
    parser.add_argument("--check", help="run the physics on 'all' or N pre-filtered cells")
    parser.add_argument("--maps", action="store_true", help="print outcome maps per pose")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)

    grid = TrialGrid.from_sizes(args.poses, args.grid)
    start = time.perf_counter()
    report = acquire(grid, args.arm, db=args.db, workers=args.workers, scheduler=args.scheduler)
    print("\n".join(report.lines()))
    for summary in report.arms:
        print("\n".join(pose_lines(grid, args.db, summary.arm, report.config, args.maps)))
    if args.check:
        sample = None if args.check == "all" else int(args.check)
        check = check_prefilter(args.db, args.arm, config=report.config, sample=sample,
                                workers=args.workers, scheduler=args.scheduler)
        print("\n".join(check.lines()))
    print(f"total wall {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
