"""Runaway queries stop: step limits count every step, a default memory guard, Ctrl-C at once,
messages that name the user's goal in one short line; deeply nested and cyclic terms end
without a crash."""

import gc
import json
import weakref

import pytest

from reasoning import (ArgumentError, CallError, Engine, MemoryLimitExceeded, QueryError,
                       ReasoningError, StepLimitExceeded, Trace)
from reasoning.limits import LARGEST_INTEGER, default_memory_limit
from rpl.cli import main
from rpl.sexp import List, Symbol, read

LEFT_RECURSION = "(<- (p ?x) (p ?y) (q ?y ?x)) (<- (p 0)) (<- (q 1 2))"


def one_line(text: str) -> bool:
    return text.count("\n") <= 1 and text.strip() != ""


def rpl(capsys, *argv):
    code = main(["query", *argv])
    out, err = capsys.readouterr()
    return code, out, err


# -- the step limit counts solutions that backtracking produces

@pytest.mark.parametrize("goal", [
    "(between 1 inf ?x)",                       # a generator: each solution is a step
    "(length ?l ?n)",                           # a Python generator
    "(member ?x (1 2 3 . ?t))",                 # clauses retried on backtracking
    "(or (between 1 inf ?x) (fail))",
])
def test_the_step_limit_bounds_the_solutions_of_a_generator(goal):
    found = 0
    with pytest.raises(StepLimitExceeded, match="step limit of 100 exceeded at"):
        for _ in Engine(step_limit=100).query(goal):
            found += 1
    assert found <= 100


@pytest.mark.parametrize("goal", [
    "(findall ?x (between 1 inf ?x) ?l)",
    "(bagof ?x (between 1 inf ?x) ?l)",
    "(setof ?x (member ?x (1 . ?t)) ?l)",
    "(not (and (between 1 inf ?x) (fail)))",
    "(forall (between 1 inf ?x) (true))",
    "(-> (fail) (true) (between 1 inf ?x))",
    "(and (member ?x (1 2 3 4 5 6 7 8 . ?t)) (fail))",
    "(call member ?x (1 2 3 4 5 . ?t))",
    "(once (and (member ?x (1 . ?t)) (== ?x 0) (fail)))",
])
def test_step_limit_errors_name_the_users_goal_in_one_short_line(goal):
    """The goal named is one the user wrote (its predicate is in the query), never one of the
    solver's internal predicates (`%member`, `%collect`, ...)."""
    for limit in (20, 3_000):  # (queries with an open list: answers grow, keep it small)
        with pytest.raises(StepLimitExceeded) as err:
            list(Engine(step_limit=limit).query(goal))
        message = str(err.value)
        assert "%" not in message and "\n" not in message and len(message) < 400
        assert "--step-limit" in message
        at = message.split(" exceeded at ")[1]  # (HEAD ..., perhaps cut short with ...
        head = read(at.lstrip("(").split(" ")[0].rstrip(")"))
        assert head in _symbols(read(goal)), message


def _symbols(term) -> set:
    out, stack = set(), [term]
    while stack:
        t = stack.pop()
        if isinstance(t, List):
            stack.extend(t)
        elif isinstance(t, Symbol):
            out.add(t)
    return out


def test_messages_show_huge_goals_shortened():
    e = Engine(step_limit=1_000)
    e.consult("(<- (loop ?l) (loop ?l))")
    with pytest.raises(StepLimitExceeded) as err:
        list(e.query("(and (findall ?x (between 1 100000 ?x) ?l) (loop ?l))", step_limit=300_000))
    assert len(str(err.value)) < 400 and "(loop (1 2 3" in str(err.value)


def test_the_cli_reports_the_step_limit_on_findall_in_one_line(capsys):
    code = main(["query", "--step-limit", "20", "(findall ?x (between 1 inf ?x) ?l)"])
    captured = capsys.readouterr()
    assert code == 1 and one_line(captured.err) and "step limit of 20" in captured.err
    assert "Traceback" not in captured.err


# -- the default memory guard

def test_engines_have_a_memory_guard_by_default():
    assert Engine().memory_limit == default_memory_limit() > 0
    assert Engine(memory_limit=None).memory_limit is None


