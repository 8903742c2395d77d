"""The s-expression reader and printer."""

import math
import pickle
import time
import tracemalloc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rpl.sexp import NIL, InputError, Keyword, List, ReadError, Span, Symbol, Var, lst, read, read_all, read_file, sym, to_text
from rpl.sexp.reader import decode
from rpl.sexp.terms import SpanTable


def test_atoms():
    assert read("Robot") is Symbol("robot")
    assert read("?Cup") is Var("cup")
    assert read("?_").is_anonymous
    assert read(":Type") is Keyword("type")
    assert read("42") == 42 and isinstance(read("42"), int)
    assert read("-7") == -7
    assert read("-1.5") == -1.5
    assert read("2e-3") == 0.002
    assert read("1e+16") == 1e16
    assert read('"a \\"b\\" \\\\ c\\nd"') == 'a "b" \\ c\nd'
    assert read("+") is Symbol("+") and read("1+") is Symbol("1+") and read("->") is Symbol("->")


def test_empty_list_is_nil():
    assert read("()") is NIL
    assert read("nil") is NIL
    assert read("NIL") is NIL
    assert to_text(NIL) == "()"
    assert read("|nil|") is Symbol("nil") and to_text(Symbol("nil")) == "|nil|"


def test_lists_and_dotted_tails():
    x = read("(a (b c) . ?rest)")
    assert isinstance(x, List) and len(x) == 2
    assert x[0] is sym("a") and x[1] == lst(sym("b"), sym("c"))
    assert x.tail is Var("rest") and not x.is_proper
    assert read("(a . (b c))") == read("(a b c)")
    assert read("(a . ())") == read("(a)")
    assert to_text(x) == "(a (b c) . ?rest)"


def test_quote_and_comments():
    assert read("'x") == lst(sym("quote"), sym("x"))
    assert read_all("; line\n a #| block\n comment |# b") == lst(sym("a"), sym("b"))


def test_case_folding_keeps_strings():
    assert read('(Achieve "Cup")') == lst(sym("achieve"), "Cup")


def test_spans_point_at_every_node():
    forms = read_all("(a\n  (b ?c)\n  \"s\")\n(d)", "plan.rpl")
    first = forms[0]
    assert forms.span_at(0) == Span("plan.rpl", 1, 1)
    assert forms.span_at(1) == Span("plan.rpl", 4, 1)
    assert first.span_at(0) == Span("plan.rpl", 1, 2)
    assert first[1].span == Span("plan.rpl", 2, 3)
    assert first[1].span_at(1) == Span("plan.rpl", 2, 6)
    assert first.span_at(2) == Span("plan.rpl", 3, 3)
    assert str(first[1].span) == "plan.rpl:2:3"


def test_rest_keeps_spans_and_tail():
    x = read("(at-location (?l) (a) (b))", "f.rpl")
    body = x.rest(2)
    assert body == read("((a) (b))") and body.span_at(0) == Span("f.rpl", 1, 19)
    assert read("(a . ?r)").rest(1) is Var("r")
    assert read("(a)").rest(1) is NIL


def test_equality_ignores_spans_but_not_tails():
    assert read("(a b)", "x") == read("(a  b)", "y")
    assert read("(a b)") != read("(a . b)")
    assert hash(read("(a (b))")) == hash(lst(sym("a"), lst(sym("b"))))
    assert read("(a b)") != ("a", "b")


def test_terms_pickle_and_stay_interned():
    x = read("(a ?b :c 1 2.5 \"d\" (e . f))")
    y = pickle.loads(pickle.dumps(x))
    assert y == x and y[0] is sym("a") and y[1] is Var("b")


def test_printer_quotes_symbols_that_would_read_otherwise():
    for name in ["Foo", "a b", "12", "1.5", "?x", ":k", ".", "", "a|b", "a\\b", "x;y", "(", "#|"]:
        assert read(to_text(Symbol(name))) is Symbol(name), name


def test_printer_floats():
    for x in [0.1, -2.5, 1e-5, 1e16, 3.0, 123456789.125]:
        assert read(to_text(x)) == x
    assert read(to_text(math.inf)) == math.inf and read(to_text(-math.inf)) == -math.inf
    with pytest.raises(ValueError):
        to_text(math.nan)


