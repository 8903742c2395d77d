"""Regression tests for review findings: each test failed before its fix.

Names that the fixes introduced (UndefinedFunction, ...) are imported inside the tests, so
that the module still collects against the code before the fixes.
"""

import json
import os
import random
import stat
import sys

import pytest

from reasoning import CallError, Engine, ReasoningError, Trace
from rpl.cli import main
from rpl.sexp import InputError, List, Symbol, Var, read, to_text


def rpl(capsys, *argv):
    code = main(["query", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> bool:
    return err.count("\n") == 1 and "Traceback" not in err


def texts(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


# -- 1. compiler: a head pair (?x . ?x) binds both halves to one variable

@pytest.mark.parametrize("occurs_check", [False, True])
def test_head_pair_of_one_variable_unifies_its_halves(occurs_check):
    e = Engine(occurs_check=occurs_check)
    e.consult("(<- (p (?x . ?x))) (<- (q ((?a . ?a)))) (<- (r (?x . ?x) ?x))")
    assert list(e.query("(p (1 . 2))")) == []
    assert list(e.query("(q ((1 . 2)))")) == []
    assert list(e.query("(p (1 . 1))")) == [{}]
    assert list(e.query("(q ((b . b)))")) == [{}]
    assert texts(e, "(p (?y . 3))") == [{"?y": "3"}]
    assert texts(e, "(r (3 . 3) ?z)") == [{"?z": "3"}]
    assert list(e.query("(r (3 . 4) ?z)")) == []
    assert texts(e, "(p ?w)")[0]["?w"].startswith("(?_")


def _random_term(rng, vars_, depth):
    r = rng.random()
    if depth <= 0 or r < 0.35:
        return rng.choice(vars_ + ["a", "b", "1", "()"])
    items = [_random_term(rng, vars_, depth - 1) for _ in range(rng.randint(1, 3))]
    if rng.random() < 0.3:
        return "(" + " ".join(items) + " . " + _random_term(rng, vars_, 0) + ")"
    return "(" + " ".join(items) + ")"


def test_compiled_heads_agree_with_generic_unification(monkeypatch):
    """Clause functions against the run-time unifier (clauses too deep to compile)."""
    from reasoning import compiler

    rng = random.Random(7)
    cases = []
    for _ in range(300):
        head = " ".join(_random_term(rng, ["?x", "?y", "?z"], 3) for _ in range(2))
        goal = " ".join(_random_term(rng, ["?u", "?v"], 3) for _ in range(2))
        cases.append((f"(<- (h {head}))", f"(h {goal})"))
    compiled = [Engine() for _ in cases]
    for e, (clause, _) in zip(compiled, cases):
        e.consult(clause)
    monkeypatch.setattr(compiler, "MAX_DEPTH", -1)  # every clause below is generic
    for e, (clause, goal) in zip(compiled, cases):
        g = Engine()
        g.consult(clause)
        assert _outcome(e, goal) == _outcome(g, goal), (clause, goal)


def _outcome(engine, goal):
    try:
        return texts(engine, goal)
    except ReasoningError as e:  # a cyclic answer
        return type(e).__name__


# -- 2. bagof/setof: the witness of each solution is unified with its group's

def test_bagof_and_setof_share_free_variables_with_the_template():
    e = Engine()
    [s] = e.query("(setof ?k (member ?k (?a ?b ?a)) ?l)")
    assert s["?l"] == List([Var("a"), Var("b")])
    [s] = e.query("(bagof ?k (member ?k (?a ?b ?a)) ?l)")
    assert s["?l"] == List([Var("a"), Var("b"), Var("a")])
    got = texts(e, "(bagof ?x (member (?x . ?y) ((1 . ?p) (2 . ?q) (3 . ?p))) ?l)")
    assert [(s["?y"], s["?p"], s["?q"], s["?l"]) for s in got] == [
        ("?y", "?y", "?q", "(1 3)"), ("?y", "?p", "?y", "(2)")]


# -- 3. trace index: only atoms are keys

def _location_trace():
    t = Trace()
    R = read
    t.add_task(1, None, R("()"), R("(top-level)"), R("()"))
    t.add_task(2, 1, R("()"), R("(at-location ((a location (to see))) (perform x))"), R("()"))
    t.add_task(3, 1, R("()"), R("(at-location ((a location (to reach))) (perform y))"), R("()"))
    t.add_task(4, 1, R("()"), R("(at-location ((the location l1)) (perform z))"), R("()"))
    t.add_task(5, 1, R("()"), R("((nested head) x)"), R("()"))
    t.add_task(6, 1, R("()"), R("(achieve ((a b) c))"), R("()"))
    t.assert_fluent(R("((on) cup table)"), 1.0)
    t.assert_fluent(R("(on cup table)"), 1.0)
    t.end(2.0)
    return t


@pytest.mark.parametrize("pattern", [
    "(at-location ((a . ?_)) . ?_)", "(at-location ((?k . ?_)) . ?_)",
    "(at-location ((a location ?p)) ?c)", "(at-location ?l ?c)", "(at-location . ?_)",
    "((nested ?h) ?x)", "((?n . ?_) . ?_)", "(achieve ((a ?b) c))", "(achieve ((?a b) ?c))",
    "(?f ?g)",
])
def test_task_goal_index_finds_what_unification_finds(pattern):
    e = Engine()
    e.use_trace(_location_trace())
    direct = [s["?t"] for s in e.query(f"(task-goal ?t {pattern})")]
    via_unify = [s["?t"] for s in e.query(f"(and (task-goal ?t ?goal) (== ?goal {pattern}))")]
    assert direct == via_unify
    if "((a . ?_))" in pattern:
        assert direct == [2, 3]


def test_holds_index_finds_fluents_with_a_list_head():
    e = Engine()
    e.use_trace(_location_trace())
    assert texts(e, "(holds ((?r) ?x table) (at 1.5))") == [{"?r": "on", "?x": "cup"}]
    assert texts(e, "(holds (?f cup table) (at 1.5))") == [{"?f": "(on)"}, {"?f": "on"}]


# -- 4. internal built-ins are not reachable from user goals

@pytest.mark.parametrize("goal", ["(%cut ?x)", "(%collect 1 2)", "(%commit 1 2 3 4)",
                                  "(%commit 1 2 3)", "(%or a b)", "(%ite 1 2 3 4)",
                                  "(%not-fail 1)", "(%body 1 2)", "(call %cut 1)"])
def test_internal_builtins_are_undefined_for_users(capsys, goal):
    code, out, err = rpl(capsys, goal)
    assert code == 2 and one_line(err) and "undefined predicate %" in err


# -- 5. malformed trace files, recording checks, atomic save

HEADER = '{"format": "rpl-trace", "version": 1, "meta": {}}\n'
TASK = '{"op": "task", "id": 1, "parent": null, "path": "()", "goal": "(g)", "code": "()"}\n'


@pytest.mark.parametrize("lines,message", [
    ('{"op": "event", "term": 5, "time": 1}', "field 'term' is a JSON number, not a string"),
    ('{"op": "event", "term": ["a"], "time": 1}', "field 'term' is a JSON array"),
    ('{"op": "task", "id": true, "parent": null, "path": "()", "goal": "(g)", "code": "()"}',
     "field 'id' is a JSON boolean"),
    ('{"op": "task", "id": 1.5, "parent": null, "path": "()", "goal": "(g)", "code": "()"}',
     "not an integer task id"),
    (TASK + '{"op": "task", "id": 2, "parent": true, "path": "()", "goal": "(g)", "code": "()"}',
     "field 'parent' is a JSON boolean"),
    (TASK + '{"op": "status", "id": true, "status": "done", "time": 1}', "field 'id'"),
    (TASK + '{"op": "status", "id": 1, "status": ["done"], "time": 1}', "field 'status'"),
    (TASK + '{"op": "result", "id": "1", "result": "x"}', "field 'id' is a JSON string"),
    ('{"op": "end", "time": "1"}', "field 'time' is a JSON string, not a number"),
    ('{"op": "end", "time": true}', "field 'time' is a JSON boolean"),
    ('{"op": "end", "time": null}', "field 'time' is a JSON null"),
    ('{"op": "end", "time": Infinity}', "Infinity is not a JSON number"),
    ('{"op": "end", "time": NaN}', "NaN is not a JSON number"),
    ('{"op": "end", "time": 1e999}', "not a finite number"),
    ('{"op": "frob", "time": 1}', 'unknown op "frob"'),
    ('{"time": 1}', "no 'op' field"),
    ('{"op": 3}', "unknown op 3"),
    ('{"op": "event", "time": 1}', "the event record has no 'term' field"),
    ('{"op": "value", "key": "(loc r)", "time": 1}', "has no 'value' field"),
    ("[1, 2]", "a JSON array, not an object"),
    ('"event"', "a JSON string, not an object"),
    ('{"op": "value", "key": "(loc r)", "value": "1", "time": 5}\n'
     '{"op": "value", "key": "(loc r)", "value": "2", "time": 1}', "before its last change"),
    ('{"op": "assert", "term": "(h c)", "time": 5}\n'
     '{"op": "retract", "term": "(h c)", "time": 1}', "before its last change"),
])
def test_malformed_trace_records_are_input_errors(tmp_path, lines, message):
    path = tmp_path / "t.jsonl"
    path.write_text(HEADER + lines + "\n")
    with pytest.raises(InputError) as err:
        Trace.load(path)
    line = 1 + len(lines.split("\n"))
    assert str(err.value).startswith(f"{path}:{line}:")
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("header,message", [
    ('{"format": "rpl-trace", "version": 1, "meta": [1]}', "meta is a JSON array, not an object"),
    ('{"format": "rpl-trace", "version": 1, "meta": "x"}', "meta is a JSON string"),
    ('{"format": "rpl-trace", "version": true, "meta": {}}',
     "version is the boolean true, expected the number 1"),
    ('{"format": "rpl-trace", "version": "1", "meta": {}}',
     'version is the string "1", expected the number 1'),
    ('{"format": "rpl-trace", "version": 1.0, "meta": {}}',
     "version is the number 1.0 \\(not an integer\\), expected the number 1"),
    ('{"format": "rpl-trace", "meta": {}}', 'has no version \\(expected "version": 1\\)'),
    ('{"format": "rpl-trace", "version": 2, "meta": {}}',
     "version 2 is not supported \\(this reader reads version 1\\)"),
])
def test_bad_trace_headers_are_input_errors(tmp_path, header, message):
    path = tmp_path / "t.jsonl"
    path.write_text(header + "\n")
    with pytest.raises(InputError, match=f"t.jsonl:1:1: .*{message}"):
        Trace.load(path)


def test_malformed_trace_is_one_line_in_rpl_query(capsys, tmp_path):
    path = tmp_path / "t.jsonl"
    path.write_text(HEADER + '{"op":"event","term":5,"time":1}\n')
    code, _, err = rpl(capsys, "--trace", str(path), "(task ?t)")
    assert code == 2 and one_line(err) and f"{path}:2:1" in err


def test_recording_rejects_non_finite_times_and_bool_ids():
    t = Trace()
    t.add_task(1, None, read("()"), read("(g)"), read("()"))
    for bad in (float("inf"), float("-inf"), float("nan"), True, "1", None):
        with pytest.raises(ValueError):
            t.add_event(read("(e)"), bad)
        with pytest.raises(ValueError):
            t.end(bad)
    with pytest.raises(ValueError):
        t.add_task(True, None, read("()"), read("(g)"), read("()"))
    with pytest.raises(ValueError):
        t.set_status(True, "done", 1.0)  # True == 1, but it is no task id
    with pytest.raises(ValueError):
        Trace({"x": float("inf")})


def test_recording_rejects_fluent_times_that_go_backwards():
    t = Trace()
    key = read("(loc robot)")
    t.set_value(key, 1, 5.0)
    t.set_value(key, 2, 5.0)  # two values at one time: allowed, the later one counts
    with pytest.raises(ValueError, match="before its last change"):
        t.set_value(key, 3, 1.0)
    t.set_value(read("(loc cup)"), 1, 1.0)  # another key has its own timeline
    term = read("(in-hand cup)")
    t.assert_fluent(term, 5.0)
    with pytest.raises(ValueError, match="before its last change"):
        t.retract_fluent(term, 1.0)
    with pytest.raises(ValueError, match="before its last change"):
        t.assert_fluent(term, 4.0)
    t.retract_fluent(term, 6.0)
    assert [(to_text(i.fluent), i.start, i.end) for i in t.intervals()] == [
        ("(loc robot 2)", 5.0, None), ("(loc cup 1)", 1.0, None), ("(in-hand cup)", 5.0, 6.0)]


def test_save_is_atomic_and_respects_the_umask(tmp_path, monkeypatch):
    t = Trace({"run": 1})
    t.add_event(read("(e)"), 1.0)
    path = tmp_path / "t.jsonl"
    old = os.umask(0o027)
    try:
        t.save(path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o640
    os.chmod(path, 0o604)
    t.save(path)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o604  # an existing file keeps its mode
    before = path.read_text()
    replaced = []

    def failing_replace(src, dst):
        replaced.append((os.path.dirname(src), os.path.dirname(dst)))
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "replace", failing_replace)
    t.add_event(read("(f)"), 2.0)
    with pytest.raises(InputError, match="cannot write trace: No space left on device"):
        t.save(path)
    assert replaced == [(str(tmp_path), str(tmp_path))]  # the temporary file was beside it
    assert path.read_text() == before  # the old trace is intact
    assert os.listdir(tmp_path) == ["t.jsonl"]  # and no temporary file is left


def test_save_to_a_directory_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot write trace: it is a directory"):
        Trace().save(tmp_path)
    with pytest.raises(InputError, match="cannot write trace"):
        Trace().save(tmp_path / "no" / "such" / "dir.jsonl")
    assert os.listdir(tmp_path) == []


# -- 6. deep nesting

DEEP = "(" * 3000 + "a" + ")" * 3000


NOTS = "(not " * 3000 + "(not fail)" + ")" * 3000  # an odd number of nots: true


@pytest.mark.parametrize("goal", [
    f"(== ?x {DEEP})", f"(member ?x ({DEEP}))", f"(findall ?x (== ?x {DEEP}) ?l)",
    f"(lisp-fun max {DEEP} ?x)", f"(setof ?x (member ?x ({DEEP} {DEEP})) ?l)",
    "(and " * 3000 + "true" + ")" * 3000, NOTS, f"(call == ?x {DEEP})",
], ids=["unify", "member", "findall", "lisp-fun", "setof", "and", "not", "call"])
def test_deeply_nested_queries_run(goal):
    assert len(list(Engine().query(goal))) == 1


@pytest.mark.parametrize("clause,goal", [
    (f"(<- (p {DEEP}))", "(p ?x)"), (f"(<- (p ?x) (== ?x {DEEP}))", "(p ?x)"),
    ("(<- (p) " + "(and " * 3000 + "true" + ")" * 3000 + ")", "(p)"), (f"(<- (p) {NOTS})", "(p)"),
], ids=["head", "body", "and", "not"])
def test_deeply_nested_clauses_load_and_run(clause, goal):
    e = Engine()
    e.consult(clause)
    assert len(list(e.query(goal))) == 1


def test_deep_nesting_through_rpl_query(capsys, tmp_path):
    code, out, err = rpl(capsys, "--json", f"(== ?x {DEEP})")
    assert code == 0 and err == "" and json.loads(out)[0]["?x"] == DEEP
    trace = tmp_path / "t.jsonl"
    t = Trace()
    t.add_task(1, None, read("()"), read(DEEP), read("()"))
    t.save(trace)
    code, out, err = rpl(capsys, "--trace", str(trace), "--json", "(task-goal 1 ?g)")
    assert code == 0 and json.loads(out) == [{"?g": DEEP}]


def test_cyclic_terms_are_errors_not_hangs():
    e = Engine()
    for goal in ("(and (== ?x (f ?x)) (lisp-fun max ?x ?y))",
                 "(and (== ?x (f . ?x)) (lisp-fun max ?x ?y))",
                 "(and (== ?x (f ?x)) (findall ?x (true) ?l))",
                 "(and (== ?x ((a ?x))) (== ?y 1))"):
        with pytest.raises(ReasoningError, match="cyclic"):
            list(e.query(goal))


# -- 7. an extension that calls sys.exit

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


def test_callable_calling_sys_exit_is_a_call_error():
    e = Engine()
    e.register("quit", lambda: sys.exit(4))
    with pytest.raises(CallError, match=r"\(lisp-fun quit \?x\): it called sys.exit\(4\)"):
        list(e.query("(lisp-fun quit ?x)"))
    e.register_predicate("bye", 1, lambda engine, args: sys.exit(5))
    with pytest.raises(CallError, match=r"\(bye 1\): it called sys.exit\(5\)"):
        list(e.query("(bye 1)"))


# -- 8. the toplevel's look-ahead keeps the solutions found before an error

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


# -- 9. NaN is not a term

def test_callable_returning_nan_is_a_call_error():
    import numpy

    e = Engine()
    with pytest.raises(CallError, match=r"\(lisp-fun - 1e999 1e999 \?x\): returned NaN, which "
                                        "is not a term"):
        list(e.query("(lisp-fun - 1e999 1e999 ?x)"))
    e.register("np-nan", lambda: numpy.float64("nan"))
    e.register("nan-list", lambda: [1, float("nan")])
    for goal in ("(lisp-fun np-nan ?x)", "(lisp-fun nan-list ?x)", "(lisp-pred np-nan)"):
        with pytest.raises(CallError, match="returned NaN, which is not a term"):
            list(e.query(goal))
    e.register_predicate("nanp", 1, lambda engine, args: [(float("nan"),)])
    with pytest.raises(CallError, match=r"\(nanp \?v\): returned NaN"):
        list(e.query("(nanp ?v)"))
    assert texts(e, "(lisp-fun * 1e308 10 ?x)") == [{"?x": "1e999"}]  # infinity is a number


# -- 10. messages name the query's own variables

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


# -- 11. an unregistered lisp-fun name is bad input

def test_unknown_function_is_bad_input(capsys):
    from reasoning import ArgumentError, UndefinedFunction

    for goal in ("(lisp-fun boom 1 ?x)", "(lisp-pred boom 1)", '(lisp-fun "boom" ?x)'):
        code, _, err = rpl(capsys, goal)
        assert code == 2 and one_line(err) and "no function named boom is registered" in err
        with pytest.raises(UndefinedFunction):
            list(Engine().query(goal))
    assert issubclass(UndefinedFunction, ArgumentError)
    code, _, err = rpl(capsys, "(lisp-fun sqrt -1 ?x)")
    assert code == 1  # an exception inside a known function is a run-time failure


# -- 12. code quality

def test_comparisons_have_their_own_docstrings():
    e = Engine()
    docs = {n: e.db.find(Symbol(n), 2).fn.__doc__ for n in ("<", ">", "<=", ">=")}
    assert len(set(docs.values())) == 4
    for name, doc in docs.items():
        assert f"({name} A B)" in doc and "lambda" not in doc


def test_one_definition_of_shared_helpers():
    from reasoning import builtins, check, compiler, extensions, solver
    symbols = sys.modules.get("reasoning.symbols")
    unify = sys.modules["reasoning.unify"]  # `reasoning.unify` is also the function's name
    assert symbols is not None

    assert builtins.strip_carets is check.strip_carets
    assert not hasattr(builtins, "_strip_carets") and not hasattr(check, "_strip_carets")
    assert not hasattr(compiler, "_ground") and compiler.is_ground is unify.is_ground
    for name in ("AND", "OR", "ARROW", "CUT", "TRUE"):
        assert name in vars(symbols)
        for module in (compiler, solver):
            assert getattr(module, name) is getattr(symbols, name)
    assert extensions.check_extension_file is check.check_extension_file
    inner, bound = check.strip_carets(read("(^ ?v (^ (?w) (p ?v ?w ?x)))"))
    assert to_text(inner) == "(p ?v ?w ?x)" and [to_text(b) for b in bound] == ["?v", "(?w)"]
    from reasoning.unify import from_sexp
    inner, bound = check.strip_carets(from_sexp(read("(^ ?v (p ?v))"), {}))
    assert len(bound) == 1 and type(inner) is tuple
