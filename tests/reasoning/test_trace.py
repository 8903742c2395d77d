"""The execution-trace model, its file format and the trace predicates with CRAM's time semantics."""

import json
import os
import stat

import pytest

from reasoning import Engine, ReasoningError, Trace
from rpl.sexp import InputError, List, read, to_text


def R(text):
    return read(text)


def small_trace():
    t = Trace({"plan": "demo.rpl", "seed": 1})
    t.add_task(1, None, R("((top-level demo))"), R("(top-level demo)"), R("(seq (a) (b))"))
    t.add_task(2, 1, R("((goal (achieve (loc robot ?l))) (top-level demo))"),
               R("(achieve (loc robot (pose 1 2 0)))"), R("(perform (an action (type navigate)))"))
    t.add_task(3, 2, R("((perform) (goal (achieve (loc robot ?l))))"), R("(perform navigate)"),
               R("(navigate ?obj)"))
    for i in (1, 2, 3):
        t.set_status(i, "created", 0.0)
    t.set_status(1, "running", 0.0)
    t.set_status(2, "running", 1.0)
    t.set_status(3, "running", 1.5)
    t.set_value(R("(loc robot)"), R("(pose 0 0 0)"), 0.0)
    t.set_value(R("(loc robot)"), R("(pose 1 2.2 0)"), 4.0)
    t.set_status(3, "done", 4.0)
    t.set_status(2, "done", 4.0)
    t.set_result(2, R("(pose 1 2.2 0)"))
    t.assert_fluent(R("(object-in-hand cup-1 left)"), 5.0)
    t.retract_fluent(R("(object-in-hand cup-1 left)"), 7.0)
    t.assert_fluent(R("(object-in-hand cup-1 left)"), 8.0)
    t.add_event(R("(object-perceived cup-1 (pose 1 2 0) ((0.01 0) (0 0.01)))"), 2.0)
    t.add_event(R("(collision robot table-1)"), 3.0)
    t.set_status(1, "failed", 9.0)
    t.set_error(1, R("(manipulation-failed cup-1)"))
    t.end(10.0)
    return t


def ask(trace, goal):
    e = Engine()
    e.use_trace(trace)
    return [{k: to_text(v) for k, v in s.items()} for s in e.query(goal)]


def test_task_records_and_read_api():
    t = small_trace()
    task = t.tasks[2]
    assert task.parent == 1 and t.tasks[1].children == [2]
    assert task.statuses == [("created", 0.0), ("running", 1.0), ("done", 4.0)]
    assert to_text(task.result) == "(pose 1 2.2 0)"
    assert [to_text(e.term) for e in t.events][1] == "(collision robot table-1)"
    spans = [(to_text(i.fluent), i.start, i.end) for i in t.intervals()]
    assert spans == [("(loc robot (pose 0 0 0))", 0.0, 4.0), ("(loc robot (pose 1 2.2 0))", 4.0, None),
                     ("(object-in-hand cup-1 left)", 5.0, 7.0),
                     ("(object-in-hand cup-1 left)", 8.0, None)]
    assert to_text(t.value_at(R("(loc robot)"), 3.9)) == "(pose 0 0 0)"
    assert t.value_at(R("(loc robot)"), 10.5) is None


def test_recording_rejects_inconsistent_calls():
    t = Trace()
    t.add_task(1, None, R("()"), R("(g)"), R("()"))
    with pytest.raises(ValueError):
        t.add_task(1, None, R("()"), R("(g)"), R("()"))
    with pytest.raises(ValueError):
        t.add_task(2, 7, R("()"), R("(g)"), R("()"))
    with pytest.raises(ValueError):
        t.set_status(1, "succeeded", 1.0)
    with pytest.raises(ValueError):
        t.set_status(1, "done", "later")
    with pytest.raises(TypeError):
        Trace({"x": object()})


