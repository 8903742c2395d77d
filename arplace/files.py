"""Atomic file writing: a temporary file beside the target, renamed over it when complete."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from reasoning import files


def atomic_path(path: str | os.PathLike) -> contextlib.AbstractContextManager[Path]:
    """A temporary path to write; on success it replaces `path`, on failure it is removed
    (`reasoning.files.atomic_path`)."""
    return files.atomic_path(path)
