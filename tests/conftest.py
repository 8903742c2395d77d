"""Fixtures shared by the test packages: the examples, a scripted in-memory world, the CLI;
and the Hypothesis profiles.

Hypothesis runs the "default" profile (few examples, quick) unless `HYPOTHESIS_PROFILE=thorough`
asks for Hypothesis's usual 100 per test. A test that wants more than others asks for a
multiple of the profile's count, so it scales with the profile:
`@settings(max_examples=3 * settings.default.max_examples)` is 75 by default, 300 thorough.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import settings

from reasoning.trace import Trace
from rpl.cli import main
from rpl.interpreter import Interpreter
from rpl.locations import ExplicitPose, ResolverChain
from rpl.program import load_program, program_from_forms
from rpl.recorder import TraceRecorder
from rpl.sexp import read_all
from rpl.testing import InMemoryProcessModules, OffsetFromObjects

settings.register_profile("default", max_examples=25, deadline=None)
settings.register_profile("thorough", max_examples=100, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
CUPS = {"cup-1": {"type": "cup", "pose": (1.0, 0.2, 0.0)}, "cup-2": {"type": "cup", "pose": (1.0, -0.2, 0.0)}}


@pytest.fixture
def examples() -> Path:
    """The folder of shipped example plans and worlds."""
    return EXAMPLES


def _run(program, objects, trace: Trace | None, pm_options: dict):
    pm = InMemoryProcessModules(objects, trace=trace, **pm_options)
    listeners = [TraceRecorder(trace)] if trace is not None else []
    interpreter = Interpreter(program, pm, ResolverChain([ExplicitPose(), OffsetFromObjects()]), listeners)
    result = interpreter.run()
    if trace is not None:
        trace.end(pm.clock.now())
    return result, pm


@pytest.fixture
def run_plan_a():
    """Run the paper's Plan A (examples/two-cups.rpl) in memory: (result, process modules)."""
    def run(trace: Trace | None = None, objects=CUPS, **pm_options):
        return _run(load_program([EXAMPLES / "two-cups.rpl"]), objects, trace, pm_options)
    return run


@pytest.fixture
def run_text():
    """Check and run plan text in memory: (result, process modules)."""
    def run(text: str, objects=CUPS, trace: Trace | None = None, **pm_options):
        return _run(program_from_forms(read_all(text, "test.rpl")), objects, trace, pm_options)
    return run


@pytest.fixture
def cli(capsys):
    """Run `rpl` in-process: (exit code, parsed JSON stdout or None, stderr) with --json."""
    def run(command: str, *args: str):
        code = main([command, "--json", *args])
        captured = capsys.readouterr()
        return code, (json.loads(captured.out) if captured.out else None), captured.err
    return run


@pytest.fixture
def tiny_learn(capsys):
    """Learn a small pick-up model of a robot (a name or a robot file) into `tmp`: (exit code,
    the --json report, the model file)."""
    def run(robot: str, tmp: Path, name: str):
        out = tmp / f"{name}.npz"
        code = main(["learn", "--robot", robot, "--poses", "3x3", "--grid", "5x5", "--tolerance-configs", "0",
                     "--height-stands", "0", "--actions", "pick-up", "--workers", "1",
                     "--db", str(tmp / f"{name}.sqlite"), "-o", str(out), "--json"])
        return code, json.loads(capsys.readouterr().out), out
    return run
