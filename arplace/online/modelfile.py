"""The model file: one `.npz` archive holding every arm model's arrays and a JSON metadata record.

Pick-up arrays are stored under "<arm>/<name>", put-down arrays (version 2) under
"put-down/<other hand>/<arm>/<name>" with their metadata in "put_downs" (a list of records like
the arms', with "arm" and "other_hand"); version-1 files load with no put-downs. Height terms
(version 3) are stored under "height/<action>/knots" and "height/<action>/coefficients" with
their learned height and report in "heights"; older files load with none. The metadata
(format name and version, the command that made the file, the frame, the conditions it was
learned under (`arplace.online.conditions`: robot, trial noise, table heights; defaults for
files that predate them), the world it was made for (`rpl learn --world`, if so), and per arm
model the grasp, acquisition grid, parameters, the data's SHA-256 and the learning report) is
UTF-8 JSON in the array "metadata". Nothing is pickled.
Files are written atomically (a temporary file in the same directory, then a rename).

`shared_model(path)` is the one cache of loaded models: every user of a model file (the
projection's location resolver, the planner, the REPL, the reasoning predicates) shares one
loaded copy per file, reloaded when the file changes.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import zipfile
import zlib
from importlib import resources
from pathlib import Path

import numpy as np

from arplace.errors import ModelFileError
from arplace.files import atomic_path
from arplace.online.conditions import LearnedConditions
from arplace.online.learning_report import ArmReport
from arplace.online.height import FACTORS, HeightTerm
from arplace.online.model import ArmModel, Model, check_action
from arplace.online.pdm import PointDistributionModel
from arplace.online.regression import QuadraticRegression
from arplace.online.tolerance import GraspTolerance

FORMAT = "rpl-planner arplace model"
"""The format name in every model file's metadata."""

FORMAT_VERSION = 3
"""The format version this code writes (2: put-down models beside the pick-up ones; 3: height
terms)."""

READ_VERSIONS = (1, 2, 3)
"""The format versions this code reads."""

PUT_DOWN_PREFIX = "put-down"
"""The first part of the array names of put-down models: "put-down/<other hand>/<arm>/<name>"."""

DEFAULT_MODEL = "data/default-model.npz"
"""Where the shipped model lives inside the arplace package: the default robot's."""

ROBOT_MODELS = "data/models"
"""Where the models shipped for other robots live inside the arplace package, ROBOT.npz each."""


def shipped_model_path(robot: str | None = None) -> str | None:
    """The file of the model shipped for `robot`, None for the default model (the default
    robot's; also what a robot gets that no model is shipped for)."""
    if robot is None or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", robot):
        return None
    ref = resources.files("arplace").joinpath(f"{ROBOT_MODELS}/{robot}.npz")
    return str(ref) if ref.is_file() else None

MAX_VALUE = 1e6
"""The largest magnitude of a model array's entry (metres, radians, coefficients): beyond it a
file is corrupt, and arithmetic on it would overflow."""

ARRAYS = ("mean", "modes", "eigenvalues", "coefficients", "r2", "object_poses", "landmarks",
          "contour_points", "contour_offsets")


