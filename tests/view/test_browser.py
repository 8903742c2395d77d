"""The pages in a real browser: headless Chromium opens them with the network blocked; they
render without console errors, the tree has a node per task, and choosing a task or an event
shows it on the map and the timeline."""

from __future__ import annotations

import pytest

from reasoning.trace import Trace


@pytest.fixture(scope="module")
def open_page(browser):
    """Open a page file with every request that is not for a file aborted: (page, errors, requests
    attempted off the file system)."""
    opened = []

    def open_(path):
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        errors, requests = [], []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(str(e)))

        def route(r):
            if r.request.url.startswith("file:"):
                r.continue_()
            else:
                requests.append(r.request.url)
                r.abort()
        page.route("**/*", route)
        page.goto(path.as_uri())
        page.wait_for_function("document.body.dataset.rendered !== undefined", timeout=30_000)
        opened.append(page)
        return page, errors, requests
    yield open_
    for page in opened:
        page.close()


@pytest.fixture(scope="module")
def run_page(open_page, plan_a_page):
    """Plan A's page, opened once for the tests that look at it (each chooses what it checks)."""
    return open_page(plan_a_page)


def test_the_run_page_renders_offline_with_a_node_per_task(run_page, plan_a_trace, tmp_path):
    page, errors, requests = run_page
    assert errors == [] and requests == []
    tasks = Trace.load(plan_a_trace).tasks
    assert page.locator("li.task[data-task-id]").count() == len(tasks)
    assert page.locator(".rpl-map .main-svg").count() > 0 and page.locator(".rpl-timeline .main-svg").count() > 0
    page.screenshot(path=str(tmp_path / "page.png"))
    assert (tmp_path / "page.png").stat().st_size > 10_000


def test_choosing_a_task_in_the_tree_shows_it_on_the_map_and_the_timeline(run_page):
    page, errors, _ = run_page
    page.locator("li.task[data-task-id='4'] > .task-row .label").click()  # the first at-location
    assert page.locator("li.task.selected").get_attribute("data-task-id") == "4"
    meta = page.evaluate("rplView.run.meta")
    path = page.evaluate(f"rplView.run.map.data[{meta['highlight']}].x.length")
    assert path >= 2  # the robot's drive to the place of task 4
    shapes = page.evaluate("rplView.run.timeline.layout.shapes")
    task = page.evaluate("rplView.run.data.tasks['4']")
    assert shapes[0]["x0"] == task["start"] and shapes[0]["y0"] == task["row"] - 0.5
    k = [p["task"] for p in page.evaluate("rplView.run.data.places")].index(4)
    assert page.evaluate(f"rplView.run.map.data[{meta['places'][k]}].visible") is True  # the ARPlace that decided it
    assert page.locator("figure.selected").get_attribute("data-place") == str(k)
    page.locator("li.task[data-task-id='4'] > .task-row button.code").click()
    assert "at-location" in page.locator("li.task[data-task-id='4'] > pre.code").inner_text()
    page.locator("li.task[data-task-id='2'] > .task-row .fold").click()
    assert not page.locator("li.task[data-task-id='3']").is_visible()
    page.locator("li.task[data-task-id='2'] > .task-row .fold").click()
    assert errors == []


def test_choosing_an_event_marks_its_place_and_its_task(run_page):
    page, errors, _ = run_page
    resolved = page.evaluate("rplView.run.data.events.filter(e => e.kind === 'location-resolved')[0]")
    page.evaluate(f"rplView.run.selectEvent({resolved['index']})")
    meta = page.evaluate("rplView.run.meta")
    marked = page.evaluate(f"[rplView.run.map.data[{meta['event']}].x[0], rplView.run.map.data[{meta['event']}].y[0]]")
    assert marked == resolved["where"]
    assert page.locator("li.task.selected").get_attribute("data-task-id") == str(resolved["task"])
    assert page.locator("figure.selected").get_attribute("data-place") == "0"
    assert errors == []


def test_the_transformation_report_renders_offline(open_page, transform_report):
    page, errors, requests = open_page(transform_report)
    assert errors == [] and requests == []
    assert page.locator(".run[data-key]").count() == 2 and page.locator(".rpl-merged.js-plotly-plot").count() == 1
