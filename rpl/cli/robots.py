"""List the shipped robot descriptions: each robot's arms, base and camera.

A robot is data, a `(def-robot NAME ...)` over URDF files (docs/robots.md); a world picks one
with `(robot :model NAME)` or `--set robot.model=NAME` (default two-panda). With --json:
`{"robots": [{"name": ..., "arms": [...], "base": ..., "chains": ..., "camera": ...,
"model": ...}]}`, "model" the ARPlace model shipped for the robot (its place in the package), or
null if none is: ARPlace then needs `--model` (`rpl learn --robot NAME` makes one).
"""

from __future__ import annotations

import argparse
import json

from rpl.cli import EXIT_OK, say

HELP = "list the shipped robot descriptions and their arms"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of `rpl robots` (none but --json)."""


def line(summary: dict) -> str:
    """One robot as a line of text."""
    base, camera = summary["base"], summary["camera"]
    chains = "; ".join(f"{arm} {' -> '.join(c['chain'])} of {c['urdf']} ({c['joints']} joints)"
                       for arm, c in summary["chains"].items())
    fov = " x ".join(f"{v:g}" for v in camera["fov"])
    return (f"{summary['name']}: {len(summary['arms'])} arm{'s' if len(summary['arms']) != 1 else ''} "
            f"({', '.join(summary['arms'])}); {base['drive']} base, radius {base['radius']:g} m, "
            f"height {base['height']:g} m; camera fov {fov} deg; {chains}; ARPlace model "
            f"{summary['model'] or 'none shipped (learn one with rpl learn --robot ' + summary['name'] + ')'}")


def run(args: argparse.Namespace) -> int:
    """Print the shipped robots."""
    from projection.robotfile import shipped_robot
    from projection.robots import shipped_names

    summaries = [{**shipped_robot(name).summary(), "model": shipped_model_file(name)} for name in shipped_names()]
    if args.json:
        print(json.dumps({"robots": summaries}))
    else:
        for s in summaries:
            say(line(s))
    return EXIT_OK


def shipped_model_file(robot: str) -> str | None:
    """The place in the package of the ARPlace model shipped for `robot`, None if none is."""
    from arplace.online.modelfile import (DEFAULT_MODEL, ROBOT_MODELS, ModelFileError, shared_model,
                                          shipped_model_path)

    if shipped_model_path(robot) is not None:
        return f"arplace/{ROBOT_MODELS}/{robot}.npz"
    try:
        default = shared_model().conditions.robot
    except ModelFileError:
        return None
    return f"arplace/{DEFAULT_MODEL}" if default == robot else None
