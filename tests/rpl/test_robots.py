"""`rpl robots` lists the shipped robots; a world's robot model reaches the projection."""

import json
import subprocess
import sys
from pathlib import Path

from rpl.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_rpl_robots_lists_the_shipped_robots_with_their_arms(capsys):
    assert main(["robots", "--json"]) == 0
    robots = json.loads(capsys.readouterr().out)["robots"]
    two = next(r for r in robots if r["name"] == "two-panda")
    assert two["arms"] == ["left", "right"] and two["base"]["radius"] == 0.3
    assert two["chains"]["right"]["chain"] == ["panda_link0", "panda_link7"]
    assert main(["robots"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("two-panda: 2 arms (left, right); holonomic base") for line in lines)
    assert any(line.startswith("one-panda: 1 arm (right); holonomic base") for line in lines)


def test_an_unknown_robot_on_the_command_line_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "rpl", "project", str(EXAMPLES / "two-cups.rpl"),
                           "--set", "robot.model=stretch"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == [
        "rpl project: error: --set robot.model=stretch: robot: :model stretch is neither a shipped "
        "robot nor one this file defines or uses (known: one-panda, two-panda)"]


def test_the_world_builds_the_robot_its_spec_names():
    from projection import worlds
    from projection.world import World

    with World(worlds.two_cups()) as w:
        assert w.robot.description.name == "two-panda"
        assert sorted(w.robot.indices) == ["left", "right"]
        assert w.robot.indices["left"].joints == tuple(range(7))
