"""The language core loads without the simulator: no numpy, no pybullet."""

import subprocess
import sys


def test_importing_the_program_loads_neither_numpy_nor_pybullet():
    code = ("import sys, rpl.program, rpl.interpreter\n"
            "print(sorted(m for m in ('numpy', 'pybullet') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
