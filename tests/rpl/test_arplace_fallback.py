"""Where ARPlace has no answer, or an uncalibrated one, the run says so: no silent fallback."""

from __future__ import annotations

import dataclasses
import math

import pytest

from arplace.online.modelfile import shared_model
from projection.belief import Belief
from projection.specs import TableSpec
from projection.worldfile import load_world
from reasoning import Engine
from reasoning.trace import Trace
from rpl.arplace_locations import PickUp, height_notes, knows_nothing_succeeds, search_place
from rpl.cli import main
from rpl.locations import Note, Resolution, ResolverChain, Unavailable, Unresolved
from rpl.program import load_program
from rpl.runs import run_plan
from rpl.sexp import to_text
from tests.conftest import EXAMPLES

WORLD = EXAMPLES / "worlds" / "two-cups.rpl"
PLAN = EXAMPLES / "two-cups.rpl"
COV = ((0.01 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2))
MIDDLE = ("table-1.size=(2.0 2.4)", "table-1.x=1.0", "cup-1.x=1.0", "cup-2.x=0.2", "robot.y=0.9")
"""cup-1 in the middle of a deep table: no edge within the model's reach."""


def cup(name: str, x: float, y: float, yaw: float, arm: str = "left") -> PickUp:
    return PickUp(name, Belief(name, (x, y, yaw), COV), arm)


def sets(changes: tuple[str, ...]) -> list[str]:
    return [a for change in changes for a in ("--set", change)]


def events(trace: Trace, goal: str) -> list[dict]:
    engine = Engine()
    engine.use_trace(trace)
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


def test_arplace_says_why_it_has_no_place():
    model, spec = shared_model(), load_world(WORLD)
    found = search_place(model, spec, [cup("cup-1", 0.75, 0.2, 1.0708)], seed=0)
    assert found.best is not None and found.unavailable == ()
    sure = ((0.002 ** 2, 0.0, 0.0), (0.0, 0.002 ** 2, 0.0), (0.0, 0.0, 0.01 ** 2))  # 1 cm in
    edge = search_place(model, spec, [PickUp("cup-1", Belief("cup-1", (0.61, 0.2, 1.0708), sure), "left")], seed=0)
    assert edge.unavailable == (("cup-1", "outside-learned-range"),)
    assert edge.best is None or edge.best[0].probabilities.max() == 0.0
    # The handle straight away lies in the gap of the learned angles across ±π, no wider than
    # their grid step: the model speaks for it.
    away = search_place(model, spec, [cup("cup-1", 0.75, 0.2, 4.71)], seed=0)
    assert away.unavailable == () and away.best is not None
    # 0.6 m in on a deep table, its handle away: the trials found no base that works there.
    deep = dataclasses.replace(spec, tables=(TableSpec("table-1", 1.35, 0.0, 0.0, (1.5, 2.4)), spec.tables[1]))
    far = search_place(model, deep, [cup("cup-1", 1.2, 0.0, math.pi / 2 + 2.7)], seed=0)
    assert far.unavailable == (("cup-1", "out-of-reach"),) and knows_nothing_succeeds(far) == 0.0
    # A mug in the middle of a 3 m table: no edge within the model's reach.
    wide = dataclasses.replace(spec, tables=(TableSpec("table-1", 2.0, 0.0, 0.0, (3.0, 3.0)),))
    middle = search_place(model, wide, [cup("cup-1", 2.0, 0.0, math.pi / 2)], seed=0)
    assert middle.best is None and middle.unavailable == (("cup-1", "no-edge"),)
    # A counter right in front of the near edge: every base that reaches touches it.
    blocked = dataclasses.replace(spec, tables=spec.tables + (TableSpec("counter", 0.1, 0.0, 0.0, (0.9, 2.4)),))
    both = [cup("cup-1", 0.75, 0.2, 1.0708), cup("cup-2", 0.75, -0.2, 2.0708, "right")]
    none = search_place(model, blocked, both, seed=0)
    assert none.best[0].probabilities.max() == 0.0
    assert none.unavailable == (("cup-1", "no-free-cell"), ("cup-2", "no-free-cell"))
    assert knows_nothing_succeeds(none) == 0.0 and knows_nothing_succeeds(edge) is None
    # Two mugs 2.2 m apart: each has a place, the two grasps have none in common.
    apart = [cup("cup-1", 0.75, 1.1, 1.0708), cup("cup-2", 0.75, -1.1, 2.0708, "right")]
    common = search_place(model, spec, apart, seed=0)
    assert common.unavailable == (("cup-1", "no-common-cell"), ("cup-2", "no-common-cell"))


class Says:
    def __init__(self, answer):
        self.answer = answer

    def resolve(self, location, pm):
        return self.answer


