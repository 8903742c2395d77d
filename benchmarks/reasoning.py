"""Benchmark of the reasoning engine, against SWI-Prolog in the same run when it is installed.

Run as `python3 benchmarks/reasoning.py [--repeat N] [--quick]`; prints one line per measure:
ours, SWI-Prolog's, and the ratio. Every number is the best of N runs (CPU time in-process;
wall time for the `rpl query` processes, with a `(bench 0)` run subtracted as start-up).

Measures: nrev30 LIPS through `rpl query` and in-process; a 100,000-deep count (a choice
point left at every level); findall over 10^6 solutions; a trace query over 10^4 tasks.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from reasoning import Engine, Trace  # noqa: E402
from rpl.sexp import read  # noqa: E402

SWIPL = shutil.which("swipl")
LIST30 = " ".join(str(i) for i in range(1, 31))

NREV = f"""
(<- (app () ?l ?l))
(<- (app (?h . ?t) ?l (?h . ?r)) (app ?t ?l ?r))
(<- (nrev () ()))
(<- (nrev (?h . ?t) ?r) (nrev ?t ?rt) (app ?rt (?h) ?r))
(<- (bench 0) (cut))
(<- (bench ?n) (nrev ({LIST30}) ?_) (lisp-fun - ?n 1 ?m) (bench ?m))
"""
NREV_PL = f"""
app([], L, L).
app([H|T], L, [H|R]) :- app(T, L, R).
nrev([], []).
nrev([H|T], R) :- nrev(T, RT), app(RT, [H], R).
bench(0) :- !.
bench(N) :- nrev([{LIST30.replace(' ', ',')}], _), M is N - 1, bench(M).
"""
COUNT = """
(<- (count ?n ?n))
(<- (count ?i ?n) (< ?i ?n) (lisp-fun + ?i 1 ?j) (count ?j ?n))
"""
COUNT_PL = """
count(N, N).
count(I, N) :- I < N, J is I + 1, count(J, N).
"""
NREV_CALLS = 496  # inferences of one nrev30


def best(f, repeat: int) -> float:
    """The smallest of `repeat` timings of `f()` (seconds)."""
    return min(f() for _ in range(repeat))


def cpu(f) -> float:
    """CPU seconds of one call of `f()`."""
    t0 = time.process_time()
    f()
    return time.process_time() - t0


def ours_query(engine: Engine, goal: str):
    """A timing function: CPU seconds to the first solution of `goal`."""
    return lambda: cpu(lambda: next(iter(engine.query(goal))))


def swipl_time(program: str, goal: str, repeat: int) -> float | None:
    """CPU seconds SWI-Prolog takes for `goal` (best of `repeat`), or None without swipl."""
    if SWIPL is None:
        return None
    with tempfile.NamedTemporaryFile("w", suffix=".pl", delete=False) as f:
        f.write(program)
        f.write(f"""
run :- garbage_collect, statistics(cputime, T0), once(({goal})), statistics(cputime, T1),
       T is T1 - T0, write(T), nl.
