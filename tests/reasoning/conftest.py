"""Say loudly, in the summary of a test run, when the differential tests could not run."""

from __future__ import annotations

from tests.reasoning.swi_prolog import SWIPL


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    """One warning line at the end of the run if SWI-Prolog is missing (not only skips)."""
    if SWIPL is not None:
        return
    skipped = [r for r in terminalreporter.stats.get("skipped", [])
               if "test_differential" in getattr(r, "nodeid", "")]
    if skipped:
        terminalreporter.write_line(
            f"WARNING: SWI-Prolog (swipl) is not installed: {len(skipped)} differential tests "
            "comparing the engine with SWI-Prolog did not run (install swi-prolog, e.g. "
            "apt-get install swi-prolog-nox, and run the tests again)", yellow=True, bold=True)
