"""Compute the ARPlace of an object pose belief: where to stand to grasp it, with what chance.

The object is given in the frame of its table edge (`--object DX,DPSI`: its distance from the
edge in metres and its handle direction in radians, 0 facing the robot; `--y` its position along
the edge), with standard deviations of the belief (`--obj-sigma SX,SY,SPSI`) and of the robot's
position (`--rob-sigma S`). Prints the best cell (x from the edge into the table, negative in
front of it; y along it; P the probability of success) and, on a terminal, a text heat map.

`--to put-down` computes the put-down ARPlace instead: `--object` is then the target pose of the
mug held in `--arm` (its handle's direction), `--other-hand` what the other hand does meanwhile.
With `--pick DX,Y,DPSI` it is merged with the pick-up ARPlace of an object at that pose at the
same edge, for the same arm (pick there, put down here, without moving the base; section 4.4):
both places and the merged one are printed, and `--png` draws the three side by side.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings

from rpl.cli import EXIT_OK, say
from rpl.cli.arguments import (MAX_ANGLE_SIGMA, MAX_POSITION_SIGMA, MAX_SAMPLES, check_outputs, integer,
                               number, numbers, output_file, robot_name, seed)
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
    parser.add_argument("--arm", metavar="ARM", help="an arm of the model (default: its first, e.g. right)")
    parser.add_argument("--to", choices=("pick-up", "put-down"), default="pick-up",
                        help="the action: grasp the object (default) or put the held mug down at --object")
    parser.add_argument("--other-hand", choices=("free", "holding"), default="free",
                        help="--to put-down: the other hand free (default) or holding a mug")
    parser.add_argument("--pick", type=numbers(3, None, (MAX_DISTANCE, MAX_DISTANCE, MAX_DISTANCE)),
                        metavar="DX,Y,DPSI", help="--to put-down: merge with the pick-up of an object "
                                                  "at this pose of the same edge (same arm)")
    parser.add_argument("--pick-sigma", type=numbers(3, 0.0, OBJ_SIGMA_MAX), default=(0.0, 0.0, 0.0),
                        metavar="SX,SY,SPSI", help="standard deviations of the --pick object's belief "
                                                   "(default 0)")
    parser.add_argument("--samples", type=integer(1, MAX_SAMPLES), default=100,
                        help=f"Monte Carlo samples, 1 to {MAX_SAMPLES:,} (default 100)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the sampling, 0 to 2^63 - 1 (default 0)")
    parser.add_argument("--model", metavar="M.npz", help="model file (default: the model shipped for --robot)")
    parser.add_argument("--robot", type=robot_name, metavar="NAME",
                        help="the shipped robot whose shipped model --model defaults to (default "
                             "two-panda; `rpl robots` lists them)")
    parser.add_argument("--png", type=output_file, metavar="P.png", help="draw the ARPlace as a heat map here")


def run(args: argparse.Namespace) -> int:
    """Compute the place and print it."""
    import numpy as np

    import scipy.ndimage  # noqa: F401 (imported before the clock starts: its import is not the ARPlace's time)

    from arplace.errors import ExtrapolationWarning
    from arplace.online.modelfile import load_model, shipped_model_path
    from arplace.online.place import merge
    from arplace.textmap import text_map

    check_outputs([args.model], {"--png": args.png}, {"--png": ".png"})
    if args.to == "pick-up" and (args.pick is not None or args.other_hand != "free"):
        raise InputError("--pick and --other-hand go with --to put-down")
    try:
        model = load_model(args.model or shipped_model_path(args.robot))
    except ValueError as e:
        raise InputError(str(e)) from None
    if args.arm is None:
        args.arm = next(iter(model.arms))
    elif args.arm not in model.arms:
        raise InputError(f"--arm {args.arm}: the model has no such arm (arms: {', '.join(model.arms)})")
    dx, dpsi = args.object
    cov = np.diag(np.square(args.obj_sigma))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ExtrapolationWarning)
        start = time.perf_counter()
        rob_cov = np.eye(2) * args.rob_sigma ** 2
        try:
            place = model.arplace((dx, args.y, dpsi), cov, rob_cov, samples=args.samples, seed=args.seed,
                                  arm=args.arm, action=args.to, other_hand=args.other_hand)
            picked = None if args.pick is None else model.arplace(
                args.pick, np.diag(np.square(args.pick_sigma)), rob_cov, samples=args.samples,
                seed=[args.seed, 1], arm=args.arm)
        except ValueError as e:
            raise InputError(str(e)) from None
        merged = None if picked is None else merge(picked, place)
        elapsed = (time.perf_counter() - start) * 1000
    notes = [str(w.message) for w in caught if issubclass(w.category, ExtrapolationWarning)]
    shown = place if merged is None else merged
    x, y, p = shown.best()
    if args.png:
        from arplace.plots import plot_arplace, plot_merge

        if merged is None:
            plot_arplace(place, args.png)
        else:
            plot_merge([picked, place], merged, args.png)
    if args.json:
        report = {"ok": True, "to": args.to, "best": [round(x, 4), round(y, 4), round(p, 4)],
                  "shape": list(shown.probabilities.shape), "elapsed_ms": round(elapsed, 3),
                  "warnings": notes, "png": args.png}
        if merged is not None:
            report["put_down_best"] = [round(v, 4) for v in place.best()]
            report["pick_up_best"] = [round(v, 4) for v in picked.best()]
        say(json.dumps(report))
        return EXIT_OK
    for note in notes:
        say(f"warning: {note}", file=sys.stderr)
    what = f"{args.arm} arm" + ("" if args.to == "pick-up" else f", put-down, other hand {args.other_hand}")
    if merged is not None:
        for label, one in (("pick-up", picked), ("put-down", place)):
            px, py, pp = one.best()
            say(f"{label} best: x {px:+.3f} m, y {py:+.3f} m, P {pp:.2f}")
        what += ", merged with the pick-up"
    say(f"best: x {x:+.3f} m, y {y:+.3f} m, P {p:.2f} ({what}; "
        f"{shown.probabilities.shape[0]} x {shown.probabilities.shape[1]} cells, {elapsed:.1f} ms)")
    if sys.stdout.isatty():
        say(text_map(shown))
    return EXIT_OK
