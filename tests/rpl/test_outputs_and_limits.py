"""Outputs that never replace what they should not, option ranges that bound the work, and
errors of the parts a command runs reported as one line: one test (or net) per class."""

from __future__ import annotations

import argparse
import json
import os
import re
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reasoning.files import atomic_write
from rpl.cli import build_parser, main
from rpl.cli.arguments import check_outputs
from rpl.sexp import InputError
from tests.conftest import EXAMPLES

ROOT = Path(__file__).resolve().parents[2]
PLAN = str(EXAMPLES / "two-cups.rpl")
WORLD = str(EXAMPLES / "worlds" / "two-cups.rpl")
SHIPPED = [ROOT / "rules" / "library" / "locations.rpl", ROOT / "arplace" / "data" / "default-model.npz"]


def run_cli(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str) -> bool:
    return len(err.strip().splitlines()) == 1 and "Traceback" not in err


def env():
    return {**os.environ, "PYTHONPATH": str(ROOT)}


# -- 1. outputs that replace the wrong thing ---------------------------------------------------

@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_the_writer_refuses_files_of_the_installed_packages(path):
    from reasoning.files import PackageDataError, check_target

    before = path.read_bytes()
    with pytest.raises(PackageDataError, match="installed package"):
        check_target(path)
    with pytest.raises(PackageDataError):
        with atomic_write(path, "wb") as f:
            f.write(b"replaced")
    assert path.read_bytes() == before


@pytest.mark.parametrize("args", [
    ["transform", PLAN, "-o", str(SHIPPED[0].with_name("mine.rpl"))],
    ["transform", PLAN, "-o", str(SHIPPED[0])],
    ["learn", "-o", str(SHIPPED[1])],
    ["project", PLAN, "--trace-out", str(ROOT / "rpl" / "trace.jsonl")],
])
def test_no_command_writes_into_the_installed_packages(capsys, args):
    code, out, err = run_cli(capsys, *args)
    assert code == 2 and one_line(err) and "installed package" in err
    assert not (ROOT / "rpl" / "trace.jsonl").exists() and not SHIPPED[0].with_name("mine.rpl").exists()


@pytest.mark.parametrize("option", ["--trace-out", "--snapshot"])
def test_an_empty_output_name_is_an_error_not_ignored(capsys, option):
    code, out, err = run_cli(capsys, "project", PLAN, option, "")
    assert code == 2 and one_line(err) and "needs a name" in err and out == ""


def test_the_repl_checks_place_pictures_like_the_commands(tmp_path):
    plan = tmp_path / "p.rpl"
    plan.write_text(Path(PLAN).read_text().replace('"worlds/', f'"{EXAMPLES}/worlds/'))
    before = plan.read_bytes()
    script = f":place cup-1 --png {plan}\n:place cup-1 --png {tmp_path / 'x.jpg'}\n"
    done = subprocess.run([sys.executable, "-m", "rpl", "repl", str(plan)], input=script, text=True,
                          capture_output=True, env=env(), cwd=tmp_path, timeout=120)
    assert "input of this run" in done.stderr and "must end in .png" in done.stderr
    assert plan.read_bytes() == before and not (tmp_path / "x.jpg").exists()