def test_the_chain_falls_back_with_the_notes_and_warns_once():
    note = Note("arplace-unavailable", "cup-1", "no-edge", "ARPlace has no place for cup-1: no-edge")
    chain = ResolverChain([Says(None), Says(Unavailable((note,))), Says(Resolution((1.0, 2.0, 0.0), strategy="fixed"))])
    for _ in range(2):
        resolution = chain.resolve("the location", None)
        assert resolution.strategy == "fixed" and resolution.notes == (note,)
    assert chain.warnings == ["ARPlace has no place for cup-1: no-edge; standing at the FIXED offset instead"]
    assert resolution.probability is None              # ARPlace knew nothing of FIXED's pose
    blocked = Note("arplace-unavailable", "cup-1", "no-free-cell", "ARPlace has no place for cup-1: no-free-cell")
    knows = ResolverChain([Says(Unavailable((blocked,), 0.0)), Says(Resolution((1.0, 2.0, 0.0), strategy="fixed"))])
    assert knows.resolve("the location", None).probability == 0.0
    alone = ResolverChain([Says(Unavailable((note,)))])
    with pytest.raises(Unresolved, match="no strategy resolves the location.*cup-1: no-edge") as e:
        alone.resolve("the location", None)
    assert e.value.kind == "location-not-resolved" and e.value.notes == (note,)
    assert alone.warnings == ["ARPlace has no place for cup-1: no-edge; no other strategy resolves the location"]


def test_rpl_project_says_so_in_one_line_and_the_trace_records_it(tmp_path, capsys):
    out = tmp_path / "t.jsonl"
    main(["project", str(PLAN), "--seed", "1", *sets(MIDDLE), "--trace-out", str(out)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("warning:")]
    assert len(lines) == 1 and "cup-1" in lines[0] and "no-edge" in lines[0]
    assert "FIXED" in lines[0]
    trace = Trace.load(out)
    assert trace.meta["warnings"] == [lines[0].removeprefix("warning: ")]
    said, *again = events(trace, "(occurs (arplace-unavailable ?task ?object ?reason) ?t)")
    assert said["?object"] == "cup-1" and said["?reason"] == "no-edge"
    assert all((a["?object"], a["?reason"]) == ("cup-1", "no-edge") for a in again)  # resolved again
    strategies = {r["?task"]: r["?strategy"] for r in
                  events(trace, "(occurs (location-resolved ?task ?pose ?p ?strategy) ?t)")}
    assert strategies[said["?task"]] == "fixed"


def test_rpl_transform_says_so_too(tmp_path, capsys):
    main(["transform", str(PLAN), "--seeds", "1", "--seed", "1", "--iterations", "1", *sets(MIDDLE),
          "-o", str(tmp_path / "t.rpl")])
    err = capsys.readouterr().err
    assert "warning: ARPlace has no place for cup-1: no-edge" in err


def test_a_table_height_the_model_was_not_learned_at_warns_once_per_run(tmp_path):
    from arplace.online.model import Model
    from arplace.online.modelfile import save_model
    from rpl.runs import location_strategy

    shipped = shared_model()
    conditions = {k: v for k, v in shipped.conditions.to_dict().items() if k != "height_span"}
    model = Model(shipped.arms, {**shipped.metadata, "conditions": conditions}, shipped.tolerances,
                  shipped.put_downs)                       # the shipped model without its height terms
    path = tmp_path / "no-heights.npz"
    save_model(model, path)
    spec = load_world(WORLD, ["table-1.height=0.9"])
    with run_plan(load_program([PLAN]), spec, 1, resolvers=location_strategy("arplace", str(path))) as run:
        assert len(run.warnings) == 1 and run.trace.meta["warnings"] == run.warnings
        assert "not calibrated for table-1" in run.warnings[0] and "0.90 m" in run.warnings[0]
        said = events(run.trace, "(occurs (arplace-uncalibrated ?task ?object table-height) ?t)")
        assert {s["?object"] for s in said} == {"cup-1", "cup-2"}
        resolved = events(run.trace, "(occurs (location-resolved ?task ?pose ?p ?strategy) ?t)")
        assert {r["?strategy"] for r in resolved} == {"arplace"}     # still the model's places
    with run_plan(load_program([PLAN]), spec, 1) as run:       # the shipped model knows 0.9 m
        assert run.warnings == []
    found = search_place(model, spec, [cup("cup-1", 0.75, 0.2, 1.0708)], seed=0)
    assert height_notes(model, spec, [cup("cup-1", 0.75, 0.2, 1.0708)], found.best[1])
    assert height_notes(shipped, spec, [cup("cup-1", 0.75, 0.2, 1.0708)], found.best[1]) == ()
    near = load_world(WORLD, ["table-1.height=0.77"])
    assert height_notes(model, near, [cup("cup-1", 0.75, 0.2, 1.0708)], found.best[1]) == ()