def test_printer_rejects_non_terms():
    with pytest.raises(TypeError):
        to_text(True)
    with pytest.raises(TypeError):
        to_text(object())


def test_keyword_and_var_names_are_checked():
    with pytest.raises(ValueError):
        Var("Big")
    with pytest.raises(ValueError):
        Keyword("")


def test_deep_nesting_reads_and_prints():
    text = "(" * 5000 + ")" * 5000
    x = read(text)
    assert to_text(x) == "(" * 4999 + "()" + ")" * 4999


@pytest.mark.parametrize(
    "text, line, column, cause",
    [
        ("(a b", 1, 1, "unbalanced '('"),
        ("(a\n  (b c)\n  (d", 3, 3, "unbalanced '('"),
        ("(a))", 1, 4, "unbalanced ')'"),
        ('(a "bc)', 1, 4, "unterminated string"),
        ("(a . )", 1, 4, "stray '.'"),
        ("(. a)", 1, 2, "stray '.'"),
        ("(a . b c)", 1, 4, "stray '.'"),
        ("x\n .", 2, 2, "stray '.'"),
        ("(a ')", 1, 4, "nothing to quote"),
        ("a #| b", 1, 3, "unterminated #| comment"),
        ("(|ab)", 1, 2, "unterminated |symbol|"),
        ("(? x)", 1, 2, "needs a name"),
        ('"a\\qb"', 1, 3, "unknown escape"),
        ("(a `b)", 1, 4, "not part of the syntax"),
    ],
)
def test_read_errors_point_at_the_input(text, line, column, cause):
    with pytest.raises(ReadError) as e:
        read_all(text, "in.rpl")
    assert (e.value.file, e.value.line, e.value.column) == ("in.rpl", line, column)
    assert cause in e.value.cause
    assert str(e.value).startswith(f"in.rpl:{line}:{column}: ")
    assert "\n" not in str(e.value)


def test_read_expects_exactly_one_form():
    with pytest.raises(ReadError, match="found more"):
        read("a b")
    with pytest.raises(ReadError, match="found none"):
        read("  ; nothing")


def test_invalid_utf8_is_a_read_error(tmp_path):
    f = tmp_path / "bad.rpl"
    f.write_bytes(b"(a\n  b\xff)")
    with pytest.raises(ReadError) as e:
        read_file(f)
    assert (e.value.line, e.value.column) == (2, 4)
    assert "invalid UTF-8" in e.value.cause


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="nope.rpl: cannot read file"):
        read_file(tmp_path / "nope.rpl")


def test_byte_order_mark_is_skipped():
    assert read(decode("\ufeff(a)".encode(), "f")) == lst(sym("a"))


# -- property tests ------------------------------------------------------------------------

LETTERS = "abcdefghijklmnopqrstuvwxyz"
names = st.builds(str.__add__, st.sampled_from(LETTERS),
                  st.text(alphabet=LETTERS + "0123456789-*+/<>=!_", max_size=8))
"""Names as `[a-z][a-z0-9-*+/<>=!_]{0,8}` (built from characters: faster than from_regex)."""
atoms = st.one_of(
    names.map(Symbol),
    st.text(max_size=6).map(Symbol),
    names.map(Keyword),
    names.map(Var),
    st.integers(),
    st.floats(allow_nan=False),
    st.text(max_size=10),
)


def lists(children):
    return st.builds(
        lambda items, tail: List(items, tail if items else None),
        st.lists(children, max_size=5),
        st.one_of(st.none(), atoms.filter(lambda a: not isinstance(a, List))),
    )


terms = st.recursive(atoms, lists, max_leaves=30)


@settings(max_examples=3 * settings.default.max_examples, deadline=None)
@given(terms)
def test_round_trip(term):
    assert read(to_text(term)) == term


@settings(max_examples=2 * settings.default.max_examples, deadline=None)
@given(st.lists(terms, max_size=4))
def test_round_trip_of_many_forms(forms):
    text = "\n".join(to_text(f) for f in forms)
    assert list(read_all(text)) == forms


sexp_chars = st.sampled_from(list("()'\".;#|?:\\ \n\tab1-e`,") + ["#|", "|#", "\\\""])


