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
