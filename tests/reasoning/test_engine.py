"""The engine's API: consulting, fact groups, dynamic predicates, errors, limits, Python calls."""

import random
import sys

import numpy
import pytest

from reasoning import (ArgumentError, CallError, Engine, InstantiationError, QueryError,
                       ReasoningError, StepLimitExceeded, UndefinedPredicate, builtins, check,
                       check_files, compiler, extensions, solver)
from reasoning.unify import from_sexp
from rpl.sexp import InputError, List, Symbol, Var, read, read_all, to_text


def solutions(engine, goal, var):
    return [to_text(s[var]) for s in engine.query(goal)]


def answers(engine, goal):
    return [{k: to_text(v) for k, v in s.items()} for s in engine.query(goal)]


def test_query_yields_every_named_variable_lazily():
    e = Engine()
    e.consult("(<- (nat 0)) (<- (nat ?n) (nat ?m) (lisp-fun + ?m 1 ?n))")
    it = e.query("(and (nat ?x) (== ?y (?x . ?_)))")
    got = [next(it) for _ in range(10)]
    assert set(got[0]) == {"?x", "?y"}
    assert got[9]["?x"] == 9
    assert to_text(got[9]["?y"]).startswith("(9 . ?")


def test_query_accepts_terms_and_keeps_source_variables_in_data():
    e = Engine()
    e.register_predicate("code", 1, lambda engine, args: [(read("(perceive ?obj)"),)])
    [s] = e.query(read("(code ?c)"))
    assert to_text(s["?c"]) == "(perceive ?obj)"  # a data variable survives as itself
    [s] = e.query("(code (perceive ?o))")
    assert s["?o"] == Var("obj")


def test_unbound_answers_are_named_after_query_variables():
    e = Engine()
    [s] = e.query("(== ?x ?y)")
    assert s == {"?x": Var("x"), "?y": Var("x")}


def test_consult_file_replaces_its_clauses_on_reconsult(tmp_path):
    path = tmp_path / "facts.rpl"
    path.write_text("(<- (p 1)) (<- (p 2))")
    e = Engine()
    e.consult(path)
    path.write_text("(<- (p 3))")
    e.consult(str(path))
    assert solutions(e, "(p ?x)", "?x") == ["3"]


def test_text_consults_accumulate():
    e = Engine()
    e.consult("(<- (p 1))")
    e.consult("(<- (p 2))")
    assert solutions(e, "(p ?x)", "?x") == ["1", "2"]


def test_fact_group_redefinition_replaces_the_group():
    e = Engine()
    e.consult("(def-fact-group colours () (<- (colour red)) (<- (colour green)))")
    e.consult("(def-fact-group colours () (<- (colour blue)))")
    assert solutions(e, "(colour ?c)", "?c") == ["blue"]


def test_adding_to_another_groups_predicate_needs_extendable():
    e = Engine()
    e.consult("(def-fact-group a () (<- (p 1)))")
    with pytest.raises(QueryError, match="defined by fact group a and"):
        e.consult("(def-fact-group b () (<- (p 2)))")
    e.consult("(def-fact-group c (q) (<- (q 1)))")
    e.consult("(def-fact-group d () (<- (q 2)))")
    assert solutions(e, "(q ?x)", "?x") == ["1", "2"]
    e.consult("(def-fact-group e (p) (<- (p 3)))")  # the new group declares it extendable
    assert solutions(e, "(p ?x)", "?x") == ["1", "3"]


def test_ignore_skips_forms_of_other_layers_and_rejects_the_rest():
    e = Engine()
    e.consult("(def-plan p () (achieve x)) (<- (r 1))", ignore=frozenset({"def-plan"}))
    assert solutions(e, "(r ?x)", "?x") == ["1"]
    with pytest.raises(QueryError, match="<string>:1:1: def-plan is not a clause"):
        e.consult("(def-plan p ())")


def test_bad_clauses_point_at_the_input():
    e = Engine()
    with pytest.raises(QueryError) as err:
        e.consult_forms(read_all("(<- (p 1))\n  (<- (q ?x) 42)", "f.rpl"), file="f.rpl")
    assert str(err.value).startswith("f.rpl:2:14: 42 is not a goal")
    with pytest.raises(QueryError, match="clause head"):
        e.consult("(<- 12)")
    with pytest.raises(QueryError, match="built-in"):
        e.consult("(<- (member a b))")
    with pytest.raises(QueryError, match="findall takes 3"):
        e.consult("(<- (p) (findall ?x (q ?x)))")


