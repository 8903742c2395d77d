"""Fixtures of the view tests: a projected trace of Plan A, its page, and a headless Chromium
(Debian's `chromium`, driven by playwright); without one the browser tests skip and the summary
of the run says so."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from rpl.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent.parent / "examples"


def chromium_path() -> str | None:
    """The Chromium to test pages in: $RPL_CHROMIUM, else Debian's `chromium` on the PATH."""
    return os.environ.get("RPL_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def browser_missing() -> str | None:
    """Why no browser test can run, or None if one can."""
    if chromium_path() is None:
        return "Chromium is not installed (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install '.[test]')"
    return None


BROWSER_MISSING = browser_missing()


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """One warning line at the end of the run if the browser tests could not run."""
    skipped = [r for r in terminalreporter.stats.get("skipped", [])
               if "tests/view/test_browser" in getattr(r, "nodeid", "")]
    if skipped:
        why = BROWSER_MISSING or "Chromium did not start"
        terminalreporter.write_line(
            f"WARNING: {why}: {len(skipped)} tests of the web pages in a real browser did not run",
            yellow=True, bold=True)


@pytest.fixture(scope="session")
def plan_a_trace(tmp_path_factory) -> Path:
    """The trace of Plan A (examples/two-cups.rpl) projected with seed 1."""
    path = tmp_path_factory.mktemp("plan-a") / "run.jsonl"
    assert main(["project", str(EXAMPLES / "two-cups.rpl"), "--seed", "1", "--trace-out", str(path)]) == 0
    return path


@pytest.fixture(scope="session")
def plan_a_page(plan_a_trace) -> Path:
    """The page of Plan A's trace, as `rpl view` writes it."""
    out = plan_a_trace.with_suffix(".html")
    assert main(["view", str(plan_a_trace), "-o", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def transform_report(tmp_path_factory) -> Path:
    """The report page of transforming Plan A on one seed, as `rpl transform --html` writes it."""
    folder = tmp_path_factory.mktemp("transform")
    report = folder / "report.html"
    assert main(["transform", str(EXAMPLES / "two-cups.rpl"), "--seeds", "1", "-o", str(folder / "b.rpl"),
                 "--html", str(report)]) == 0
    return report


@pytest.fixture(scope="session")
def browser():
    """A headless Chromium (skips the test where there is none)."""
    if BROWSER_MISSING is not None:
        pytest.skip(BROWSER_MISSING)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        try:
            chromium = p.chromium.launch(executable_path=chromium_path(), args=["--no-sandbox"])
        except Exception as e:  # playwright's Error: a browser that cannot start here
            pytest.skip(f"Chromium did not start: {str(e).splitlines()[0]}")
        yield chromium
        chromium.close()
