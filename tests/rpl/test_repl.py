"""`rpl repl`: on a real pseudo-terminal (pexpect), through a pipe, and its parts in-process."""

import io
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from reasoning import Trace
from rpl.cli.repl import run_script
from rpl.cli.repl.commands import COMMANDS, find_command, run_command, task_table
from rpl.cli.repl.completion import complete
from rpl.cli.repl.reading import Incomplete, needs_more, read_query
from rpl.cli.repl.session import Session
from rpl.sexp import InputError, ReadError, read

ROOT = Path(__file__).resolve().parents[2]
PLAN = "examples/two-cups.rpl"
TIMEOUT = 30  # seconds: generous, the machine is shared
ESCAPES = r"(?:\x1b\[[0-9;?]*[A-Za-z])*"  # colours and cursor moves of the line editor
CONTINUATION = r"\n" + ESCAPES + r"\|"  # a new line, then the "|  " prompt


def on_screen(text):
    """A pattern for `text` as the line editor draws it: escapes may come between characters."""
    return ESCAPES.join(re.escape(c) for c in text)


@pytest.fixture
def env(tmp_path):
    """An environment whose home and XDG state are in tmp_path, with a terminal prompt_toolkit
    can drive without asking the terminal for the cursor position."""
    e = {k: v for k, v in os.environ.items() if not k.startswith("XDG_")}
    e.update(HOME=str(tmp_path / "home"), XDG_STATE_HOME=str(tmp_path / "state"), TERM="xterm",
             PROMPT_TOOLKIT_NO_CPR="1", COLUMNS="120", LINES="30")
    return e


@pytest.fixture
def rules(tmp_path):
    path = tmp_path / "rules.rpl"
    path.write_text("(<- (ancestor ?x ?y) (parent ?x ?y))\n"
                    "(<- (ancestor ?x ?y) (ancestor ?x ?z) (parent ?z ?y))\n"  # left-recursive
                    "(<- (parent tom bob))\n"
                    "(def-flaw skipped-for-now (true))\n")
    return str(path)


