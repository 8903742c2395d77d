"""Unification and term conversion shared by the plan language and the engine."""

from reasoning.unify import LVar, from_sexp, match, substitute, to_sexp, unify
from rpl.sexp import Var, read


def test_match_binds_pattern_variables_to_data():
    assert match(read("(entity-picked-up ?obj ?arm)"), read("(entity-picked-up cup-1 left)")) == {
        Var("obj"): read("cup-1"), Var("arm"): read("left")}
    assert match(read("(a ?x . ?rest)"), read("(a b c d)"))[Var("rest")] == read("(c d)")
    assert match(read("(a ?x ?x)"), read("(a b c)")) is None
    assert match(read("(p 1)"), read("(p 1.0)")) is None


def test_variables_inside_data_are_constants():
    assert match(read("(perceive ?x)"), read("(perceive ?obj)")) == {Var("x"): Var("obj")}
    assert match(read("(perceive cup)"), read("(perceive ?obj)")) is None


def test_substitute_keeps_unbound_variables():
    assert substitute(read("(f ?x ?y . ?t)"), {Var("x"): 1, Var("t"): read("(2 3)")}) == read("(f 1 ?y 2 3)")


def test_unbound_variables_get_distinct_names():
    env = {}
    term = from_sexp(read("(f ?a ?b ?a)"), env)
    text = to_sexp(term)
    assert text[1] == text[3] and text[1] != text[2]


def test_unify_long_lists_without_recursion():
    env = {}
    a = from_sexp(read("(" + " ".join(["?x"] * 50000) + ")"), env)
    b = from_sexp(read("(" + " ".join(["1"] * 50000) + ")"))
    assert unify(a, b, []) and env[Var("x")].ref == 1
    assert isinstance(env[Var("x")], LVar)
