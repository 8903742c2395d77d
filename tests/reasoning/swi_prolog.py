"""Run s-expression programs in SWI-Prolog: translate clauses and goals, print solutions back.

The translation maps our surface syntax onto ISO Prolog: `(<- H G...)` to `H :- G, ...`,
lists to Prolog lists (dotted tails included), `==` to `=`, `lisp-fun` arithmetic to `is`,
`bound` to `nonvar`, `(^ V G)` to `V^G`; goals only known at run time go through `'$g'/1`,
which translates a list goal in Prolog before calling it. Solutions print as s-expressions,
variables as `?_123` (`normalize` renames them by first appearance).
"""

from __future__ import annotations

import shutil
import subprocess

from rpl.sexp import NIL, List, Symbol, Var, read, read_all

SWIPL = shutil.which("swipl")

ARITH = {"+": "+", "-": "-", "*": "*", "/": "/"}
FUNS = {"abs": "abs", "sqrt": "sqrt", "min": "min", "max": "max"}
COMPARE = {"<": "<", ">": ">", "<=": "=<", ">=": ">="}
SAME = {"member", "append", "length", "between", "findall", "forall", "once", "ignore", "call",
        "bagof", "setof", "ground", "true", "fail", "false"}

RUNTIME = r"""
:- style_check(-singleton).
'$g'(G) :- var(G), !, throw(error(instantiation_error, '$g'/1)).
'$g'(G) :- '$tr'(G, P), call(P).
'$tr'(G, call(G)) :- var(G), !.
'$tr'(cut, !) :- !.
'$tr'(G, G) :- atom(G), !.
'$tr'([and], true) :- !.
'$tr'([and, G], P) :- !, '$tr'(G, P).
'$tr'([and, G|Gs], (P, Q)) :- !, '$tr'(G, P), '$tr'([and|Gs], Q).
'$tr'([or], fail) :- !.
'$tr'([or, G], P) :- !, '$tr'(G, P).
'$tr'([or, G|Gs], (P ; Q)) :- !, '$tr'(G, P), '$tr'([or|Gs], Q).
'$tr'([not, G], \+ P) :- !, '$tr'(G, P).
'$tr'([thnot, G], \+ P) :- !, '$tr'(G, P).
'$tr'(['->', C, T], (P -> Q)) :- !, '$tr'(C, P), '$tr'(T, Q).
'$tr'(['->', C, T, E], (P -> Q ; R)) :- !, '$tr'(C, P), '$tr'(T, Q), '$tr'(E, R).
'$tr'([cut], !) :- !.
'$tr'(['==', A, B], A = B) :- !.
'$tr'([bound, A], nonvar(A)) :- !.
'$tr'(['<', A, B], A < B) :- !.
'$tr'(['>', A, B], A > B) :- !.
'$tr'(['<=', A, B], A =< B) :- !.
'$tr'(['>=', A, B], A >= B) :- !.
'$tr'([findall, T, G, L], findall(T, '$g'(G), L)) :- !.
'$tr'([forall, C, A], forall('$g'(C), '$g'(A))) :- !.
'$tr'([once, G], once('$g'(G))) :- !.
'$tr'([call, G|As], P) :- !, G =.. [F|Args0], append(Args0, As, Args), G2 =.. [F|Args], '$tr'(G2, P).
'$tr'([F|Args], P) :- P =.. [F|Args].
sx(T) :- var(T), !, write('?'), write(T).
sx([]) :- !, write('()').
sx([H|T]) :- !, write('('), sx(H), sxt(T).
sx(T) :- string(T), !, writeq(T).
sx(T) :- write(T).
sxt(T) :- var(T), !, write(' . '), sx(T), write(')').
sxt([]) :- !, write(')').
sxt([H|T]) :- !, write(' '), sx(H), sxt(T).
sxt(T) :- write(' . '), sx(T), write(')').
sxs(Vs) :- sx(Vs), nl.
run(Limit, Goal, Vars) :-
    catch(forall(limit(Limit, Goal), sxs(Vars)), E, (print_message(silent, E), write('ERROR'), nl)),
    write('END'), nl.
"""


