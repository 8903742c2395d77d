"""Benchmark of the checks of ARPlace's pick-up places: what planning the arm from a place's best
cells and casting the look's sight rays from them cost, and how often they change the place.

    python3 benchmarks/arm_check.py [--situations 60] [--seed 0]

The situations are the pipeline experiment's (`rpl.evaluation.pipeline`) in its walled layouts
(a deep counter against a kitchen's wall, a table in a walled room), the mug believed at its
true pose with the covariance of a look at medium noise. Each pick-up location is resolved by
`ARPlaceLocation` twice in the same run: with the projection's process modules (the check on
where a wall or another table is near, the look's everywhere) and, as the baseline, with the
same modules made unable to tell (`can_pick_from` and `can_see_from` None: the model's best
cell, as before the checks), after one untimed
resolution that fills the world's caches for both. Prints the median
and largest time per resolution of each, their ratio, and how many places the check moved or
re-rated.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from arplace.online.modelfile import shared_model  # noqa: E402
from projection.belief import Belief  # noqa: E402
from projection.world import World  # noqa: E402
from rpl.arplace_locations import ARPlaceLocation  # noqa: E402
from rpl.designators import Designator  # noqa: E402
from rpl.evaluation.pipeline import sample_situation  # noqa: E402
from rpl.sexp import Symbol as S  # noqa: E402
from rpl.world_modules import WorldProcessModules  # noqa: E402

COV = ((0.03 ** 2, 0.0, 0.0), (0.0, 0.03 ** 2, 0.0), (0.0, 0.0, 0.15 ** 2))
"""The mug's belief covariance: a look from about a metre at the pipeline's medium noise."""


class Unchecked(WorldProcessModules):
    """The projection's process modules that cannot tell whether an arm motion plans or a look
    sees."""

    def can_pick_from(self, name, arm, base, believed):
        return None

    def can_see_from(self, name, base, believed):
        return None


def location(mug: Designator, arm: str) -> Designator:
    return Designator(S("location"), ((S("to"), (S("pick-up"),)), (S("object"), (mug,)), (S("arm"), (S(arm),))))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--situations", type=int, default=60, help="walled situations to resolve (default 60)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the situations (default 0)")
    args = parser.parse_args()
    resolver = ARPlaceLocation(shared_model())
    times: dict[str, list[float]] = {"checked": [], "unchecked": []}
    moved = rerated = 0
    index = 0
    while len(times["checked"]) < args.situations:
        situation = sample_situation(args.seed, index)
        index += 1
        if situation.layout == "table":
            continue
        world = World(situation.spec, seed=situation.seed)
        spec_mug = situation.spec.objects[0]
        mug = Designator(S("object"), ((S("type"), (S("cup"),)), (S("name"), (S("mug"),))),
                         belief=Belief("mug", (spec_mug.x, spec_mug.y, spec_mug.yaw), COV))
        answers = {}
        resolver.resolve(location(mug, situation.arm), Unchecked(world))  # warms the world's caches (floor map)
        for name, modules in (("unchecked", Unchecked(world)), ("checked", WorldProcessModules(world))):
            start = time.perf_counter()
            answers[name] = resolver.resolve(location(mug, situation.arm), modules)
            times[name].append((time.perf_counter() - start) * 1000)
        world.close()
        a, b = answers["unchecked"], answers["checked"]
        if getattr(a, "pose", None) != getattr(b, "pose", None):
            moved += 1
        elif getattr(a, "probability", None) != getattr(b, "probability", None):
            rerated += 1
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{args.situations} pick-up places in walled situations (seed {args.seed})")
    for name in ("unchecked", "checked"):
        print(f"  {name:9s}: median {med[name]:7.1f} ms, largest {max(times[name]):7.1f} ms per resolution")
    print(f"  the checks cost {med['checked'] / med['unchecked']:.1f}x the unchecked resolution (medians); "
          f"it moved {moved} places and re-rated {rerated} in place")


if __name__ == "__main__":
    main()