main :- forall(between(1, {repeat}, _), run).
""")
    try:
        out = subprocess.run([SWIPL, "-q", "--stack-limit=4g", "-g", "main", "-t", "halt", f.name],
                             capture_output=True, text=True, timeout=600, check=True).stdout
        return min(float(x) for x in out.split())
    finally:
        os.unlink(f.name)


def rpl_query_lips(n: int, repeat: int) -> tuple[float, float]:
    """nrev30 LIPS through the `rpl query` command, and the start-up time subtracted."""
    with tempfile.NamedTemporaryFile("w", suffix=".rpl", delete=False) as f:
        f.write(NREV)
    cmd = [sys.executable, "-m", "rpl", "query", "-f", f.name]

    def wall(goal: str) -> float:
        t0 = time.perf_counter()
        subprocess.run(cmd + [goal], check=True, capture_output=True, cwd=ROOT)
        return time.perf_counter() - t0
    try:
        startup = best(lambda: wall("(bench 0)"), repeat)
        total = best(lambda: wall(f"(bench {n})"), repeat)
    finally:
        os.unlink(f.name)
    return NREV_CALLS * n / (total - startup), startup


def trace_of(n_tasks: int) -> Trace:
    """A synthetic trace: n/2 pick-up goals, each with an at-location sub-task."""
    t = Trace({"benchmark": "reasoning"})
    t.add_task(0, None, read("((top-level bench))"), read("(top-level bench)"), read("()"))
    for i in range(1, n_tasks // 2 + 1):
        pick, loc = 2 * i - 1, 2 * i
        t.add_task(pick, 0, read(f"((goal (achieve (entity-picked-up cup-{i}))))"),
                   read(f"(achieve (entity-picked-up cup-{i} left))"), read("(at-location)"))
        t.add_task(loc, pick, read("((goal-context (at-location)))"),
                   read(f"(at-location ((a location (to pick-up) (the object cup-{i}))) (perform x))"),
                   read("(perform x)"))
        t.set_status(pick, "created", float(i))
        t.set_status(pick, "running", float(i))
        t.set_status(pick, "done" if i % 7 else "failed", i + 0.5)
    t.end(n_tasks + 1.0)
    return t


TRACE_QUERY = ("(findall (?t ?l) (and (task-goal ?lt (at-location (?l) . ?_)) (parent-task ?lt ?t) "
               "(task-goal ?t (achieve (entity-picked-up ?o . ?_))) (task-outcome ?t done)) ?all)")


def pl_term(t) -> str:
    """Reader term `t` (no variables) as Prolog text."""
    from rpl.sexp import NIL, List, Symbol
    if t is NIL:
        return "[]"
    if isinstance(t, List):
        tail = "" if t.tail is NIL else " | " + pl_term(t.tail)
        return "[" + ", ".join(pl_term(x) for x in t) + tail + "]"
    if isinstance(t, Symbol):
        return "'" + t.name.replace("'", "\\'") + "'"
    return repr(t)


def trace_facts_pl(trace: Trace) -> str:
    """The trace as SWI-Prolog facts, for the same query there."""
    lines = []
    for task in trace.tasks.values():
        lines.append(f"task_goal({task.id}, {pl_term(task.goal)}).")
        if task.parent is not None:
            lines.append(f"parent_task({task.id}, {task.parent}).")
        if task.statuses and task.statuses[-1][0] in ("done", "failed"):
            lines.append(f"task_outcome({task.id}, {task.statuses[-1][0]}).")
    return "\n".join(lines) + "\n"


TRACE_QUERY_PL = ("findall([T, L], (task_goal(LT, ['at-location', [L] | _]), parent_task(LT, T), "
                  "task_goal(T, [achieve, ['entity-picked-up', _ | _]]), task_outcome(T, done)), All)")


def report(name: str, ours: float, theirs: float | None, unit: str, higher_is_better: bool) -> None:
    """Print one measure and its ratio to SWI-Prolog."""
    if theirs is None:
        print(f"{name:<34} {ours:>14,.3f} {unit:<6} (swipl not installed)")
        return
    ratio = ours / theirs if higher_is_better else theirs / ours
    print(f"{name:<34} {ours:>14,.3f} {unit:<6} swipl {theirs:>14,.3f} {unit:<6} ours/swipl {ratio:6.3f}")


def main(argv: list[str] | None = None) -> int:
    """Run every measure and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per measure (best is kept)")
    parser.add_argument("--quick", action="store_true", help="smaller sizes, for a smoke test")
    args = parser.parse_args(argv)
    r = args.repeat
    n_nrev = 300 if args.quick else 10_000
    deep = 10_000 if args.quick else 100_000
    many = 10_000 if args.quick else 1_000_000
    n_tasks = 1_000 if args.quick else 10_000
    print(f"python {sys.version.split()[0]}, swipl {'found' if SWIPL else 'missing'}, "
          f"load average {os.getloadavg()[0]:.2f} (best of {r})")

    lips, startup = rpl_query_lips(n_nrev, r)
    swi_nrev = swipl_time(NREV_PL, f"bench({n_nrev})", r)
    report("nrev30 via rpl query (LIPS)", lips, swi_nrev and NREV_CALLS * n_nrev / swi_nrev, "LIPS", True)
    print(f"{'  (rpl query start-up subtracted)':<34} {startup:>14,.3f} s")

    e = Engine()
    e.consult(NREV)
    t = best(ours_query(e, f"(bench {n_nrev})"), r)
    report("nrev30 in-process (LIPS)", NREV_CALLS * n_nrev / t,
           swi_nrev and NREV_CALLS * n_nrev / swi_nrev, "LIPS", True)

    e = Engine()
    e.consult(COUNT)
    t = best(ours_query(e, f"(once (count 0 {deep}))"), r)
    report(f"count to {deep:,} (deep, s)", t, swipl_time(COUNT_PL, f"count(0, {deep})", r), "s", False)

    e = Engine()
    t = best(ours_query(e, f"(findall ?x (between 1 {many} ?x) ?l)"), r)
    report(f"findall over {many:,} (s)", t,
           swipl_time("", f"findall(X, between(1, {many}, X), L)", r), "s", False)

    trace = trace_of(n_tasks)
    e = Engine()
    e.use_trace(trace)
    t_view = cpu(lambda: next(iter(e.query("(task 0)"))))  # builds the trace's query view
    t = best(ours_query(e, TRACE_QUERY), r)
    report(f"trace query over {n_tasks:,} tasks (s)", t,
           swipl_time(trace_facts_pl(trace), TRACE_QUERY_PL, r), "s", False)
    print(f"{'  (trace view build, once per trace)':<34} {t_view:>14,.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
