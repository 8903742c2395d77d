"""`rpl query`: toplevel-style and JSON output, files, traces, extensions, limits, errors."""

import json
import subprocess
import sys

import pytest

from reasoning import Trace
from rpl.cli import main
from rpl.sexp import read


def rpl(capsys, *argv):
    code = main(["query", *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def rules(tmp_path):
    path = tmp_path / "rules.rpl"
    path.write_text("(def-plan ignored ())\n(<- (p 1 (a b))) (<- (p 2 ()))\n")
    return str(path)


def test_toplevel_output(capsys, rules):
    assert rpl(capsys, "-f", rules, "(p ?x ?y)") == (0, "?x = 1,\n?y = (a b) ;\n?x = 2,\n?y = ().\n", "")
    assert rpl(capsys, "-f", rules, "(p 1 ?_)")[1] == "true.\n"
    assert rpl(capsys, "(member 9 (1 2))")[1] == "no.\n"
    assert rpl(capsys, "(== ?x ?y)")[1] == "?y = ?x.\n"


def test_json_output_maps_every_goal_variable(capsys, rules):
    code, out, _ = rpl(capsys, "--json", "-f", rules, "(p ?x ?y)")
    assert code == 0
    assert json.loads(out) == [{"?x": "1", "?y": "(a b)"}, {"?x": "2", "?y": "()"}]
    assert json.loads(rpl(capsys, "--json", "(member 9 ())")[1]) == []
    assert json.loads(rpl(capsys, "--json", "(length ?l 1)")[1]) == [{"?l": "(?_g1)"}]


def test_limit_stops_an_infinite_generator(capsys):
    code, out, _ = rpl(capsys, "--limit", "3", "--json", "(between 1 inf ?x)")
    assert json.loads(out) == [{"?x": "1"}, {"?x": "2"}, {"?x": "3"}]


def test_trace_and_extension(capsys, tmp_path):
    t = Trace()
    t.add_task(1, None, read("()"), read("(achieve (entity-picked-up cup-1))"), read("()"))
    t.save(tmp_path / "t.jsonl")
    ext = tmp_path / "ext.py"
    ext.write_text("def register(engine):\n    engine.register('shout', lambda s: s.name + '!')\n")
    code, out, _ = rpl(capsys, "--trace", str(tmp_path / "t.jsonl"), "--extension", str(ext), "--json",
                       "(and (task-goal ?t (achieve (entity-picked-up ?o))) (lisp-fun shout ?o ?s))")
    assert code == 0 and json.loads(out) == [{"?t": "1", "?o": "cup-1", "?s": '"cup-1!"'}]


@pytest.mark.parametrize("argv,code,message", [
    (["(p"], 2, "<query>:1:1: unbalanced '('"),
    (["(nope 1)"], 2, "undefined predicate nope/1"),
    (["(lisp-fun sqrt -1 ?x)"], 1, "ValueError"),
    (["--step-limit", "100", "(between 1 inf ?x) (fail)"], 2, "expected one form"),
    (["--step-limit", "100", "(and (between 1 inf ?x) (fail))"], 1, "step limit of 100"),
    (["--trace", "/no/such.jsonl", "(task ?t)"], 2, "cannot read trace"),
    (["-f", "/no/such.rpl", "(true)"], 2, "cannot read file"),
])
def test_errors_are_one_line(capsys, argv, code, message):
    got, out, err = rpl(capsys, *argv)
    assert got == code
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_clause_file_points_at_the_form(capsys, tmp_path):
    path = tmp_path / "bad.rpl"
    path.write_text("(<- (p 1))\n(frobnicate)\n")
    code, _, err = rpl(capsys, "-f", str(path), "(p ?x)")
    assert code == 2 and f"{path}:2:1: frobnicate is not a clause" in err


def test_rpl_query_as_a_process(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "rpl", "query", "--json", "(append ?x ?y (1))"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == [{"?x": "()", "?y": "(1)"}, {"?x": "(1)", "?y": "()"}]


def test_ctrl_c_stops_a_runaway_query_with_one_line(tmp_path):
    import signal
    import time
    rules = tmp_path / "loop.rpl"
    rules.write_text("(<- (loop) (loop))\n")
    proc = subprocess.Popen([sys.executable, "-m", "rpl", "query", "-f", str(rules), "(loop)"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert err.strip() == "rpl query: error: interrupted" and "Traceback" not in err
