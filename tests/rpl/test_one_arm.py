"""A robot with one arm: it ships, projects a plan that names its arm, and rejects one that
names an arm it does not have; nothing assumes two arms."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from projection.locations import fixed_offset
from projection.robotfile import shipped_robot
from projection.robots import check_robot
from rpl.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_one_panda_ships_with_one_arm_that_fits_its_urdf():
    one = shipped_robot("one-panda")
    assert one.arm_names == ("right",) and one.arms_by_side == ("right",)
    assert sorted(check_robot(one)) == ["right"]
    assert shipped_robot("two-panda").arms_by_side == ("right", "left")


def test_the_fixed_offset_comes_from_the_arms_mount_and_reach():
    import dataclasses

    from projection.arm.kinematics import arm_kinematics

    two = shipped_robot("two-panda")
    assert fixed_offset(two.arm("right")) == (-0.45, 0.45)
    assert fixed_offset(two.arm("left")) == (-0.45, -0.45)
    reach = arm_kinematics(two.arm("right")).reach
    centred = dataclasses.replace(two.arm("right"), mount=(0.12, 0.0, 0.5))
    assert fixed_offset(centred) == (round(-0.12 - reach / 2, 2), 0.0)
    forward = dataclasses.replace(two.arm("right"), mount=(0.32, -0.2, 0.5))
    assert fixed_offset(forward) == (-0.65, 0.45)


def test_pick_and_place_runs_with_the_one_armed_robot(capsys):
    code = main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--set", "robot.model=one-panda",
                 "--seed", "0", "--strategy", "fixed", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["success"], report


def test_a_plan_naming_an_arm_the_robot_does_not_have_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "rpl", "project", str(EXAMPLES / "two-cups.rpl"),
                           "--set", "robot.model=one-panda", "--strategy", "fixed"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "one-panda has no arm left (arms: right)" in proc.stdout.splitlines()[0]


def test_a_pick_up_naming_no_arm_takes_the_free_one_and_fails_when_it_is_full():
    from rpl.failures import PlanFailure
    from rpl.process import ProcessModules

    class OneArm(ProcessModules):
        arms = ("right",)

        def __init__(self, held):
            self.held = held

        def holding(self):
            return self.held

    cup = None  # a pick-up's choice does not look at the object
    assert OneArm({}).choose_arm(cup, picking=True) == "right"
    with pytest.raises(PlanFailure, match="the arm is full"):
        OneArm({"right": "cup-2"}).choose_arm(cup, picking=True)


def test_the_planner_says_a_merge_of_two_pick_ups_needs_two_hands(capsys, tmp_path):
    out = tmp_path / "b.rpl"
    code = main(["transform", str(EXAMPLES / "two-cups-one-arm.rpl"), "--set", "robot.model=one-panda",
                 "--strategy", "fixed", "--seeds", "1", "--json", "-o", str(out)])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and not report["applied"]
    assert report["notes"] == ["cup-1 (right arm) and cup-2 (right arm): not applicable: one arm (robot "
                               "one-panda holds one object at a time; the merge needs two hands)"]


def test_a_one_armed_robot_rejects_the_two_handed_plan_a_and_says_why_no_merge_applies(tmp_path):
    world = EXAMPLES / "worlds" / "two-cups-one-panda.rpl"
    proc = subprocess.run([sys.executable, "-m", "rpl", "transform", str(EXAMPLES / "two-cups.rpl"),
                           "--world", str(world), "--strategy", "fixed", "--seeds", "1",
                           "-o", str(tmp_path / "b.rpl")], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and not (tmp_path / "b.rpl").exists()
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "one-panda has no arm left (arms: right) (seed 0); merging its locations is not applicable: " \
           "one arm (robot one-panda holds one object at a time; the merge needs two hands)" in proc.stderr


def test_only_a_missing_arm_on_a_one_armed_robot_gets_the_merge_note():
    from projection.specs import WorldSpec
    from rpl.cli.transform import missing_arm_note
    from rpl.failures import MissingArm, PlanError
    from rpl.runs import load_plan_in_world

    one = load_plan_in_world(str(EXAMPLES / "two-cups.rpl"), None,
                             str(EXAMPLES / "worlds" / "two-cups-one-panda.rpl"), []).spec
    two = load_plan_in_world(str(EXAMPLES / "two-cups.rpl"), None, None, []).spec
    assert isinstance(one, WorldSpec) and one.robot_description.name == "one-panda"
    missing = MissingArm("location (arm left)", "one-panda", "left", ("right",), None)
    assert missing_arm_note(missing, one).endswith("not applicable: one arm (robot one-panda holds "
                                                   "one object at a time; the merge needs two hands)")
    assert missing_arm_note(PlanError("unbound ?x"), one) == ""
    assert missing_arm_note(MissingArm("location (arm middle)", "two-panda", "middle", ("left", "right"), None), two) == ""


def test_trial_conditions_name_a_robot_other_than_the_default_only():
    from arplace.acquisition.cells import TrialConditions
    from rpl.sexp import InputError

    default = TrialConditions()
    assert "robot" not in default.describe() and default.learned().robot == "two-panda"
    one = TrialConditions(robot="one-panda")
    assert one.describe() == {**default.describe(), "robot": "one-panda"}
    assert one.spec().robot.model == "one-panda" and one.arms == ("right",)
    assert one.learned().robot == "one-panda" and default.spec() == TrialConditions().spec()
    with pytest.raises(InputError, match="one-panda has one arm"):
        TrialConditions(action="put-down", other_hand="holding", robot="one-panda")


def test_projecting_with_a_model_of_another_robot_is_one_line_exit_2(tmp_path):
    import dataclasses

    from arplace.online.modelfile import save_model, shared_model

    model = shared_model()
    meta = {**model.metadata, "conditions": {**model.metadata["conditions"], "robot": "one-panda"}}
    path = tmp_path / "other.npz"
    save_model(dataclasses.replace(model, metadata=meta), path)
    proc = subprocess.run([sys.executable, "-m", "rpl", "project", str(EXAMPLES / "two-cups.rpl"),
                           "--model", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [
        "rpl project: error: the ARPlace model was learned for robot one-panda, the world's robot is "
        "two-panda: learn one with `rpl learn --robot two-panda` and pass it with --model, or use "
        "--strategy fixed"]
    two = tmp_path / "two.npz"
    save_model(model, two)
    proc = subprocess.run([sys.executable, "-m", "rpl", "project", str(EXAMPLES / "pick-and-place.rpl"),
                           "--set", "robot.model=one-panda", "--model", str(two)], capture_output=True, text=True)
    assert proc.returncode == 2 and "learned for robot two-panda, the world's robot is one-panda" in proc.stderr


def test_each_shipped_robot_projects_with_the_model_shipped_for_it(capsys):
    from arplace.online.modelfile import shared_model, shipped_model_path
    from rpl.runs import location_strategy

    assert shipped_model_path("two-panda") is None and shipped_model_path(None) is None
    assert shipped_model_path("../default-model") is None and shipped_model_path("no-such-robot") is None
    assert shared_model(robot="one-panda").conditions.robot == "one-panda"
    assert shared_model(robot="two-panda") is shared_model()
    models = [r.model for r in location_strategy("arplace", robot="one-panda") if hasattr(r, "model")]
    assert [m.conditions.robot for m in models] == ["one-panda", "one-panda"]
    code = main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--set", "robot.model=one-panda",
                 "--seed", "0", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["success"], report
    assert main(["robots", "--json"]) == 0
    listed = {r["name"]: r["model"] for r in json.loads(capsys.readouterr().out)["robots"]}
    assert listed == {"one-panda": "arplace/data/models/one-panda.npz",
                      "two-panda": "arplace/data/default-model.npz"}


def test_rpl_learn_runs_its_trials_with_the_robot_it_names(tmp_path, capsys, tiny_learn):
    from arplace.online.modelfile import load_model

    code, report, out = tiny_learn("one-panda", tmp_path, "one")
    assert code == 0 and list(report["report"]) == ["right"]
    model = load_model(out)
    assert model.conditions.robot == "one-panda" and list(model.arms) == ["right"]
    assert main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--set", "robot.model=one-panda",
                 "--model", str(out), "--json"]) in (0, 1)
    capsys.readouterr()
    assert main(["learn", "--robot", "one-panda", "--arm", "left", "--poses", "1x1", "--grid", "1x1",
                 "--actions", "pick-up", "--db", str(tmp_path / "x.sqlite"), "-o", str(tmp_path / "x.npz")]) == 2
    assert "unknown arm 'left' (arms: right, both)" in capsys.readouterr().err
    # The stored acquisition knows its robot: its arms are one-panda's.
    from arplace.acquisition.acquire import check_prefilter, load_dataset
    from rpl.sexp import InputError

    with pytest.raises(InputError, match=r"unknown arm 'left' \(arms of one-panda: right\)"):
        load_dataset(tmp_path / "one.sqlite", "left")
    assert load_dataset(tmp_path / "one.sqlite", "right").arm == "right"
    assert check_prefilter(tmp_path / "one.sqlite", "both", sample=1, workers=1).checked == 1


def test_the_tools_offer_the_arms_of_the_model_or_robot(capsys):
    assert main(["place", "--object", "0.2,1.5", "--robot", "one-panda", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["ok"]
    assert main(["place", "--object", "0.2,1.5", "--robot", "one-panda", "--arm", "left"]) == 2
    assert capsys.readouterr().err.strip() == ("rpl place: error: --arm left: the model has no such arm "
                                               "(arms: right)")
    assert main(["place", "--object", "0.2,1.5", "--arm", "left", "--json"]) == 0
    capsys.readouterr()
    assert main(["learn", "--arm", "middle", "-o", "never.npz"]) == 2
    assert "unknown arm 'middle' (arms: left, right, both)" in capsys.readouterr().err
