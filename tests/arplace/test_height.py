"""The height term: the on-line factor, its learning, its trials, its place in the model file."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from arplace.acquisition.heights import HeightData, grid_heights
from arplace.errors import ModelFileError
from arplace.learning.height import knots_of, learn_height, report_lines
from arplace.online.height import HeightTerm, features, hats
from arplace.online.model import Model
from arplace.online.modelfile import FORMAT_VERSION, load_model, save_model


def synthetic_heights(n: int = 600, seed: int = 0) -> HeightData:
    """Height trials where a stand fails on tables above 1.0 m (farther objects sooner), and
    below 0.4 m; every stand succeeds at 0.75 m."""
    rng = np.random.default_rng(seed)
    h = np.round(rng.uniform(0.3, 1.2, n) / 0.025) * 0.025
    h[: n // 5] = 0.75
    dx = rng.uniform(0.1, 0.7, n)
    psi = rng.uniform(-2.7, 2.7, n)
    ok = (h >= 0.4) & (h <= 1.1 - 0.3 * dx)
    return HeightData("pick-up", 0.75, h, dx, psi, np.array(["right"] * n), ok, n // 5, n // 5,
                      (0.3, 1.2))


@pytest.fixture(scope="module")
def term() -> HeightTerm:
    return learn_height(synthetic_heights())


def test_the_hat_basis_interpolates_between_knots():
    knots = np.array([0.3, 0.5, 0.7])
    b = hats([0.3, 0.4, 0.7, 0.9], knots)
    assert b == pytest.approx(np.array([[1, 0, 0], [0.5, 0.5, 0], [0, 0, 1], [0, 0, 1]]))
    assert features(0.4, 0.2, 0.0, knots).shape == (1, 12)


def test_the_learned_height_keeps_the_gsm_s_probability(term):
    assert term.factor(0.75, 0.3, 0.5) == 1.0
    assert 0.95 < term.factor(0.70, 0.3, 0.5) <= 1.0


def test_a_high_table_makes_a_far_object_fail(term):
    assert term.factor(1.15, 0.2, 0.0) < 0.2
    assert term.factor(1.0, 0.6, 0.0) < term.factor(1.0, 0.15, 0.0)
    assert term.factor(0.35, 0.3, 0.0) < 0.3


def test_outside_its_span_the_term_knows_nothing(term):
    assert term.covers(0.3) and term.covers(1.2) and not term.covers(1.25)
    assert term.factor(1.3, 0.3, 0.0) == 0.0
    assert term.success(np.array([0.2]), 0.3, 0.0)[0] == 0.0


def test_the_report_gives_bands_of_heights(term):
    bands = term.report["bands"]
    assert [b["band"][0] for b in bands][:2] == pytest.approx([0.3, 0.4])
    top = [b for b in bands if b["band"][0] >= 1.1 - 1e-9][0]
    assert top["observed"] == 0.0 and top["predicted"] < 0.3
    assert "pick-up height term: 600 trials" in report_lines(term)[0]


def test_learning_needs_successes_and_failures():
    data = synthetic_heights()
    with pytest.raises(ValueError, match="successes and failures"):
        learn_height(dataclasses.replace(data, success=np.ones_like(data.success)))


@pytest.mark.parametrize("change, message", [
    (dict(knots=np.array([0.5])), "knots"),
    (dict(knots=np.array([0.5, 0.4])), "knots"),
    (dict(weights=np.zeros(3)), "weights"),
    (dict(learned=1.5), "learned height"),
])
def test_a_malformed_term_is_refused(term, change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(term, **change)


def test_the_trials_draw_heights_on_a_grid():
    g = grid_heights((0.3, 1.2))
    assert g[0] == 0.3 and g[-1] == 1.2 and len(g) == 37
    assert knots_of((0.3, 1.2)).tolist() == pytest.approx(np.linspace(0.3, 1.2, 10).tolist())
    with pytest.raises(ValueError, match="lowest < highest"):
        grid_heights((0.8, 0.8))


def test_a_place_at_a_high_table_promises_less(model, term):
    tall = Model(model.arms, model.metadata, model.tolerances, model.put_downs, {"pick-up": term})
    at = {h: tall.arplace((0.4, 0.0, 0.0), samples=30, seed=1, table_height=h).probabilities.max()
          for h in (0.75, 1.05)}
    base = model.arplace((0.4, 0.0, 0.0), samples=30, seed=1, table_height=1.05).probabilities.max()
    assert at[0.75] == pytest.approx(base)
    assert at[1.05] == pytest.approx(base * term.factor(1.05, 0.4, 0.0))
    assert tall.knows_height(1.05) and not model.knows_height(1.05)
    assert not tall.knows_height(1.05, "put-down")
    spanned = Model(model.arms, {"conditions": {"height_span": [0.3, 1.2]}}, {}, {}, {"pick-up": term})
    assert spanned.knows_height(1.05) and not spanned.knows_height(1.05, "put-down")  # no put-down term


def test_the_model_file_keeps_the_height_terms(model, term, tmp_path):
    path = tmp_path / "m.npz"
    save_model(Model(model.arms, model.metadata, model.tolerances, model.put_downs,
                     {"pick-up": term}), path)
    back = load_model(path)
    assert back.metadata["format_version"] == FORMAT_VERSION == 3
    t = back.heights["pick-up"]
    assert t.knots.tolist() == term.knots.tolist() and t.learned == 0.75
    for h in (0.35, 0.9, 1.1):
        assert t.factor(h, 0.3, 1.0) == term.factor(h, 0.3, 1.0)
    assert t.report["bands"] == term.report["bands"]


def test_a_corrupt_height_term_is_a_model_file_error(model, term, tmp_path):
    from tests.arplace.test_modelfile import rewrite_metadata

    path = tmp_path / "m.npz"
    save_model(Model(model.arms, model.metadata, model.tolerances, model.put_downs,
                     {"pick-up": term}), path)
    bad = tmp_path / "bad.npz"
    rewrite_metadata(path, bad, lambda m, a: a.update({"height/pick-up/knots": np.array([0.3])}))
    with pytest.raises(ModelFileError, match="pick-up height term"):
        load_model(bad)


def test_a_term_of_another_action_is_refused(model, term):
    with pytest.raises(ValueError, match="height term of a pick-up"):
        Model(model.arms, {}, {}, {}, {"put-down": term})
