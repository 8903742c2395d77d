"""`rpl learn` and `rpl place`: the model learned from trials, and places computed from it."""

from __future__ import annotations

import contextlib
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from arplace.online.modelfile import load_model, save_model
from rpl.cli import main
from tests.arplace.conftest import FAST


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    from arplace.acquisition.synthetic import synthetic_dataset
    from arplace.learning.learn import learn

    path = tmp_path_factory.mktemp("model") / "synthetic.npz"
    save_model(learn(synthetic_dataset("right"), synthetic_dataset("left"), params=FAST), path)
    return path


def synthetic_cells(cells, conditions, force_trial=False):
    """`evaluate_cells` labelling cells as `synthetic_dataset` does (the synthetic region, its
    pre-filter) instead of with physics trials: what `rpl learn` does with trials, in
    milliseconds."""
    from arplace.acquisition.cells import CellResult
    from arplace.acquisition.synthetic import in_region
    from projection.specs import ROBOT_RADIUS

    out = []
    kind = {"action": conditions.action, "other_hand": conditions.other_hand}
    for cell in cells:
        success = bool(in_region(cell.arm, *cell.obj, cell.base, **kind)[0])
        filtered = not success and (not in_region(cell.arm, *cell.obj, cell.base, grow=0.15, **kind)[0]
                                    or cell.base[0] > -ROBOT_RADIUS)
        reason = "" if success else "unreachable" if filtered else "collision"
        out.append(CellResult(cell, success, reason, filtered, 0.0, 0.0, 0.0, "synthetic"))
    return out


def synthetic_stands(conditions, stands):
    """`run_stands` with every stand working at the learned height and failing on tables above
    1.0 m (farther objects sooner) or below 0.4 m."""
    return [(True, [0.4 <= h <= 1.1 - 0.3 * s.obj[0] for h in s.heights]) for s in stands]


@pytest.fixture
def synthetic_trials(monkeypatch):
    """Trials labelled by the synthetic region, on threads of this process, and the tests'
    coarse learning settings."""
    import dataclasses

    from arplace.acquisition import acquire, heights
    from arplace.acquisition.executors import ExecutorChoice
    from arplace.learning import learn

    @contextlib.contextmanager
    def threads(self):
        with ThreadPoolExecutor(self.local_workers) as ex:
            yield ex

    monkeypatch.setattr(acquire, "evaluate_cells", synthetic_cells)
    monkeypatch.setattr(heights, "run_stands", synthetic_stands)
    monkeypatch.setattr(ExecutorChoice, "open", threads)
    original = learn.learn

    def fast(*datasets, params=FAST, **kwargs):
        return original(*datasets, params=dataclasses.replace(FAST, empty=params.empty), **kwargs)

    monkeypatch.setattr(learn, "learn", fast)