@settings(max_examples=5 * settings.default.max_examples, deadline=None)
@given(st.one_of(st.text(max_size=40), st.lists(sexp_chars, max_size=30).map("".join)))
def test_arbitrary_text_raises_only_read_error(text):
    try:
        forms = read_all(text)
    except ReadError as e:
        assert e.line >= 1 and e.column >= 1 and "\n" not in str(e)
    else:
        assert read_all(to_text(forms)[1:-1]) == forms if forms else True


@settings(max_examples=2 * settings.default.max_examples, deadline=None)
@given(st.binary(max_size=40))
def test_arbitrary_bytes_raise_only_read_error(data):
    try:
        read_all(decode(data, "f"))
    except ReadError as e:
        assert 1 <= e.line <= data.count(b"\n") + 1 and e.column >= 1 and "\n" not in str(e)


# -- scale: time and memory linear in the text (issue 8: a 20 MB plan took 98 s and 3.7 GB) --

def _plan_text(n: int) -> str:
    return "".join(
        f"(def-plan plan-{i} (?a)\n  ;; plan {i}\n  (with-designators ((?c (an object (type cup)"
        f" (name cup-{i}))))\n    (seq (achieve (entity-picked-up ?c left))\n"
        f"         (if (== ?a {i}) (perform (an action (goal (pose {i}.5 -1.25 0.0)))) (seq))"
        f"\n         (let ((?x \"text {i}\")) '(a . b)))))\n" for i in range(n))


def _cpu_seconds(f) -> float:
    best = math.inf
    for _ in range(3):
        start = time.process_time()
        f()
        best = min(best, time.process_time() - start)
    return best


def test_reading_time_is_linear_in_the_text():
    small, large = _plan_text(150), _plan_text(600)
    ratio = _cpu_seconds(lambda: read_all(large)) / _cpu_seconds(lambda: read_all(small))
    assert ratio < 5.5, ratio  # 4 for linear time; the lark tree and the collector gave 7
    strings = ['"' + "x" * 200_000 + '"', '"' + "x" * 800_000 + '"']
    short, long = (_cpu_seconds(lambda s=s: read(s)) for s in strings)
    assert long < 0.5 and long / max(short, 1e-4) < 8


def test_reading_memory_is_a_small_factor_of_the_text():
    text = _plan_text(300)
    read_all(text)
    tracemalloc.start()
    try:
        forms = read_all(text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(forms) == 300
    assert peak < 50 * len(text), peak / len(text)  # 125 times the text before


def test_spans_are_packed_and_behave_like_a_tuple():
    x = read("(a (b c)\n \"d\")", "f.rpl")
    assert isinstance(x.spans, SpanTable) and len(x.spans) == 3
    assert list(x.spans) == [Span("f.rpl", 1, 2), Span("f.rpl", 1, 4), Span("f.rpl", 2, 2)]
    assert x.spans[-1] == Span("f.rpl", 2, 2) and x.spans[1:].file == "f.rpl"
    assert x.rest(1).span_at(1) == Span("f.rpl", 2, 2)
    y = List([1], x)  # a list tail is flattened: spans of both parts are kept
    assert y.span_at(2) == Span("f.rpl", 1, 4) and y.spans[0] is None
    assert read("(a . (b c))", "g").span_at(2) == Span("g", 1, 9)


def test_text_can_start_on_a_later_line():
    x = read("(a\n (b))", "t.jsonl", 7)
    assert x.span == Span("t.jsonl", 7, 1) and x[1].span == Span("t.jsonl", 8, 2)
    with pytest.raises(ReadError) as e:
        read("(a\n (b", "t.jsonl", 7)
    assert (e.value.line, e.value.column) == (8, 2)
    with pytest.raises(ReadError) as e:
        read('(a\n "\\q")', "t.jsonl", 7)
    assert (e.value.line, e.value.column) == (8, 3)


def test_readers_in_threads_keep_their_own_files():
    import threading

    results: dict = {}

    def work(name: str) -> None:
        results[name] = all(read_all(_plan_text(20), name).span_at(i).file == name
                            for i in range(20))
    threads = [threading.Thread(target=work, args=(f"file-{k}",)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == {f"file-{k}": True for k in range(4)}