def test_save_and_load_round_trip(tmp_path):
    t = small_trace()
    path = tmp_path / "t.jsonl"
    t.save(path)
    header = json.loads(path.read_text().splitlines()[0])
    assert header == {"format": "rpl-trace", "version": 1, "meta": {"plan": "demo.rpl", "seed": 1}}
    u = Trace.load(path)
    assert u.meta == t.meta and u.end_time == 10.0
    assert {i: (x.parent, x.path, x.goal, x.code, x.statuses, x.result, x.error)
            for i, x in u.tasks.items()} == {
        i: (x.parent, x.path, x.goal, x.code, x.statuses, x.result, x.error)
        for i, x in t.tasks.items()}
    assert u.intervals() == t.intervals() and u.events == t.events
    assert ask(u, "(task-code 3 ?c)") == [{"?c": "(navigate ?obj)"}]


def test_load_errors_name_file_and_line(tmp_path):
    path = tmp_path / "t.jsonl"
    small_trace().save(path)
    text = path.read_text()
    path.write_text(text[:-20])
    with pytest.raises(InputError, match=r"t.jsonl:\d+:1: truncated trace"):
        Trace.load(path)
    lines = text.splitlines(keepends=True)
    path.write_text("".join(lines[:3]) + '{"op": "status", "id": 1\n' + "".join(lines[4:]))
    with pytest.raises(InputError, match=r"t.jsonl:4:\d+: corrupt trace line"):
        Trace.load(path)
    path.write_text(text.replace('"version": 1', '"version": 2', 1))
    with pytest.raises(InputError, match="t.jsonl:1:1: trace format version 2 is not supported"):
        Trace.load(path)
    path.write_text('{"hello": 1}\n')
    with pytest.raises(InputError, match="not an rpl trace"):
        Trace.load(path)
    path.write_text(lines[0] + '{"op": "status", "id": 99, "status": "done", "time": 1}\n')
    with pytest.raises(InputError, match="t.jsonl:2:1: inconsistent trace record: unknown task 99"):
        Trace.load(path)
    with pytest.raises(InputError, match="cannot read trace"):
        Trace.load(tmp_path / "missing.jsonl")


def test_task_predicates():
    t = small_trace()
    assert ask(t, "(task ?t)") == [{"?t": "1"}, {"?t": "2"}, {"?t": "3"}]
    assert ask(t, "(task-goal ?t (achieve (loc robot ?p)))") == [{"?t": "2", "?p": "(pose 1 2 0)"}]
    assert ask(t, "(parent-task 3 ?p)") == [{"?p": "2"}]
    assert ask(t, "(parent-task ?c 1)") == [{"?c": "2"}]
    assert ask(t, "(sub-task 3 ?a)") == [{"?a": "2"}, {"?a": "1"}]
    assert ask(t, "(sub-task ?d 1)") == [{"?d": "2"}, {"?d": "3"}]
    assert ask(t, "(sub-task 1 ?a)") == []
    assert ask(t, "(task-status 2 ?s ?time)") == [
        {"?s": "created", "?time": "0.0"}, {"?s": "running", "?time": "1.0"},
        {"?s": "done", "?time": "4.0"}]
    assert ask(t, "(task-started-at 3 ?t)") == [{"?t": "1.5"}]
    assert ask(t, "(task-ended-at ?x ?t)") == [{"?x": "1", "?t": "9.0"}, {"?x": "2", "?t": "4.0"},
                                               {"?x": "3", "?t": "4.0"}]
    assert ask(t, "(task-created-at 1 ?t)") == [{"?t": "0.0"}]
    assert ask(t, "(task-outcome ?x ?o)") == [{"?x": "1", "?o": "failed"}, {"?x": "2", "?o": "done"},
                                              {"?x": "3", "?o": "done"}]
    assert ask(t, "(task-result ?x ?r)") == [{"?x": "2", "?r": "(pose 1 2.2 0)"}]
    assert ask(t, "(task-error 1 ?e)") == [{"?e": "(manipulation-failed cup-1)"}]
    assert ask(t, "(task-path 3 (?first . ?_))") == [{"?first": "(perform)"}]
    assert ask(t, "(task-goal nope ?g)") == []