def test_learn_acquires_learns_saves_and_resumes(tmp_path, capsys, synthetic_trials):
    args = ["learn", "--arm", "right", "--poses", "2x3", "--dx-obj", "0.15:0.25", "--dpsi-obj=-0.6:0.6",
            "--grid", "6x9", "--workers", "2", "--tolerance-configs", "0", "--height-stands", "0", "--actions", "pick-up",
            "--db", str(tmp_path / "t.sqlite"), "-o", str(tmp_path / "m.npz")]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "arm right: 324 trials" in out and "SVM held-out" in out and "R²" in out
    model = load_model(tmp_path / "m.npz")
    assert set(model.arms) == {"right"} and model.metadata["command"].startswith("rpl learn")
    conditions = model.conditions              # the situations the trials were run in
    assert conditions.robot == "two-panda" and conditions.table_heights == (0.75,)
    assert conditions.noise["profile"] == "noiseless" and conditions.noise["pos_std"] == 0.0
    assert main(args + ["--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["acquisition"]["evaluated"] == 0 and report["acquisition"]["resumed"] == 324


PUT_DOWN_GRID = ["--arm", "right", "--pd-poses", "2x3", "--pd-dx-obj", "0.15:0.25",
                 "--pd-dpsi-obj=-0.6:0.6", "--pd-grid", "6x9", "--workers", "2"]


def test_learn_makes_put_down_models_beside_the_pick_ups(tmp_path, capsys, synthetic_trials):
    args = ["learn", *PUT_DOWN_GRID, "--poses", "2x3", "--dx-obj", "0.15:0.25", "--dpsi-obj=-0.6:0.6",
            "--grid", "6x9", "--tolerance-configs", "0", "--height-stands", "0", "--db", str(tmp_path / "t.sqlite"),
            "-o", str(tmp_path / "m.npz"), "--plots", str(tmp_path / "plots")]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "arm right: 324 trials" in out
    for other in ("free", "holding"):
        assert f"acquisition (put-down, other hand {other}) " in out
        assert f"put-down, arm right, other hand {other}: 324 trials" in out
    assert (tmp_path / "plots" / "arplace-put-down-holding-right.png").exists()
    model = load_model(tmp_path / "m.npz")
    assert set(model.arms) == {"right"} and set(model.put_downs) == {("right", "free"), ("right", "holding")}
    assert model.put_down("right", "holding").report.trials == 324


def test_learn_keeps_a_base_model_s_pick_ups(tmp_path, capsys, synthetic_trials, model_file):
    args = ["learn", *PUT_DOWN_GRID, "--actions", "put-down", "--other-hand", "free",
            "--base-model", str(model_file), "--db", str(tmp_path / "t.sqlite"), "-o", str(tmp_path / "m.npz")]
    assert main(args + ["--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and list(report["put_down_reports"]) == ["right/free"] and report["report"] == {}
    assert report["kept"] == ["pick-up right", "pick-up left"]
    base, model = load_model(model_file), load_model(tmp_path / "m.npz")
    assert set(model.put_downs) == {("right", "free")}
    for arm in ("right", "left"):
        assert model.arm(arm).data_hash == base.arm(arm).data_hash
        assert (model.arm(arm).pdm.mean == base.arm(arm).pdm.mean).all()
    assert model.metadata["base"] == "synthetic.npz"  # its command, or without one its name


@pytest.mark.parametrize("args, message", [
    (["--actions", "pick-up,carry"], "unknown action 'carry'"),
    (["--pd-poses", "0x3"], "target poses"),
    (["--pd-grid", "41x3"], "each of N and M is from 1 to 40"),
    (["--pd-dx-obj", "0.6:0.1"], "FROM <= TO"),
    (["--base-model", "/nonexistent.npz"], "--base-model"),
    (["--other-hand", "left"], "invalid choice"),
    (["--poses", "4"], "object poses"),
    (["--dx-obj", "0.4:0.1"], "FROM <= TO"),
    (["-o", "model.txt"], "must end in .npz"),
    (["--workers", "0"], "not a positive number"),
    (["--heights", "0.8:0.8"], "0 < FROM < TO <= 3"),
    (["--heights", "0:1"], "0 < FROM < TO <= 3"),
    (["--height-trials", "0"], "--height-trials"),
])
def test_learn_bad_input_is_one_line(capsys, args, message):
    assert main(["learn", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_place_prints_the_best_cell_and_json(model_file, capsys, tmp_path):
    assert main(["place", "--object", "0.2,0.5", "--obj-sigma", "0.03,0.03,0.3", "--rob-sigma", "0.05",
                 "--model", str(model_file), "--png", str(tmp_path / "p.png")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("best: x -") and ("P 0." in out or "P 1.00" in out)
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["place", "--json", "--object", "0.2,0.5", "--model", str(model_file)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and len(report["best"]) == 3 and report["best"][0] < 0 and report["best"][2] > 0.9
    assert report["elapsed_ms"] < 1000 and len(report["shape"]) == 2


def test_place_warns_when_extrapolating(model_file, capsys):
    assert main(["place", "--object", "0.9,0.0", "--model", str(model_file)]) == 0
    assert "outside the right arm's learned range" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--object", "0.2"], "expected 2 comma-separated numbers"),
    (["--object", "0.2,nan"], "expected 2 comma-separated numbers"),
    (["--object", "0.2,0", "--rob-sigma", "-1"], "non-negative"),
    (["--object", "0.2,0", "--model", "/nonexistent.npz"], "model"),
])
def test_place_bad_input_is_one_line(capsys, args, message):
    assert main(["place", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_learn_keeps_the_tolerance_trials_and_reuses_them(tmp_path, capsys, synthetic_trials, monkeypatch):
    from arplace.acquisition import tolerance
    from arplace.acquisition.tolerance import ToleranceData

    calls = []

    def fake(model, arm, configurations, errors, **kwargs):
        calls.append(arm)
        rng = np.random.default_rng(0)
        e = rng.normal(0, 1, (200, 3)) * (0.02, 0.02, 0.3)
        dx = rng.uniform(0.15, 0.25, 200)
        return ToleranceData(arm, e, np.abs(e[:, 2]) < 0.25, configurations, configurations, (0.05, 0.7), dx)

    monkeypatch.setattr(tolerance, "acquire_tolerance", fake)
    args = ["learn", "--arm", "right", "--actions", "pick-up", "--poses", "2x3", "--dx-obj", "0.15:0.25", "--dpsi-obj=-0.6:0.6",
            "--grid", "6x9", "--workers", "2", "--tolerance-configs", "5", "--tolerance-errors", "2", "--height-stands", "0",
            "--db", str(tmp_path / "t.sqlite"), "-o", str(tmp_path / "m.npz")]
    assert main(args) == 0 and calls == ["right"]
    assert (tmp_path / "t.sqlite.tolerance-right.npz").is_file()
    assert main(args) == 0 and calls == ["right"]            # found, not run again
    assert load_model(tmp_path / "m.npz").tolerances["right"].pose_terms
    assert main(args[:-4] + ["--tolerance-errors", "3", "--db", str(tmp_path / "t.sqlite"), "-o",
                             str(tmp_path / "m.npz")]) == 0
    assert calls == ["right", "right"]                       # other trials: run


def test_learn_adds_a_height_term_and_keeps_its_trials(tmp_path, capsys, synthetic_trials, monkeypatch):
    from arplace.acquisition import heights

    calls = []
    original = heights.acquire_heights

    def counted(*args, **kwargs):
        calls.append(args[1].action)
        return original(*args, **kwargs)

    monkeypatch.setattr(heights, "acquire_heights", counted)
    args = ["learn", "--poses", "2x3", "--dx-obj", "0.15:0.25", "--dpsi-obj=-0.6:0.6",
            "--grid", "6x9", "--pd-poses", "2x3", "--pd-grid", "6x9", "--pd-dx-obj", "0.15:0.25",
            "--pd-dpsi-obj=-0.6:0.6", "--other-hand", "free", "--tolerance-configs", "0",
            "--height-stands", "12", "--height-trials", "3", "--heights", "0.3:1.2",
            "--db", str(tmp_path / "t.sqlite"), "-o", str(tmp_path / "m.npz")]
    assert main(args) == 0 and calls == ["pick-up", "put-down"]
    out = capsys.readouterr().out
    assert "pick-up height term:" in out and "put-down height term:" in out
    model = load_model(tmp_path / "m.npz")
    assert set(model.heights) == {"pick-up", "put-down"}
    assert model.conditions.height_span == (0.3, 1.2)
    assert model.knows_height(1.1) and model.knows_height(1.1, "put-down")
    assert model.heights["pick-up"].factor(1.15, 0.25, 0.0) < 0.5
    assert (tmp_path / "t.sqlite.heights-pick-up.npz").is_file()
    assert main(args) == 0 and calls == ["pick-up", "put-down"]      # found, not run again


def test_learn_adds_only_a_height_term_to_a_base_model(tmp_path, capsys, synthetic_trials, model_file):
    out = tmp_path / "m.npz"
    args = ["learn", "--actions", "none", "--base-model", str(model_file), "--height-stands", "10",
            "--height-trials", "3", "--db", str(tmp_path / "t.sqlite"), "-o", str(out)]
    assert main(args) == 0
    assert "pick-up height term:" in capsys.readouterr().out
    base, model = load_model(model_file), load_model(out)
    assert set(model.heights) == {"pick-up"} and model.metadata["base"]
    for arm in base.arms:
        assert model.arm(arm).data_hash == base.arm(arm).data_hash


@pytest.mark.parametrize("extra", [[], ["--height-stands", "0"]])
def test_learn_none_needs_a_base_model_and_height_trials(tmp_path, capsys, model_file, extra):
    base = [] if not extra else ["--base-model", str(model_file)]
    assert main(["learn", "--actions", "none", *base, *extra, "-o", str(tmp_path / "m.npz")]) == 2
    err = capsys.readouterr().err
    assert "--actions none learns only the height term" in err and len(err.strip().splitlines()) == 1


NOISY_WORLD = """
(def-world noisy-kitchen
  (table counter :x 1.0 :y 0.0 :size (0.8 2.0) :height 0.9)
  (object mug :type cup :on counter :x 0.7 :y 0.0 :yaw 1.57)
  (noise :loc-std (0.05 0.05 0.03) :pos-std 0.06 :yaw-std 0.6 :yaw-std-per-m 0.1)
  (robot :model one-panda :x -1.0 :y 0.0 :yaw 0.0))
"""


def test_learn_for_a_world_takes_its_robot_its_looks_error_and_its_heights(tmp_path, capsys, synthetic_trials,
                                                                           monkeypatch):
    from arplace.acquisition import tolerance
    from arplace.acquisition.tolerance import ToleranceData
    from rpl.cli.learn import WORLD_TOLERANCE_MARGIN

    asked = []

    def fake(model, arm, configurations, errors, **kwargs):
        asked.append((kwargs["max_pos_std"], kwargs["max_yaw_std"]))
        rng = np.random.default_rng(0)
        e = rng.normal(0, 1, (200, 3)) * (0.05, 0.05, 0.6)
        return ToleranceData(arm, e, np.abs(e[:, 2]) < 0.5, configurations, configurations,
                             asked[-1], rng.uniform(0.15, 0.25, 200))

    monkeypatch.setattr(tolerance, "acquire_tolerance", fake)
    world = tmp_path / "noisy.rpl"
    world.write_text(NOISY_WORLD, encoding="utf-8")
    out = tmp_path / "m.npz"
    args = ["learn", "--world", str(world), "--actions", "pick-up", "--poses", "2x3", "--dx-obj", "0.15:0.25",
            "--dpsi-obj=-0.6:0.6", "--grid", "6x9", "--workers", "1", "--tolerance-configs", "5",
            "--tolerance-errors", "2", "--height-stands", "0", "--db", str(tmp_path / "t.sqlite"), "-o", str(out)]
    assert main(args) == 0
    look = (0.06 + 0.005 * 1.2, 0.6 + 0.1 * 1.2)          # the world's look from LOOK_DISTANCE
    assert asked == [pytest.approx((WORLD_TOLERANCE_MARGIN * look[0], WORLD_TOLERANCE_MARGIN * look[1]))]
    model = load_model(out)
    assert model.conditions.robot == "one-panda" and list(model.arms) == ["right"]
    assert model.metadata["world"] == "noisy-kitchen" and str(tmp_path) not in model.metadata["command"]
    from projection.worldfile import load_world
    from rpl.arplace_locations import PickUp, look_notes

    grasp = [PickUp("mug", None, "right")]
    assert look_notes(model, load_world(world), grasp) == ()                 # made for this world's look
    assert [n.reason for n in look_notes(load_model(None), load_world(world), grasp)] == ["perception-noise"]
    capsys.readouterr()
    assert main(["learn", "--world", str(world), "--robot", "two-panda", "-o", str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["rpl learn: error: --world decides the robot and the table heights: give --robot or "
                   "--world, not both"] and not (tmp_path / "x.npz").exists()


def test_learn_for_a_world_spans_the_height_trials_over_its_tables(tmp_path):
    import argparse

    from rpl.cli.learn import WORLD_HEIGHT_MARGIN, for_world

    world = tmp_path / "noisy.rpl"
    world.write_text(NOISY_WORLD, encoding="utf-8")
    args = argparse.Namespace(world=str(world), robot=None, heights=None)
    assert for_world(args) == "noisy-kitchen"
    assert args.heights == pytest.approx((0.9 - WORLD_HEIGHT_MARGIN, 0.9 + WORLD_HEIGHT_MARGIN))
    assert args.robot == "one-panda" and args.described == ("one-panda", None)
    plain = argparse.Namespace(world=None, robot=None, heights=None)
    assert for_world(plain) is None and plain.robot == "two-panda" and plain.heights == (0.3, 1.2)
