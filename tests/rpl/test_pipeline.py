"""`rpl evaluate pipeline`: sampled situations, outcomes read from traces, fallbacks counted,
the table's shape, and the same result for a seed whatever the number of workers."""

from __future__ import annotations

import json
import math

import pytest

from projection.specs import ObjectSpec, RobotSpec, TableSpec, WorldSpec
from reasoning.trace import Trace
from rpl.cli import main
from rpl.evaluation import pipeline
from rpl.evaluation.pipeline import (BINS, COUNTER_DEPTHS, EDGE_MARGIN, HEIGHT_BANDS, HEIGHTS, LAYOUTS, NOISE_LEVELS,
                                     PipelineResult, Ranges, Situation, outcome_of,
                                     project, run_pipeline, sample_situation, situations, summary)
from rpl.evaluation.results import RunInfo
from rpl.sexp import read


def test_situations_depend_on_the_seed_and_their_index_only():
    cases = situations(4, 2 * len(LAYOUTS) * len(NOISE_LEVELS))
    assert cases[:5] == situations(4, 5)
    assert cases[7] == sample_situation(4, 7) and cases[7] != sample_situation(5, 7)
    assert [c.layout for c in cases[:3]] == list(LAYOUTS)
    assert {c.level for c in cases} == set(NOISE_LEVELS)
    for c in cases:
        mug = c.spec.objects[0]
        assert 2.0 <= math.hypot(mug.x - c.spec.robot.x, mug.y - c.spec.robot.y) <= 4.0
        assert HEIGHTS[0] <= c.spec.table(mug.table).height <= HEIGHTS[1]
    assert any(c.spec.walls for c in cases) and any(not c.spec.walls for c in cases)


def _trace(events: list[str], picked: bool) -> Trace:
    """A fetch's trace: root, at-location (task 2) and its pick-up (task 3)."""
    trace = Trace()
    trace.add_task(1, None, read("((plan fetch-mug 1))"), read("(fetch-mug left)"), read("(x)"))
    trace.add_task(2, 1, read("((at-location 1))"), read("(at-location ((a location (to pick-up))))"),
                   read("(x)"))
    trace.add_task(3, 2, read("((perform 1))"),
                   read("(perform (an action (type pick-up) (object mug) (arm left)))"), read("(x)"))
    for t in (1, 2, 3):
        trace.set_status(t, "created", 0.0)
        trace.set_status(t, "running", 0.0)
    for k, e in enumerate(events):
        trace.add_event(read(e), 1.0 + k)
    for t in (3, 2, 1):
        trace.set_status(t, "done" if picked else "failed", 9.0)
        if not picked:
            trace.set_error(t, read('(grasp-failed "pick-up mug: missed" missed)'))
    return trace


def test_the_last_resolution_of_the_pick_ups_location_counts():
    case = sample_situation(0, 0)
    o = outcome_of(case, _trace(["(location-resolved 2 (pose 0 0 0) 0.4 arplace)",
                                 "(location-resolved 7 (pose 0 0 0) 0.1 arplace)",
                                 "(location-resolved 2 (pose 1 0 0) 0.9 arplace)"], True))
    assert (o.probability, o.strategy, o.resolutions, o.success, o.fallback) == (0.9, "arplace", 2, True, False)
    assert o.place == (1.0, 0.0, 0.0) and o.attempted and not o.beyond_walls
    o = outcome_of(case, _trace(["(location-resolved 2 (pose 1 0 0) 0.9 arplace)"], False))
    assert not o.success and o.failure == "grasp-failed: missed"


def test_both_forms_of_fallback_are_counted():
    case = sample_situation(0, 0)
    fixed = outcome_of(case, _trace(["(location-resolved 2 (pose 0 0 0) unknown fixed)"], False))
    said = outcome_of(case, _trace(["(arplace-unavailable 2 mug out-of-range)",
                                    "(location-resolved 2 (pose 0 0 0) 0.3 arplace)"], False))
    fine = outcome_of(case, _trace(["(location-resolved 2 (pose 0 0 0) 0.8 arplace)"], True))
    assert fixed.fallback and fixed.probability is None and fixed.fallback_why == "resolved by FIXED"
    assert said.fallback and said.probability == 0.3 and said.fallback_why == "out-of-range"
    twice = outcome_of(case, _trace(["(arplace-unavailable 2 mug no-free-cell)", "(arplace-unavailable 2 mug no-edge)",
                                     "(arplace-unavailable 2 mug no-free-cell)"], False))
    assert twice.fallback_why == "no-free-cell; no-edge"
    head = summary([fixed, said, fine])
    assert head["fallbacks"] == 2 and head["fallback_share"] == pytest.approx(2 / 3)
    assert head["with_p"] == 2 and head["mean_p"] == pytest.approx(0.55) and head["observed"] == 0.5


