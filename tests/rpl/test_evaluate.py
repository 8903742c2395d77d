"""`rpl evaluate`: one-line errors, the JSON of each experiment, --out DIR, the exact command."""

from __future__ import annotations

import json
import os

import pytest

from rpl.cli import build_parser, main
from rpl.cli.evaluate import EXPERIMENTS, command_line


@pytest.mark.parametrize("args, message", [
    ([], "required: EXPERIMENT"),
    (["nonsense"], "invalid choice"),
    (["robustness", "--trials", "0"], "not a positive number"),
    (["robustness", "--sigmas", "0.1,x"], "comma-separated numbers"),
    (["robustness", "--sigmas", "0.1,-0.2"], "at least 0"),
    (["robustness", "--grasp-belief", "psychic"], "invalid choice"),
    (["robustness", "--workers", "2", "--scheduler", "tcp://h:1"], "not both"),
    (["robustness", "--model", "/no/such/model.npz"], "no such model file"),
    (["calibration", "--obj-sigma", "0.1,0.2"], "3 comma-separated numbers"),
    (["calibration", "--rob-sigma", "-1"], "non-negative"),
    (["accuracy", "--object", "0.01,0.0", "--workers", "1"], "not fully on table"),
    (["accuracy", "--seed", "-3"], "seed"),
    (["pipeline", "--heights", "0.2:0.9"], "0.3 <= FROM <= TO <= 1.2"),
    (["pipeline", "--heights", "0.9:0.8"], "0.3 <= FROM <= TO <= 1.2"),
    (["pipeline", "--heights", "high"], "expected FROM:TO"),
])
def test_bad_input_is_one_line(capsys, args, message):
    assert main(["evaluate", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_out_must_be_a_directory(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["evaluate", "robustness", "--out", str(f)]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main(["evaluate", "calibration", "--out", str(tmp_path / "a" / "b")]) == 2
    assert "no such directory" in capsys.readouterr().err


def test_json_error_with_the_flag_after_the_experiment(capsys):
    assert main(["evaluate", "robustness", "--json", "--trials", "0"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is False and "--trials" in out["error"]


def test_robustness_json_and_out(tmp_path, capsys):
    out_dir = tmp_path / "report"
    args = ["evaluate", "robustness", "--trials", "1", "--sigmas", "0.1", "--workers", "1",
            "--seed", "3", "--out", str(out_dir), "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] and data["experiment"] == "robustness" and data["trials"] == 1
    assert [r["vary"] for r in data["rows"]] == ["object", "robot", "both"]
    assert {"vary", "sigma", "arplace", "fixed", "p_value"} <= set(data["rows"][0])
    assert {"left", "right"} <= set(data["model"]["data_hash"])        # and the put-down models'
    assert data["command"].startswith("rpl evaluate robustness ") and "--seed 3" in data["command"]
    assert sorted(p.name for p in out_dir.iterdir()) == [
        "report.md", "robustness-fragment.md", "robustness.json", "robustness.md", "robustness.png"]
    assert sorted(data["outputs"]) == sorted(str(p) for p in out_dir.iterdir())
    fragment = (out_dir / "robustness-fragment.md").read_text()
    assert f"Command: `{data['command']}`" in fragment
    assert json.loads((out_dir / "robustness.json").read_text())["rows"] == data["rows"]


def test_accuracy_text_output(tmp_path, capsys):
    args = ["evaluate", "accuracy", "--train", "12", "--test", "6", "--repeats", "2", "--sizes",
            "4,12", "--workers", "1"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "## SVM accuracy against training-set size" in out and "| 12 |" in out
    assert "levels off, with the map" in out and "about 300" in out


def test_the_command_line_reproduces_the_arguments():
    parser = build_parser()
    args = parser.parse_args(["evaluate", "calibration", "--poses", "3", "--obj-sigma",
                              "0.05,0.05,0.5", "--seed", "9"])
    line = command_line(args)
    assert line.startswith("rpl evaluate calibration ") and "--obj-sigma 0.05,0.05,0.5" in line
    again = parser.parse_args(line.split()[1:])
    keep = lambda ns: {k: v for k, v in vars(ns).items() if k not in ("run", "command_options")}  # noqa: E731
    assert keep(again) == keep(args)


def test_grasp_beliefs_match_the_experiments():
    from rpl.evaluation.decisions import GRASP_BELIEFS

    parser = build_parser()
    for name in ("robustness", "calibration"):
        with pytest.raises(Exception):
            parser.parse_args(["evaluate", name, "--grasp-belief", "x"])
        for belief in GRASP_BELIEFS:
            assert parser.parse_args(["evaluate", name, "--grasp-belief", belief]).grasp_belief == belief
    assert {"robustness", "accuracy", "calibration", "plan-ab", "least-commitment"} <= set(EXPERIMENTS)
    assert "all" not in EXPERIMENTS                             # the name of the whole run


def test_plan_ab_merges_near_cups_and_not_far_ones(tmp_path, capsys):
    from tests.conftest import EXAMPLES

    args = ["evaluate", "plan-ab", "--json", "--plan-file", str(EXAMPLES / "two-cups.rpl"),
            "--distances", "0.4:2.0:1.6", "--seeds", "1", "--held-out", "1", "--workers", "1",
            "--out", str(tmp_path)]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    near, far = report["rows"]
    assert report["decided_on"] == near["decided_on"] == [0]
    assert report["reported_on"] == near["reported_on"] == [100]
    assert len(near["before_runs"]) == 1 and near["planner_before_s"] > 0
    assert near["distance_m"] == 0.4 and near["transformed"] and near["after_s"] < near["before_s"]
    assert far["distance_m"] == 2.0 and not far["transformed"] and "not merged" in far["rejected_why"]
    assert report["largest_merged_m"] == 0.4
    text = (tmp_path / "report.md").read_text()
    assert "## Plan A against Plan B" in text and "![plan-ab.png](plan-ab.png)" in text
    assert "decided on seeds 0; success and durations are on the held-out seeds 100" in text
    assert (tmp_path / "plan-ab.png").read_bytes()[:4] == b"\x89PNG"


def test_least_commitment_draws_each_decision(tmp_path, capsys):
    from tests.conftest import EXAMPLES

    args = ["evaluate", "least-commitment", "--json", "--plan-file", str(EXAMPLES / "least-commitment.rpl"),
            "--out", str(tmp_path), "--seeds", "2", "--workers", "1"]
    assert main(args) == 0
    report = json.loads(capsys.readouterr().out)
    promise = report["promise"]                  # one at-location per seed, each with its P
    assert promise["seeds"] == 2 and promise["places"] == 2 and 0.0 < promise["mean_p"] <= 1.0
    assert promise["observed"] in (0.0, 0.5, 1.0) and promise["kept"] == (abs(promise["mean_p"] - promise["observed"]) <= 0.1)
    assert "Over seeds 0-1: 2 places with a P" in (tmp_path / "least-commitment.md").read_text()
    first, *rest = [json.loads(line) for line in (tmp_path / "least-commitment-trace.jsonl").open()]
    assert first["meta"]["plan_file"] == "least-commitment.rpl"      # no folders of this machine
    assert all(os.sep not in f for r in rest for f in (r.get("spans") or {}).get("files", []))
    decisions = report["decisions"]
    assert len(decisions) >= 2 and decisions[0]["time"] < decisions[-1]["time"]
    assert any(d["redirected"] for d in decisions)
    assert all((tmp_path / d["picture"]).exists() for d in decisions)
    assert "## Least commitment" in (tmp_path / "report.md").read_text()


def test_the_report_puts_the_pipeline_first_and_new_experiments_last(monkeypatch):
    from rpl.cli.evaluate import report_order

    assert set(report_order()) == set(EXPERIMENTS)
    monkeypatch.setitem(EXPERIMENTS, "zzz", EXPERIMENTS["least-commitment"])
    monkeypatch.setitem(EXPERIMENTS, "pipeline", EXPERIMENTS["least-commitment"])
    order = report_order()
    assert order[0] == "pipeline" and order[-1] == "zzz"


def test_all_quick_writes_a_report_with_every_section(tmp_path, capsys, monkeypatch):
    from rpl.cli.evaluate import report_order
    from tests.conftest import EXAMPLES

    monkeypatch.chdir(EXAMPLES.parent)                        # the default example plans
    assert main(["evaluate", "all", "--quick", "--workers", "1", "--json",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ok"] and list(summary["experiments"]) == report_order()
    assert summary["report"] == str(tmp_path / "report.md")
    report = (tmp_path / "report.md").read_text()
    headings = [(tmp_path / f"{name}-fragment.md").read_text().splitlines()[0]
                for name in report_order()]
    assert all(h.startswith("## ") for h in headings)
    assert [report.index(h) for h in headings] == sorted(report.index(h) for h in headings)
    for name, done in summary["experiments"].items():
        assert done["command"].startswith(f"rpl evaluate {name} ") and "--quick" not in done["command"]
        assert f"Command: `{done['command']}`" in report