def save_model(model: Model, path: str | os.PathLike, command: str | None = None) -> None:
    """Write `model` to `path` atomically; `command` (the command line that made it) is recorded."""
    arrays, arms, put_downs = {}, {}, []
    for name, arm in model.arms.items():
        arms[name] = _save_arm(arm, _stored_name(name), arrays)
    for (name, other), arm in model.put_downs.items():
        prefix = f"{PUT_DOWN_PREFIX}/{_stored_name(other, 'other hand')}/{_stored_name(name)}"
        info = _save_arm(arm, prefix, arrays)
        put_downs.append({"arm": name, "other_hand": other, **info})
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION,
            "command": command if command is not None else model.metadata.get("command"),
            "frame": model.metadata.get("frame"), "conditions": model.conditions.to_dict(),
            "package_version": _version(), "arms": arms, "put_downs": put_downs}
    if model.metadata.get("base"):
        meta["base"] = model.metadata["base"]  # the command of the file some models came from
    if model.metadata.get("world"):
        meta["world"] = model.metadata["world"]  # the world `rpl learn --world` made it for
    meta["tolerances"] = _save_tolerances(model, arrays)
    meta["heights"] = _save_heights(model, arrays)
    text = json.dumps(_plain(meta), ensure_ascii=False, allow_nan=False)
    arrays["metadata"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:  # atomic_path fsyncs the file
        np.savez_compressed(f, **arrays)


def _stored_name(name: str, what: str = "arm") -> str:
    if not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise ValueError(f"{what} name {name!r} cannot be stored (letters, digits, _ and - only)")
    return name


def _save_arm(arm: ArmModel, prefix: str, arrays: dict) -> dict:
    """Put one arm model's arrays under `prefix` into `arrays`; its metadata record."""
    lengths = [len(c) for c in arm.contours]
    for key, value in (("mean", arm.pdm.mean), ("modes", arm.pdm.modes),
                       ("eigenvalues", arm.pdm.eigenvalues),
                       ("coefficients", arm.regression.coefficients), ("r2", arm.regression.r2),
                       ("object_poses", arm.object_poses), ("landmarks", arm.landmarks),
                       ("contour_points", np.concatenate(arm.contours)),
                       ("contour_offsets", np.concatenate([[0], np.cumsum(lengths)]))):
        arrays[f"{prefix}/{key}"] = np.asarray(value)
    arrays[f"{prefix}/empty_poses"] = np.asarray(arm.empty_poses, dtype=float).reshape(-1, 2)
    return {"grasp": arm.grasp, "d": arm.pdm.d, "rect": list(arm.rect),
            "object_range": [list(r) for r in arm.object_range], "grid": arm.grid,
            "parameters": arm.params, "data_hash": arm.data_hash,
            "report": None if arm.report is None else arm.report.to_dict()}


def load_model(path: str | os.PathLike | None = None) -> Model:
    """The model in `path`, or the one shipped with the package (arplace/data/default-model.npz)."""
    if path is None:
        ref = resources.files("arplace").joinpath(DEFAULT_MODEL)
        if not ref.is_file():
            raise ModelFileError(f"no default model is installed (arplace/{DEFAULT_MODEL}); learn "
                                 "one with `rpl learn -o model.npz` and pass its path")
        with resources.as_file(ref) as p:
            return _load(Path(p))
    return _load(Path(path))


def shared_model(path: str | os.PathLike | None = None, robot: str | None = None) -> Model:
    """The model in `path` (default: the one shipped for `robot`, see `shipped_model_path`) as
    `load_model` reads it, loaded once per file version and shared by every caller (treat it
    as read-only)."""
    if path is None:
        path = shipped_model_path(robot)
    if path is None:
        return _cached(None, None)
    name = os.path.abspath(path)
    try:
        stat = os.stat(name)
    except OSError:
        return load_model(name)  # the error says why
    return _cached(name, (stat.st_mtime_ns, stat.st_size))


MODELS_KEPT = 4
"""Loaded models `shared_model` keeps (one per file version)."""


@functools.lru_cache(maxsize=MODELS_KEPT)
def _cached(path: str | None, version: tuple[int, int] | None) -> Model:
    return load_model(path)


def _load(path: Path) -> Model:
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            if "metadata" not in npz.files:
                raise ModelFileError(f"{path}: not an ARPlace model file (no metadata)")
            meta = _metadata(path, npz["metadata"])
            arms = {name: _arm(path, name, info, npz) for name, info in meta["arms"].items()}
            put_downs = _put_downs(path, meta.get("put_downs", []), npz)
            tolerances = _load_tolerances(path, meta.get("tolerances") or {}, npz)
            heights = _load_heights(path, meta.get("heights") or {}, npz)
    except ModelFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError) as e:
        why = "not an .npz archive of arrays" if "pickle" in str(e) else " ".join(str(e).split())
        raise ModelFileError(f"{path}: not a readable ARPlace model file ({why})") from None
    if not arms and not put_downs:
        raise ModelFileError(f"{path}: the model file holds no arm")
    try:
        conditions = LearnedConditions.from_dict(meta.get("conditions"))
    except (TypeError, ValueError) as e:
        raise ModelFileError(f"{path}: corrupt model file (conditions: {e})") from None
    return Model(arms, {"command": meta.get("command"), "frame": meta.get("frame"),
                        "conditions": conditions.to_dict(), "format_version": meta["format_version"],
                        "package_version": meta.get("package_version"), "path": str(path),
                        **{k: meta[k] for k in ("base", "world") if meta.get(k)}},
                 tolerances, put_downs, heights)


