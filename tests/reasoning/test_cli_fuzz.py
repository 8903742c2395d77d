"""A net of generated input: `rpl query` with generated queries, clause files and corrupted
traces must end cleanly (exit 0, 1 or 2), with at most one line of error, no traceback and
no raw control byte in what it prints."""

from __future__ import annotations

import contextlib
import io
import json
import random
from datetime import timedelta

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reasoning.trace import Trace
from rpl.cli import main
from rpl.sexp import read, to_text

CONTROL = {chr(c) for c in range(32) if c != 10} | {chr(c) for c in range(0x7f, 0xa0)}
LIMITS = ["--step-limit", "3000", "--limit", "5", "--memory-limit", "256"]
FUZZ = settings(max_examples=5 * settings.default.max_examples // 2, deadline=timedelta(seconds=10),
                derandomize=True, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """`rpl ARGV` in-process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse's usage errors
            code = e.code
    return code, out.getvalue(), err.getvalue()


def assert_clean(code, out: str, err: str) -> None:
    """Exit 0, 1 or 2; one line of error at most; no traceback; no raw control byte."""
    assert code in (0, 1, 2), (code, err[-500:])
    assert "Traceback" not in err and "Traceback" not in out, err[-2000:]
    assert err.count("\n") <= 1 and (code != 0 or err == ""), err[-500:]
    assert not CONTROL & set(out) and not CONTROL & set(err), (out[-300:], err[-300:])


# -- generated queries

symbols = st.sampled_from(["a", "b", "cup-1", "nil", "inf", "t", "robot", "loc", "|a b|",
                           "|\\x1b;[2J|", "|\\x7;|", "p", "q", "member", "task"])
atoms = st.one_of(
    symbols,
    st.sampled_from(["?x", "?y", "?z", "?_", ":k"]),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["9" * 4000, "1e999", "-1e999", "0.5", "1e-300", "-0"]),
    st.text(max_size=6).map(lambda s: to_text(s)),  # strings with any character, escaped
)
BUILTINS = ["member", "append", "length", "between", "findall", "bagof", "setof", "not",
            "->", "or", "and", "==", "<", ">=", "lisp-fun", "lisp-pred", "call", "once",
            "forall", "ignore", "cut", "true", "fail", "bound", "ground", "^", "task",
            "task-goal", "holds", "occurs", "sub-task", "task-status", "p", "undefined-pred"]
FUNCTIONS = ["+", "-", "*", "/", "sqrt", "abs", "min", "max", "boom"]


def goals(depth: int = 3):
    """Goal text: built-ins and user predicates applied to terms and sub-goals."""
    if depth == 0:
        return st.one_of(atoms, st.sampled_from(["(true)", "(fail)", "(cut)"]))
    sub = goals(depth - 1)
    term = st.recursive(atoms, lambda inner: st.lists(inner, max_size=4).map(
        lambda xs: "(" + " ".join(xs) + ")"), max_leaves=8)
    call = st.tuples(st.sampled_from(BUILTINS), st.lists(st.one_of(term, sub), max_size=4)).map(
        lambda p: "(" + " ".join([p[0], *p[1]]) + ")")
    fun = st.tuples(st.sampled_from(["lisp-fun", "lisp-pred"]), st.sampled_from(FUNCTIONS),
                    st.lists(term, max_size=3)).map(
        lambda p: "(" + " ".join([p[0], p[1], *p[2]]) + ")")
    return st.one_of(call, fun, sub)


CLAUSES = """
(<- (p ?x) (member ?x (1 2 3)))
(<- (p ?x) (p ?y) (lisp-fun + ?y 1 ?x))
(<- (q ?l) (q (a . ?l)))
(dynamic r/1)
"""


@FUZZ
@given(goal=goals(), use_rules=st.booleans())
def test_generated_queries_end_cleanly(tmp_path_factory, goal, use_rules):
    argv = ["query", *LIMITS]
    if use_rules:
        rules = tmp_path_factory.getbasetemp() / "fuzz-rules.rpl"
        rules.write_text(CLAUSES)
        argv += ["-f", str(rules)]
    assert_clean(*run_cli(argv + [goal]))


@FUZZ
@given(text=st.one_of(st.text(max_size=40),
                      st.lists(st.sampled_from(list("()'\"?;#|\\ .:ax1\x1b\x00")), max_size=30)
                      .map("".join)),
       json_out=st.booleans())
def test_arbitrary_query_text_ends_cleanly(text, json_out):
    argv = ["query", *LIMITS] + (["--json"] if json_out else [])
    assert_clean(*run_cli(argv + ["--", text] if text.startswith("-") else argv + [text]))


@FUZZ
@given(text=st.text(max_size=200))
def test_arbitrary_clause_files_end_cleanly(tmp_path_factory, text):
    rules = tmp_path_factory.getbasetemp() / "fuzz-any.rpl"
    rules.write_text(CLAUSES + text, encoding="utf-8", errors="surrogatepass")
    assert_clean(*run_cli(["query", *LIMITS, "-f", str(rules), "(p ?x)"]))


# -- generated and corrupted traces

def _valid_trace_lines() -> list[str]:
    t = Trace({"plan": "fuzz"})
    R = read
    t.add_task(1, None, R("((plan demo 1))"), R("(demo)"), read("(seq (achieve (at cup-1)))", "p.rpl"))
    t.add_task(2, 1, R("((achieve (at cup-1) 1) (plan demo 1))"), R("(achieve (at cup-1))"),
               read("(achieve (at cup-1))", "p.rpl"))
    t.set_status(1, "created", 0.0)
    t.set_status(1, "running", 0.0)
    t.set_status(2, "created", 0.5)
    t.set_status(2, "running", 0.5)
    t.set_value(R("(loc robot)"), R("(pose 0 0 0)"), 0.5)
    t.add_event(R("(collision robot table-1)"), 1.0)
    t.assert_fluent(R("(object-in-hand cup-1 left)"), 2.0)
    t.set_status(2, "done", 3.0)
    t.set_result(2, R("(pose 1 2 0)"))
    t.retract_fluent(R("(object-in-hand cup-1 left)"), 3.5)
    t.set_status(1, "failed", 4.0)
    t.set_error(1, R("(grasp-failed \"no\")"))
    t.end(5.0)
    return list(t.json_lines())


JSON_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-3, 10**30), st.floats(),
                        st.sampled_from(["", "(", "(a . b)", "1", "done", "running", "\x1b[2J",
                                         "9" * 5000, "?x", "((((("]),
                        st.lists(st.integers(), max_size=3))


@st.composite
def corrupted_traces(draw) -> str:
    """A valid trace file with a few random corruptions: JSON fields, lines, bytes."""
    lines = _valid_trace_lines()
    rng = random.Random(draw(st.integers(0, 2**32)))
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["field", "drop", "swap", "dup", "byte", "cut", "time"]))
        i = rng.randrange(len(lines))
        if kind in ("field", "time") and not _is_json_object(lines[i]):
            continue  # corrupted by an earlier step
        if kind == "field" and i > 0:
            record = json.loads(lines[i])
            key = rng.choice(sorted(record) + ["op", "spans", "version"])
            record[key] = draw(JSON_VALUES)
            lines[i] = json.dumps(record)
        elif kind == "field":
            header = json.loads(lines[0])
            header[rng.choice(["version", "meta", "format"])] = draw(JSON_VALUES)
            lines[0] = json.dumps(header)
        elif kind == "drop" and len(lines) > 1:
            del lines[i]
        elif kind == "swap":
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "dup":
            lines.insert(i, lines[i])
        elif kind == "byte" and lines[i]:
            k = rng.randrange(len(lines[i]))
            lines[i] = lines[i][:k] + chr(rng.randrange(0, 256)) + lines[i][k + 1:]
        elif kind == "cut":
            lines[i] = lines[i][:rng.randrange(len(lines[i]) + 1)]
        elif kind == "time" and i > 0:
            record = json.loads(lines[i])
            if "time" in record:
                record["time"] = draw(st.sampled_from([-1, 0, 1e308, 2.5, 99]))
                lines[i] = json.dumps(record)
    return "\n".join(lines) + draw(st.sampled_from(["\n", "", "\n\n"]))


def _is_json_object(line: str) -> bool:
    try:
        return isinstance(json.loads(line), dict)
    except ValueError:
        return False


TRACE_QUERIES = ["(task ?t)", "(task-goal ?t ?g)", "(task-code ?t ?c)",
                 "(task-status ?t ?s ?time)", "(holds ?f (at ?t))", "(occurs ?e ?t)",
                 "(holds (loc robot ?p) (throughout ?a ?b))", "(sub-task ?t ?a)",
                 "(task-outcome ?t ?o)", "(task-error ?t ?e)"]


@FUZZ
@given(text=corrupted_traces(), goal=st.sampled_from(TRACE_QUERIES), json_out=st.booleans())
def test_corrupted_traces_end_cleanly(tmp_path_factory, text, goal, json_out):
    path = tmp_path_factory.getbasetemp() / "fuzz-trace.jsonl"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    argv = ["query", *LIMITS, "--trace", str(path)] + (["--json"] if json_out else [])
    assert_clean(*run_cli(argv + [goal]))


def test_the_valid_trace_of_the_net_loads(tmp_path):
    """The corruptions start from a trace that loads and answers."""
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join(_valid_trace_lines()) + "\n")
    code, out, err = run_cli(["query", "--trace", str(path), "(task-outcome ?t ?o)"])
    assert code == 0 and err == "" and "?o = failed" in out
