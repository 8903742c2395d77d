"""Without a browser the browser tests skip, and the run's summary says so in one line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def test_a_missing_browser_is_reported_in_the_summary(tmp_path):
    root = Path(__file__).resolve().parent.parent.parent
    env = {k: v for k, v in os.environ.items() if k != "RPL_CHROMIUM"}
    env["PATH"] = str(tmp_path)  # no chromium there
    run = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-n", "0",
                          "tests/view/test_browser.py"], cwd=root, env=env, capture_output=True, text=True,
                         timeout=300)
    out = run.stdout
    warning = [line for line in out.splitlines() if "Chromium is not installed" in line]
    assert len(warning) == 1 and "tests of the web pages in a real browser did not run" in warning[0], out[-2000:]
    assert run.returncode == 0 and " skipped" in out