def test_a_mug_far_from_every_edge_is_a_counted_fallback():
    table = TableSpec("table", 0.0, 0.0, 0.0, (1.8, 1.8), 0.75)
    spec = WorldSpec("far-mug", (table,), (ObjectSpec("mug", "table", 0.0, 0.0, 0.3),),
                     RobotSpec(-2.5, 0.0, 0.0), NOISE_LEVELS["low"])
    case = Situation(0, "table", "low", spec, "right", 1, "anywhere")
    outcome = project(case)
    assert outcome.fallback and outcome.failure != "" and not outcome.failure.startswith("error")
    result = PipelineResult([outcome], RunInfo("", {}, 0, "this process"))
    assert result.summary()["fallbacks"] == 1 and "Fallbacks: 1 (100.0 %)" in result.table()


@pytest.fixture(scope="module")
def tiny():
    from arplace.online.modelfile import load_model

    return run_pipeline(load_model(None), runs=3, seed=11, choice=None)


def test_a_tiny_run_has_the_tables_shape(tiny, tmp_path):
    data = tiny.as_dict()
    assert data["experiment"] == "pipeline" and data["physical_trials"] == 3 and len(data["outcomes"]) == 3
    assert {"runs", "with_p", "fallbacks", "fallback_share", "criteria"} <= set(data["summary"])
    assert [g["name"] for g in data["by_layout"]] == list(LAYOUTS)
    for b in data["bins"]:
        assert {"bin", "count", "mean_predicted", "observed", "ci_low", "ci_high"} <= set(b)
        assert b["low"] in BINS and b["ci_low"] <= b["observed"] <= b["ci_high"]
    assert sum(b["count"] for b in data["bins"]) == data["summary"]["with_p"]
    table = tiny.table()
    assert "Per noise level:" in table and "Fallbacks:" in table and "Done when:" in table
    assert "Per table height:" in table
    assert {g["name"] for g in data["by_height"]} <= {name for name, _ in HEIGHT_BANDS}
    written = pipeline.plot(tiny, tmp_path / "p.png")
    assert written is None and (tmp_path / "p.png").stat().st_size > 1000


