"""The execution-trace model, its file format and the trace predicates with CRAM's time semantics."""

import json

import pytest

from reasoning import Engine, ReasoningError, Trace
from rpl.sexp import InputError, read, to_text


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
    t.add_event(R("(collision robot table-1)"), 3.0)
    t.add_event(R("(object-perceived cup-1 (pose 1 2 0) ((0.01 0) (0 0.01)))"), 2.0)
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
    assert [to_text(e.term) for e in t.events][0] == "(collision robot table-1)"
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