def _metadata(path: Path, raw: np.ndarray) -> dict:
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise ModelFileError(f"{path}: corrupt model file (metadata is not JSON)") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an ARPlace model file (format "
                             f"{meta.get('format') if isinstance(meta, dict) else None!r})")
    if meta.get("format_version") not in READ_VERSIONS:
        raise ModelFileError(f"{path}: model format version {meta.get('format_version')!r}; this "
                             f"rpl-planner reads versions {', '.join(map(str, READ_VERSIONS))}")
    if not isinstance(meta.get("arms"), dict):
        raise ModelFileError(f"{path}: corrupt model file (no arms in the metadata)")
    return meta


def _put_downs(path: Path, records: object,
               npz: np.lib.npyio.NpzFile) -> dict[tuple[str, str], ArmModel]:
    """The put-down models of the metadata's "put_downs" records (none in version-1 files)."""
    if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
        raise ModelFileError(f"{path}: corrupt model file (put_downs is not a list of records)")
    out = {}
    for info in records:
        arm, other = info.get("arm"), info.get("other_hand")
        if not isinstance(arm, str) or other not in ("free", "holding") or (arm, other) in out:
            raise ModelFileError(f"{path}: corrupt model file (put-down record of arm {arm!r}, "
                                 f"other hand {other!r})")
        out[(arm, other)] = _arm(path, arm, info, npz, f"{PUT_DOWN_PREFIX}/{other}/{arm}",
                                 ("put-down", other))
    return out


def _arm(path: Path, name: str, info: dict, npz: np.lib.npyio.NpzFile, prefix: str | None = None,
         action: tuple[str, str] = ("pick-up", "free")) -> ArmModel:
    prefix = prefix or name
    what = f"{name} arm" if action[0] == "pick-up" else f"{name} arm's put-down ({action[1]})"
    missing = [k for k in ARRAYS if f"{prefix}/{k}" not in npz.files]
    if missing:
        raise ModelFileError(f"{path}: corrupt model file ({what} lacks {', '.join(missing)})")
    a = {k: npz[f"{prefix}/{k}"] for k in ARRAYS}
    for key, values in a.items():
        if values.dtype.kind not in "fiu":
            raise ModelFileError(f"{path}: corrupt model file ({prefix}/{key} holds {values.dtype}, "
                                 "not numbers)")
        if not np.all(np.isfinite(values)) or (values.size and np.abs(values).max() > MAX_VALUE):
            raise ModelFileError(f"{path}: corrupt model file ({prefix}/{key} holds values that are "
                                 f"not finite or beyond ±{MAX_VALUE:g})")
    try:
        d = int(info["d"])
        pdm = PointDistributionModel(a["mean"], a["modes"], a["eigenvalues"], d)
        offs = a["contour_offsets"]
        contours = tuple(a["contour_points"][i:j] for i, j in zip(offs[:-1], offs[1:]))
        m = len(a["mean"]) // 2
        n = len(a["object_poses"])
        shapes_ok = (a["modes"].shape[0] == 2 * m and a["modes"].shape[1] >= d
                     and a["eigenvalues"].shape == (a["modes"].shape[1],)
                     and a["landmarks"].shape == (n, m, 2) and len(contours) == n
                     and a["object_poses"].shape == (n, 2))
        if not shapes_ok:
            raise ValueError("array shapes do not agree")
        report = info.get("report")
        return ArmModel(name, info.get("grasp", ""), pdm,
                        QuadraticRegression(a["coefficients"], a["r2"]), a["object_poses"],
                        a["landmarks"], contours, tuple(info["rect"]),
                        None if report is None else ArmReport.from_dict(report),
                        info.get("parameters", {}), info.get("data_hash", ""), info.get("grid", {}),
                        _empty_poses(npz, prefix), *action)
    except (KeyError, TypeError, ValueError, OverflowError) as e:
        raise ModelFileError(f"{path}: corrupt model file ({what}: {e})") from None


