"""`rpl query`: toplevel-style and JSON output, files, traces, extensions, limits, errors."""

import json
import subprocess
import sys

import pytest

from reasoning import ArgumentError, Engine, ReasoningError, Trace, UndefinedFunction
from rpl.cli import main
from rpl.sexp import read


def rpl(capsys, *argv):
    code = main(["query", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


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


def busy_for(pid: int, cpu_seconds: float, timeout: float = 60.0) -> None:
    """Wait until process `pid` has used `cpu_seconds` of CPU (a wall-clock sleep is too short on
    a loaded machine: the signal then lands while the command is still starting)."""
    import os
    import time

    stat = f"/proc/{pid}/stat"
    if not os.path.exists(stat):
        time.sleep(cpu_seconds + 1.0)
        return
    tick = os.sysconf("SC_CLK_TCK")
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with open(stat) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / tick >= cpu_seconds:
            return
        time.sleep(0.05)


def test_ctrl_c_stops_a_runaway_query_with_one_line(tmp_path):
    import signal
    rules = tmp_path / "loop.rpl"
    rules.write_text("(<- (loop) (loop))\n")
    proc = subprocess.Popen([sys.executable, "-m", "rpl", "query", "-f", str(rules), "(loop)"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # even if ours is ignored
    try:
        busy_for(proc.pid, 1.5)  # well into the search, however loaded the machine is
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:  # not stopped: never leave a runaway search behind the test
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130
    assert err.strip() == "rpl query: error: interrupted" and "Traceback" not in err


# -- errors: one line, the right exit code, the query's own names

@pytest.mark.parametrize("goal", ["(%cut ?x)", "(%collect 1 2)", "(%commit 1 2 3 4)",
                                  "(%commit 1 2 3)", "(%or a b)", "(%ite 1 2 3 4)",
                                  "(%not-fail 1)", "(%body 1 2)", "(call %cut 1)"])
def test_internal_builtins_are_undefined_for_users(capsys, goal):
    code, out, err = rpl(capsys, goal)
    assert code == 2 and one_line(err) and "undefined predicate %" in err


def test_malformed_trace_is_one_line_in_rpl_query(capsys, tmp_path):
    path = tmp_path / "t.jsonl"
    path.write_text('{"format": "rpl-trace", "version": 1, "meta": {}}\n'
                    '{"op":"event","term":5,"time":1}\n')
    code, _, err = rpl(capsys, "--trace", str(path), "(task ?t)")
    assert code == 2 and one_line(err) and f"{path}:2:1" in err


@pytest.mark.parametrize("source", ["import sys\nsys.exit(3)\n",
                                    "import sys\ndef register(engine):\n    sys.exit(3)\n"])
def test_extension_calling_sys_exit_is_one_line_error(capsys, tmp_path, source):
    ext = tmp_path / "ext.py"
    ext.write_text(source)
    code, _, err = rpl(capsys, "--extension", str(ext), "(true)")
    assert code == 2 and one_line(err) and "sys.exit(3)" in err
    rules = tmp_path / "rules.rpl"
    rules.write_text('(load-extension "ext.py")\n')
    code, _, err = rpl(capsys, "-f", str(rules), "(true)")
    assert code == 2 and one_line(err) and f"{rules}:1:1" in err and "sys.exit(3)" in err


def test_solution_before_a_lookahead_error_is_printed(capsys):
    code, out, err = rpl(capsys, "(or (== ?x 1) (lisp-fun sqrt -1 ?x))")
    assert code == 1 and out == "?x = 1 ;\n" and one_line(err) and "math domain error" in err
    code, out, err = rpl(capsys, "(or (== ?x 1) (== ?x 2) (nope))")
    assert code == 2 and out == "?x = 1 ;\n?x = 2 ;\n" and "undefined predicate nope/0" in err


def test_limit_must_be_positive(capsys):
    code = main(["query", "--limit", "0", "(== ?x 1)"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "positive" in err
    assert rpl(capsys, "--limit", "1", "(member ?x (1 2))")[1] == "?x = 1.\n"


def test_error_messages_use_the_query_variable_names(capsys):
    code, _, err = rpl(capsys, "(lisp-fun boom ?x)")
    assert "(lisp-fun boom ?x): no function named boom" in err
    code, _, err = rpl(capsys, "(holds (loc robot ?p) ?when)")
    assert "(holds (loc robot ?p) ?when): no execution trace" in err
    e = Engine()
    with pytest.raises(ReasoningError, match=r"\(< \?y 1\): argument 1 is unbound"):
        list(e.query("(and (== ?x ?y) (< ?x 1))"))  # ?x is bound to ?y: ?y is what is left
    with pytest.raises(ReasoningError, match=r"called as \(nope \?a \(\?b \. \?c\)\)"):
        list(e.query("(nope ?a (?b . ?c))"))
    e.consult("(<- (p ?v) (< ?v 1))")
    with pytest.raises(ReasoningError, match=r"\(< \?z 1\)"):
        list(e.query("(p ?z)"))
    with pytest.raises(ReasoningError, match=r"\(< \?_g\d+ 1\)"):
        list(e.query("(p ?_)"))  # not a query variable: a generated name


def test_unknown_function_is_bad_input(capsys):
    for goal in ("(lisp-fun boom 1 ?x)", "(lisp-pred boom 1)", '(lisp-fun "boom" ?x)'):
        code, _, err = rpl(capsys, goal)
        assert code == 2 and one_line(err) and "no function named boom is registered" in err
        with pytest.raises(UndefinedFunction):
            list(Engine().query(goal))
    assert issubclass(UndefinedFunction, ArgumentError)
    code, _, err = rpl(capsys, "(lisp-fun sqrt -1 ?x)")
    assert code == 1  # an exception inside a known function is a run-time failure
