"""Differential tests: every program gives SWI-Prolog's solutions, in SWI-Prolog's order."""

import pytest

from reasoning import Engine, ReasoningError
from rpl.sexp import List

from tests.reasoning.diff_programs import PROGRAMS
from tests.reasoning.swi_prolog import SWIPL, normalize, run_swipl

LIMIT = 30  # solutions compared per query (some queries enumerate forever)

pytestmark = pytest.mark.skipif(SWIPL is None, reason="swipl is not installed")


def ours(clauses: str, queries: list[str]) -> list[list]:
    """Each query's solutions in our engine, in the form `run_swipl` returns."""
    engine = Engine()
    engine.consult(clauses or ";")
    results = []
    for q in queries:
        found = []
        try:
            for i, s in enumerate(engine.query(q)):
                if i >= LIMIT:
                    break
                found.append(normalize(List(list(s.values()))))
        except ReasoningError:
            found.append("ERROR")
        results.append(found)
    return results


def test_there_are_at_least_40_programs():
    assert len(PROGRAMS) >= 40
    assert len({name for name, _, _ in PROGRAMS}) == len(PROGRAMS)


@pytest.mark.parametrize("name,clauses,queries", PROGRAMS, ids=[p[0] for p in PROGRAMS])
def test_same_solutions_as_swipl(name, clauses, queries, tmp_path):
    expected = run_swipl(clauses, queries, LIMIT, str(tmp_path / f"{name}.pl"))
    got = ours(clauses, queries)
    for query, want, have in zip(queries, expected, got):
        assert have == want, f"{name}: {query}"
    assert len(got) == len(expected) == len(queries)


def test_a_missing_swipl_is_reported_in_the_summary(tmp_path):
    """Without swipl on the PATH the run says so in one line at the end, not only as skips."""
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PATH=str(tmp_path))  # no swipl there
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0",
                          "tests/reasoning/test_differential.py", "-k", "at_least_40 or and_"],
                         cwd=root, env=env, capture_output=True, text=True, timeout=300).stdout
    warning = [line for line in out.splitlines() if "SWI-Prolog (swipl) is not installed" in line]
    assert len(warning) == 1 and "differential tests" in warning[0], out[-2000:]