KINDS = ["new", "existing", "link", "dangling-link", "fifo", "device", "input", "package", "directory"]


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=st.sampled_from(KINDS), data=st.binary(max_size=64))
def test_output_paths_net(tmp_path_factory, kind, data):
    """Whatever an output names, the one check and the one writer agree: an input or package
    data is refused before anything is written, a special file stays special, a link stays a
    link and its target gets the content, and a refusal is one line."""
    folder = tmp_path_factory.mktemp("out")
    plan = folder / "plan.rpl"
    plan.write_text("(def-plan p ())")
    target = folder / "target"
    path = {"new": folder / "new.jsonl", "existing": folder / "old.jsonl", "link": folder / "l.jsonl",
            "dangling-link": folder / "d.jsonl", "fifo": folder / "f.jsonl", "device": Path(os.devnull),
            "input": plan, "package": SHIPPED[0], "directory": folder}[kind]
    if kind == "existing":
        path.write_bytes(b"old")
    elif kind == "link":
        target.write_bytes(b"old")
        path.symlink_to(target)
    elif kind == "dangling-link":
        path.symlink_to(folder / "nowhere")
    elif kind == "fifo":
        os.mkfifo(path)
    before = {p: p.read_bytes() for p in (plan, SHIPPED[0])}
    try:
        check_outputs([str(plan)], {"--trace-out": str(path)})
    except InputError as e:
        assert kind in ("input", "package", "directory") and "\n" not in str(e)
        assert {p: p.read_bytes() for p in before} == before
        return
    assert kind not in ("input", "package", "directory")
    if kind == "fifo":
        reader = subprocess.Popen(["cat", str(path)], stdout=subprocess.PIPE)
        with atomic_write(path, "wb") as f:
            f.write(data)
        assert reader.communicate(timeout=10)[0] == data
        assert stat.S_ISFIFO(os.lstat(path).st_mode)
        return
    with atomic_write(path, "wb") as f:
        f.write(data)
    if kind == "device":
        assert stat.S_ISCHR(os.stat(path).st_mode)
    elif kind in ("link", "dangling-link"):
        assert path.is_symlink() and path.read_bytes() == data
    else:
        assert path.read_bytes() == data


def test_least_commitment_lists_every_file_it_writes_and_names_them_after_itself(tmp_path, capsys):
    (tmp_path / "trace.jsonl").write_text("someone's trace")
    code, out, err = run_cli(capsys, "evaluate", "least-commitment", "--json", "--out", str(tmp_path))
    assert code == 0, err
    listed = {os.path.basename(p) for p in json.loads(out)["outputs"]}
    written = {p.name for p in tmp_path.iterdir()} - {"trace.jsonl"}
    assert listed == written and "least-commitment-trace.jsonl" in listed
    assert (tmp_path / "trace.jsonl").read_text() == "someone's trace"


# -- 2. unbounded work from one option ---------------------------------------------------------

def subcommand_options(parser=None, prefix=()):
    """(subcommand words, option, action) for every option that takes a value."""
    parser = parser or build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from subcommand_options(sub, (*prefix, name))
        elif action.option_strings and action.nargs != 0:
            yield prefix, action.option_strings[-1], action


UNBOUNDED = {int, float, "count", "positive", "non_negative"}


def test_every_number_option_has_a_range():
    loose = [(" ".join(p), o) for p, o, a in subcommand_options()
             if a.type in UNBOUNDED or getattr(a.type, "__name__", None) in UNBOUNDED]
    assert loose == []


RANGES = [  # (command words, option, lowest, highest accepted); each value is an integer
    (["place", "--object", "0.2,1.5"], "--samples", 1, 100_000),
    (["transform", PLAN], "--seeds", 1, 50),
    (["transform", PLAN], "--iterations", 1, 20),
    (["learn"], "--workers", 1, 256),
    (["learn"], "--height-stands", 0, 5000),
    (["learn"], "--height-trials", 1, 20),
    (["evaluate", "robustness"], "--trials", 1, 10_000),
    (["evaluate", "accuracy"], "--train", 1, 10_000),
    (["evaluate", "accuracy"], "--repeats", 1, 100),
    (["evaluate", "calibration"], "--poses", 1, 1000),
    (["evaluate", "calibration"], "--trials-per-pose", 1, 100),
    (["evaluate", "plan-ab"], "--seeds", 1, 50),
    (["query", "(true)"], "--limit", 1, 10 ** 6),
    (["query", "(true)"], "--memory-limit", 1, 3072),
]

SIGMAS = [  # (command words, option, template, largest accepted)
    (["place", "--object", "0.2,1.5"], "--rob-sigma", "{}", 1.0),
    (["place", "--object", "0.2,1.5"], "--obj-sigma", "{},0,0", 1.0),
    (["evaluate", "calibration"], "--rob-sigma", "{}", 1.0),
    (["evaluate", "robustness"], "--sigmas", "0,{}", 1.0),
]


def parses(words) -> bool:
    try:
        build_parser().parse_args(words)
    except InputError:
        return False
    return True


@given(row=st.sampled_from(RANGES), value=st.integers(-10 ** 13, 10 ** 13))
def test_count_ranges_are_checked_at_parse_time(row, value):
    words, option, lo, hi = row
    assert parses([*words, option, str(value)]) == (lo <= value <= hi)


