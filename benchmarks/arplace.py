"""Benchmark of the on-line ARPlace computation: one ARPlace of 100 samples, one boundary.

Run as `python3 benchmarks/arplace.py [--model M] [--runs N]`; prints medians (with a model that
has a grasp tolerance, also the ARPlace with the grasp-time term). Without --model it
learns a model from the synthetic acquisition (`arplace.acquisition.synthetic`, a few seconds).
The baseline, measured in the same run, is the same ARPlace with the histogram counted by a point-in-polygon
test of every cell centre against every boundary (matplotlib.path, the rasteriser's reference).
The paper's example belief: (Δx, y, Δψ) = (0.2, 0, 1.5), σ 0.03 m, 0.03 m, 0.30 rad; σ_rob 0.05 m.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from arplace.acquisition.synthetic import synthetic_dataset  # noqa: E402
from arplace.learning.learn import learn  # noqa: E402
from arplace.online import model as online_model  # noqa: E402
from arplace.online.modelfile import load_model  # noqa: E402

OBJ_MEAN = (0.2, 0.0, 1.5)
OBJ_COV = np.diag([0.03 ** 2, 0.03 ** 2, 0.30 ** 2])
ROB_COV = np.diag([0.05 ** 2, 0.05 ** 2])


def point_in_polygon_counts(polygons: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                            weights: np.ndarray | None = None) -> np.ndarray:
    """The baseline histogram: matplotlib's point-in-polygon test of every cell per polygon."""
    from matplotlib.path import Path

    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    w = np.ones(len(polygons)) if weights is None else weights
    out = np.zeros(len(pts))
    for poly, wi in zip(polygons, w):
        out += wi * Path(poly).contains_points(pts)
    return out.reshape(gx.shape)


def median_time(fn, runs: int) -> float:
    """Median wall time (s) of `runs` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its numbers."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", help="model file (default: learn one from synthetic trials)")
    ap.add_argument("--runs", type=int, default=200, help="timed calls per measurement")
    ap.add_argument("--arm", default="right")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    if args.model:
        model = load_model(args.model)
    else:
        t = time.perf_counter()
        model = learn(synthetic_dataset(args.arm))
        print(f"learned a synthetic {args.arm}-arm model in {time.perf_counter() - t:.1f} s")
    arm = model.arm(args.arm)

    def place():
        return model.arplace(OBJ_MEAN, OBJ_COV, ROB_COV, samples=100, seed=0, arm=args.arm)

    fast = median_time(place, args.runs)
    shape = place().shape
    boundary = median_time(lambda: arm.boundary(0.2, 1.5), args.runs * 20)
    slow = median_time(lambda: _baseline_place(model, args.arm), max(args.runs // 10, 5))
    check = np.abs(place().probabilities - _baseline_place(model, args.arm).probabilities).max()
    print(f"ARPlace, 100 samples, {shape[0]} x {shape[1]} cells of 2.5 cm: median "
          f"{fast * 1e3:.2f} ms (scan-line) vs {slow * 1e3:.2f} ms (point-in-polygon baseline): "
          f"{slow / fast:.1f}x faster; largest difference {check:.1e}")
    print(f"one boundary reconstruction (regression -> PDM): median {boundary * 1e6:.1f} µs")
    if args.arm in model.tolerances:
        from arplace.online.tolerance import Perception

        look = Perception(0.005, 0.005, 0.03, 0.05)  # the worlds' default noise

        def grounded():
            return model.arplace(OBJ_MEAN, OBJ_COV, ROB_COV, samples=100, seed=0, arm=args.arm,
                                 perception=look)

        with_look = median_time(grounded, args.runs)
        print(f"ARPlace with the grasp-time term (the look's error): median {with_look * 1e3:.2f} ms "
              f"({with_look / fast:.2f}x the ARPlace without it)")
    else:
        print("the model has no grasp tolerance: the grasp-time term is not measured")
    return 0


def _baseline_place(model, arm: str):
    """The benchmark's ARPlace with the baseline histogram."""
    original = online_model.rasterise
    online_model.rasterise = point_in_polygon_counts
    try:
        return model.arplace(OBJ_MEAN, OBJ_COV, ROB_COV, samples=100, seed=0, arm=arm)
    finally:
        online_model.rasterise = original


if __name__ == "__main__":
    sys.exit(main())
