"""Put-down arm models: the Model's API, their ARPlaces and merges, and the model file's version 2."""

import json
import warnings

import numpy as np
import pytest
from tests.arplace.conftest import PAPER_OBJ_COV, PAPER_ROB_COV

from arplace.acquisition.synthetic import synthetic_dataset
from arplace.errors import ExtrapolationWarning, ModelFileError
from arplace.learning.learn import dataset_hash
from arplace.online.model import ArmModel, Model
from arplace.online.modelfile import FORMAT_VERSION, load_model, save_model
from arplace.online.place import merge
from arplace.online.tolerance import Perception

TARGET = (0.2, 0.0, 0.5)


def test_put_down_models_are_kept_by_arm_and_other_hand(put_down_model):
    m = put_down_model
    assert set(m.put_downs) == {(a, o) for a in ("right", "left") for o in ("free", "holding")}
    for (arm, other), pd in m.put_downs.items():
        assert m.has_put_down(arm, other) and m.put_down(arm, other) is pd
        assert (pd.arm, pd.action, pd.other_hand) == (arm, "put-down", other)
    assert m.put_down("right") is m.put_downs[("right", "free")]
    assert m.arm("right").action == "pick-up" and m.arm("right").other_hand == "free"
    assert not m.has_put_down("middle")


def test_put_down_errors_name_what_is_missing(model, put_down_model):
    assert not model.has_put_down("right")
    with pytest.raises(ValueError, match="holds no put-down model"):
        model.put_down("right")
    only_free = Model(put_down_model.arms, {}, put_downs={("right", "free"):
                                                          put_down_model.put_down("right")})
    with pytest.raises(ValueError, match="no put-down model of the right arm with the other hand "
                                         "holding .*right arm with the other hand free"):
        only_free.put_down("right", "holding")
    with pytest.raises(ValueError, match="unknown other_hand"):
        put_down_model.put_down("right", "full")
    with pytest.raises(ValueError, match="unknown action"):
        put_down_model.arplace(TARGET, arm="right", action="hand-over")
    with pytest.raises(ValueError, match="no put-down model"):
        model.arplace(TARGET, arm="right", action="put-down")


def test_arm_model_and_model_check_their_kinds(put_down_model):
    pd = put_down_model.put_down("right")
    with pytest.raises(ValueError, match="pick-up model is learned with the other hand free"):
        ArmModel(pd.arm, pd.grasp, pd.pdm, pd.regression, pd.object_poses, pd.landmarks,
                 pd.contours, pd.rect, action="pick-up", other_hand="holding")
    with pytest.raises(ValueError, match=r"put_downs\['left', 'free'\] holds a put-down model of "
                                         "the right arm"):
        Model({}, {}, put_downs={("left", "free"): pd})


def test_put_down_places_come_from_the_put_down_models(put_down_model):
    m = put_down_model
    pick = m.arplace(TARGET, PAPER_OBJ_COV, PAPER_ROB_COV, seed=3, arm="right")
    free = m.arplace(TARGET, PAPER_OBJ_COV, PAPER_ROB_COV, seed=3, arm="right", action="put-down")
    holding = m.arplace(TARGET, PAPER_OBJ_COV, PAPER_ROB_COV, seed=3, arm="right",
                        action="put-down", other_hand="holding")
    assert free.arm == "right" and free.objects == pick.objects
    # The synthetic put-down region is narrower than the pick-up's, narrower still when holding.
    area = [float((p.probabilities > 0.5).sum()) for p in (pick, free, holding)]
    assert area[0] > area[1] > area[2] > 0
    # the same computation as a pick-up place of the put-down arm model
    same = Model({"right": m.put_down("right")}).arplace(TARGET, PAPER_OBJ_COV, PAPER_ROB_COV,
                                                         seed=3, arm="right")
    assert np.array_equal(same.probabilities, free.probabilities)


def test_put_down_places_ignore_perception(put_down_model):
    m = put_down_model
    plain = m.arplace(TARGET, PAPER_OBJ_COV, seed=1, arm="left", action="put-down")
    looked = m.arplace(TARGET, PAPER_OBJ_COV, seed=1, arm="left", action="put-down",
                       perception=Perception(0.02, 0.01, 0.1, 0.05))
    assert np.array_equal(plain.probabilities, looked.probabilities)


def test_put_down_from_particles(put_down_model):
    rng = np.random.default_rng(0)
    pts = np.column_stack([0.2 + 0.02 * rng.standard_normal(50), 0.02 * rng.standard_normal(50),
                           0.5 + 0.2 * rng.standard_normal(50)])
    m = put_down_model
    a = m.arplace_from_particles(pts, arm="right", action="put-down", other_hand="holding")
    b = Model({"right": m.put_down("right", "holding")}).arplace_from_particles(pts, arm="right")
    assert np.array_equal(a.probabilities, b.probabilities)
    with pytest.raises(ValueError, match="unknown action"):
        m.arplace_from_particles(pts, arm="right", action="put")


def test_put_down_range_warning_names_the_put_down(put_down_model):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        put_down_model.arplace((0.9, 0.0, 0.0), arm="right", action="put-down",
                               other_hand="holding")
    msg = [str(w.message) for w in got if issubclass(w.category, ExtrapolationWarning)]
    assert msg and "put-down target" in msg[0] and "right arm's put-down (other hand holding)" in msg[0]