def test_a_left_recursion_stops_at_the_memory_limit_with_a_message():
    e = Engine(memory_limit=48 << 20)
    e.consult(LEFT_RECURSION)
    with pytest.raises(MemoryLimitExceeded) as err:
        list(e.query("(p ?x)"))
    message = str(err.value)
    assert "memory limit of 48 MB exceeded at (p " in message
    assert "--memory-limit" in message and "Engine(memory_limit=" in message
    assert "\n" not in message and gc.isenabled()


def test_the_memory_guard_lets_deep_recursion_run():
    e = Engine()
    e.consult("(<- (count ?n ?n)) (<- (count ?i ?n) (< ?i ?n) (lisp-fun + ?i 1 ?j) (count ?j ?n))")
    assert next(iter(e.query("(once (count 0 100000))"))) == {}


def test_the_cli_takes_a_memory_limit(capsys, tmp_path):
    rules = tmp_path / "left.rpl"
    rules.write_text(LEFT_RECURSION)
    code = main(["query", "--memory-limit", "40", "-f", str(rules), "(p ?x)"])
    err = capsys.readouterr().err
    assert code == 1 and one_line(err) and "memory limit of 40 MB" in err
    assert main(["query", "--memory-limit", "default", "(true)"]) == 0
    capsys.readouterr()
    for bad in ("none", "off", "0", "-1", "3073", "lots"):  # no value turns the limit off
        assert main(["query", "--memory-limit", bad, "(true)"]) == 2
        assert one_line(capsys.readouterr().err)


# -- Ctrl-C stops a query at once

def test_an_interrupt_releases_the_query_before_the_collector_runs():
    """What made Ctrl-C take 12 s: the collector walked the dead query's structures, which
    the traceback kept alive. Now they are released as the interrupt leaves the query."""
    witnesses = []

    def lazy(engine, args):
        def solutions():
            yield (1,)
            yield (2,)
        it = solutions()
        witnesses.append(weakref.ref(it))
        return it

    def interrupt(n):
        if n >= 20_000:
            raise KeyboardInterrupt
        return n + 1

    e = Engine()
    e.register_predicate("lazy", 1, lazy)
    e.register("tick", interrupt)
    e.consult("(<- (run ?n) (lazy ?_) (lisp-fun tick ?n ?m) (run ?m) (q))")
    gc_was = gc.isenabled()
    try:
        list(e.query("(run 0)"))
    except KeyboardInterrupt:
        assert all(w() is None for w in witnesses)  # the choice points are gone already
    else:
        pytest.fail("no KeyboardInterrupt")
    assert len(witnesses) == 20_001 and gc.isenabled() == gc_was


# -- integers too long to be terms, clauses given as queries

def test_an_integer_result_too_long_to_print_is_a_call_error(capsys):
    big = "9" * 3000
    with pytest.raises(CallError, match="an integer of more than 4300 digits"):
        list(Engine().query(f"(lisp-fun * {big} {big} ?x)"))
    code = main(["query", f"(lisp-fun * {big} {big} ?x)"])
    err = capsys.readouterr().err
    assert code == 1 and one_line(err) and len(err) < 600 and "Traceback" not in err
    with pytest.raises(ArgumentError, match="counted past the largest integer"):
        list(Engine().query(f"(between {LARGEST_INTEGER} inf ?x)"))


@pytest.mark.parametrize("goal", ["(<- (p) (p))", "(and (true) (<- (p)))", "(dynamic p/1)",
                                  "(def-fact-group g () (<- (p)))"])
def test_clauses_given_as_queries_say_where_clauses_go(goal, capsys):
    with pytest.raises(QueryError, match="not a goal: put it in a file and consult that"):
        Engine().query(goal)
    code = main(["query", goal])
    err = capsys.readouterr().err
    assert code == 2 and one_line(err) and "rpl query -f FILE" in err


def test_a_clause_called_as_a_goal_at_run_time_says_so():
    with pytest.raises(Exception, match="undefined predicate <-/2 .*top-level form of clause"):
        list(Engine().query("(and (== ?g (<- (p) (p))) (call ?g))"))


def test_one_step_that_would_allocate_past_the_limit_is_refused():
    with pytest.raises(MemoryLimitExceeded, match="a list of 100000000000 elements needs about"):
        list(Engine().query("(length ?l 100000000000)"))
    assert len(next(iter(Engine().query("(length ?l 1000)")))["?l"]) == 1000


# -- deep nesting and cyclic terms end, without crashing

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