@given(row=st.sampled_from(SIGMAS), value=st.floats(-1e308, 1e308) | st.sampled_from([0.0, 1.0, 1.0001]))
def test_sigma_ranges_are_checked_at_parse_time(row, value):
    words, option, template, hi = row
    assert parses([*words, option, template.format(repr(value))]) == (0.0 <= value <= hi)


PREFIXES = {"place": ["place", "--object", "0.2,1.5"], "project": ["project", PLAN],
            "transform": ["transform", PLAN], "query": ["query", "(true)"], "view": ["view", "t.jsonl"],
            "evaluate all": ["evaluate", "all", "--out", "out"]}
"""What each subcommand needs besides the option under test (the others need nothing)."""

RANGED = [(PREFIXES.get(" ".join(p), list(p)), option, action.type.range)
          for p, option, action in subcommand_options() if hasattr(action.type, "range")]


def test_the_range_net_covers_every_subcommand():
    covered = {words[0] if words[0] != "evaluate" else " ".join(words[:2]) for words, _, _ in RANGED}
    assert {"place", "project", "transform", "query", "learn", "evaluate robustness", "evaluate accuracy",
            "evaluate calibration", "evaluate plan-ab", "evaluate pipeline"} <= covered


@given(row=st.sampled_from(RANGED), where=st.floats(-0.5, 1.5), far=st.booleans())
def test_every_ranged_option_accepts_exactly_its_range(row, where, far):
    """A net over every option of every subcommand that takes a number: a value is accepted
    at parse time exactly when it lies in the option's range."""
    words, option, (lo, hi) = row
    value = lo + where * (hi - lo) if not far else (hi + 1) * 10 ** 6 * where
    if isinstance(lo, int) and isinstance(hi, int):
        value = round(value)
    assert parses([*words, option, repr(value)]) == (lo <= value <= hi)


def test_robustness_takes_at_most_ten_levels():
    assert parses(["evaluate", "robustness", "--sigmas", ",".join(["0.1"] * 10)])
    assert not parses(["evaluate", "robustness", "--sigmas", ",".join(["0.1"] * 11)])


def test_the_largest_place_fits_in_four_gigabytes():
    """The extreme accepted values of `rpl place` under an address-space limit of 4 GiB."""
    limit = "import resource; resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30)); "
    code = limit + ("from rpl.cli import main; raise SystemExit(main(['place', '--object', '0.2,1.5', "
                    "'--obj-sigma', '1,1,3.14159', '--rob-sigma', '1', '--samples', '100000', '--json']))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env(),
                          timeout=300)
    assert done.returncode == 0, done.stderr[-500:]
    assert json.loads(done.stdout)["ok"]


def test_trials_are_submitted_a_window_at_a_time(monkeypatch):
    """However many trials an experiment has, the executor holds at most IN_FLIGHT tasks: the
    trial count scales the time, not the executor's memory."""
    import contextlib
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from arplace.acquisition.executors import ExecutorChoice
    from rpl.evaluation import physical_trials

    lock, running, most = threading.Lock(), [0], [0]

    def batch(trials, conditions):
        return [physical_trials.TrialResult(t % 3 == 0, "", float(t), 0.0) for t in trials]

    class Counting(ThreadPoolExecutor):
        def submit(self, *args):
            with lock:
                running[0] += 1
                most[0] = max(most[0], running[0])
            future = super().submit(*args)
            future.add_done_callback(lambda _: done())
            return future

    def done():
        with lock:
            running[0] -= 1

    @contextlib.contextmanager
    def threads(self):
        with Counting(4) as ex:
            yield ex

    monkeypatch.setattr(physical_trials, "run_batch", batch)
    monkeypatch.setattr(physical_trials, "IN_FLIGHT", 5)
    monkeypatch.setattr(ExecutorChoice, "open", threads)
    results = physical_trials.run_trials(list(range(1003)), ExecutorChoice(), progress=False)
    assert [r.duration for r in results] == [float(t) for t in range(1003)]
    assert most[0] <= 5 + 1  # (a task's done callback may run just after the next is submitted)


