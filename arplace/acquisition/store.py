"""The SQLite store of acquisition results: one row per finished cell, committed as it arrives.

Rows are keyed by (configuration hash, arm, object pose, base position); the configuration
(grid, world, grasp, pre-filters, code fingerprint) is stored as JSON under its hash, so a
re-run of the same configuration skips the finished cells. Each run of `acquire` is a session;
every row names the session that wrote it. WAL journal, one commit per row: a killed run or a
Ctrl-C loses only the cells that had not finished.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
from typing import Iterator, NamedTuple

from arplace.acquisition.cells import CellResult
from reasoning.files import record_written
from rpl.sexp import InputError

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS configs (
    hash TEXT PRIMARY KEY, description TEXT NOT NULL, created REAL NOT NULL);
CREATE TABLE IF NOT EXISTS sessions (
    id INTEGER PRIMARY KEY AUTOINCREMENT, config TEXT NOT NULL REFERENCES configs(hash),
    started REAL NOT NULL, ended REAL, status TEXT NOT NULL, arms TEXT NOT NULL,
    executor TEXT NOT NULL, host TEXT NOT NULL, pid INTEGER NOT NULL,
    evaluated INTEGER NOT NULL DEFAULT 0, wall REAL, cpu REAL);
CREATE TABLE IF NOT EXISTS trials (
    config TEXT NOT NULL REFERENCES configs(hash), arm TEXT NOT NULL,
    dx_obj REAL NOT NULL, dpsi_obj REAL NOT NULL, dx_rob REAL NOT NULL, dy_rob REAL NOT NULL,
    pose_index INTEGER NOT NULL, base_index INTEGER NOT NULL,
    success INTEGER NOT NULL, reason TEXT NOT NULL, prefiltered INTEGER NOT NULL,
    sim_duration REAL NOT NULL, wall REAL NOT NULL, cpu REAL NOT NULL, worker TEXT NOT NULL,
    details TEXT NOT NULL, session INTEGER NOT NULL REFERENCES sessions(id), finished REAL NOT NULL,
    PRIMARY KEY (config, arm, dx_obj, dpsi_obj, dx_rob, dy_rob));
"""

class StoredTrial(NamedTuple):
    """One stored cell: where, what happened, what it cost, who ran it."""

    arm: str
    dx_obj: float
    dpsi_obj: float
    dx_rob: float
    dy_rob: float
    pose_index: int
    base_index: int
    success: bool
    reason: str
    prefiltered: bool
    sim_duration: float
    wall: float
    cpu: float
    worker: str
    session: int


def key_value(v: float) -> float:
    """A coordinate as stored in a key (rounded to 1e-9, so that it compares exactly)."""
    return round(float(v), 9) + 0.0


