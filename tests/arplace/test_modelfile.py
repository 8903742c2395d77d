"""The model file: round trip, versioning, clear errors, atomic writes, the default model."""

import os
import json
import pathlib
import zipfile

import numpy as np
import pytest
from tests.arplace.conftest import PAPER_OBJ_COV, PAPER_ROB_COV

from arplace.errors import ModelFileError
from arplace.learning.learn import dataset_hash
from arplace.online import modelfile
from arplace.online.modelfile import FORMAT_VERSION, load_model, save_model


def test_round_trip_keeps_everything(model, datasets, tmp_path):
    path = tmp_path / "model.npz"
    save_model(model, path, command="rpl learn --arm both -o model.npz")
    back = load_model(path)
    assert set(back.arms) == {"right", "left"}
    assert back.metadata["command"] == "rpl learn --arm both -o model.npz"
    assert back.metadata["format_version"] == FORMAT_VERSION
    for arm in ("right", "left"):
        a, b = model.arm(arm), back.arm(arm)
        for x, y in ((a.pdm.mean, b.pdm.mean), (a.pdm.modes, b.pdm.modes),
                     (a.regression.coefficients, b.regression.coefficients),
                     (a.landmarks, b.landmarks), (a.object_poses, b.object_poses)):
            assert np.array_equal(x, y)
        assert all(np.array_equal(c, d) for c, d in zip(a.contours, b.contours))
        assert b.pdm.d == a.pdm.d and b.rect == a.rect and b.grasp == "side"
        assert b.data_hash == dataset_hash(datasets[arm])
        assert b.grid == {"object_poses": 16, "base_x": 11, "base_y": 17, "trials": 2992}
        assert b.params["svm"] == {"sigma": 0.1, "C": 40.0, "success_weight": 2.0}
        pa = model.arplace((0.2, 0.0, 1.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=5, arm=arm)
        pb = back.arplace((0.2, 0.0, 1.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=5, arm=arm)
        assert np.array_equal(pa.probabilities, pb.probabilities)
    assert str(back.report) == str(model.report)
    meta = json.loads(np.load(path)["metadata"].tobytes())
    assert meta["frame"].startswith("table-edge") and meta["format"] == modelfile.FORMAT


def test_saving_is_atomic(model, tmp_path, monkeypatch):
    path = tmp_path / "model.npz"
    save_model(model, path)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OSError, match="disk full"):
        save_model(model, path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]


def rewrite_metadata(src, dst, change):
    with np.load(src) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(arrays["metadata"].tobytes())
    change(meta, arrays)
    arrays["metadata"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with open(dst, "wb") as f:
        np.savez(f, **arrays)


def test_clear_errors_for_bad_files(model, tmp_path):
    good = tmp_path / "good.npz"
    save_model(model, good)
    with pytest.raises(ModelFileError, match="no such model file"):
        load_model(tmp_path / "missing.npz")
    text = tmp_path / "text.npz"
    text.write_text("not a model")
    with pytest.raises(ModelFileError, match="not a readable ARPlace model file"):
        load_model(text)
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[:5000])
    with pytest.raises(ModelFileError, match="not a readable ARPlace model file"):
        load_model(cut)
    other = tmp_path / "other.npz"
    with open(other, "wb") as f:
        np.savez(f, weights=np.zeros(3))
    with pytest.raises(ModelFileError, match="no metadata"):
        load_model(other)
    newer = tmp_path / "newer.npz"
    rewrite_metadata(good, newer, lambda m, a: m.update(format_version=FORMAT_VERSION + 1))
    with pytest.raises(ModelFileError, match=f"format version {FORMAT_VERSION + 1}; this "
                                             f"rpl-planner reads versions 1, 2, {FORMAT_VERSION}"):
        load_model(newer)
    alien = tmp_path / "alien.npz"
    rewrite_metadata(good, alien, lambda m, a: m.update(format="something else"))
    with pytest.raises(ModelFileError, match="not an ARPlace model file"):
        load_model(alien)
    lacking = tmp_path / "lacking.npz"
    rewrite_metadata(good, lacking, lambda m, a: a.pop("left/modes"))
    with pytest.raises(ModelFileError, match="left arm lacks modes"):
        load_model(lacking)
    wrong = tmp_path / "wrong.npz"
    rewrite_metadata(good, wrong, lambda m, a: a.update({"right/landmarks": np.zeros((2, 2, 2))}))
    with pytest.raises(ModelFileError, match="corrupt model file"):
        load_model(wrong)
    assert isinstance(ModelFileError("x"), ValueError)


def test_corrupt_bytes_inside_the_archive(model, tmp_path):
    path = tmp_path / "m.npz"
    save_model(model, path)
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("right/modes.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + 20:start + 40] = bytes(20)
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(data))
    with pytest.raises(ModelFileError):
        load_model(bad)


def test_the_default_model(model, tmp_path, monkeypatch):
    monkeypatch.setattr(modelfile, "DEFAULT_MODEL", "data/absent-model.npz")
    with pytest.raises(ModelFileError, match="no default model is installed.*rpl learn"):
        load_model()
    (tmp_path / "data").mkdir()
    save_model(model, tmp_path / "data" / "absent-model.npz")
    monkeypatch.setattr(modelfile.resources, "files", lambda package: pathlib.Path(tmp_path))
    assert set(load_model().arms) == {"right", "left"}


def test_arm_names_must_be_storable(model, tmp_path):
    from arplace.online.model import Model

    bad = Model({"right/x": model.arm("right")})
    with pytest.raises(ValueError, match="cannot be stored"):
        save_model(bad, tmp_path / "x.npz")


def test_the_shared_model_is_loaded_once_per_file_version(model, tmp_path):
    path = tmp_path / "m.npz"
    save_model(model, path)
    first = modelfile.shared_model(path)
    assert modelfile.shared_model(str(path)) is first and modelfile.shared_model() is modelfile.shared_model()
    save_model(model, path, command="again")
    os.utime(path, ns=(1, 1))                    # a new version even within the clock's resolution
    again = modelfile.shared_model(path)
    assert again is not first and again.metadata["command"] == "again"
    with pytest.raises(ModelFileError, match="no such model file"):
        modelfile.shared_model(tmp_path / "absent.npz")


def test_the_learned_conditions_are_recorded_and_older_files_read_as_the_legacy_ones(model, tmp_path):
    import dataclasses

    from arplace.online.conditions import LEGACY, LearnedConditions

    assert model.conditions == LEGACY            # learned without saying: the defaults
    kitchens = LearnedConditions("two-panda", {"profile": "noiseless"}, (0.72, 0.75, 0.85))
    path = tmp_path / "model.npz"
    save_model(dataclasses.replace(model, metadata={**model.metadata, "conditions": kitchens.to_dict()}), path)
    back = load_model(path)
    assert back.conditions == kitchens
    assert back.conditions.knows_height(0.78) and not back.conditions.knows_height(0.95)
    assert back.conditions.height_gap(0.9) == pytest.approx(0.05)
    old = tmp_path / "old.npz"
    rewrite_metadata(path, old, lambda meta, arrays: meta.pop("conditions"))
    assert load_model(old).conditions == LEGACY
    bad = tmp_path / "bad.npz"
    rewrite_metadata(path, bad, lambda meta, arrays: meta.update(conditions={"table_heights": []}))
    with pytest.raises(ModelFileError, match="conditions"):
        load_model(bad)


def test_the_shipped_model_knows_the_trial_world_only():
    from arplace.acquisition.cells import TrialConditions

    shipped = load_model().conditions
    assert shipped.robot == "two-panda" and shipped.table_heights == (0.75,)
    assert shipped.noise["profile"] == "noiseless"
    learned = TrialConditions().learned()
    assert learned.robot == shipped.robot and learned.table_heights == shipped.table_heights
    assert learned.noise["profile"] == "noiseless" and learned.noise["loc_std"] == [0.0, 0.0, 0.0]
