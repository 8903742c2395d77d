"""A pick-up place promises the grasp from the estimate of the look at the stand."""

from __future__ import annotations

import dataclasses

import numpy as np

from arplace.online.model import Model
from arplace.online.modelfile import shared_model
from arplace.online.tolerance import GraspTolerance
from projection.belief import Belief
from projection.specs import NoiseSpec
from projection.worldfile import load_world
from rpl.arplace_locations import PickUp, look_notes, perception_of, search_place
from tests.conftest import EXAMPLES

WORLD = EXAMPLES / "worlds" / "two-cups.rpl"
COV = ((0.01 ** 2, 0.0, 0.0), (0.0, 0.01 ** 2, 0.0), (0.0, 0.0, 0.05 ** 2))


def tolerance(arm: str, trained=(0.05, 0.7)) -> GraspTolerance:
    w = np.zeros(9)
    w[3] = w[4] = -1.0 / 0.02 ** 2
    w[5] = -1.0 / 0.2 ** 2
    return GraspTolerance(arm, 5.0, w, np.zeros(9), np.ones(9), trained)


def grounded(trained=(0.05, 0.7)) -> Model:
    base = shared_model()
    return Model(base.arms, base.metadata, {a: tolerance(a, trained) for a in base.arms})


def world(**noise) -> object:
    spec = load_world(WORLD)
    return dataclasses.replace(spec, noise=dataclasses.replace(spec.noise, **noise))


def cup_1(spec) -> PickUp:
    obj = spec.object("cup-1")
    return PickUp("cup-1", Belief("cup-1", obj.pose, COV), "left")


def best_p(model: Model, spec) -> float:
    found = search_place(model, spec, [cup_1(spec)], seed=0)
    return float(found.best[0].probabilities.max())


def test_a_noisier_look_promises_less():
    model = grounded()
    quiet, loud = world(yaw_std=0.02, pos_std=0.002), world(yaw_std=0.3, pos_std=0.03)
    assert best_p(model, loud) < best_p(model, quiet) - 0.2
    plain = Model(model.arms, model.metadata)
    assert best_p(plain, loud) == best_p(plain, quiet)  # the GSM alone does not see the look


def test_the_world_gives_the_look_its_noise():
    look = perception_of(world(pos_std=0.01, pos_std_per_m=0.02, yaw_std=0.1, yaw_std_per_m=0.05))
    assert look.std(1.0) == (0.03, 0.15000000000000002)


def test_a_look_beyond_the_trials_or_no_tolerance_is_said():
    spec = world(yaw_std=0.8)
    (note,) = look_notes(grounded(), spec, [cup_1(spec)])
    assert (note.kind, note.obj, note.reason) == ("arplace-uncalibrated", "cup-1", "perception-noise")
    assert "learned up to" in note.text
    plain = shared_model()
    if "left" not in plain.tolerances:
        (note,) = look_notes(Model(plain.arms, plain.metadata), spec, [cup_1(spec)])
        assert "no grasp tolerance" in note.text
    assert look_notes(grounded(), world(), [cup_1(world())]) == ()
    exact = dataclasses.replace(load_world(WORLD), noise=NoiseSpec.noiseless())
    assert look_notes(Model(plain.arms, plain.metadata), exact, [cup_1(exact)]) == ()
