"""Pictures (PNG, atomically) and the text heat map."""

import numpy as np
import pytest
from tests.arplace.conftest import PAPER_OBJ_COV, PAPER_ROB_COV

from arplace import plots
from arplace.learning.accuracy import learning_curve
from arplace.online.place import merge, union
from arplace.textmap import symbol, text_map

PNG = b"\x89PNG\r\n\x1a\n"


def test_every_figure_is_a_png(model, datasets, tmp_path):
    place = model.arplace((0.2, 0.0, 1.0), PAPER_OBJ_COV, PAPER_ROB_COV, samples=20, seed=0)
    other = model.arplace((0.2, -0.3, 0.0), PAPER_OBJ_COV, PAPER_ROB_COV, samples=20, seed=1,
                          arm="left")
    curve = learning_curve(datasets["right"], sizes=[10, 40], repeats=2,
                           pose=tuple(datasets["right"].object_poses()[5]))
    arm = model.arm("right")
    edges = union(model.arplace((0.2, 0.0, 1.0), frame=(0.0, 0.0, 0.0), seed=0),
                  model.arplace((0.2, 0.0, 1.0), frame=(2.0, 2.0, 1.0), seed=0))
    for name, draw in [("fig1", lambda p: plots.plot_arplace(place, p)),
                       ("fig13", lambda p: plots.plot_arplace(edges, p)),
                       ("fig6", lambda p: plots.plot_data_map(arm, datasets["right"], p)),
                       ("fig8", lambda p: plots.plot_modes(arm, p)),
                       ("fig12", lambda p: plots.plot_merge([place, other], merge(place, other),
                                                            p)),
                       ("fig18", lambda p: plots.plot_learning_curve(curve, p))]:
        path = tmp_path / f"{name}.png"
        draw(path)
        assert path.read_bytes()[:8] == PNG, name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        f"{n}.png" for n in ("fig1", "fig13", "fig6", "fig8", "fig12", "fig18"))


def test_a_failed_picture_leaves_no_file(model, tmp_path):
    place = model.arplace((0.2, 0.0, 1.0), seed=0)
    with pytest.raises(Exception):
        plots.plot_arplace(place, tmp_path / "no-such-dir" / "x.png")
    assert list(tmp_path.iterdir()) == []


def test_text_map_fits_80_columns_and_marks_the_best(model):
    place = model.arplace((0.2, 0.0, 1.0), PAPER_OBJ_COV, PAPER_ROB_COV, seed=0)
    text = text_map(place)
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= 80
    assert sum("**" in line for line in lines[1:-4]) == 1         # the rows, not the legend
    assert "#" in text and "o" in text and "best P" in lines[0]
    x, y, p = place.best()
    assert f"{p:.2f}" in lines[0]
    big = model.arplace((0.2, 0.0, 1.0), PAPER_OBJ_COV, np.eye(2) * 0.3 ** 2, seed=0, cell=0.01)
    assert max(len(line) for line in text_map(big).splitlines()) <= 80
    assert [symbol(v) for v in (0.0, 0.1, 0.25, 0.55, 0.94, 0.95, 1.0)] == \
        [" ", ".", "2", "5", "9", "#", "#"]
