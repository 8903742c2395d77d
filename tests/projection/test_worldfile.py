"""World files: parsing, overrides and clear errors."""

from pathlib import Path

import pytest

from projection.worldfile import check_files, load_world, used_world
from rpl.sexp import InputError, read_all, read_file

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
WORLD = EXAMPLES / "worlds" / "two-cups.rpl"


def test_example_world_loads():
    spec = load_world(WORLD)
    assert spec.name == "two-cups"
    assert [t.name for t in spec.tables] == ["table-1", "table-2"]
    assert [o.name for o in spec.objects] == ["cup-1", "cup-2"]
    assert all(o.table == "table-1" and o.type == "cup" for o in spec.objects)


def test_overrides_change_the_world():
    spec = load_world(WORLD, ["cup-2.y=-0.1", "robot.yaw=0.5", "noise.pos-std=0", "table-1.height=0.8"])
    assert spec.object("cup-2").y == -0.1 and spec.robot.yaw == 0.5
    assert spec.noise.pos_std == 0.0 and spec.tables[0].height == 0.8


@pytest.mark.parametrize("override, message", [
    ("cup-9.y=1", "no table, wall or object named cup-9 (known: table-1, table-2, cup-1, cup-2, robot, noise)"),
    ("cup-2.colour=1", "unknown key :colour for object cup-2"),
    ("cup-2.y=abc", ":y must be a finite number, not abc"),
    ("robot.x=1e999", ":x must be a finite number, not 1e999"),
    ("cup-2", "expected NAME.KEY=VALUE"),
    ("cup-2.y=(1", "bad value"),
])
def test_bad_overrides(override, message):
    with pytest.raises(InputError, match="--set " + override.replace("(", r"\(") + ": ") as e:
        load_world(WORLD, [override])
    assert message in str(e.value)


@pytest.mark.parametrize("override, line, message", [
    ("cup-2.x=3", 11, "object cup-2 at (3.000, -0.200) is not fully on table table-1"),
    ("robot.x=1.0", 12, "robot at (1.000, -0.900) is inside table table-1"),
    ("cup-2.y=0.19", 10, "objects cup-1 and cup-2 overlap"),
])
def test_impossible_poses_point_at_their_clause(override, line, message):
    with pytest.raises(InputError) as e:
        load_world(WORLD, [override])
    assert e.value.span.line == line and message in e.value.message


@pytest.mark.parametrize("text, column, message", [
    ("(def-world w (table t :x 0 :y 0) (lamp l))", 34, "expected a world clause"),
    ("(def-world w (table t :x 0 :y 0 :size (1 2 3)))", 39, ":size must be a list of 2 finite numbers"),
    ("(def-world w (table t :x 0 :y 0 :colour red))", 33, "unknown key :colour"),
    ("(def-world w (table t :x 0 :y))", 28, "every :key needs a value"),
    ("(def-world w (table t :y 0))", 14, "table t needs :x"),
    ("(def-world w (robot :x 0 :y -2))", 1, "has no table"),
    ("(def-world (w))", 12, "def-world needs a name"),
    ("(def-world w (table t :x 0 :y 0) (object c :on u :x 0 :y 0))", 34, "unknown table 'u'"),
    ("(def-world w (table t :x 0 :y 0) (table t :x 5 :y 0))", 34, "t is already defined"),
    ("(def-world w (table t :shape l :x 0 :y 0 :size (1 1)))", 14, "L-shaped table takes"),
    ('(use-world 42)', 1, "use-world takes the path"),
    ('(use-world "nowhere.rpl")', 12, "world file nowhere.rpl not found"),
])
def test_world_errors(text, column, message):
    [error] = check_files([read_all(text, "w.rpl")])
    assert (error.span.file, error.span.line, error.span.column) == ("w.rpl", 1, column)
    assert message in error.message


def test_l_shaped_table():
    text = "(def-world w (table c :shape l :x 0 :y 0 :length-x 2 :length-y 1.6 :depth 0.7) (robot :x -1 :y -1))"
    assert check_files([read_all(text, "w.rpl")]) == []


def test_plan_names_its_world():
    path = used_world(read_file(EXAMPLES / "two-cups.rpl"))
    assert path is not None and Path(path).resolve() == WORLD.resolve()


WALLED = """(def-world walled
  (table table-1 :x 1.1 :y 0.0 :size (1.0 2.4) :height 0.75)
  (wall middle :from (-0.5 -0.2) :to (-0.5 2.0) :thickness 0.15)
  (object cup-1 :type cup :on table-1 :x 0.75 :y 0.2 :yaw 1.0708)
  (robot :x -1.8 :y 1.0 :yaw 0.0))"""