def test_pick_and_put_and_put_and_put_merge(put_down_model):
    m = put_down_model
    frame = (1.0, 2.0, 0.5)
    pick = m.arplace((0.2, 0.0, 0.5), arm="right", frame=frame, seed=0)
    put = m.arplace((0.2, 0.3, 0.5), arm="right", frame=frame, seed=0, action="put-down")
    other = m.arplace((0.2, 0.5, -0.5), arm="left", frame=frame, seed=0, action="put-down",
                      other_hand="holding")
    both = merge(pick, put)
    x, y, p = both.best()
    assert p == pytest.approx(pick.at(x, y) * put.at(x, y))
    assert merge(put, other).arm == "right+left"


def test_learning_sorts_datasets_by_action(put_down_model):
    report = put_down_model.report
    assert set(report.arms) == {"right", "left"} and len(report.put_downs) == 4
    text = str(report)
    assert "put-down, arm right, other hand holding:" in text and text.startswith("arm right:")
    pd = put_down_model.put_down("left", "holding")
    data = synthetic_dataset("left", action="put-down", other_hand="holding")
    assert pd.data_hash == dataset_hash(data)
    assert pd.data_hash != dataset_hash(synthetic_dataset("left"))
    assert dataset_hash(synthetic_dataset("left", action="put-down")) != pd.data_hash


def test_model_file_round_trip_keeps_the_put_downs(put_down_model, tmp_path):
    path = tmp_path / "model.npz"
    save_model(put_down_model, path, command="rpl learn --actions pick-up,put-down")
    back = load_model(path)
    assert back.metadata["format_version"] == FORMAT_VERSION >= 2
    assert set(back.put_downs) == set(put_down_model.put_downs)
    for key, a in put_down_model.put_downs.items():
        b = back.put_downs[key]
        assert (b.action, b.other_hand, b.arm) == ("put-down", key[1], key[0])
        assert b.data_hash == a.data_hash and b.grid == a.grid and b.rect == a.rect
        for x, y in ((a.pdm.mean, b.pdm.mean), (a.pdm.modes, b.pdm.modes),
                     (a.regression.coefficients, b.regression.coefficients),
                     (a.landmarks, b.landmarks), (a.object_poses, b.object_poses)):
            assert np.array_equal(x, y)
        assert b.report == a.report
        pa = put_down_model.arplace(TARGET, PAPER_OBJ_COV, seed=2, arm=key[0], action="put-down",
                                    other_hand=key[1])
        pb = back.arplace(TARGET, PAPER_OBJ_COV, seed=2, arm=key[0], action="put-down",
                          other_hand=key[1])
        assert np.array_equal(pa.probabilities, pb.probabilities)
    assert str(back.report) == str(put_down_model.report)
    with np.load(path) as npz:
        assert "put-down/holding/left/mean" in npz.files and "left/mean" in npz.files
        meta = json.loads(npz["metadata"].tobytes())
    assert [(r["arm"], r["other_hand"]) for r in meta["put_downs"]] == list(put_down_model.put_downs)
    assert all(r["data_hash"] and r["report"] for r in meta["put_downs"])


def test_version_one_files_still_load(model, tmp_path):
    """A version-1 file (no put_downs record) loads with no put-downs."""
    path = tmp_path / "v1.npz"
    save_model(model, path)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(arrays["metadata"].tobytes())
    meta["format_version"] = 1
    del meta["put_downs"]
    arrays["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    back = load_model(path)
    assert back.put_downs == {} and back.metadata["format_version"] == 1
    assert set(back.arms) == {"right", "left"}


def test_the_shipped_model_holds_both_arms_put_downs_beside_the_pick_ups():
    shipped = load_model()
    assert set(shipped.arms) == {"right", "left"} and set(shipped.tolerances) == {"right", "left"}
    assert set(shipped.put_downs) == {(a, o) for a in ("right", "left") for o in ("free", "holding")}
    for pd in shipped.put_downs.values():
        assert pd.report.trials == 5236 and pd.data_hash and pd.report.svm_cv_accuracy_executed > 0.8
    command = shipped.metadata["command"]                     # one run made both actions' models
    assert command.startswith("rpl learn ") and "--pd-poses" in command and "--poses" in command
    assert "base" not in shipped.metadata


def test_corrupt_put_down_records_are_clear_errors(put_down_model, tmp_path):
    good = tmp_path / "good.npz"
    save_model(put_down_model, good)
    with np.load(good) as npz:
        arrays = {k: npz[k] for k in npz.files}

    def broken(change, name):
        meta = json.loads(arrays["metadata"].tobytes())
        a = dict(arrays)
        change(meta, a)
        a["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        path = tmp_path / name
        with open(path, "wb") as f:
            np.savez(f, **a)
        return path

    bad = broken(lambda m, a: m["put_downs"][0].update(other_hand="both"), "hand.npz")
    with pytest.raises(ModelFileError, match="put-down record of arm 'right', other hand 'both'"):
        load_model(bad)
    bad = broken(lambda m, a: a.pop("put-down/free/right/modes"), "modes.npz")
    with pytest.raises(ModelFileError, match=r"right arm's put-down \(free\) lacks modes"):
        load_model(bad)
    bad = broken(lambda m, a: m.update(put_downs={"right": {}}), "table.npz")
    with pytest.raises(ModelFileError, match="put_downs is not a list"):
        load_model(bad)