class TrialStore:
    """An open acquisition database (created if missing)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        if os.path.isdir(self.path):
            raise InputError(f"cannot use {self.path} as a database: it is a directory")
        parent = os.path.dirname(os.path.abspath(self.path))
        if not os.path.isdir(parent):
            raise InputError(f"cannot create database {self.path}: no such directory {parent}")
        if not os.path.exists(self.path):
            record_written(self.path)  # sqlite creates it, among the files the command wrote
        try:
            self.db = sqlite3.connect(self.path, timeout=30.0)
            version = self.db.execute("PRAGMA user_version").fetchone()[0]
            tables = self.db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        except sqlite3.DatabaseError as e:
            raise InputError(f"{self.path} is not an acquisition database ({e})") from None
        if tables and version != SCHEMA_VERSION:
            self.db.close()
            raise InputError(f"{self.path} is not an acquisition database of this version "
                             f"(schema {version}, expected {SCHEMA_VERSION})")
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.execute("PRAGMA foreign_keys=ON")
        with self.db:
            self.db.executescript(_SCHEMA)
            self.db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    def close(self) -> None:
        """Close the connection (everything is committed already)."""
        self.db.close()

    def __enter__(self) -> "TrialStore":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- configurations ----------------------------------------------------------------------

    def add_config(self, config_hash: str, description: dict[str, object]) -> None:
        """Record a configuration under its hash (once)."""
        with self.db:
            self.db.execute("INSERT OR IGNORE INTO configs VALUES (?, ?, ?)",
                            (config_hash, json.dumps(description, sort_keys=True), time.time()))

    def config(self, config_hash: str) -> dict[str, object]:
        """The stored description of a configuration."""
        row = self.db.execute("SELECT description FROM configs WHERE hash = ?", (config_hash,)).fetchone()
        if row is None:
            raise InputError(f"{self.path}: no acquisition with configuration {config_hash}")
        return json.loads(row[0])

    def configs(self, arm: str | None = None) -> list[str]:
        """Hashes of the configurations with rows (of `arm`), oldest first."""
        sql = ("SELECT c.hash FROM configs c WHERE EXISTS (SELECT 1 FROM trials t WHERE "
               "t.config = c.hash" + (" AND t.arm = ?" if arm else "") + ") ORDER BY c.created")
        return [r[0] for r in self.db.execute(sql, (arm,) if arm else ())]

    # -- sessions ----------------------------------------------------------------------------

    def start_session(self, config_hash: str, arms: tuple[str, ...], executor: str) -> int:
        """Open a session of `acquire`; refuses while another live process writes here."""
        record_written(self.path)
        host, pid = socket.gethostname(), os.getpid()
        for other, opid in self.db.execute(
                "SELECT id, pid FROM sessions WHERE status = 'running' AND host = ?", (host,)):
            if opid != pid and _alive(opid):
                raise InputError(f"{self.path}: another acquisition (pid {opid}, session {other}) "
                                 "is writing to it; wait for it or use another database")
        with self.db:
            self.db.execute("UPDATE sessions SET status = 'killed' WHERE status = 'running' AND host = ?",
                            (host,))
            cur = self.db.execute(
                "INSERT INTO sessions (config, started, status, arms, executor, host, pid) "
                "VALUES (?, ?, 'running', ?, ?, ?, ?)",
                (config_hash, time.time(), ",".join(arms), executor, host, pid))
        return int(cur.lastrowid)

    def end_session(self, session: int, status: str, evaluated: int, wall: float, cpu: float) -> None:
        """Close a session with its status ("done", "interrupted", "failed") and costs."""
        with self.db:
            self.db.execute("UPDATE sessions SET ended = ?, status = ?, evaluated = ?, wall = ?, "
                            "cpu = ? WHERE id = ?", (time.time(), status, evaluated, wall, cpu, session))

    def sessions(self, config_hash: str) -> list[dict[str, object]]:
        """The sessions of a configuration, oldest first, as dicts of their columns."""
        cur = self.db.execute("SELECT * FROM sessions WHERE config = ? ORDER BY id", (config_hash,))
        names = [d[0] for d in cur.description]
        return [dict(zip(names, row)) for row in cur]

    # -- trials ------------------------------------------------------------------------------

    def finished(self, config_hash: str) -> set[tuple[str, float, float, float, float]]:
        """Keys (arm, dx_obj, dpsi_obj, dx_rob, dy_rob) of the finished cells of a configuration."""
        return set(self.db.execute("SELECT arm, dx_obj, dpsi_obj, dx_rob, dy_rob FROM trials "
                                   "WHERE config = ?", (config_hash,)))

    def add(self, config_hash: str, session: int, result: CellResult) -> None:
        """Store one finished cell and commit."""
        c = result.cell
        with self.db:
            self.db.execute(
                f"INSERT INTO trials VALUES ({', '.join('?' * 18)})",
                (config_hash, c.arm, *(key_value(v) for v in (*c.obj, *c.base)), c.pose_index,
                 c.base_index, int(result.success), result.reason, int(result.prefiltered),
                 result.sim_duration, result.wall, result.cpu, result.worker,
                 json.dumps(result.details, sort_keys=True), session, time.time()))

    def rows(self, config_hash: str, arm: str | None = None) -> Iterator[StoredTrial]:
        """The rows of a configuration (of one arm) in grid order: arm, pose, base."""
        sql = ("SELECT arm, dx_obj, dpsi_obj, dx_rob, dy_rob, pose_index, base_index, success, "
               "reason, prefiltered, sim_duration, wall, cpu, worker, session FROM trials "
               "WHERE config = ?" + (" AND arm = ?" if arm else "")
               + " ORDER BY arm DESC, pose_index, base_index")
        for row in self.db.execute(sql, (config_hash, arm) if arm else (config_hash,)):
            yield StoredTrial(*row[:7], bool(row[7]), row[8], bool(row[9]), *row[10:])


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