def test_walls_are_obstacles():
    forms = read_all(WALLED, "w.rpl")
    assert check_files([forms]) == []
    from projection.worldfile import world_from_form

    spec = world_from_form(forms[0])
    [wall] = spec.walls
    assert (wall.x0, wall.y0, wall.x1, wall.y1, wall.thickness) == (-0.5, -0.2, -0.5, 2.0, 0.15)
    assert [o.name for o in spec.obstacles()] == ["table-1", "middle"]
    assert spec.obstacles()[1].distance(-0.5, 1.0) < 0


def test_robot_inside_a_wall_is_an_error():
    from projection.worldfile import world_from_form

    with pytest.raises(InputError) as e:
        world_from_form(read_all(WALLED, "w.rpl")[0], ["robot.x=-0.55"])
    assert "robot at (-0.550, 1.000) is inside wall middle" in e.value.message
    assert e.value.span.line == 5
    [error] = check_files([read_all("(def-world w (table t :x 0 :y 0) (wall v :from (1 1)))", "w.rpl")])
    assert "wall v needs :to" in error.message


@pytest.mark.parametrize("override, line, message", [
    ("table-2.size=(1e-9 1e-9)", 9, "table table-2 size 1e-09 x 1e-09 m is outside 0.1-100 m per side"),
    ("table-2.x=1.1", 9, "tables table-1 and table-2 overlap"),
    ("table-2.x=0.5", 9, "tables table-1 and table-2 overlap"),
    ("noise.pos-std=1e160", 7, "noise :pos-std 1e+160 is outside 0-0.5 m"),
    ("noise.loc-std=(0.01 0.01 7)", 7, "noise :loc-std 7 is outside 0-3.142 rad"),
    ("noise.max-range=0", 7, "noise :max-range 0 is outside 0-100 m (and must be positive)"),
    ("cup-1.x=1e300", 10, "object cup-1 x = 1e+300 m is outside ±1000 m (world coordinates are bounded)"),
    ("robot.y=-2000", 12, "robot y = -2000 m is outside ±1000 m"),
    ("table-1.x=999.8", 8, "table table-1 reaches 1000.3 m outside ±1000 m"),
    ("robot.yaw=1e200", 12, "robot yaw 1e+200 rad is outside ±100 rad"),
])
def test_out_of_bounds_values_are_errors_at_their_clause(override, line, message):
    with pytest.raises(InputError) as e:
        load_world(WORLD, [override])
    assert e.value.span.line == line and message in e.value.message
    assert len(e.value.message) < 200                    # no 300-digit numbers


def test_identical_tables_are_an_error_at_the_second():
    text = "(def-world w (table a :x 0 :y 0) (table b :x 0 :y 0) (robot :x -3 :y 0))"
    [error] = check_files([read_all(text, "w.rpl")])
    assert error.span.column == 34 and "tables a and b overlap" in error.message


def test_tables_may_touch():
    text = "(def-world w (table a :x 0 :y 0 :size (1 1)) (table b :x 1 :y 0 :size (1 1)) (robot :x -3 :y 0))"
    assert check_files([read_all(text, "w.rpl")]) == []


def test_a_world_names_its_robot(tmp_path):
    f = tmp_path / "w.rpl"
    f.write_text(WORLD.read_text().replace("(robot ", "(robot :model two-panda ", 1))
    assert load_world(f).robot.model == "two-panda"
    assert load_world(WORLD).robot.model == "two-panda"
    assert load_world(WORLD, ["robot.model=two-panda"]).robot.model == "two-panda"


def test_an_unknown_robot_model_lists_the_known_ones(tmp_path):
    f = tmp_path / "w.rpl"
    f.write_text(WORLD.read_text().replace("(robot ", "(robot :model stretch ", 1))
    with pytest.raises(InputError) as e:
        load_world(f)
    line = next(i for i, t in enumerate(f.read_text().splitlines(), 1) if ":model" in t)
    assert str(e.value).startswith(f"{f}:{line}:")
    assert str(e.value).endswith("robot: :model stretch is neither a shipped robot nor one this file "
                                 "defines or uses (known: one-panda, two-panda)")
    with pytest.raises(InputError, match=r"--set robot.model=stretch: .*\(known: one-panda, two-panda\)"):
        load_world(WORLD, ["robot.model=stretch"])
