"""The on-line path needs neither scikit-learn nor the simulator: `arplace.online` computes an
ARPlace from the shipped model with numpy alone."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SCRIPT = """
import json, sys
import numpy as np
import arplace.online
from arplace.online.modelfile import load_model
from arplace.online.place import merge, union, with_cost

model = load_model()
place = model.arplace((0.2, 0.0, 0.5), np.diag([0.03, 0.03, 0.3]) ** 2, np.diag([0.05, 0.05]) ** 2,
                      samples=20, seed=0)
print(json.dumps({"best": place.best()[2], "modules": sorted(sys.modules)}))
"""


def test_the_online_path_imports_neither_sklearn_nor_pybullet():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         env=env, cwd=ROOT, check=True).stdout
    data = json.loads(out)
    roots = {m.split(".")[0] for m in data["modules"]}
    assert not roots & {"sklearn", "pybullet", "matplotlib"}
    ours = [m for m in data["modules"] if m.startswith("arplace.")]
    assert ours and all(m.split(".")[1] in ("online", "errors", "files") for m in ours), ours
    assert 0.0 < data["best"] <= 1.0