def test_holds_at_a_time_point():
    t = small_trace()
    assert ask(t, "(holds (loc robot ?p) (at 3.9))") == [{"?p": "(pose 0 0 0)"}]
    assert ask(t, "(holds (loc robot ?p) (at 4.0))") == [{"?p": "(pose 1 2.2 0)"}]  # [start, end)
    assert ask(t, "(holds (loc robot ?p) (at 10.0))") == [{"?p": "(pose 1 2.2 0)"}]  # trace end
    assert ask(t, "(holds (loc robot ?p) (at 10.5))") == []
    assert ask(t, "(holds (object-in-hand ?o ?a) (at 7))") == []
    assert ask(t, "(holds (loc robot ?p) (at ?t))") == [
        {"?p": "(pose 0 0 0)", "?t": "0.0"}, {"?p": "(pose 1 2.2 0)", "?t": "4.0"}]
    assert ask(t, "(holds (object-in-hand cup-1 ?a) (at ?t))") == [
        {"?a": "left", "?t": "5.0"}, {"?a": "left", "?t": "8.0"}]


def test_holds_throughout_and_during():
    t = small_trace()
    assert ask(t, "(holds (object-in-hand cup-1 left) (throughout 5 7))") == [{}]
    assert ask(t, "(holds (object-in-hand cup-1 left) (throughout 5 7.5))") == []
    assert ask(t, "(holds (object-in-hand cup-1 left) (during 6.5 9))") == [{}, {}]
    assert ask(t, "(holds (object-in-hand cup-1 left) (during 7 8))") == []
    assert ask(t, "(holds (object-in-hand ?o ?a) (throughout ?s ?e))") == [
        {"?o": "cup-1", "?a": "left", "?s": "5.0", "?e": "7.0"},
        {"?o": "cup-1", "?a": "left", "?s": "8.0", "?e": "10.0"}]
    assert ask(t, "(holds (loc robot ?p) (throughout 1 ?e))") == [{"?p": "(pose 0 0 0)", "?e": "4.0"}]
    with pytest.raises(ReasoningError, match="the time is"):
        ask(t, "(holds (loc robot ?p) (sometime))")


def test_valued_fluents_merge_repeated_values_and_same_time_changes():
    t = Trace()
    key = R("(loc cup-1)")
    t.set_value(key, R("a"), 0.0)
    t.set_value(key, R("a"), 1.0)
    t.set_value(key, R("b"), 2.0)
    t.set_value(key, R("c"), 2.0)
    t.end(3.0)
    assert [(to_text(i.fluent), i.start, i.end) for i in t.intervals()] == [
        ("(loc cup-1 a)", 0.0, 2.0), ("(loc cup-1 c)", 2.0, None)]
    assert ask(t, "(holds (loc cup-1 a) (throughout 0 2))") == [{}]


def test_occurs():
    t = small_trace()
    assert ask(t, "(occurs (collision robot ?x) ?t)") == [{"?x": "table-1", "?t": "3.0"}]
    assert ask(t, "(occurs (object-perceived cup-1 ?pose ?_) 2.0)") == [{"?pose": "(pose 1 2 0)"}]
    assert ask(t, "(occurs ?e 99)") == []


def test_trace_predicates_need_a_trace_and_follow_changes():
    e = Engine()
    with pytest.raises(ReasoningError, match="no execution trace"):
        list(e.query("(task ?t)"))
    t = Trace()
    e.use_trace(t)
    assert list(e.query("(task ?t)")) == []
    t.add_task(7, None, R("()"), R("(g)"), R("()"))
    assert [s["?t"] for s in e.query("(task ?t)")] == [7]


# -- consistency: an inconsistent trace is rejected at the line that breaks it

HEADER = '{"format": "rpl-trace", "version": 1, "meta": {}}'


def _task(i, parent="null"):
    return (f'{{"op": "task", "id": {i}, "parent": {parent}, "path": "()", "goal": "(g {i})", '
            '"code": "()"}')


