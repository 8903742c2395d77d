"""Rule files: `rpl check` validates flaws and rules; the shipped library loads."""

from __future__ import annotations

import pytest

from rpl.cli import main
from rules.loading import load_rules
from rules.ruleset import replaced_task_var
from rpl.sexp import Var, read

RULE = """(def-flaw f (task-goal ?t (achieve ?g)))
(def-tr-rule r :flaw f
  :input-schema ((and (task-goal ?loc (at-location (?l) . ?code)) (sub-task ?loc ?t)))
  :output-plan ((at-location (?l) . ?code)))
"""


def check(tmp_path, capsys, text):
    path = tmp_path / "rules.rpl"
    path.write_text(text)
    code = main(["check", str(path)])
    out, err = capsys.readouterr()
    return code, out, err, str(path)


def test_the_shipped_library_loads_and_checks():
    rules = load_rules()
    assert {f.name for f in rules.flaws} == {"unoptimized-locations", "unachieved-goal-location", "failed-grasp",
                                             "failed-put-down"}
    assert {r.name.name for r in rules.rules} == {"fix-unoptimized-locations", "perceive-again-and-retry-grasp",
                                                  "put-down-elsewhere"}
    assert [r.flaw.name for r in rules.rules_for(rules.rules[0].flaw)] == [rules.rules[0].flaw.name]


def test_a_good_rule_file_checks(tmp_path, capsys):
    code, out, _, path = check(tmp_path, capsys, RULE)
    assert code == 0 and out == f"{path}: ok (1 flaw, 1 rule)\n"


@pytest.mark.parametrize("text, where, message", [
    (RULE.replace(":flaw f", ":flaw g"), (2, 25), "no flaw named g"),
    (RULE.replace(":output-plan ((at-location (?l) . ?code))", ":output-plan ((at-location (?l) . ?code) (seq))"),
     (4, 16), "the input schema has 1 conjunctions and the output plan 2 forms"),
    (RULE.replace("(at-location (?l) . ?code)))\n", "(at-location (?nowhere) . ?code)))\n"), (4, 31),
     "nothing binds ?nowhere"),
    (RULE.replace("(task-goal ?loc (at-location (?l) . ?code))", "(task-code ?loc ?code)"), (3, 19),
     "names no task to replace"),
    (RULE.replace(":output-plan ((at-location (?l) . ?code))", ":output-plan ((perceive ?l))"), (4, 16),
     "replaces an at-location task, so it is an (at-location ...) form"),
    (RULE.replace(":flaw f", ":flaw f :colour red"), (2, 25), "expected one of :flaw"),
    ("(def-flaw f)", (1, 1), "a flaw is (def-flaw NAME QUERY)"),
    ("(def-flaw f (1 2))", (1, 13), "does not start with a predicate name"),
])
def test_malformed_rules_are_errors_at_their_place(tmp_path, capsys, text, where, message):
    code, _, err, path = check(tmp_path, capsys, text)
    assert code == 2 and message in err, err
    line, column = where
    assert err.startswith(f"{path}:{line}:"), err


def test_output_code_may_bind_its_own_variables(tmp_path, capsys):
    text = RULE.replace("(at-location (?l) . ?code)))\n",
                        "(at-location (?l) (with-failure-handling ((grasp-failed ?e (retry))) . ?code))))\n")
    assert check(tmp_path, capsys, text)[0] == 0


def test_a_transformation_binds_what_it_names(tmp_path, capsys):
    text = RULE.replace(":output-plan ((at-location (?l) . ?code))",
                        ":transformation (dict :?place ?l) :output-plan ((at-location (?place) . ?code))")
    assert check(tmp_path, capsys, text)[0] == 0


def test_the_replaced_task_is_the_first_task_goal():
    assert replaced_task_var(read("(and (sub-task ?a ?b) (task-goal ?c (at-location . ?_)))")) is Var("c")
    assert replaced_task_var(read("(task-goal ?t (perform ?a))")) is Var("t")
    assert replaced_task_var(read("(sub-task ?a ?b)")) is None