def test_check_files_collects_every_error_with_its_span():
    forms = read_all('(<- 1)\n(def-fact-group g (p) (q))\n(load-extension "nope.hy")\n'
                     '(dynamic p)\n(def-plan x ())\n(<- (ok) (-> a))', "rules.rpl")
    errors = check_files([forms])
    assert [str(e).split(": ")[0] for e in errors] == [
        "rules.rpl:1:5", "rules.rpl:2:23", "rules.rpl:3:1", "rules.rpl:4:10", "rules.rpl:6:10"]
    assert all(isinstance(e, InputError) for e in errors)


def test_undefined_predicates_are_errors_unless_dynamic():
    e = Engine()
    with pytest.raises(UndefinedPredicate, match=r"undefined predicate nope/1 called as \(nope 1\)"):
        list(e.query("(nope 1)"))
    e.consult("(dynamic nope/1)")
    assert list(e.query("(nope 1)")) == []
    e.declare_dynamic("other", 2)
    assert list(e.query("(not (other 1 2))")) == [{}]


def test_wrong_arity_of_a_defined_name_is_undefined():
    e = Engine()
    e.consult("(<- (p 1))")
    with pytest.raises(UndefinedPredicate, match="p/2"):
        list(e.query("(p 1 2)"))


def test_step_limit_stops_a_runaway_query():
    e = Engine(step_limit=10_000)
    e.consult("(<- (loop) (loop))")
    with pytest.raises(StepLimitExceeded, match="step limit of 10000 exceeded at \\(loop\\)"):
        list(e.query("(loop)"))
    with pytest.raises(StepLimitExceeded):
        list(e.query("(and (between 1 inf ?x) (fail))"))
    assert len(list(e.query("(between 1 100 ?x)", step_limit=1000))) == 100


def test_deep_recursion_works_with_default_settings():
    e = Engine()
    e.consult("""
    (<- (len () 0))
    (<- (len (?_ . ?t) ?n) (len ?t ?m) (lisp-fun + ?m 1 ?n))
    (<- (mk 0 ()))
    (<- (mk ?n (?n . ?t)) (> ?n 0) (lisp-fun - ?n 1 ?m) (mk ?m ?t))
    """)
    [s] = e.query("(and (mk 100000 ?l) (len ?l ?n))")
    assert s["?n"] == 100000 and len(s["?l"]) == 100000


def test_occurs_check_option():
    with pytest.raises(ReasoningError, match="cyclic"):
        list(Engine().query("(== ?x (f ?x))"))
    with pytest.raises(ReasoningError, match="cyclic"):
        list(Engine().query("(== ?x (a . ?x))"))
    assert list(Engine().query("(not (not (== ?x (f ?x))))")) == [{"?x": Var("x")}]
    e = Engine(occurs_check=True)
    assert list(e.query("(== ?x (f ?x))")) == []
    e.consult("(<- (same ?x ?x)) (<- (wrap ?x (?x)))")
    assert list(e.query("(same ?y (g ?y))")) == []
    assert list(e.query("(wrap ?y ?y)")) == []
    assert len(list(e.query("(wrap 1 ?z)"))) == 1


def test_lisp_fun_and_lisp_pred_call_registered_python():
    e = Engine()
    e.register("pair", lambda a, b: [a, b])
    e.register("evenp", lambda n: n % 2 == 0)
    e.register("sym", lambda s: Symbol(s.upper().lower() + "!"))
    assert solutions(e, "(lisp-fun pair 1 (a) ?r)", "?r") == ["(1 (a))"]
    assert solutions(e, "(lisp-fun pair 1 2 (?m ?c))", "?c") == ["2"]  # destructuring
    assert solutions(e, "(and (member ?x (1 2 3 4)) (lisp-pred evenp ?x))", "?x") == ["2", "4"]
    assert solutions(e, "(lisp-fun sym \"ab\" ?s)", "?s") == ["ab!"]
    assert solutions(e, "(lisp-fun / 7 2 ?r)", "?r") == ["3.5"]
    assert solutions(e, "(lisp-fun max 1 5 3 ?r)", "?r") == ["5"]


def test_exceptions_in_callables_are_errors_naming_the_call():
    e = Engine()
    with pytest.raises(CallError, match=r"\(lisp-fun sqrt -1 \?r\): ValueError: math domain"):
        list(e.query("(lisp-fun sqrt -1 ?r)"))
    with pytest.raises(CallError, match="ZeroDivisionError"):
        list(e.query("(lisp-fun / 1 0 ?r)"))
    with pytest.raises(ArgumentError, match="no function named frob"):
        list(e.query("(lisp-fun frob 1 ?r)"))
    e.register("bad", lambda: object())
    with pytest.raises(CallError, match="not a term"):
        list(e.query("(lisp-fun bad ?r)"))


