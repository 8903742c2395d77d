"""Atomic file writing (a temporary file beside the target, renamed over it when complete),
and arrays kept under the key that decided them."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import TYPE_CHECKING

from reasoning import files

if TYPE_CHECKING:
    import numpy as np


def atomic_path(path: str | os.PathLike) -> contextlib.AbstractContextManager[Path]:
    """A temporary path to write; on success it replaces `path`, on failure it is removed
    (`reasoning.files.atomic_path`)."""
    return files.atomic_path(path)


def keep_arrays(path: str | os.PathLike, key: str, **arrays: "np.ndarray") -> None:
    """Write `arrays` to the .npz `path` (atomically) under `key`, what decided them, so that a
    later run with the same key can take them instead of computing them again."""
    import numpy as np

    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, key=np.array(key), **arrays)


def kept_arrays(path: str | os.PathLike, key: str) -> "dict[str, np.ndarray] | None":
    """The arrays `keep_arrays` kept in `path` under `key`; None if there are none, or others,
    or the file is not readable."""
    import numpy as np

    if not os.path.isfile(path):
        return None
    try:
        with np.load(path, allow_pickle=False) as f:
            if str(f["key"]) != key:
                return None
            return {name: f[name] for name in f.files if name != "key"}
    except (OSError, KeyError, ValueError):
        return None
