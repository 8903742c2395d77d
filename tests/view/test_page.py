"""The page of a run: what it holds, without a browser."""

from __future__ import annotations

import math
import re

import pytest

from reasoning.trace import Trace
from rpl.sexp import read
from rpl.view import page as pages
from rpl.view.places import world_grid
from rpl.view.scene import ellipse, table_outlines
from rpl.view.timeline import event_marks, task_rows


def test_the_page_is_self_contained_and_has_an_element_per_task(plan_a_trace, plan_a_page):
    html = plan_a_page.read_text()
    trace = Trace.load(plan_a_trace)
    assert not re.search(r"<script[^>]+src=|<link[^>]+href=|<img[^>]+src=\"?http", html)
    ids = re.findall(r'<li class="task[^"]*" data-task-id="(\d+)"', html)
    assert sorted(map(int, ids)) == sorted(trace.tasks)
    assert "examples/two-cups.rpl:16:3" in html  # the perceive's source position
    resolved = [e for e in trace.events if str(e.term[0]) == "location-resolved"]
    assert html.count('class="rpl-place"') == len(resolved) == 2


def test_tasks_come_in_tree_order_and_events_sit_on_their_tasks(plan_a_trace):
    trace = Trace.load(plan_a_trace)
    rows = task_rows(trace)
    assert [r.row for r in rows] == list(range(len(trace.tasks)))
    assert all(trace.tasks[r.id].parent == r.parent for r in rows)
    for mark in event_marks(trace, rows):
        goal = str(trace.tasks[mark.task].goal)
        if mark.kind == "object-perceived":
            assert goal.startswith(("(perceive", "(perform (an action (type pick-up)")), goal
        if mark.kind == "location-resolved":
            assert goal.startswith("(at-location")


def test_a_failed_task_is_a_failure_marker_where_it_began():
    trace = Trace()
    trace.add_task(1, None, read("((plan p 1))"), read("(p)"), read("(p)"))
    trace.add_task(2, 1, read("((perform a 1))"), read("(perform a)"), read("(perform a)"))
    for id in (1, 2):
        trace.set_status(id, "created", 0.0)
        trace.set_status(id, "running", 0.0)
    trace.set_status(2, "failed", 1.5)
    trace.set_error(2, read('(grasp-failed "missed" missed)'))
    trace.set_status(1, "failed", 1.5)
    trace.set_error(1, read('(grasp-failed "missed" missed)'))
    trace.end(1.5)
    marks = event_marks(trace, task_rows(trace))
    assert [(m.kind, m.task, m.time) for m in marks] == [("failure", 2, 1.5)]


def test_a_belief_ellipse_has_the_spread_of_its_covariance():
    xs, ys = ellipse((1.0, 2.0), ((0.04, 0.0), (0.0, 0.01)), sigmas=2.0)
    assert max(xs) == pytest.approx(1.4) and min(xs) == pytest.approx(0.6)
    assert max(ys) == pytest.approx(2.2, abs=1e-3)


def test_a_turned_table_is_drawn_turned():
    from projection.specs import TableSpec

    xs, ys = table_outlines(TableSpec("t", 0.0, 0.0, math.pi / 2, (2.0, 1.0)))[0]
    assert max(xs) == pytest.approx(0.5) and max(ys) == pytest.approx(1.0)


@pytest.mark.parametrize("yaw", [0.0, math.pi / 2, math.pi, -math.pi / 2])
def test_an_arplace_lands_on_the_map_where_its_edge_frame_puts_it(yaw):
    from types import SimpleNamespace

    import numpy as np

    prob = np.zeros((3, 4))
    prob[2, 1] = 1.0  # one cell at edge-frame (x, y) = (2, 1)
    place = SimpleNamespace(probabilities=prob, xs=np.arange(3.0), ys=np.arange(4.0))
    xs, ys, z, regular = world_grid(place, (10.0, 20.0, yaw))
    assert regular
    j, i = next((j, i) for j, row in enumerate(z) for i, v in enumerate(row) if v)
    expected = (10.0 + 2 * math.cos(yaw) - math.sin(yaw), 20.0 + 2 * math.sin(yaw) + math.cos(yaw))
    assert (xs[i], ys[j]) == pytest.approx(expected)


def test_a_large_trace_is_thinned_and_the_page_says_so(plan_a_trace, monkeypatch):
    monkeypatch.setattr(pages, "MAX_TREE_TASKS", 5)
    trace = Trace.load(plan_a_trace)
    html = pages.run_page(trace, pages.world_of(trace), None, "thinned")
    assert len(re.findall(r'data-task-id="\d+"', html)) == 5
    assert f"thinned: the trace has {len(trace.tasks)} tasks" in html
