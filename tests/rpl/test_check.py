"""`rpl check`: every malformed-input kind gives one line at the exact position and exit 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rpl.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
GOAL = "(def-goal (achieve (entity-picked-up ?o ?a)) (perceive ?o))\n"


def check(tmp_path, text, capsys, name="plan.rpl", *extra):
    f = tmp_path / name
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    code = main(["check", str(f), *extra])
    out, err = capsys.readouterr()
    return code, out, err, str(f)


@pytest.mark.parametrize("example", sorted(EXAMPLES.rglob("*.rpl")), ids=lambda p: p.name)
def test_examples_are_valid(example, capsys):
    assert main(["check", str(example)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and out[0].startswith(f"{example}: ok (")


CASES = [
    # (text, line, column, message fragment)
    ("(def-plan p ()\n  (seq (a b)", 2, 3, "unbalanced '('"),
    ("(def-plan p ())\n)", 2, 1, "unbalanced ')'"),
    ('(def-plan p () "abc)', 1, 16, "unterminated string"),
    ("(def-plan p () (seq . ))", 1, 21, "stray '.'"),
    ("(def-plan p ()\n  (frobnicate 1))", 2, 3, "unknown form 'frobnicate'"),
    ("(hello)", 1, 1, "unknown top-level form 'hello'"),
    ("42", 1, 1, "expected a top-level form"),
    ("(def-plan p ()\n  (at-location))", 2, 3, "at-location is missing an argument"),
    ("(def-plan p ()\n  (at-location (an object (type cup)) (seq)))", 2, 16, "location in parentheses"),
    ("(def-plan p ()\n  (at-location ((an object (type cup)))))", 2, 17, "expected a location designator"),
    ("(def-goal (entity-picked-up ?x))", 1, 11, "def-goal needs (achieve PATTERN)"),
    ("(def-goal)", 1, 1, "def-goal needs (achieve PATTERN)"),
    ("(def-goal (achieve ?x))", 1, 20, "a goal pattern is a list"),
    ("(def-plan ?v ())", 1, 11, "not the variable ?v"),
    ("(def-plan (a b) ())", 1, 11, "not a list"),
    ("(def-plan 42 ())", 1, 11, "must be a symbol"),
    ("(def-plan achieve ())", 1, 11, "special form"),
    ("(def-plan p)", 1, 1, "def-plan needs a name and a parameter list"),
    ("(def-plan p x)", 1, 13, "parameter list"),
    ("(def-plan p (x))", 1, 14, "must be a variable"),
    ("(def-plan p () (seq))\n(def-plan p ())", 2, 11, "already defined at"),
    ("(def-plan p ()\n  (perceive (an objekt (type cup))))", 2, 17, "unknown designator kind 'objekt'"),
    ("(def-plan p ()\n  (perform (an object (type cup))))", 2, 12, "expected an action designator"),
    ("(def-plan p ()\n  (perceive (an object cup)))", 2, 24, "a designator property is (key value)"),
    ("(def-plan p ()\n  (achieve (entity-put-down cup)))", 2, 12, "no def-goal matches (achieve (entity-put-down cup))"),
    ("(def-plan p ()\n  (achieve cup))", 2, 12, "goal pattern such as"),
    ("(def-plan p ()\n  (perceive ?cup))", 2, 13, "unbound variable ?cup"),
    ("(def-plan p ()\n  (retry))", 2, 3, "retry is only allowed"),
    ("(def-plan p ()\n  (p 1))", 2, 3, "takes 0 argument(s), given 1"),
    ("(def-plan p ()\n  (if))", 2, 3, "if is missing arguments"),
    ("(def-plan p ()\n  (perceive))", 2, 3, "perceive is missing an argument"),
    ("(def-plan p ()\n  (perceive ?a ?b))", 2, 3, "perceive has too many arguments"),
    ("(def-plan p ()\n  (let ((x 1)) (seq)))", 2, 9, "a binding is (?VAR VALUE)"),
    ("(def-plan p ()\n  (with-designators ((?c (type cup))) (seq)))", 2, 26, "binds designators"),
    ("(def-plan p ()\n  (with-failure-handling ((grasp-failed)) (seq)))", 2, 27, "a handler is"),
    ("(def-plan p ()\n  (with-failure-handling ((grasp-failed ?e (retry 0))) (seq)))", 2, 51, "positive number"),
    ("(def-plan p ()\n  (fail \"oops\"))", 2, 9, "failure class symbol"),
    ("(def-plan p ()\n  (5 6))", 2, 3, "a form starts with a symbol"),
    (b"(def-plan p ()\n  (seq \xff))", 2, 8, "invalid UTF-8 byte 0xff"),
]


@pytest.mark.parametrize("text, line, column, message", CASES, ids=[c[3] for c in CASES])
def test_malformed_input(tmp_path, capsys, text, line, column, message):
    code, out, err, path = check(tmp_path, text if isinstance(text, bytes) else GOAL + text, capsys)
    offset = 0 if isinstance(text, bytes) else 1
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"{path}:{line + offset}:{column}: "), lines[0]
    assert message in lines[0]
    assert "Traceback" not in err and out == ""


def test_every_error_is_reported(tmp_path, capsys):
    code, _, err, path = check(tmp_path, "(def-plan p ()\n  (foo)\n  (bar))\n(baz)", capsys)
    assert code == 2
    assert [line.split(": ")[0] for line in err.splitlines()] == [f"{path}:2:3", f"{path}:3:3", f"{path}:4:1"]


def test_files_are_checked_together(tmp_path, capsys):
    (tmp_path / "goals.rpl").write_text(GOAL)
    (tmp_path / "plan.rpl").write_text("(def-plan p ()\n  (achieve (entity-picked-up (an object) left)))")
    assert main(["check", str(tmp_path / "plan.rpl"), str(tmp_path / "goals.rpl")]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2
    assert main(["check", str(tmp_path / "plan.rpl")]) == 2


def test_missing_file(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.rpl")]) == 2
    assert "nope.rpl: cannot read file" in capsys.readouterr().err


def test_json_output(tmp_path, capsys):
    code, out, _, path = check(tmp_path, GOAL + "(def-plan p ()\n  (foo))", capsys, "plan.rpl", "--json")
    assert code == 2
    report = json.loads(out)
    assert report["ok"] is False
    assert report["errors"] == [{"file": path, "line": 3, "column": 3, "message": "unknown form 'foo'"}]
    assert main(["check", "--json", str(EXAMPLES / "two-cups.rpl")]) == 0
    ok = json.loads(capsys.readouterr().out)
    assert ok["ok"] is True and ok["files"][0]["forms"] == {"use-world": 1, "def-plan": 1, "def-goal": 1}


def test_command_line_exit_code_and_no_traceback(tmp_path):
    f = tmp_path / "bad.rpl"
    f.write_text("(def-plan p ()\n  (at-location))")
    proc = subprocess.run([sys.executable, "-m", "rpl", "check", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith(f"{f}:2:3: ") and "Traceback" not in proc.stderr
