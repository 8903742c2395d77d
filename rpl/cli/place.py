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
from rpl.cli.arguments import check_outputs, numbers, positive
from rpl.sexp import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl place`."""
    parser.add_argument("--object", type=numbers(2), required=True, metavar="DX,DPSI",
                        help="the object's distance from the edge (m) and handle direction (rad)")
    parser.add_argument("--y", type=float, default=0.0, help="the object's position along the edge (m)")
    parser.add_argument("--obj-sigma", type=numbers(3), default=(0.0, 0.0, 0.0), metavar="SX,SY,SPSI",
                        help="standard deviations of the object belief (m, m, rad; default 0)")
    parser.add_argument("--rob-sigma", type=float, default=0.0, metavar="S",
                        help="standard deviation of the robot's position (m; default 0)")
    parser.add_argument("--arm", choices=("left", "right"), default="right")
    parser.add_argument("--samples", type=positive, default=100, help="Monte Carlo samples (default 100)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sampling (default 0)")
    parser.add_argument("--model", metavar="M.npz", help="model file (default: the shipped model)")
    parser.add_argument("--png", metavar="P.png", help="draw the ARPlace as a heat map here")


def run(args: argparse.Namespace) -> int:
    """Compute the place and print it."""
    import numpy as np

    import scipy.ndimage  # noqa: F401 (imported before the clock starts: its import is not the ARPlace's time)

    from arplace.errors import ExtrapolationWarning
    from arplace.online.modelfile import load_model
    from arplace.textmap import text_map

    check_outputs([args.model], {"--png": args.png}, {"--png": ".png"})
    if args.rob_sigma < 0 or any(s < 0 for s in args.obj_sigma):
        raise InputError("standard deviations must be non-negative")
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
    if args.png:
        say(f"picture: {args.png}")
    return EXIT_OK