def _status(i, status, time):
    return f'{{"op": "status", "id": {i}, "status": "{status}", "time": {time}}}'


RUN = [_task(1), _status(1, "created", 0), _status(1, "running", 1)]


@pytest.mark.parametrize("lines,message", [
    (RUN + [_status(1, "done", 2), _status(1, "running", 3)],
     "task 1 cannot become running after done (at 2): a task ends once"),
    ([_task(1), _status(1, "created", 0), _status(1, "done", 1), _status(1, "running", 2)],
     "cannot become running after done"),
    (RUN + [_status(1, "done", 0.5)], "task 1 cannot become done at 0.5: it became running later"),
    ([_task(1), _status(1, "running", 0)], "task 1 cannot become running before created"),
    (RUN + [_status(1, "created", 2)], "cannot become created after running"),
    (RUN + [_status(1, "done", 2), _status(1, "failed", 2)], "a task ends once"),
    (['{"op": "event", "term": "(a)", "time": 5}', '{"op": "event", "term": "(b)", "time": 4}'],
     "event at 4 comes after an event at 5"),
    (['{"op": "end", "time": 5}', '{"op": "event", "term": "(b)", "time": 6}'],
     "the trace ended at 5: nothing can be recorded after its end"),
    (RUN + ['{"op": "end", "time": 5}', '{"op": "result", "id": 1, "result": "x"}'],
     "the trace ended at 5"),
    (['{"op": "end", "time": 5}', '{"op": "end", "time": 6}'], "the trace ended at 5"),
    (['{"op": "end", "time": 5}', _task(1)], "the trace ended at 5"),
    (RUN + ['{"op": "end", "time": 0.5}'], "the end at 0.5 is before the last recorded time 1"),
    (['{"op": "value", "key": "(loc r)", "value": "1", "time": 7}', '{"op": "end", "time": 3}'],
     "the end at 3 is before the last recorded time 7"),
    (RUN + ['{"op": "result", "id": 1, "result": "x"}'],
     "task 1 cannot have a result: it is running, not done"),
    (RUN + [_status(1, "failed", 2), '{"op": "result", "id": 1, "result": "x"}'],
     "cannot have a result: it is failed, not done"),
    (RUN + [_status(1, "done", 2), '{"op": "error", "id": 1, "error": "(oops)"}'],
     "cannot have a error: it is done, not failed"),
    (RUN + [_status(1, "done", 2), '{"op": "result", "id": 1, "result": "x"}',
            '{"op": "result", "id": 1, "result": "y"}'], "task 1 has its result already"),
    (RUN + [_status(1, "done", 2), _task(2, 1)],
     "task 2 cannot be added: its parent task 1 is done since 2"),
    (RUN + [_task(2, 1), _status(2, "created", 1), _status(1, "failed", 2),
            _status(2, "running", 3)], "task 2 cannot become running: its parent task 1 is failed"),
])
def test_inconsistent_traces_are_rejected_at_their_line(tmp_path, lines, message):
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join([HEADER] + lines) + "\n")
    with pytest.raises(InputError) as err:
        Trace.load(path)
    assert str(err.value).startswith(f"{path}:{len(lines) + 1}:1: inconsistent trace record: ")
    assert message in str(err.value)


def test_a_consistent_trace_with_records_of_one_time_loads(tmp_path):
    path = tmp_path / "t.jsonl"
    lines = RUN + [_task(2, 1), _status(2, "created", 1), _status(2, "failed", 1),
                   '{"op": "error", "id": 2, "error": "(oops)"}', _status(1, "done", 1),
                   '{"op": "result", "id": 1, "result": "()"}',
                   '{"op": "event", "term": "(a)", "time": 0}', '{"op": "end", "time": 1}']
    path.write_text("\n".join([HEADER] + lines) + "\n")
    t = Trace.load(path)
    assert t.tasks[2].statuses == [("created", 1), ("failed", 1)] and t.end_time == 1


# -- source positions survive save and load

