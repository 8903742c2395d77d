"""Compute the ARPlace of an object pose belief: where to stand to grasp it, with what chance.

The object is given in the frame of its table edge (`--object DX,DPSI`: its distance from the
edge in metres and its handle direction in radians, 0 facing the robot; `--y` its position along
the edge), with standard deviations of the belief (`--obj-sigma SX,SY,SPSI`) and of the robot's
position (`--rob-sigma S`). Prints the best cell (x from the edge into the table, negative in
front of it; y along it; P the probability of success) and, on a terminal, a text heat map.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings

from rpl.cli import EXIT_OK, say
from rpl.cli.arguments import (MAX_ANGLE_SIGMA, MAX_POSITION_SIGMA, MAX_SAMPLES, check_outputs, integer,
                               number, numbers, output_file, seed)
from rpl.sexp import InputError


MAX_DISTANCE = 100.0
"""The largest |value| of --object and --y (metres or radians): far beyond any table."""

OBJ_SIGMA_MAX = (MAX_POSITION_SIGMA, MAX_POSITION_SIGMA, MAX_ANGLE_SIGMA)
"""The largest standard deviations of --obj-sigma."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl place`."""
    parser.add_argument("--object", type=numbers(2, None, (MAX_DISTANCE, MAX_DISTANCE)), required=True,
                        metavar="DX,DPSI", help="the object's distance from the edge (m) and handle "
                                                f"direction (rad), each at most {MAX_DISTANCE:g}")
    parser.add_argument("--y", type=number(-MAX_DISTANCE, MAX_DISTANCE), default=0.0,
                        help=f"the object's position along the edge (m, within ±{MAX_DISTANCE:g}; default 0)")
    parser.add_argument("--obj-sigma", type=numbers(3, 0.0, OBJ_SIGMA_MAX), default=(0.0, 0.0, 0.0),
                        metavar="SX,SY,SPSI",
                        help="standard deviations of the object belief (m, m, rad; default 0; at "
                             f"most {MAX_POSITION_SIGMA:g}, {MAX_POSITION_SIGMA:g}, {MAX_ANGLE_SIGMA:.2f})")
    parser.add_argument("--rob-sigma", type=number(0.0, MAX_POSITION_SIGMA), default=0.0, metavar="S",
                        help=f"standard deviation of the robot's position (m, 0 to {MAX_POSITION_SIGMA:g}; "
                             "default 0)")
    parser.add_argument("--arm", choices=("left", "right"), default="right")
    parser.add_argument("--samples", type=integer(1, MAX_SAMPLES), default=100,
                        help=f"Monte Carlo samples, 1 to {MAX_SAMPLES:,} (default 100)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the sampling, 0 to 2^63 - 1 (default 0)")
    parser.add_argument("--model", metavar="M.npz", help="model file (default: the shipped model)")
    parser.add_argument("--png", type=output_file, metavar="P.png", help="draw the ARPlace as a heat map here")


def run(args: argparse.Namespace) -> int:
    """Compute the place and print it."""
    import numpy as np

    import scipy.ndimage  # noqa: F401 (imported before the clock starts: its import is not the ARPlace's time)

    from arplace.errors import ExtrapolationWarning
    from arplace.online.modelfile import load_model
    from arplace.textmap import text_map

    check_outputs([args.model], {"--png": args.png}, {"--png": ".png"})
    try:
        model = load_model(args.model)
    except ValueError as e:
        raise InputError(str(e)) from None
    dx, dpsi = args.object
    cov = np.diag(np.square(args.obj_sigma))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ExtrapolationWarning)
        start = time.perf_counter()
        try:
            place = model.arplace((dx, args.y, dpsi), cov, np.eye(2) * args.rob_sigma ** 2,
                                  samples=args.samples, seed=args.seed, arm=args.arm)
        except ValueError as e:
            raise InputError(str(e)) from None
        elapsed = (time.perf_counter() - start) * 1000
    notes = [str(w.message) for w in caught if issubclass(w.category, ExtrapolationWarning)]
    x, y, p = place.best()
    if args.png:
        from arplace.plots import plot_arplace

        plot_arplace(place, args.png)
    if args.json:
        say(json.dumps({"ok": True, "best": [round(x, 4), round(y, 4), round(p, 4)],
                        "shape": list(place.probabilities.shape), "elapsed_ms": round(elapsed, 3),
                        "warnings": notes, "png": args.png}))
        return EXIT_OK
    for note in notes:
        say(f"warning: {note}", file=sys.stderr)
    say(f"best: x {x:+.3f} m, y {y:+.3f} m, P {p:.2f} ({args.arm} arm; "
        f"{place.probabilities.shape[0]} x {place.probabilities.shape[1]} cells, {elapsed:.1f} ms)")
    if sys.stdout.isatty():
        say(text_map(place))
    return EXIT_OK