def test_builtin_argument_errors():
    e = Engine()
    with pytest.raises(InstantiationError):
        list(e.query("(< ?x 1)"))
    with pytest.raises(ArgumentError, match="not a number"):
        list(e.query("(> a 1)"))
    with pytest.raises(InstantiationError):
        list(e.query("(call ?g)"))
    with pytest.raises(ArgumentError, match="3 is not a goal"):
        list(e.query("(and (== ?g 3) (call ?g))"))
    with pytest.raises(QueryError, match="<query>:1:7: 3 is not a goal"):
        e.query("(call 3)")


def test_register_predicate_protocol():
    e = Engine()
    seen = []

    def near(engine, args):
        seen.append(args)
        a, b = args
        if a is not None and b is None:
            yield (None, List([a, Symbol("near")]))
            yield (None, [a, "far"])
        elif a is not None:
            yield (None, None)

    e.register_predicate("near", 2, near)
    assert solutions(e, "(near cup ?l)", "?l") == ["(cup near)", '(cup "far")']
    assert seen[0] == (Symbol("cup"), None)
    assert list(e.query("(near cup anything)")) == [{}]
    e.register_predicate("yes", 1, lambda engine, args: args[0] == 1)
    assert list(e.query("(yes 1)")) == [{}] and list(e.query("(yes 2)")) == []
    e.register_predicate("boom", 1, lambda engine, args: 1 / 0)
    with pytest.raises(CallError, match=r"\(boom 1\): ZeroDivisionError"):
        list(e.query("(boom 1)"))


def test_extensions_in_hy_and_python(tmp_path):
    (tmp_path / "ext.hy").write_text('(defn register [engine]\n'
                                     '  (.register engine "double" (fn [x] (* 2 x))))\n')
    (tmp_path / "ext2.py").write_text("def register(engine):\n"
                                      "    engine.register('triple', lambda x: 3 * x)\n")
    rules = tmp_path / "rules.rpl"
    rules.write_text('(load-extension "ext.hy")\n(load-extension "ext2.py")\n'
                     '(<- (six ?x) (lisp-fun double 3 ?x))\n')
    e = Engine()
    e.consult(rules)
    assert solutions(e, "(six ?x)", "?x") == ["6"]
    assert solutions(e, "(lisp-fun triple 2 ?x)", "?x") == ["6"]
    (tmp_path / "broken.py").write_text("x = = 1\n")
    with pytest.raises(QueryError, match="broken.py failed to load: SyntaxError"):
        e.consult('(load-extension "%s")' % (tmp_path / "broken.py"))
    (tmp_path / "noreg.py").write_text("x = 1\n")
    with pytest.raises(QueryError, match="no register"):
        e.consult('(load-extension "%s")' % (tmp_path / "noreg.py"))


def test_generic_clauses_for_deeply_nested_terms():
    e = Engine()
    nested = "x"
    for _ in range(60):
        nested = f"(f {nested} ?v)"
    e.consult(f"(<- (deep {nested} ?v ?w) (== ?w (got ?v)) (cut))\n(<- (deep ?_ ?_ no))")
    [s] = e.query(f"(deep {nested.replace('?v', '1')} ?a ?b)")
    assert s["?a"] == 1 and to_text(s["?b"]) == "(got 1)"


def test_cut_is_local_to_its_clause_and_opaque_in_meta_calls():
    e = Engine()
    e.consult("""
    (<- (p 1)) (<- (p 2)) (<- (p 3))
    (<- (a ?x) (p ?x) (cut))
    (<- (b ?x) (a ?x))
    (<- (b 9))
    """)
    assert solutions(e, "(b ?x)", "?x") == ["1", "9"]
    assert solutions(e, "(and (p ?x) (not (not (and (p ?y) (cut)))))", "?x") == ["1", "2", "3"]
    assert solutions(e, "(and (p ?x) (call (and (p ?y) (cut))))", "?x") == ["1", "2", "3"]


def test_a_recursion_twice_as_deep_as_required_does_not_crash():
    """The design card asks for 100,000-deep recursion; the depth is bounded by memory, not by
    Python's stack, so twice that (with a pending goal in every frame) works too."""
    e = Engine()
    e.consult("""
    (<- (sum 0 0))
    (<- (sum ?n ?s) (> ?n 0) (lisp-fun - ?n 1 ?m) (sum ?m ?t) (lisp-fun + ?t ?n ?s))
    """)
    [s] = e.query("(sum 200000 ?s)")
    assert s["?s"] == 200000 * 200001 // 2


def test_clauses_before_a_bad_form_stay_usable():
    e = Engine()
    with pytest.raises(QueryError):
        e.consult("(<- (p 1)) (<- (p 2)) (bad form)")
    assert solutions(e, "(p ?x)", "?x") == ["1", "2"]


def test_goals_missing_their_arguments_are_errors_not_crashes():
    engine = Engine()
    for goal in ("lisp-pred", "lisp-fun", "call"):
        with pytest.raises(ReasoningError):
            list(engine.query(goal))