class Translator:
    """Our clauses and goals as Prolog text."""

    def __init__(self) -> None:
        self.vars: dict[Var, str] = {}

    def var(self, v: Var) -> str:
        if v.is_anonymous:
            return "_"
        name = self.vars.get(v)
        if name is None:
            name = self.vars[v] = f"V{len(self.vars)}"
        return name

    def term(self, t) -> str:
        if type(t) is Var:
            return self.var(t)
        if t is NIL:
            return "[]"
        if isinstance(t, List):
            items = ", ".join(self.term(x) for x in t)
            tail = "" if t.tail is NIL else " | " + self.term(t.tail)
            return f"[{items}{tail}]"
        if type(t) is Symbol:
            return "'" + t.name.replace("\\", "\\\\").replace("'", "\\'") + "'"
        if isinstance(t, str):
            return '"' + t.replace("\\", "\\\\").replace('"', '\\"') + '"'
        return repr(t)

    def arith(self, t) -> str:
        if isinstance(t, List) and t and type(t[0]) is Symbol:
            raise ValueError("nested arithmetic is not part of the language")
        return self.term(t)

    def goal(self, g) -> str:
        if type(g) is Var:
            return f"'$g'({self.var(g)})"
        if type(g) is Symbol:
            return "!" if g.name == "cut" else self.term(g)
        head, args = g[0].name, list(g[1:])
        if head == "and":
            return "(" + ", ".join(self.goal(a) for a in args) + ")" if args else "true"
        if head == "or":
            return "(" + " ; ".join(self.goal(a) for a in args) + ")" if args else "fail"
        if head in ("not", "thnot"):
            return f"\\+ {self.goal(args[0])}"
        if head == "->":
            c, t = self.goal(args[0]), self.goal(args[1])
            return f"({c} -> {t} ; {self.goal(args[2])})" if len(args) == 3 else f"({c} -> {t})"
        if head == "cut":
            return "!"
        if head == "==":
            return f"{self.term(args[0])} = {self.term(args[1])}"
        if head == "bound":
            return f"nonvar({self.term(args[0])})"
        if head in COMPARE:
            return f"{self.term(args[0])} {COMPARE[head]} {self.term(args[1])}"
        if head == "lisp-fun":
            return self.lisp_fun(args)
        if head in ("findall", "bagof", "setof"):
            return f"{head}({self.term(args[0])}, {self.meta(args[1], head != 'findall')}, " \
                   f"{self.term(args[2])})"
        if head in ("forall",):
            return f"forall({self.meta(args[0])}, {self.meta(args[1])})"
        if head in ("once", "ignore"):
            return f"{head}({self.meta(args[0])})"
        if head == "call":
            if type(args[0]) is Var:
                return f"'$g'([call, {', '.join(self.term(a) for a in args)}])"
            target = args[0]
            extra = args[1:]
            goal = List(list(target) + extra) if isinstance(target, List) else List([target] + extra)
            return f"call(({self.goal(goal)}))"
        return self.call(g)

    def meta(self, g, carets: bool = False) -> str:
        if carets and isinstance(g, List) and len(g) == 3 and g[0] is Symbol("^"):
            return f"{self.term(g[1])}^{self.meta(g[2], True)}"
        return f"({self.goal(g)})"

    def lisp_fun(self, args) -> str:
        f, operands, result = args[0].name, args[1:-1], args[-1]
        xs = [self.arith(a) for a in operands]
        if f in ARITH:
            if f == "-" and len(xs) == 1:
                expr = f"-({xs[0]})"
            else:
                expr = f" {ARITH[f]} ".join(f"({x})" for x in xs)
        elif f in FUNS:
            expr = f"{FUNS[f]}({', '.join(xs)})"
        else:
            raise ValueError(f"no Prolog translation of lisp-fun {f}")
        return f"{self.term(result)} is {expr}"

    def call(self, g) -> str:
        name = self.term(g[0])
        if g[0].name in SAME:
            name = g[0].name
        args = ", ".join(self.term(a) for a in g[1:])
        return f"{name}({args})" if args else name

    def clause(self, form) -> str:
        self.vars = {}
        head = form[1]
        head_text = self.term(head) if type(head) is Symbol else self.call(head)
        body = [self.goal(g) for g in form[2:]]
        return head_text + (" :- " + ", ".join(body) if body else "") + "."


def program_text(clauses: str, queries: list[str], limit: int) -> str:
    """A Prolog file that defines `clauses` and prints the solutions of each query."""
    tr = Translator()
    lines = [RUNTIME]
    for form in read_all(clauses):
        if form[0].name == "dynamic":
            lines.append(":- dynamic " + ", ".join(
                "'" + s.name.rpartition('/')[0] + "'/" + s.name.rpartition('/')[2]
                for s in form[1:]) + ".")
        else:
            lines.append(tr.clause(form))
    lines.append("main :-")
    for q in queries:
        tr.vars = {}
        goal = tr.goal(read(q))
        names = [tr.var(v) for v in _vars(read(q))]
        lines.append(f"    run({limit}, ({goal}), [{', '.join(names)}]),")
    lines.append("    true.")
    return "\n".join(lines) + "\n"


def _vars(t) -> list[Var]:
    from reasoning.engine import source_vars
    return source_vars(t)


def run_swipl(clauses: str, queries: list[str], limit: int, path: str) -> list[list]:
    """Each query's solutions in SWI-Prolog: lists of value texts, 'ERROR' at an error."""
    with open(path, "w") as f:
        f.write(program_text(clauses, queries, limit))
    proc = subprocess.run([SWIPL, "-q", "--stack-limit=2g", "-g", "main", "-t", "halt", path],
                          capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise RuntimeError(f"swipl failed on {path}: {proc.stderr.strip()[:400]}")
    results, current = [], []
    for line in proc.stdout.splitlines():
        if line == "END":
            results.append(current)
            current = []
        elif line == "ERROR":
            current.append("ERROR")
        else:
            current.append(normalize(read(line)))
    return results


def normalize(t):
    """`t` with its variables renamed `?_1`, `?_2`... in order of first appearance, as text.

    Variable names differ between the systems, but which values share a variable must not.
    """
    from rpl.sexp import to_text
    return to_text(_anon(t, {}))


def _anon(t, names: dict):
    if type(t) is Var:
        name = names.get(t)
        if name is None:
            name = names[t] = Var(f"_{len(names) + 1}")
        return name
    if isinstance(t, List) and t is not NIL:
        items = [_anon(x, names) for x in t]
        return List(items, _anon(t.tail, names))
    return t