def default_sigint() -> None:
    """Give the child Ctrl-C's default action: a test run started in the background (SIGINT
    ignored, and inherited) must not make the REPL deaf to it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def spawn(env, *argv):
    pytest.importorskip("prompt_toolkit")
    pexpect = pytest.importorskip("pexpect")
    child = pexpect.spawn(sys.executable, ["-m", "rpl", "repl", *argv], env=env, cwd=str(ROOT),
                          dimensions=(30, 120), encoding="utf-8", timeout=TIMEOUT,
                          preexec_fn=default_sigint)
    child.expect_exact("?-")  # the prompt ("?- ": the space is a cursor move on a terminal)
    return child


def run_line(child, text):
    """Type `text` and Enter; return once the editor has handed the line over."""
    child.send(text + "\r")
    child.expect_exact("\x1b[?2004l")  # prompt_toolkit leaves the line editor


def quit_(child):
    child.send(":quit\r")
    child.expect_exact(__import__("pexpect").EOF)
    child.close()
    assert child.exitstatus == 0


# -- on a pseudo-terminal

def test_answers_one_at_a_time(env):
    child = spawn(env)
    run_line(child, "(member ?x (1 2 3))")
    child.expect_exact("?x = 1")
    child.send(";")
    child.expect_exact(" ;\r\n?x = 2")
    child.send(" ")
    child.expect_exact(" ;\r\n?x = 3.\r\n")  # the last one: no more, so `.` at once
    child.expect_exact("?-")
    run_line(child, "(member ?x (a b))")
    child.expect_exact("?x = a")
    child.send("\r")  # Enter: stop here
    child.expect_exact(".\r\n")
    child.expect_exact("?-")
    run_line(child, "(member b (a b))")
    child.expect_exact("true.\r\n")
    run_line(child, "(member c (a b))")
    child.expect_exact("no.\r\n")
    quit_(child)
    history = Path(env["XDG_STATE_HOME"]) / "rpl" / "history"
    assert "+(member ?x (1 2 3))" in history.read_text()
    assert not Path(env["HOME"]).exists()  # nothing written to the home


def test_multi_line_query(env):
    child = spawn(env)
    child.send("(findall ?x\r")
    child.expect(CONTINUATION)  # not complete: a continuation line
    child.send("   (member ?x (1 2))\r")
    child.expect(CONTINUATION)
    run_line(child, "  ?l)")
    child.expect_exact("?l = (1 2).")
    quit_(child)


def test_tab_completes_predicate_names(env, rules):
    child = spawn(env, "--rules", rules)
    child.send("(memb\t")
    child.expect(on_screen("member"))  # the completed name, shown in the editor
    run_line(child, " ?x (1))")
    child.expect_exact("?x = 1.")  # (memb ?x (1)) would be an undefined predicate
    child.send("(once (ances\t")
    child.expect(on_screen("ancestor"))  # a consulted clause
    run_line(child, " tom ?who))")
    child.expect_exact("?who = bob.")
    child.send("(task-go\t")
    child.expect(on_screen("task-goal"))  # a trace predicate
    run_line(child, " ?t ?g)")
    child.expect_exact("no execution trace is loaded")  # no trace is loaded: one line, then the prompt
    child.expect_exact("?-")
    quit_(child)


def test_errors_print_one_line_and_return_to_the_prompt(env):
    child = spawn(env)
    for text, message in [(")", "error: <query>:1:1: unbalanced ')'"),
                          ("(frob 1)", "error: undefined predicate frob/1 called as (frob 1)"),
                          (":frob", "error: unknown command :frob (commands: :help :load"),
                          (":load /no/such.rpl", "cannot read file"),
                          (":hy (/ 1 0)", "error: hy: ZeroDivisionError: division by zero"),
                          (":hy (exit 3)", "use :quit to leave")]:
        run_line(child, text)
        child.expect_exact(message)
        child.expect_exact("?-")
    run_line(child, "(== ?x ok)")
    child.expect_exact("?x = ok.")
    quit_(child)


def test_ctrl_c_stops_a_runaway_query(env, rules):
    child = spawn(env, "--rules", rules)
    for runaway, running in [("(and (between 1 inf ?x) fail)", None),
                             ("(ancestor tom nobody)", None),  # left recursion: grows without end
                             ("(or (== ?x 1) (and (between 1 inf ?y) fail))", "?x = 1")]:
        run_line(child, runaway)
        if running is None:
            time.sleep(1.0)  # well into the search, on a loaded machine too
        else:
            child.expect_exact(running)  # looking for the next answer from now on
        started = time.monotonic()
        child.send("\x03")
        child.expect_exact("% interrupted", timeout=10)
        child.expect_exact("?-", timeout=10)
        assert time.monotonic() - started < 5
    run_line(child, "(between 1 inf ?x)")
    child.expect_exact("?x = 1")
    child.send(";")
    child.expect_exact("?x = 2")
    child.send("\x03")  # Ctrl-C at the choice: stop, as Enter does
    child.expect_exact(".\r\n")
    run_line(child, "(== ?y alive)")
    child.expect_exact("?y = alive.")
    quit_(child)


def test_ctrl_c_while_looking_ahead_keeps_the_answer(env):
    child = spawn(env)
    run_line(child, "(or (== ?x 1) (and (between 1 inf ?y) fail))")
    child.expect_exact("?x = 1")
    time.sleep(1.0)  # looking ahead by now, on a loaded machine too
    child.send("\x03")
    child.expect_exact(" ;")
    child.expect_exact("% interrupted")
    child.expect_exact("?-")
    quit_(child)


def test_plan_projected_at_start_and_commands(env):
    child = spawn(env, PLAN, "--seed", "1")
    assert "done:" in child.before and "seed 1" in child.before
    run_line(child, "(task-goal 1 ?g)")
    child.expect_exact("?g = (fetch-two-cups).")
    child.send("(task-goal ?t (achieve (entity-pi\t")
    child.expect(on_screen("entity-picked-up"))  # a goal name of the loaded plan
    run_line(child, " ?c ?a)))")
    child.expect_exact("?t = 2")
    child.send("\r")
    run_line(child, ":tasks")
    child.expect_exact("(fetch-two-cups)")
    child.expect_exact("?-")
    quit_(child)


def test_end_of_input_ends_the_session(env):
    child = spawn(env)
    child.sendeof()
    child.expect_exact(__import__("pexpect").EOF)
    child.close()
    assert child.exitstatus == 0


# -- through a pipe

def repl_pipe(env, text, *argv):
    return subprocess.run([sys.executable, "-m", "rpl", "repl", *argv], input=text, env=env,
                          cwd=str(ROOT), capture_output=True, text=True, timeout=120)


def test_a_pipe_prints_every_answer(env):
    proc = repl_pipe(env, "(member ?x (1 2))\n")
    assert (proc.returncode, proc.stdout, proc.stderr) == (0, "?x = 1 ;\n?x = 2.\n", "")


def test_a_pipe_accumulates_lines_and_goes_on_after_errors(env):
    proc = repl_pipe(env, "(member ?x\n  (1 2))\n(frob)\n:nope\n(== ?x\n; comment\n 1)\n(append ?a\n")
    assert proc.stdout == "?x = 1 ;\n?x = 2.\n?x = 1.\n"
    assert proc.stderr.splitlines() == [
        "error: undefined predicate frob/0 called as (frob)",
        "error: unknown command :nope (commands: :help :load :project :tasks :hy :flaws :transform :place :quit)",
        "error: <query>:1:1: unbalanced '(': no ')' closes it (end of input)"]
    assert proc.returncode == 1  # some input gave an error


def test_a_pipe_json_answers(env):
    proc = repl_pipe(env, "(member ?x (1 2))\n(member ?x ())\n", "--json")
    assert proc.stdout == '[{"?x": "1"}, {"?x": "2"}]\n[]\n'


def tasks_of_two_cups(seed: int) -> int:
    """How many tasks a projection of the two-cups example with `seed` has."""
    from rpl.runs import load_plan_in_world, run_plan

    loaded = load_plan_in_world(PLAN)
    with run_plan(loaded.program, loaded.spec, seed) as run:
        return len(run.trace.tasks)


def test_load_project_tasks_in_a_pipe(env):
    script = (f":load {PLAN}\n:tasks\n:project --seed 2\n:tasks\n"
              "(and (task-goal ?t (achieve (entity-picked-up ?c ?arm))) (task-outcome ?t ?o))\n"
              ":hy (len (. trace tasks))\n:quit\n(never reached)\n")
    proc = repl_pipe(env, script)
    out = proc.stdout.splitlines()
    assert out[0] == f"{PLAN}: 1 world reference, 1 plan, 1 goal; world two-cups (examples/worlds/two-cups.rpl)"
    assert out[1].startswith("done: ") and out[1].endswith("seed 2, world two-cups")
    assert out[2].split() == ["id", "status", "start", "end", "goal"]
    assert out[3].split()[:3] == ["1", "done", "0.0"] and out[3].endswith("(fetch-two-cups)")
    assert "?arm = left" in proc.stdout and "?arm = right" in proc.stdout
    assert out[-1] == str(tasks_of_two_cups(2))  # the REPL's trace is the run's
    assert proc.stderr == "error: no trace: give rpl repl a PLAN or --trace FILE, or :load and :project\n"


def test_trace_file_and_rules_at_start(env, tmp_path, rules):
    t = Trace()
    t.add_task(1, None, read("()"), read("(achieve (entity-picked-up cup-1))"), read("()"))
    t.set_status(1, "created", 0.0)
    t.set_status(1, "running", 0.0)
    t.set_status(1, "failed", 2.5)
    t.set_error(1, read('(grasp-failed "slipped")'))
    t.save(tmp_path / "t.jsonl")
    proc = repl_pipe(env, "(task-goal ?t ?g)\n(once (ancestor tom ?x))\n:tasks\n",
                     "--trace", str(tmp_path / "t.jsonl"), "--rules", rules)
    assert proc.stdout.splitlines()[:3] == [
        "?t = 1,", "?g = (achieve (entity-picked-up cup-1)).", "?x = bob."]
    assert '   1  failed     0.0     2.5  (achieve (entity-picked-up cup-1))  ! (grasp-failed "slipped")' \
        in proc.stdout
    assert proc.stderr.strip().endswith("rules.rpl: 3 clauses, 1 flaw")


def test_bad_command_line_is_one_line(env):
    proc = repl_pipe(env, "", "/no/such.rpl")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "cannot read file" in proc.stderr


# -- in-process

def test_reading_decides_incomplete_or_malformed():
    assert read_query("(member ?x (1 2))") == read("(member ?x (1 2))")
    assert read_query("  ; just a comment\n") is None
    for text in ["(member ?x", "(a (b\n c)", '(== ?x "two\nlines', "(a #| open comment"]:
        assert needs_more(text)
        with pytest.raises(Incomplete):
            read_query(text)
    for text in [")", "(a))", "(a) (b)", "(a `b)"]:
        assert not needs_more(text)
        with pytest.raises(ReadError):
            read_query(text)
    assert not needs_more(":load (")  # a command is whole at the end of its line
    assert COMMANDS["hy"].needs_more("(setv x\n") and not COMMANDS["hy"].needs_more("(+ 1 2)")


def test_completion_candidates():
    names = {"member": "built-in", "memo": "clause", "task-goal": "trace", "cup-1": "object"}
    assert [(c.text, c.replace, c.kind) for c in complete("(and (mem", "(and (mem", names, COMMANDS)] \
        == [("member", 3, "built-in"), ("memo", 3, "clause")]
    assert [c.text for c in complete("(holds (loc CUP", "", names, COMMANDS)] == ["cup-1"]
    assert [c.text for c in complete(":pr", ":pr", names, COMMANDS)] == [":project"]
    assert [c.text for c in complete("(p ?obj ?o", "(p ?obj ?o", names, COMMANDS)] == ["?obj"]
    assert complete("(member ", "(member ", names, COMMANDS) == []
    assert len(complete("(", "(", names, COMMANDS)) == len(names)


def test_session_names_for_completion(rules):
    session = Session()
    session.load(rules)
    session.load(str(ROOT / PLAN))  # loads the world of its use-world, no projection
    names = session.completion_names()
    expected = {"member": "built-in", "findall": "built-in", "not": "built-in", "true": "built-in",
                "and": "control", "cut": "control",
                "lisp-fun": "built-in", "task-goal": "trace", "holds": "trace",
                "ancestor": "clause", "parent": "clause", "fetch-two-cups": "plan",
                "entity-picked-up": "goal", "loc": "goal", "cup-1": "object", "cup-2": "object",
                "robot": "object", "arm": "key", "type": "key", "to": "key", "object": "key"}
    assert {k: names.get(k) for k in expected} == expected
    assert "an" not in names and "the" not in names  # quantifiers are not keys
    assert not any(n.startswith("%") for n in names)


def test_commands_report_bad_input():
    session = Session()
    out = io.StringIO()
    with pytest.raises(InputError, match=r"unknown command :nonsense \(commands: :help :load "
                                         r":project :tasks :hy :flaws :transform :place :quit\)"):
        find_command("nonsense")
    for text, message in [(":project", "no plan is loaded"), (":project --seed x", "is not an integer"),
                          (":tasks now", "takes no arguments"), (":load a b", "takes one file")]:
        with pytest.raises(InputError, match=message):
            run_command(session, text, out)


def test_task_table_indents_by_depth():
    t = Trace()
    t.add_task(1, None, read("()"), read("(plan p)"), read("()"))
    t.add_task(2, 1, read("()"), read("(achieve (g 1))"), read("()"))
    t.set_status(1, "created", 0.0)
    t.set_status(1, "running", 0.0)
    t.set_status(2, "created", 0.5)
    assert task_table(t, 80).splitlines()[1:] == [
        "   1 running     0.0       -  (plan p)",
        "   2 created       -       -    (achieve (g 1))"]


def test_step_answers_with_keys():
    pytest.importorskip("prompt_toolkit")
    from rpl.cli.repl.terminal import step_answers

    def run(goal_solutions, keys):
        out, pressed = io.StringIO(), iter(keys)
        step_answers(iter(goal_solutions), out, lambda: next(pressed))
        return out.getvalue()

    two = [{"?x": 1}, {"?x": 2}]
    assert run(two, ";") == "?x = 1 ;\n?x = 2.\n"
    assert run(two, "\n") == "?x = 1.\n"
    assert run(two, "x ") == "?x = 1\n% ; or space: next solution, Enter: stop (not 'x')\n?x = 1 ;\n?x = 2.\n"
    assert run([], "") == "no.\n"
    assert run([{}], "") == "true.\n"


def test_history_path_follows_xdg():
    pytest.importorskip("prompt_toolkit")
    from rpl.cli.repl.terminal import history_path

    assert history_path({"XDG_STATE_HOME": "/s", "XDG_DATA_HOME": "/d", "HOME": "/h"}) == "/s/rpl/history"
    assert history_path({"XDG_DATA_HOME": "/d", "HOME": "/h"}) == "/d/rpl/history"
    assert history_path({"XDG_STATE_HOME": "relative", "HOME": "/h"}) == "/h/.local/state/rpl/history"


def test_run_script_in_process():
    from rpl.cli.repl import evaluate_input

    session = Session()
    out, err = io.StringIO(), io.StringIO()
    code = run_script(io.StringIO("(length ?l 2)\n(nope)\n"),
                      lambda text, answers: evaluate_input(session, text, answers, out, err), out)
    assert code == 1 and out.getvalue() == "?l = (?_g1 ?_g2).\n"
    assert err.getvalue() == "error: undefined predicate nope/0 called as (nope)\n"


def test_load_completes_file_names(tmp_path):
    pytest.importorskip("prompt_toolkit")
    from prompt_toolkit.completion import CompleteEvent
    from prompt_toolkit.document import Document

    from rpl.cli.repl.terminal import SessionCompleter

    (tmp_path / "plan-a.rpl").write_text("")
    completer = SessionCompleter(lambda: {"member": "built-in"})
    text = f":load {tmp_path}/pl"
    got = list(completer.get_completions(Document(text, len(text)), CompleteEvent(completion_requested=True)))
    assert [c.text for c in got] == ["an-a.rpl"]
    got = list(completer.get_completions(Document("(mem", 4), CompleteEvent(completion_requested=True)))
    assert [(c.text, c.start_position, c.display_meta_text) for c in got] == [("member", -3, "built-in")]


def test_world_option_overrides_the_plans_world(env):
    proc = repl_pipe(env, ":tasks\n", PLAN, "--world", "examples/worlds/kitchen-l.rpl")
    assert proc.returncode == 0, proc.stderr
    assert "world kitchen-l" in proc.stderr and "(fetch-two-cups)" in proc.stdout


def test_flaws_place_and_transform_in_a_pipe(env):
    script = ":flaws\n:place cup-1 --arm left\n:transform --seeds 1\n:project\n:place nothing\n"
    proc = repl_pipe(env, script, PLAN)
    out = proc.stdout
    assert "unoptimized-locations (?task-1 = 4" in out and "repaired by: fix-unoptimized-locations" in out
    assert "merged ARPlace best P" in out
    assert "cup-1 (left arm): best base pose (pose " in out and "'**' best" in out
    assert "rule fix-unoptimized-locations: kept:" in out and "the transformed plan is now the loaded plan" in out
    runs = [line for line in out.splitlines() if line.startswith("done: ")]
    assert len(runs) == 1 and float(runs[0].split()[1]) < 30.0
    assert "no belief about an object named nothing" in proc.stderr