def test_predicates_lists_what_a_query_can_call_with_its_kind(tmp_path):
    e = Engine()
    ext = tmp_path / "ext.py"
    ext.write_text("def register(engine):\n    engine.register_predicate('from-ext', 1, "
                   "lambda engine, args: True)\n")
    e.consult(f'(<- (p 1)) (<- (p 2)) (dynamic q/2) (load-extension "{ext}")')
    e.register_predicate("py", None, lambda engine, args: True)
    found = {(p.name, p.arity): p.kind for p in e.predicates()}
    assert found[("p", 1)] == "clause" and found[("q", 2)] == "dynamic"
    assert found[("py", None)] == "python" and found[("from-ext", 1)] == "python"
    assert found[("member", 2)] == found[("findall", 3)] == found[("call", None)] == "built-in"
    assert found[("task-goal", 2)] == found[("holds", 2)] == "trace"
    assert found[("and", None)] == found[("->", 3)] == found[("cut", 0)] == "control"
    assert not any(name.startswith("%") for name, _ in found)  # the solver's own helpers
    names = [(p.name, -1 if p.arity is None else p.arity) for p in e.predicates()]
    assert names == sorted(names) and len(names) == len(set(names))
    e.register_predicate("between", 3, lambda engine, args: True)  # a built-in replaced
    assert {(p.name, p.arity): p.kind for p in e.predicates()}[("between", 3)] == "python"
    assert all(p.kind in ("control", "built-in", "trace") for p in Engine().predicates())


# -- compiled clause heads

@pytest.mark.parametrize("occurs_check", [False, True])
def test_head_pair_of_one_variable_unifies_its_halves(occurs_check):
    e = Engine(occurs_check=occurs_check)
    e.consult("(<- (p (?x . ?x))) (<- (q ((?a . ?a)))) (<- (r (?x . ?x) ?x))")
    assert list(e.query("(p (1 . 2))")) == []
    assert list(e.query("(q ((1 . 2)))")) == []
    assert list(e.query("(p (1 . 1))")) == [{}]
    assert list(e.query("(q ((b . b)))")) == [{}]
    assert answers(e, "(p (?y . 3))") == [{"?y": "3"}]
    assert answers(e, "(r (3 . 3) ?z)") == [{"?z": "3"}]
    assert list(e.query("(r (3 . 4) ?z)")) == []
    assert answers(e, "(p ?w)")[0]["?w"].startswith("(?_")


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
        return answers(engine, goal)
    except ReasoningError as e:  # a cyclic answer
        return type(e).__name__


# -- all-solutions predicates

def test_bagof_and_setof_share_free_variables_with_the_template():
    e = Engine()
    [s] = e.query("(setof ?k (member ?k (?a ?b ?a)) ?l)")
    assert s["?l"] == List([Var("a"), Var("b")])
    [s] = e.query("(bagof ?k (member ?k (?a ?b ?a)) ?l)")
    assert s["?l"] == List([Var("a"), Var("b"), Var("a")])
    got = answers(e, "(bagof ?x (member (?x . ?y) ((1 . ?p) (2 . ?q) (3 . ?p))) ?l)")
    assert [(s["?y"], s["?p"], s["?q"], s["?l"]) for s in got] == [
        ("?y", "?y", "?q", "(1 3)"), ("?y", "?p", "?y", "(2)")]


# -- Python callables that misbehave

def test_callable_calling_sys_exit_is_a_call_error():
    e = Engine()
    e.register("quit", lambda: sys.exit(4))
    with pytest.raises(CallError, match=r"\(lisp-fun quit \?x\): it called sys.exit\(4\)"):
        list(e.query("(lisp-fun quit ?x)"))
    e.register_predicate("bye", 1, lambda engine, args: sys.exit(5))
    with pytest.raises(CallError, match=r"\(bye 1\): it called sys.exit\(5\)"):
        list(e.query("(bye 1)"))


def test_callable_returning_nan_is_a_call_error():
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
    assert answers(e, "(lisp-fun * 1e308 10 ?x)") == [{"?x": "1e999"}]  # infinity is a number


# -- the code itself

def test_comparisons_have_their_own_docstrings():
    e = Engine()
    docs = {n: e.db.find(Symbol(n), 2).fn.__doc__ for n in ("<", ">", "<=", ">=")}
    assert len(set(docs.values())) == 4
    for name, doc in docs.items():
        assert f"({name} A B)" in doc and "lambda" not in doc


def test_one_definition_of_shared_helpers():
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
    inner, bound = check.strip_carets(from_sexp(read("(^ ?v (p ?v))"), {}))
    assert len(bound) == 1 and type(inner) is tuple
