"""`rpl project`: plans run in the pybullet world, deterministic per seed, with queryable traces."""

import json
from pathlib import Path

import pytest

from reasoning import Engine, Trace
from rpl.cli import main
from rpl.sexp import to_text

ROOT = Path(__file__).resolve().parents[2]
PLAN = str(ROOT / "examples" / "two-cups.rpl")
WORLD = str(ROOT / "examples" / "worlds" / "two-cups.rpl")


def project(capsys, *args):
    code = main(["project", "--json", *args])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if captured.out else None), captured.err


def without_wall_time(report):
    return {k: v for k, v in report.items() if k != "wall_time_s"}


@pytest.fixture(scope="module")
def plan_a(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan-a")
    trace = out / "trace.jsonl"
    assert main(["project", PLAN, "--seed", "0", "--trace-out", str(trace), "--snapshot", str(out / "s.png")]) == 0
    return out, Trace.load(trace)


def test_plan_a_projects_with_both_pick_ups_done(capsys):
    code, report, _ = project(capsys, PLAN)
    assert code == 0 and report["success"] is True and report["failure"] is None
    picks = [t for t in report["tasks"] if t["goal"].startswith("(achieve (entity-picked-up")]
    assert [t["status"] for t in picks] == ["done", "done"]
    assert set(report) >= {"success", "duration_s", "tasks", "trace"}
    assert set(report["tasks"][0]) >= {"id", "goal", "status", "started_at", "ended_at", "path"}
    assert 20.0 < report["duration_s"] < 60.0


def test_same_seed_same_json_other_seed_other_noise(capsys):
    _, first, _ = project(capsys, PLAN, "--seed", "3")
    _, again, _ = project(capsys, PLAN, "--seed", "3")
    _, other, _ = project(capsys, PLAN, "--seed", "4")
    assert without_wall_time(first) == without_wall_time(again)
    assert first["duration_s"] != other["duration_s"]
    assert [t["goal"] for t in first["tasks"]] != [t["goal"] for t in other["tasks"]]


def test_trace_holds_fluents_and_events(plan_a):
    out, trace = plan_a
    engine = Engine()
    engine.use_trace(trace)

    def query(goal):
        return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]
    end = trace.end_time
    assert query(f"(holds (object-in-hand cup-1 left) (at {end}))") == [{}]
    assert [s["?arm"] for s in query(f"(holds (object-in-hand cup-2 ?arm) (at {end}))")] == ["right"]
    assert query("(holds (object-in-hand ?o ?a) (at 0.5))") == []
    assert {s["?o"] for s in query("(occurs (object-perceived ?o ?pose ?cov) ?t)")} == {"cup-1", "cup-2"}
    assert {s["?o"] for s in query("(occurs (object-lifted ?o ?arm) ?t)")} == {"cup-1", "cup-2"}
    poses = query("(holds (loc robot ?pose) (at 0.0))")
    assert len(poses) == 1 and poses[0]["?pose"].startswith("(pose -1.8 -0.9 ")
    assert trace.meta["seed"] == 0 and trace.meta["world"] == "two-cups"
    assert (out / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_base_too_close_collides(tmp_path, capsys):
    plan = tmp_path / "close.rpl"
    plan.write_text(f"""(use-world "{WORLD}")
(def-plan too-close ()
  (with-designators ((?cup (an object (type cup) (name cup-1))))
    (perceive ?cup)
    (at-location ((a location (pose 0.35 0.2 0.0)))
      (perform (an action (type pick-up) (object ?cup) (arm left))))))""")
    code, report, _ = project(capsys, str(plan), "--trace-out", str(tmp_path / "t.jsonl"))
    assert code == 1 and report["success"] is False
    assert report["failure"]["class"] == "navigation-failed"
    engine = Engine()
    engine.use_trace(Trace.load(tmp_path / "t.jsonl"))
    assert [to_text(s["?b"]) for s in engine.query("(occurs (collision robot ?b) ?t)")][:1] == ["table-1"]


@pytest.mark.parametrize("args, message", [
    (["--set", "cup-9.y=0.3"], "no table, wall or object named cup-9"),
    (["--set", "cup-2.colour=red"], "unknown key :colour for object cup-2"),
    (["--set", "cup-2.x=3.0"], "is not fully on table table-1"),
    (["--set", "robot.x=1.0", "--set", "robot.y=0.0"], "is inside table table-1"),
    (["--world", "/nonexistent/world.rpl"], "cannot read file"),
    (["--plan", "no-such-plan"], "no plan named 'no-such-plan'"),
    (["--trace-out", "/nonexistent/dir/t.jsonl"], "no such directory"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, args, message):
    code = main(["project", PLAN, *args])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and message in err


def test_a_plan_without_world_is_an_error(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text("(def-plan p () (seq))")
    assert main(["project", str(plan)]) == 2
    assert "no world" in capsys.readouterr().err


def test_the_robot_drives_around_a_wall(tmp_path, capsys):
    world = tmp_path / "walled.rpl"
    # 1 m high: the base has to go around it, the head camera (1.4 m) sees the cups over it
    world.write_text("""(def-world walled
  (table table-1 :x 1.1 :y 0.0 :size (1.0 2.4) :height 0.75)
  (wall middle :from (-0.5 -0.2) :to (-0.5 2.0) :thickness 0.15 :height 1.0)
  (object cup-1 :type cup :on table-1 :x 0.75 :y 0.2 :yaw 1.0708)
  (object cup-2 :type cup :on table-1 :x 0.75 :y -0.2 :yaw 2.0708)
  (robot :x -1.8 :y 1.0 :yaw 0.0))""")
    code, report, _ = project(capsys, PLAN, "--world", str(world), "--strategy", "fixed",
                              "--trace-out", str(tmp_path / "t.jsonl"))
    assert code == 0 and report["success"]
    engine = Engine()
    engine.use_trace(Trace.load(tmp_path / "t.jsonl"))
    assert list(engine.query("(occurs (collision ?a ?b) ?t)")) == []


def test_listing_2_sees_the_true_pose_at_the_end_of_each_navigation(plan_a):
    _, trace = plan_a
    engine = Engine()
    engine.use_trace(trace)
    found = [{k: to_text(v) for k, v in s.items()} for s in engine.query("""
        (and (task-goal ?task (achieve (loc robot ?goal-loc)))
             (task-status ?task done ?t)
             (holds (loc robot ?robot-loc) (at ?t)))""")]
    assert len(found) == 2
    for s in found:
        assert s["?robot-loc"] != s["?goal-loc"]  # localization error: the paper's flaw is there
    assert len(list(engine.query("(and (task-ended-at 1 ?t) (holds (achieved (entity-picked-up ?o ?a)) (at ?t)))"))) == 2


def test_pick_and_place_example(tmp_path, capsys):
    code, report, _ = project(capsys, str(ROOT / "examples" / "pick-and-place.rpl"),
                              "--trace-out", str(tmp_path / "t.jsonl"))
    assert code == 0 and report["success"]
    engine = Engine()
    engine.use_trace(Trace.load(tmp_path / "t.jsonl"))
    [s] = engine.query("(and (task-ended-at 1 ?t) (holds (loc cup-2 (pose ?x ?y ?z ?yaw)) (at ?t)))")
    assert abs(s["?x"] - 0.75) < 0.03 and abs(s["?y"] + 0.5) < 0.03
    assert list(engine.query("(and (task-ended-at 1 ?t) (holds (object-in-hand ?o ?a) (at ?t)))")) == []


def test_a_reused_world_gives_the_trace_of_a_fresh_one(tmp_path):
    from projection.world import World
    from projection.worldfile import load_world
    from rpl.program import load_program
    from rpl.runs import run_plan as run

    program, spec = load_program([PLAN]), load_world(WORLD)

    def text(done, name):
        path = tmp_path / name
        done.trace.save(path)
        return path.read_text()

    with run(program, spec, 2) as fresh:
        expected = text(fresh, "fresh.jsonl")
    with World(spec, seed=5) as world:
        first = text(run(program, spec, 2, world=world), "first.jsonl")
        run(program, spec, 7, world=world)
        again = text(run(program, spec, 2, world=world), "again.jsonl")
    assert first == expected and again == expected
