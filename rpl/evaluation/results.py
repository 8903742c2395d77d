"""What every experiment returns (`Result`), its run's provenance, markdown tables, and the files
of `--out DIR`.

Each experiment's result has `name`, `info` (a `RunInfo`), `rows` (the records of its table),
`as_dict()` (the JSON), `table()` (markdown), `fragment(pictures)` (a markdown section for
DIR/report.md: our numbers next to the paper's, the exact command, the model's data hashes) and
`pictures()` (the files it draws). `write_outputs` puts, for an experiment NAME, DIR/NAME.md (the
table), DIR/NAME.json, DIR/NAME-fragment.md and its pictures (DIR/NAME*.png) into DIR, each file
atomically.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Protocol, Sequence

from arplace.files import atomic_path
if TYPE_CHECKING:
    from arplace.online.model import Model


@dataclass(frozen=True)
class RunInfo:
    """How a result was made: the command, the model (`model_info`), the seed, the executor,
    the wall time (s) and the physical trials run."""

    command: str
    model: dict
    seed: int
    executor: str
    wall: float = 0.0
    trials: int = 0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """Plain data."""
        return {"command": self.command, "model": self.model, "seed": self.seed,
                "executor": self.executor, "wall_s": round(self.wall, 3), "physical_trials": self.trials,
                **self.extra}

    def lines(self) -> list[str]:
        """Markdown lines: the command and the model."""
        hashes = ", ".join(f"{arm} `{h[:16]}`" for arm, h in sorted(self.model["data_hash"].items()))
        base = self.model.get("base_command")
        made = f"`{self.model['command']}`" + (f", its other models by `{base}`" if base else "")
        return [f"Command: `{self.command}`  ",
                f"Model: `{self.model['path']}` (made by {made}; data SHA-256 {hashes})  ",
                f"{self.trials} physical trials on {self.executor}, {self.wall:.0f} s wall."]


def merged(*parts: dict) -> dict:
    """The union of dicts whose keys must not collide (a collision is a ValueError)."""
    out: dict = {}
    for part in parts:
        clash = set(out) & set(part)
        if clash:
            raise ValueError(f"keys given twice: {', '.join(sorted(clash))}")
        out.update(part)
    return out


def without_folders(command: str) -> str:
    """A command line with every path cut to its file name (`--db /srv/data/a.sqlite` ->
    `--db a.sqlite`): provenance names files, never the folders of the machine it ran on."""
    import shlex

    try:
        words = shlex.split(command)
    except ValueError:
        return command
    return shlex.join(_file_name(w) for w in words)


def _file_name(word: str) -> str:
    flag, eq, value = word.partition("=")
    if eq and flag.startswith("-"):
        return f"{flag}={_file_name(value)}"
    return os.path.basename(word.rstrip("/")) or word if "/" in word and "://" not in word else word


def model_info(model: "Model") -> dict:
    """The model's provenance: its file's name (the shipped model's place in the package), the
    command that made it and that of the file its other models came from (paths cut to file
    names), each arm's data hash (pick-ups by arm, put-downs as `put-down/HAND/ARM`), and the
    span of heights of each action's height term."""
    from importlib import resources

    path = model.metadata.get("path")
    package = os.path.abspath(str(resources.files("arplace")))
    inside = path is not None and os.path.abspath(str(path)).startswith(os.path.join(package, "data") + os.sep)
    return {"path": os.path.relpath(os.path.abspath(str(path)), os.path.dirname(package)).replace(os.sep, "/")
            + " (shipped)" if inside else os.path.basename(str(path)) if path else "(in memory)",
            "command": without_folders(model.metadata.get("command") or "unknown"),
            "base_command": without_folders(model.metadata["base"]) if model.metadata.get("base") else None,
            "package_version": model.metadata.get("package_version"),
            "data_hash": {**{arm: m.data_hash for arm, m in model.arms.items()},
                          **{f"put-down/{hand}/{arm}": m.data_hash
                             for (arm, hand), m in getattr(model, "put_downs", {}).items()}},
            "height_terms": {action: list(t.span) for action, t in getattr(model, "heights", {}).items()}}


def plain(value: object) -> object:
    """JSON-able data: NaN becomes None, numpy scalars and arrays plain Python, tuples lists."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return None if math.isnan(value) else float(value)
    return value


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A markdown table; floats are printed as given (format them before)."""
    line = lambda cells: "| " + " | ".join(str(c) for c in cells) + " |"  # noqa: E731
    return "\n".join([line(headers), line(["---"] * len(headers))] + [line(r) for r in rows])


def number(value: float | None, digits: int = 2) -> str:
    """A number for a table: fixed digits, '—' for None or NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return f"{value:.{digits}f}"


def p_text(p: float) -> str:
    """A p-value for a table: 3 significant digits, '< 0.001' below."""
    return "< 0.001" if p < 0.001 else f"{p:.3g}"


class Result(Protocol):
    """What every experiment returns: all that `rpl evaluate` and its report use of it."""

    name: str
    """The experiment's name: of its files in --out DIR and its place in the report."""
    info: RunInfo
    """How the result was made."""

    @property
    def rows(self) -> Sequence[object]:
        """The records its table shows, one per line (dataclasses)."""
        ...

    def as_dict(self) -> dict:
        """The JSON form: the rows, the summary, the run."""
        ...

    def table(self) -> str:
        """The rows as markdown."""
        ...

    def fragment(self, pictures: Sequence[str] = ()) -> str:
        """The section of DIR/report.md, linking `pictures` (file names in DIR)."""
        ...

    def pictures(self) -> dict[str, Callable[[str], None]]:
        """The pictures it draws: file name -> a function that draws it into a path."""
        ...


def write_outputs(result: Result, folder: str | os.PathLike) -> list[str]:
    """Write the table, JSON, pictures and fragment of a result into `folder` (created if
    missing). The paths written."""
    folder = os.fspath(folder)
    os.makedirs(folder, exist_ok=True)
    written = []
    pictures = result.pictures()
    for name, draw in pictures.items():
        path = os.path.join(folder, name)
        draw(path)
        written.append(path)
    texts = {f"{result.name}.md": result.table() + "\n",
             f"{result.name}.json": json.dumps(plain(result.as_dict()), indent=2, allow_nan=False) + "\n",
             f"{result.name}-fragment.md": result.fragment(list(pictures)) + "\n"}
    for name, text in texts.items():
        path = os.path.join(folder, name)
        with atomic_path(path) as tmp:
            tmp.write_text(text, encoding="utf-8")
        written.append(path)
    return written