def _all_spans(term):
    """Every span of `term`: each list's own and each item's, in one order."""
    out, stack = [], [term]
    while stack:
        t = stack.pop()
        if isinstance(t, List) and t:
            out.append(t.span)
            for i in range(len(t)):
                out.append(t.span_at(i))
                stack.append(t[i])
    return out


def test_task_code_keeps_its_source_spans_through_save_and_load(run_plan_a, examples, tmp_path):
    trace = Trace()
    run_plan_a(trace)
    path = tmp_path / "run.jsonl"
    trace.save(path)
    loaded = Trace.load(path)
    two_cups = str(examples / "two-cups.rpl")
    restored = 0
    for i, task in trace.tasks.items():
        for field in ("code", "goal"):
            before = [s if s and not s.file.startswith("<") else None  # <rpl>: no file
                      for s in _all_spans(getattr(task, field))]
            after = _all_spans(getattr(loaded.tasks[i], field))
            if any(before):  # every span restored, unknown ones stay unknown
                assert after == before, (i, field)
                restored += 1
            else:  # no span recorded: the term points at its record in the trace
                assert all(s.file == str(path) for s in after), (i, field)
    assert restored >= len(trace.tasks)
    spans = {str(t.code.span) for t in loaded.tasks.values() if isinstance(t.code, List)}
    assert f"{two_cups}:16:3" in spans  # (at-location ...) in the def-goal
    loaded.save(path)  # a loaded trace saves its spans again
    again = Trace.load(path)
    assert all(_all_spans(again.tasks[i].code) == _all_spans(t.code) for i, t in loaded.tasks.items()
               if isinstance(t.code, List) and t.code.span and t.code.span.file == two_cups)


def test_terms_without_recorded_spans_point_at_their_record(tmp_path):
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join([HEADER, _task(1), '{"op": "event", "term": "(a (b))", "time": 0}'])
                    + "\n")
    t = Trace.load(path)
    assert str(t.tasks[1].goal.span) == f"{path}:2:1"
    assert str(t.events[0].term[1].span) == f"{path}:3:4"


def test_spans_that_do_not_fit_their_term_are_rejected(tmp_path):
    t = Trace()
    t.add_task(1, None, R("()"), R("(g)"), read("(a (b c))", "plan.rpl"))
    path = tmp_path / "t.jsonl"
    t.save(path)
    record = json.loads(path.read_text().splitlines()[1])
    assert record["spans"] == {"files": ["plan.rpl"], "code": "@0 1:1 2 4 4 5 7"}
    for spans, message in [
        ({"files": ["plan.rpl"], "code": "@0 1:1"}, "the spans of field 'code': 1 spans for a term"),
        ({"files": ["plan.rpl"], "code": "@0 1:1 2 4 4 5 7 9"}, "7 spans for a term with fewer"),
        ({"files": [], "code": "@0 1:1"}, "file @0 is not one of the 0 files"),
        ({"files": ["p"], "code": "1:1"}, "'1:1' is before any file"),
        ({"files": ["p"], "code": "@0 x:1"}, "'x:1' is not a span"),
        ({"files": ["p"], "code": "@0 0:1"}, "before line or column 1"),
        ({"files": ["p"], "code": [1]}, "of 'code' is a JSON array, not a string"),
        ({"code": "@0 1:1"}, "has no 'files' list"),
        ({"files": ["\x1b[2J.rpl"], "code": "@0 1:1"}, "a character that is not printable"),
        ({"files": ["p"], "path": ""}, "names field \"path\""),
        ([], "is a JSON array, not an object"),
    ]:
        record["spans"] = spans
        path.write_text(HEADER + "\n" + json.dumps(record) + "\n")
        with pytest.raises(InputError, match=f"t.jsonl:2:1: malformed trace record: .*{message}"):
            Trace.load(path)