def test_the_same_seed_gives_the_same_runs_on_two_workers(tiny, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["evaluate", "pipeline", "--runs", "3", "--seed", "11", "--workers", "2",
                 "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["outcomes"] == json.loads(json.dumps(tiny.as_dict()["outcomes"]))
    assert data["command"] == "rpl evaluate pipeline --workers 2 --seed 11 --out out --runs 3"
    assert {"pipeline.png", "pipeline.md", "pipeline.json", "pipeline-fragment.md"} <= {
        p.name for p in out.iterdir()}


def test_tables_are_sampled_over_kitchen_heights_and_banded():
    from rpl.evaluation.pipeline import Outcome

    heights = [sample_situation(0, k).spec.tables[0].height for k in range(40)]
    assert HEIGHTS[0] <= min(heights) and max(heights) <= HEIGHTS[1]
    assert max(heights) - min(heights) > 0.3
    bands = [Outcome(0, "table", "low", "right", "anywhere", h, 3.0).band for h in (0.55, 0.79, 0.8, 1.1)]
    assert bands == ["0.55-0.70 m", "0.70-0.80 m", "0.80-0.95 m", "0.95-1.10 m"]


def test_a_run_draws_its_tables_from_the_ranges_it_is_given():
    from arplace.online.modelfile import load_model

    ranges = Ranges(heights=(1.0, 1.0), counter_depths=(0.9, 0.9))
    result = run_pipeline(load_model(None), runs=2, seed=3, choice=None, ranges=ranges)
    assert [o.height for o in result.outcomes] == [1.0, 1.0]
    assert "tables 1.00-1.00 m high, the deep counter 0.90-0.90 m deep" in result.fragment()
    assert result.as_dict()["ranges"] == {"heights": (1.0, 1.0), "counter_depths": (0.9, 0.9)}


def _counters(ranges: Ranges = Ranges(), count: int = 60) -> list[Situation]:
    return [s for s in situations(0, count, ranges) if s.layout == "deep-counter"]


def test_the_deep_counter_is_a_kitchen_counters_depth_its_far_mugs_within_reach():
    counters = _counters()
    depths = [s.spec.tables[0].size[0] for s in counters]
    assert COUNTER_DEPTHS[0] <= min(depths) and max(depths) <= COUNTER_DEPTHS[1]
    far = [s.spec.objects[0].x for s in counters if s.mode == "far-edge"]
    assert far and max(far) <= COUNTER_DEPTHS[1] - EDGE_MARGIN
    assert all(s.spec.walls[2].x0 > s.spec.tables[0].size[0] for s in counters)  # the east wall behind it


def test_deeper_counters_are_drawn_when_asked_for_and_nothing_else_changes(tmp_path):
    deep = Ranges(counter_depths=(0.85, 1.0))
    assert all(0.85 <= s.spec.tables[0].size[0] <= 1.0 for s in _counters(deep))
    others = lambda ranges: [s for s in situations(0, 12, ranges) if s.layout != "deep-counter"]  # noqa: E731
    assert others(deep) == others(Ranges())


@pytest.mark.parametrize("value", ["0.3:0.8", "0.9:0.7", "deep"])
def test_counter_depths_out_of_range_are_a_one_line_error(value, capsys):
    assert main(["evaluate", "pipeline", "--counter-depths", value]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--counter-depths" in err


def _rated(p: float, success: bool, index: int) -> "pipeline.Outcome":
    return pipeline.Outcome(index, "table", "low", "right", "edge", 0.75, 3.0, "arplace",
                            (0.0, 0.0, 0.0), False, p, 1, False, "", True, success, "")


def test_chance_tells_an_unlucky_bin_from_one_that_is_off():
    kept = [_rated(1.0, True, k) for k in range(30)]
    off = [_rated(0.5, False, 30 + k) for k in range(40)]              # promised 0.5, none came true
    fair = [_rated(0.7, k % 10 < 7, 70 + k) for k in range(40)]       # 0.7 promised, 0.7 observed
    result = PipelineResult(kept + off + fair, RunInfo("", {}, 0, "this process"))
    passed, p_values = result.chance
    assert p_values["[0.95, 1.00]"] == 1.0 and p_values["[0.40, 0.60)"] == 0.0
    assert p_values["[0.60, 0.80)"] > 0.5
    assert 0.1 < passed < 0.9                          # 40 runs at 0.5 and 0.7 are off by chance too
    head = result.summary()
    assert head["calibrated_pass_rate"] == passed and head["bin_p_values"] == p_values
    assert "By chance alone" in result.table() and "p if calibrated" in result.table()


def test_calibrated_replays_draw_each_outcome_from_its_own_p():
    from rpl.evaluation import stats

    sure = stats.calibrated_replays([0.0] * 5 + [1.0] * 5, BINS, replays=50)
    assert sure.shape == (50, len(BINS) - 1)
    assert sure[:, 0].max() == 0.0 and sure[:, -1].max() == 0.0 and math.isnan(sure[0, 3])
    half = stats.calibrated_replays([0.5] * 400, BINS, replays=2000, seed=3)
    assert half[:, 2].mean() == pytest.approx(0.8 * 0.5 / 20, rel=0.15)   # E|X̄ - p| = σ√(2/π)/√n
    again = stats.calibrated_replays([0.5] * 400, BINS, replays=2000, seed=3)
    assert (half[:, 2] == again[:, 2]).all()


def test_the_pipelines_defaults_are_the_ones_its_help_names():
    import argparse

    from rpl.cli.evaluate import pipeline_arguments

    parser = argparse.ArgumentParser()
    pipeline_arguments(parser)
    text = " ".join(parser.format_help().split())
    assert f"(default {pipeline.DEFAULT_RUNS})" in text
    for lo, hi in (HEIGHTS, COUNTER_DEPTHS):
        assert f"(default {lo:.2f}:{hi:.2f})" in text
