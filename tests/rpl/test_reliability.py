"""Hostile and mistaken input to `rpl check` and `rpl project`: one-line errors, exit codes,
nothing lost, nothing half-written, no raw control bytes, and a failed run keeps its record."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reasoning import Trace
from rpl.cli import main
from tests.conftest import EXAMPLES

PLAN = str(EXAMPLES / "two-cups.rpl")
WORLD = str(EXAMPLES / "worlds" / "two-cups.rpl")
PERCEIVE_ONLY = f"""(use-world "{WORLD}")
(def-plan look () (perceive (an object (name cup-1))))
"""


def run_cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def one_clean_line(err: str) -> bool:
    lines = err.strip().splitlines()
    return len(lines) == 1 and "Traceback" not in err and "\x1b" not in err


# -- data loss -----------------------------------------------------------------------------

@pytest.mark.parametrize("option", ["--trace-out", "--snapshot"])
def test_no_output_overwrites_an_input_of_the_run(tmp_path, capsys, option):
    plan = tmp_path / "plan.png" if option == "--snapshot" else tmp_path / "plan.rpl"
    plan.write_text(PERCEIVE_ONLY)
    before = plan.read_bytes()
    code, out, err = run_cli(capsys, "project", str(plan), option, str(plan))
    assert code == 2 and one_clean_line(err) and "input of this run" in err and out == ""
    assert plan.read_bytes() == before


def test_an_output_may_not_overwrite_the_world(tmp_path, capsys):
    world = tmp_path / "w.rpl"
    world.write_text(open(WORLD).read())
    plan = tmp_path / "p.rpl"
    plan.write_text(PERCEIVE_ONLY.replace(WORLD, "w.rpl"))
    code, _, err = run_cli(capsys, "project", str(plan), "--trace-out", str(world))
    assert code == 2 and "input of this run" in err and world.read_text() == open(WORLD).read()


def test_two_outputs_may_not_share_a_path(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text(PERCEIVE_ONLY)
    out = str(tmp_path / "x.png")
    code, _, err = run_cli(capsys, "project", str(plan), "--trace-out", out, "--snapshot", out)
    assert code == 2 and one_clean_line(err) and "--trace-out writes there too" in err
    assert not os.path.exists(out)


@pytest.mark.parametrize("args, message", [
    (["--snapshot", "/proc/scene.png"], "cannot write in /proc"),
    (["--snapshot", "scene.jpg"], "must end in .png"),
    (["--seed", "-5"], "a seed is an integer from 0"),
    (["--seed", "99999999999999999999"], "a seed is an integer from 0"),
    (["--plan", ""], "no plan named '||'"),
    (["--arg", "(a"], "--arg 1 ('(a'): unbalanced '('"),
])
def test_bad_options_are_one_line_before_the_run(capsys, args, message):
    code, out, err = run_cli(capsys, "project", PLAN, *args)
    assert code == 2 and one_clean_line(err) and message in err and out == ""


@pytest.mark.parametrize("text", ["", "(def-world w (table t :x 0 :y 0))"])
def test_a_file_without_a_plan_says_so(tmp_path, capsys, text):
    plan = tmp_path / "p.rpl"
    plan.write_text(text)
    code, _, err = run_cli(capsys, "project", str(plan))
    assert code == 2 and one_clean_line(err) and "no def-plan to run" in err


# -- a failure half-way keeps what it recorded ------------------------------------------------

def test_a_plan_error_during_a_run_keeps_the_tree_and_the_trace(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text(PERCEIVE_ONLY + """
(def-plan broken ()
  (perceive (an object (name cup-1)))
  (let ((?g (no-such-goal))) (achieve ?g)))""")
    trace = tmp_path / "t.jsonl"
    code, out, err = run_cli(capsys, "project", str(plan), "--plan", "broken", "--trace-out", str(trace))
    assert code == 2 and err == ""
    assert out.startswith("ERROR (") and "no def-goal matches (achieve (no-such-goal))" in out
    marked = [line for line in out.splitlines() if "<-" in line]
    assert len(marked) == 1 and "(achieve (no-such-goal))" in marked[0] and "plan-error" in marked[0]
    loaded = Trace.load(trace)
    assert [t.statuses[-1][0] for t in loaded.tasks.values()] == ["failed", "done", "failed"]
    assert loaded.end_time is not None and loaded.end_time >= 1.0


def test_json_reports_have_one_shape(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text(PERCEIVE_ONLY)
    code, out, _ = run_cli(capsys, "project", "--json", str(plan))
    report = json.loads(out)
    assert code == 0 and report["ok"] is True and report["error"] is None
    assert report["value"].startswith("(an object (name cup-1))")
    assert all({"result", "error"} <= set(t) for t in report["tasks"])
    code, out, _ = run_cli(capsys, "project", "--json", str(plan), "--seed", "-1")
    assert code == 2 and json.loads(out) == {"ok": False, "error": json.loads(out)["error"]}


# -- terminal injection -----------------------------------------------------------------------

def test_control_bytes_in_names_are_printed_escaped(tmp_path, capsys):
    evil = "|\\x1b;[2J\\x1b;[1;31mHACKED\\x1b;[0m|"
    plan = tmp_path / "p.rpl"
    plan.write_text(f'(use-world "{WORLD}")\n(def-plan p () (fail {evil} "bad \\x1b;[2J"))\n'
                    f"(def-plan q () ({evil}))\n")
    code, out, err = run_cli(capsys, "check", str(plan))
    assert code == 2 and "\x1b" not in out + err and "\\x1b;[1;31mHACKED" in err
    plan.write_text(plan.read_text().replace(f"(def-plan q () ({evil}))\n", ""))
    code, out, err = run_cli(capsys, "project", str(plan))
    assert code == 1 and "\x1b" not in out + err and "HACKED" in out


# -- checks that let things through -----------------------------------------------------------

@pytest.mark.parametrize("body, message", [
    ("(perform (an action (type navigate) (goal 1 2 3)))", "(goal ...) takes a variable"),
    ("(perform (an action (type navigate)))", "a navigate action needs (goal ...)"),
    ("(perform (an action (type put-down) (object (an object (name c)))))", "needs (location ...)"),
    ("(with-failure-handling ((grasp-faild ?e (retry))) (seq))", "unknown failure class grasp-faild"),
    ("(at-location ((a location (pose 1 2))) (seq))", "a location's pose is (pose X Y YAW)"),
    ("(perform (an action (type fly)))", "unknown action type fly"),
])
def test_checks_catch_mistaken_plans(tmp_path, capsys, body, message):
    plan = tmp_path / "p.rpl"
    plan.write_text(f"(def-plan p () {body})")
    code, _, err = run_cli(capsys, "check", str(plan))
    assert code == 2 and message in err and "Traceback" not in err


def test_a_failure_class_raised_by_the_plan_can_be_caught(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text('(def-plan p () (with-failure-handling ((my-failure ?e (return 1))) (fail my-failure "x")))')
    assert run_cli(capsys, "check", str(plan))[0] == 0


# -- depth ------------------------------------------------------------------------------------

def test_long_chains_of_plans_and_deep_code_check(tmp_path, capsys):
    chain = "\n".join(f"(def-plan p{i} () (p{i + 1}))" for i in range(251)) + "\n(def-plan p251 () (seq 1))"
    deep = "(def-plan d () " + "(seq " * 1000 + "1" + ")" * 1000 + ")"
    plan = tmp_path / "p.rpl"
    plan.write_text(chain + "\n" + deep)
    code, out, err = run_cli(capsys, "check", str(plan))
    assert code == 0 and "253 plans" in out


# -- Ctrl-C while starting up -----------------------------------------------------------------

def test_ctrl_c_while_starting_up_is_one_line():
    code = ("import signal, os, sys\n"
            "import rpl.cli\n"
            "def boom(*a): raise KeyboardInterrupt\n"
            "rpl.cli.build_parser = boom\n"
            "sys.argv = ['rpl', 'check', 'x']\n"
            "rpl.cli.entry()\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 130 and p.stderr.strip().splitlines() == ["rpl: error: interrupted"]


# -- generated input --------------------------------------------------------------------------

NAMES = st.sampled_from(["table-1", "cup-1", "cup-2", "robot", "noise", "cup-9"])
KEYS = st.sampled_from(["x", "y", "yaw", "size", "height", "mass", "loc-std", "pos-std", "max-range",
                        "colour", "type", "on", "shape"])
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.integers().map(str),
                   st.sampled_from(["(1 2)", "(1e-9 1e-9)", "(1 2 3)", "cup", "l", "(", "\"s\"", "",
                                    "1e300", "-1e300", "nan", "|\x1b|"]),
                   st.text(max_size=8))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(overrides=st.lists(st.tuples(NAMES, KEYS, VALUES), max_size=3))
def test_generated_world_overrides_fail_cleanly(capsys, overrides):
    args = []
    for name, key, value in overrides:
        args += ["--set", f"{name}.{key}={value}"]
    # checking the world is enough to reach every override and validation path without physics
    from projection.worldfile import load_world
    from rpl.sexp import InputError

    try:
        load_world(WORLD, [a for a in args if a != "--set"])
    except InputError as e:
        assert "\n" not in str(e)


PIECES = st.sampled_from(list("()?:;\"|\\#'. abcdefgpl-01234\n\x1b\x00") + [
    "def-plan", "def-goal", "def-world", "achieve", "perceive", "at-location", "perform", "let",
    "if", "seq", "(an object)", "(a location (pose 1 2 3))", "with-failure-handling", "retry",
    "return", "fail", "(table t :x 0 :y 0)", "<-", "use-world", "?x", ":k", "(p)"])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.lists(PIECES, max_size=40).map("".join))
def test_generated_files_check_cleanly(tmp_path_factory, capsys, text):
    path = tmp_path_factory.mktemp("gen") / "g.rpl"
    path.write_text(text)
    code, out, err = run_cli(capsys, "check", str(path))
    assert code in (0, 2)
    assert "Traceback" not in err and "\x1b" not in out + err and "\x00" not in out + err
    if code == 2:
        assert err.strip() and all(line.startswith(str(path)) for line in err.strip().splitlines())


def test_the_version_is_printed_on_stdout_and_exits_zero(capsys):
    assert main(["--version"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("rpl ") and len(out.splitlines()) == 1 and err == ""