def test_old_readers_ignore_spans_and_new_readers_load_traces_without_them(tmp_path):
    path = tmp_path / "t.jsonl"
    path.write_text("\n".join([HEADER, _task(1)]) + "\n")
    assert Trace.load(path).tasks[1].code == R("()")
    record = json.loads(_task(1))
    record["spans"] = {"files": ["p.rpl"], "code": "-"}
    record["future-field"] = 1  # fields a reader does not know are ignored
    path.write_text("\n".join([HEADER, json.dumps(record)]) + "\n")
    assert Trace.load(path).tasks[1].code == R("()")


def test_loading_time_is_linear_in_the_length_of_a_line(tmp_path):
    import time

    def seconds(n):
        value = "(" + " ".join(f"{i * 0.001:.3f}" for i in range(n)) + ")"
        path = tmp_path / f"t{n}.jsonl"
        path.write_text("\n".join([HEADER, json.dumps(
            {"op": "value", "key": "(cloud)", "value": value, "time": 0})]) + "\n")
        best = float("inf")
        for _ in range(3):
            start = time.process_time()
            Trace.load(path)
            best = min(best, time.process_time() - start)
        return best
    assert seconds(32_000) / seconds(8_000) < 5.5  # 4 if linear, 16 if quadratic


# -- the trace predicates' indexes find what unification finds

def _location_trace():
    t = Trace()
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
    t = _location_trace()
    assert ask(t, "(holds ((?r) ?x table) (at 1.5))") == [{"?r": "on", "?x": "cup"}]
    assert ask(t, "(holds (?f cup table) (at 1.5))") == [{"?f": "(on)"}, {"?f": "on"}]


# -- malformed files, recording checks, atomic save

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
    path.write_text(HEADER + "\n" + lines + "\n")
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


def test_recording_rejects_non_finite_times_and_bool_ids():
    t = Trace()
    t.add_task(1, None, R("()"), R("(g)"), R("()"))
    for bad in (float("inf"), float("-inf"), float("nan"), True, "1", None):
        with pytest.raises(ValueError):
            t.add_event(R("(e)"), bad)
        with pytest.raises(ValueError):
            t.end(bad)
    with pytest.raises(ValueError):
        t.add_task(True, None, R("()"), R("(g)"), R("()"))
    with pytest.raises(ValueError):
        t.set_status(True, "done", 1.0)  # True == 1, but it is no task id
    with pytest.raises(ValueError):
        Trace({"x": float("inf")})


def test_recording_rejects_fluent_times_that_go_backwards():
    t = Trace()
    key = R("(loc robot)")
    t.set_value(key, 1, 5.0)
    t.set_value(key, 2, 5.0)  # two values at one time: allowed, the later one counts
    with pytest.raises(ValueError, match="before its last change"):
        t.set_value(key, 3, 1.0)
    t.set_value(R("(loc cup)"), 1, 1.0)  # another key has its own timeline
    term = R("(in-hand cup)")
    t.assert_fluent(term, 5.0)
    with pytest.raises(ValueError, match="before its last change"):
        t.retract_fluent(term, 1.0)
    with pytest.raises(ValueError, match="before its last change"):
        t.assert_fluent(term, 4.0)
    t.retract_fluent(term, 6.0)
    assert [(to_text(i.fluent), i.start, i.end) for i in t.intervals()] == [
        ("(loc robot 2)", 5.0, None), ("(loc cup 1)", 1.0, None), ("(in-hand cup)", 5.0, 6.0)]


def test_save_is_atomic_and_keeps_the_mode_open_would_give(tmp_path, monkeypatch):
    t = Trace({"run": 1})
    t.add_event(R("(e)"), 1.0)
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
    t.add_event(R("(f)"), 2.0)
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


def test_every_record_kind_of_the_file_replays_a_recording_call():
    import inspect

    from reasoning import trace, tracefile

    assert set(trace.REPLAY) == set(tracefile.RECORDS)
    for op, method in trace.REPLAY.items():
        params = list(inspect.signature(getattr(Trace, method)).parameters)[1:]
        fields = [*tracefile.RECORDS[op], *tracefile.OPTIONAL.get(op, {})]
        assert params == fields, op