def test_a_gif_keeps_a_bounded_number_of_frames():
    """A GIF is encoded at the end: however long the run and however many frames a second, it
    keeps at most MAX_GIF_FRAMES, evenly spaced, each shown as long as the frames it stands for."""
    from rpl.view import video

    recording = video.VideoRecording.__new__(video.VideoRecording)
    recording.frames, recording._gif, recording._gif_step = 0, [], 1
    for n in range(3000):  # frame n drawn once, standing for 1 or 3 frames
        count = 1 + 2 * (n % 2)
        recording._keep_for_gif(recording.frames, count)
        recording.frames += count
    kept, step = recording._gif, recording._gif_step
    assert video.MAX_GIF_FRAMES // 2 < len(kept) <= video.MAX_GIF_FRAMES
    assert len(kept) == -(-recording.frames // step)  # every step-th frame of the run
    assert kept == sorted(kept) and kept[1] - kept[0] <= step


def test_calibration_draws_true_poses_on_the_table_at_the_largest_sigmas():
    """At σ_y = 1 m a drawn mug stood beyond the table's end and the run failed (exit 1)."""
    from arplace.acquisition.cells import TrialConditions
    from projection.locations import object_pose_from_features
    from rpl.evaluation.calibration import sample_truth
    from rpl.evaluation.decisions import Uncertainty
    from rpl.evaluation.physical_trials import trial_rng

    conditions = TrialConditions()
    table, edge = conditions.spec().tables[0], conditions.edge()
    for k in range(20):
        (dx, y, dpsi), _ = sample_truth(trial_rng(0, "test", "c", k), (0.3, 0.0, 0.0),
                                        Uncertainty((1.0, 1.0, 3.14159), 1.0), conditions)
        assert table.contains(*object_pose_from_features(edge, dx, dpsi, y)[:2])


# -- 3. parts whose errors escape --------------------------------------------------------------

RULES = {
    "undefined": ("(def-flaw f (no-such-predicate ?x))", "undefined predicate no-such-predicate/1"),
    "endless": ("(<- (loops ?x) (loops ?x))\n(def-flaw f (loops ?x))", "step limit of 2000 exceeded"),
    "raises": (None, "the transformation failed: ZeroDivisionError"),
    "exits": (None, "the transformation called sys.exit(3)"),
}
HY_RULE = """(def-flaw any-pick (task-goal ?pick-task (perform (an action (type pick-up) . ?_))))
(def-tr-rule hy-rule
  :flaw any-pick
  :input-schema ((and (task-goal ?location-task (at-location (?location) . ?code))
                      (parent-task ?pick-task ?location-task)))
  :transformation {}
  :output-plan ((at-location (?location) . ?code)))"""


@pytest.mark.parametrize("kind", RULES)
def test_transform_reports_a_rule_file_that_check_accepts_but_fails(tmp_path, capsys, kind):
    text, message = RULES[kind]
    if text is None:
        text = HY_RULE.format("(/ 1 0)" if kind == "raises" else "(do (import sys) (sys.exit 3))")
    rules = tmp_path / "r.rpl"
    rules.write_text(text)
    assert run_cli(capsys, "check", str(rules))[0] == 0
    out_file = tmp_path / "out.rpl"
    code, out, err = run_cli(capsys, "transform", PLAN, "--seeds", "1", "--rules", str(rules),
                             "--step-limit", "2000", "-o", str(out_file))
    assert code == 2 and one_line(err) and message in err and str(rules) in err
    assert not out_file.exists()


def test_transform_rejects_a_plan_that_project_rejects(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text(f'(use-world "{WORLD}")\n(def-plan broken ()\n  (perceive (an object (name cup-1)))\n'
                    "  (let ((?g (no-such-goal))) (achieve ?g)))")
    assert run_cli(capsys, "project", str(plan))[0] == 2
    out_file = tmp_path / "out.rpl"
    code, out, err = run_cli(capsys, "transform", str(plan), "--seeds", "1", "-o", str(out_file))
    assert code == 2 and one_line(err) and "no def-goal matches" in err and out == ""
    assert not out_file.exists()


@pytest.mark.parametrize("value", [float("nan"), 1e308])
def test_a_model_file_with_wild_values_is_one_line_naming_it(tmp_path, capsys, value):
    import numpy as np

    with np.load(SHIPPED[1]) as npz:
        arrays = {k: np.full_like(npz[k], value) if k != "metadata" and npz[k].dtype.kind == "f" else npz[k]
                  for k in npz.files}
    bad = tmp_path / "bad.npz"
    np.savez(bad, **arrays)
    code, out, err = run_cli(capsys, "place", "--object", "0.2,1.5", "--model", str(bad))
    assert code == 2 and one_line(err) and str(bad) in err and "not finite" in err


def test_a_deep_top_level_form_checks_without_a_traceback(tmp_path, capsys):
    deep = tmp_path / "deep.rpl"
    deep.write_text("(" * 600 + ")" * 600)
    code, out, err = run_cli(capsys, "check", str(deep))
    assert code == 2 and one_line(err) and "starts with a symbol" in err and len(err) < 300


def test_learn_checks_its_plot_folder_before_any_trial(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code, out, err = run_cli(capsys, "learn", "--plots", str(blocker), "--db", str(tmp_path / "d.sqlite"),
                             "-o", str(tmp_path / "m.npz"))
    assert code == 2 and one_line(err) and "not a directory" in err
    assert not (tmp_path / "d.sqlite").exists()


def test_a_negative_repl_seed_is_one_line():
    done = subprocess.run([sys.executable, "-m", "rpl", "repl", "--seed", "-1"], input="", text=True,
                          capture_output=True, env=env(), timeout=60)
    assert done.returncode == 2 and one_line(done.stderr) and "a seed is an integer" in done.stderr


# -- 4. output that grows without bound --------------------------------------------------------

def test_check_warns_about_plans_that_recurse_without_end(tmp_path, capsys):
    plan = tmp_path / "p.rpl"
    plan.write_text("(def-plan foo () (foo))\n(def-plan a () (seq (b)))\n(def-plan b () (let ((?x 1)) (a)))\n"
                    "(def-plan fine () (if (= 1 2) (fine)))\n")
    code, out, err = run_cli(capsys, "check", str(plan))
    assert code == 0
    warned = re.findall(r"plan '([a-z]+)' calls itself", err)
    assert warned == ["foo", "a", "b"]


def test_a_deep_task_tree_prints_a_capped_table():
    from rpl.cli.project import MAX_TABLE_LINES, human

    n = 5000
    tasks = [{"id": i, "parent": i - 1 if i else None, "depth": i, "goal": "(foo)", "status": "failed",
              "started_at": 0.0, "ended_at": 0.0, "error": "(plan-error \"too deep\")",
              "failed_here": i == n - 1} for i in range(n)]
    report = {"success": False, "error": "too deep", "duration_s": 0.0, "wall_time_s": 1.0, "seed": 0,
              "world": "w", "tasks": tasks, "tasks_left_out": 0, "trace": None}
    text = human(report)
    lines = text.splitlines()
    assert len(lines) <= MAX_TABLE_LINES + 3 and max(map(len, lines)) < 300
    assert f"{n - MAX_TABLE_LINES} more tasks" in text and "[4999] (foo)  <- " in lines[-1]


def test_the_repl_task_table_is_capped_like_the_commands():
    from types import SimpleNamespace

    from rpl.cli.project import MAX_TABLE_LINES
    from rpl.cli.repl.commands import task_table
    from rpl.sexp import read

    n = 5000
    tasks = {i: SimpleNamespace(id=i, parent=i - 1 if i else None, statuses=[("failed", 0.0)],
                                goal=read("(foo)"), error=None) for i in range(n)}
    lines = task_table(SimpleNamespace(tasks=tasks), width=120).splitlines()
    assert len(lines) == MAX_TABLE_LINES + 2 and max(map(len, lines)) <= 120
    assert lines[-1].startswith(f"... {n - MAX_TABLE_LINES} more tasks") and "[199] (foo)" in lines[-2]


# -- 5. wrong or misleading output -------------------------------------------------------------

def test_the_text_map_marks_the_best_cell_it_reports():
    import numpy as np

    from arplace.online.place import ARPlace
    from arplace.textmap import text_map

    prob = np.zeros((8, 8))
    prob[0:2, 0:2] = 1.0  # numpy's argmax: (0, 0); the reported best: a plateau's centre
    prob[4:8, 4:8] = 1.0
    centres = (np.arange(8) + 0.5) * 0.1

    def marks(p):
        text = text_map(ARPlace(p, centres, centres, "right", 0.1))
        return [(r, line.index("**")) for r, line in enumerate(text.splitlines()[1:-1]) if "**" in line]

    place = ARPlace(prob, centres, centres, "right", 0.1)
    assert place.best_cell() != (0, 0)
    only_best = np.zeros((8, 8))
    only_best[place.best_cell()] = 1.0
    assert marks(prob) == marks(only_best)


@pytest.mark.parametrize("words", [["place", "--object", "-0.2,1.5"], ["learn", "--dx-obj", "-0.1:0.4"],
                                   ["place", "--object", "0.2,1.5", "--y", "-1e-2"]])
def test_negative_numbers_are_values_not_options(words):
    assert parses(words)


def test_override_errors_name_the_override_not_the_world_line(capsys):
    code, out, err = run_cli(capsys, "project", PLAN, "--set", "cup-2.y=99")
    assert code == 2 and one_line(err) and "--set cup-2.y=99" in err and "two-cups.rpl:" not in err


def test_check_rejects_what_a_run_rejects(tmp_path, capsys):
    two = tmp_path / "w.rpl"
    world = Path(WORLD).read_text()
    two.write_text(world + "\n" + world.replace("(def-world two-cups", "(def-world other"))
    code, _, err = run_cli(capsys, "check", str(two))
    assert code == 2 and "one def-world" in err
    plan = tmp_path / "p.rpl"
    plan.write_text(f'(use-world "{tmp_path}")\n(def-plan p () (perceive (an object (name c))))')
    code, _, err = run_cli(capsys, "check", str(plan))
    assert code == 2 and "is a directory" in err


def test_model_errors_do_not_repeat_numpys_advice(capsys):
    code, _, err = run_cli(capsys, "place", "--object", "0.2,1.5", "--model", str(ROOT / "README.md"))
    assert code == 2 and "allow_pickle" not in err and "pickle.load" not in err


def test_plan_ab_shows_no_plan_b_success_when_it_kept_plan_a_and_takes_no_scheduler():
    from rpl.evaluation.plan_ab import Row, markdown

    row = Row(2.0, "apart", False, None, 30.0, 30.0, 1.0, 1.0, "not merged")
    assert "| 1.00 | - | not merged |" in markdown([row], {})
    assert not parses(["evaluate", "plan-ab", "--scheduler", "tcp://localhost:1"])
    assert not parses(["evaluate", "least-commitment", "--scheduler", "tcp://localhost:1"])


def test_the_planner_reports_progress_run_by_run():
    from rules.loading import load_rules
    from rules.planner import Planner
    from rpl.program import program_from_forms
    from rpl.sexp import read_all
    from tests.rules.test_planner import PICK, ScriptedRunner

    program = program_from_forms(read_all(PICK, "pick.rpl"))
    heard = []
    Planner(program, load_rules(), ScriptedRunner(program), seeds=(0, 1), progress=heard.append).run()
    assert heard[:2] == ["projecting the plan, seed 0 (1/2)", "projecting the plan, seed 1 (2/2)"]
    assert any(h.startswith("projecting candidate 1") for h in heard)


# -- 6. paths that only work from one folder ---------------------------------------------------

def test_default_plans_are_found_from_any_folder(tmp_path, monkeypatch):
    from rpl.cli.evaluate import default_example

    monkeypatch.chdir(tmp_path)
    for name in ("two-cups.rpl", "least-commitment.rpl"):
        assert os.path.isfile(default_example(name))


PLACE_QUERY = "(and (task-goal ?t (at-location (?l) . ?_)) (arplace ?l ?p) (arplace-best ?p ?pose ?prob))"


def test_a_trace_needs_neither_its_folder_nor_its_world_file(tmp_path, capsys, monkeypatch):
    """A trace keeps the world it was projected in (its absolute path, source and overrides):
    moved, and with the world file moved away, it still answers ARPlace queries and draws its
    map from any folder."""
    made = tmp_path / "made"
    (made / "worlds").mkdir(parents=True)
    (made / "worlds" / "w.rpl").write_text(Path(WORLD).read_text())
    (made / "p.rpl").write_text(Path(PLAN).read_text().replace("worlds/two-cups.rpl", "worlds/w.rpl"))
    monkeypatch.chdir(made)
    assert run_cli(capsys, "project", "p.rpl", "--trace-out", "t.jsonl", "--set", "cup-2.y=-0.25")[0] == 0
    meta = json.loads((made / "t.jsonl").read_text().splitlines()[0])["meta"]
    assert meta["world_file"] == str(made / "worlds" / "w.rpl") and "(def-world" in meta["world_source"]
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    os.replace(made / "t.jsonl", elsewhere / "t.jsonl")
    os.replace(made, tmp_path / "gone")
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(capsys, "query", "--trace", "elsewhere/t.jsonl", "--json", PLACE_QUERY,
                             "--limit", "1")
    assert code == 0 and json.loads(out), err
    code, out, err = run_cli(capsys, "view", "elsewhere/t.jsonl", "-o", "t.html", "--json")
    assert code == 0, err
    assert "could not be read" not in (tmp_path / "t.html").read_text()
    from reasoning.trace import Trace
    from rpl.runs import recorded_world

    spec = recorded_world(Trace.load(elsewhere / "t.jsonl").meta)
    assert next(o for o in spec.objects if o.name == "cup-2").y == -0.25  # with its overrides


def test_an_old_trace_finds_its_world_file_beside_it(tmp_path, capsys, monkeypatch):
    """A trace from before traces kept their world names a file relative to where it was made."""
    from rpl.runs import recorded_world

    (tmp_path / "made" / "worlds").mkdir(parents=True)
    (tmp_path / "made" / "worlds" / "w.rpl").write_text(Path(WORLD).read_text())
    monkeypatch.chdir(tmp_path)
    meta = {"world_file": "worlds/w.rpl", "overrides": []}
    assert recorded_world(meta, "made/t.jsonl").name == "two-cups"
    with pytest.raises(InputError, match="give --world"):
        recorded_world(meta, "t.jsonl")


# -- 7. docs and texts that are not true -------------------------------------------------------

def test_help_texts_tell_the_truth(capsys):
    from rpl.cli.evaluate import EXPERIMENTS

    code, out, _ = run_cli(capsys, "--help")
    assert all(name in out for name in EXPERIMENTS)
    run_cli(capsys, "repl", "--help")
    assert "skipped" not in capsys.readouterr().out
    assert parses(["transform", PLAN, "--goal-tolerance", "0.05,0.1"])


def test_reasoning_docs_name_functions_that_exist():
    import reasoning

    text = (ROOT / "docs" / "reasoning.md").read_text()
    for name in set(re.findall(r"`reasoning\.([a-z_]+)\(", text)):
        assert hasattr(reasoning, name), name


def test_no_tracker_numbers_or_machine_paths_in_shipped_texts():
    pattern = re.compile(r"\b[Ii]ssue \d+|/work/|/home/")
    found = [f"{p.relative_to(ROOT)}: {m.group()}"
             for folder in ("rpl", "arplace", "rules", "reasoning", "projection", "docs")
             for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".md", ".rpl")
             for m in [pattern.search(p.read_text(encoding="utf-8"))] if m]
    assert found == []


def test_provenance_names_files_not_folders():
    from arplace.online.modelfile import load_model
    from rpl.evaluation.results import model_info, without_folders

    info = model_info(load_model())
    assert "/" not in info["command"].replace("tcp://", "") and not os.path.isabs(info["path"])
    assert without_folders("rpl learn --db /a/b/c.sqlite -o=/x/m.npz") == "rpl learn --db c.sqlite -o=m.npz"


def test_keys_typed_ahead_at_an_answer_prompt_are_kept():
    import io

    from rpl.cli.repl.terminal import Keys, step_answers

    reads = iter([";;", "\x1b[A", "."])
    out = io.StringIO()
    step_answers([{"?x": n} for n in range(5)], out, Keys(lambda: next(reads)))
    assert out.getvalue() == ("?x = 0 ;\n?x = 1 ;\n?x = 2\n% ; or space: next solution, Enter: stop "
                              "(not '\\x1b[A')\n?x = 2.\n")