TOLERANCE_ARRAY = "tolerance"
"""Per arm, the grasp tolerance as one vector: intercept, 9 weights, 9 offsets, 9 scales."""


def _save_tolerances(model: Model, arrays: dict) -> dict:
    out = {}
    for arm, t in model.tolerances.items():
        arrays[f"{arm}/{TOLERANCE_ARRAY}"] = np.concatenate([[t.intercept], t.weights, t.offset, t.scale])
        out[arm] = {"trained": list(t.trained), "report": t.report}
    return out


def _load_tolerances(path: Path, info: dict, npz: np.lib.npyio.NpzFile) -> dict[str, GraspTolerance]:
    if not isinstance(info, dict):
        raise ModelFileError(f"{path}: corrupt model file (tolerances are not a table)")
    out = {}
    for arm, entry in info.items():
        key = f"{arm}/{TOLERANCE_ARRAY}"
        try:
            v = np.asarray(npz[key], dtype=float)
            if v.shape not in ((28,), (40,)):
                raise ValueError(f"{key} has shape {v.shape}, not (28,) or (40,)")
            n = (len(v) - 1) // 3
            out[arm] = GraspTolerance(arm, float(v[0]), v[1:1 + n], v[1 + n:1 + 2 * n], v[1 + 2 * n:],
                                      tuple(float(x) for x in entry["trained"]), entry.get("report") or {})
        except (KeyError, TypeError, ValueError) as e:
            raise ModelFileError(f"{path}: corrupt model file ({arm} arm's grasp tolerance: {e})") from None
    return out


HEIGHT_PREFIX = "height"
"""The first part of the height terms' array names: "height/<action>/knots", ".../coefficients"
(intercept, weights, offsets, scales)."""


def _save_heights(model: Model, arrays: dict) -> dict:
    out = {}
    for action, t in model.heights.items():
        arrays[f"{HEIGHT_PREFIX}/{action}/knots"] = t.knots
        arrays[f"{HEIGHT_PREFIX}/{action}/coefficients"] = np.concatenate(
            [[t.intercept], t.weights, t.offset, t.scale])
        out[action] = {"learned": t.learned, "report": t.report}
    return out


def _load_heights(path: Path, info: dict, npz: np.lib.npyio.NpzFile) -> dict[str, HeightTerm]:
    if not isinstance(info, dict):
        raise ModelFileError(f"{path}: corrupt model file (heights are not a table)")
    out = {}
    for action, entry in info.items():
        try:
            check_action(action)
            knots = np.asarray(npz[f"{HEIGHT_PREFIX}/{action}/knots"], dtype=float)
            v = np.asarray(npz[f"{HEIGHT_PREFIX}/{action}/coefficients"], dtype=float)
            n = FACTORS * len(knots)
            if v.shape != (1 + 3 * n,):
                raise ValueError(f"coefficients have shape {v.shape}, not ({1 + 3 * n},)")
            out[action] = HeightTerm(action, float(entry["learned"]), knots, float(v[0]),
                                     v[1:1 + n], v[1 + n:1 + 2 * n], v[1 + 2 * n:],
                                     entry.get("report") or {})
        except (KeyError, TypeError, ValueError) as e:
            raise ModelFileError(f"{path}: corrupt model file ({action} height term: {e})") from None
    return out


def _empty_poses(npz: np.lib.npyio.NpzFile, prefix: str) -> np.ndarray:
    """The arm model's training poses without a success region (none in older files)."""
    key = f"{prefix}/empty_poses"
    if key not in npz.files:
        return np.zeros((0, 2))
    poses = np.asarray(npz[key], dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 2 or not np.all(np.isfinite(poses)):
        raise ValueError(f"{key} must be finite (k, 2) poses, got shape {poses.shape}")
    return poses


def _plain(value: object) -> object:
    """JSON-able data: NaN becomes null, numpy scalars and tuples plain Python."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _version() -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rpl-planner")
    except PackageNotFoundError:
        return None
