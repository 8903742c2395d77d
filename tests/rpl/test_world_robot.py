"""A robot defined in a world file: the world runs with it, `rpl learn --robot FILE` learns its
models, and a run with such a model takes it; bad definitions are one-line errors."""

import json
from pathlib import Path

import pytest

from projection.robots import ROBOTS_DIR
from projection.worldfile import load_world
from rpl.cli import main
from rpl.sexp import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ONE_PANDA = (Path(ROBOTS_DIR) / "one-panda.rpl").read_text()
WORLD = (EXAMPLES / "worlds" / "two-cups.rpl").read_text()


def _world(tmp_path: Path, robot_name: str = "my-bot", model: str = "my-bot", radius: str = "0.32") -> Path:
    robot = ONE_PANDA.replace("(def-robot one-panda", f"(def-robot {robot_name}").replace(
        ":radius 0.3", f":radius {radius}")
    world = WORLD.replace("(robot :x -1.8", f"(robot :model {model} :x -1.8")
    f = tmp_path / "world.rpl"
    f.write_text(robot + "\n" + world)
    return f


def test_a_world_runs_the_robot_it_defines(tmp_path, capsys):
    spec = load_world(_world(tmp_path))
    assert spec.robot.model == "my-bot" and spec.robot_description.name == "my-bot"
    assert spec.robot_radius == 0.32 and spec.robot_description.arm_names == ("right",)
    code = main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--world", str(_world(tmp_path)),
                 "--strategy", "fixed", "--seed", "0", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["success"], report


def test_a_world_robot_needs_a_model_learned_for_it(tmp_path, capsys):
    assert main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--world", str(_world(tmp_path))]) == 2
    assert "the ARPlace model was learned for robot two-panda, the world's robot is my-bot" in \
        capsys.readouterr().err


@pytest.mark.parametrize("robot_name, model, message", [
    ("one-panda", "one-panda", "def-robot one-panda: a shipped robot has this name; give yours another"),
    ("my-bot", "her-bot", "robot: :model her-bot is neither a shipped robot nor one this file defines or uses"),
])
def test_bad_world_robots_are_one_line_errors(tmp_path, robot_name, model, message):
    with pytest.raises(InputError) as e:
        load_world(_world(tmp_path, robot_name, model))
    assert message in str(e.value) and "\n" not in str(e.value) and str(e.value).startswith(str(tmp_path))


def test_a_bad_clause_of_a_world_robot_names_its_line(tmp_path, capsys):
    f = _world(tmp_path)
    f.write_text(f.read_text().replace(":chain (panda_link0 panda_link7)", ":chain (panda_link0 nowhere)"))
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr()
    lines = (err.out + err.err).strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{f}:10:22: arm right :chain: unknown link nowhere")


def test_rpl_learn_takes_a_robot_file(tmp_path, capsys, tiny_learn):
    from arplace.online.modelfile import load_model

    world = _world(tmp_path)
    code, report, out = tiny_learn(str(world), tmp_path, "my")
    assert code == 0 and list(report["report"]) == ["right"]
    model = load_model(out)
    assert model.conditions.robot == "my-bot" and list(model.arms) == ["right"]
    assert main(["project", str(EXAMPLES / "pick-and-place.rpl"), "--world", str(world),
                 "--model", str(out), "--json"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["world"] == "two-cups"
    from arplace.acquisition.acquire import load_dataset

    assert load_dataset(tmp_path / "my.sqlite", "right").arm == "right"
    assert main(["learn", "--robot", str(tmp_path / "none.rpl"), "-o", str(tmp_path / "x.npz")]) == 2
    assert "neither a shipped robot (one-panda, two-panda) nor a robot file" in capsys.readouterr().err


def test_a_world_uses_a_robot_from_its_own_file(tmp_path, capsys):
    robot = ONE_PANDA.replace("(def-robot one-panda", "(def-robot my-bot")
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "my-bot.rpl").write_text(robot)
    world = tmp_path / "world.rpl"
    world.write_text('(use-robot "robots/my-bot.rpl")\n' + WORLD.replace("(robot :x -1.8", "(robot :model my-bot :x -1.8"))
    spec = load_world(world)
    assert spec.robot_description.name == "my-bot" and spec.robot_description.arm_names == ("right",)
    assert main(["check", str(world)]) == 0
    assert "1 robot reference, 1 world" in capsys.readouterr().out
    # A robot file that is not there: one line at the form.
    world.write_text(world.read_text().replace("robots/my-bot.rpl", "robots/none.rpl"))
    with pytest.raises(InputError) as e:
        load_world(world)
    assert str(e.value).startswith(f"{world}:1:12: robot file robots/none.rpl not found")
    assert main(["check", str(world)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [str(e.value)]
    world.write_text('(use-robot robots)\n' + WORLD)
    with pytest.raises(InputError, match="use-robot takes the path of a robot file"):
        load_world(world)


def test_rpl_check_finds_what_loading_the_world_would_refuse(tmp_path, capsys):
    f = _world(tmp_path)
    f.write_text(f.read_text() + "\n" + ONE_PANDA.replace("(def-robot one-panda", "(def-robot my-bot"))
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith("robot my-bot is defined twice")
    f = _world(tmp_path, "one-panda", "one-panda")
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{f}:5:12: def-robot one-panda: a shipped robot has this name; give yours another"]


def test_rpl_learn_takes_the_robot_a_world_uses_and_refuses_a_file_without_one(tmp_path, capsys):
    from rpl.cli.arguments import described_robot

    (tmp_path / "my-bot.rpl").write_text(ONE_PANDA.replace("(def-robot one-panda", "(def-robot my-bot"))
    world = tmp_path / "world.rpl"
    world.write_text('(use-robot "my-bot.rpl")\n' + WORLD.replace("(robot :x -1.8", "(robot :model my-bot :x -1.8"))
    name, robot = described_robot(str(world))
    assert name == "my-bot" and robot.arm_names == ("right",)
    assert described_robot("one-panda") == ("one-panda", None)
    bare = EXAMPLES / "worlds" / "two-cups.rpl"
    assert main(["learn", "--robot", str(bare), "-o", str(tmp_path / "x.npz")]) == 2
    assert f"{bare}: expected one robot (a def-robot or a use-robot), found 0" in capsys.readouterr().err
    shipped = tmp_path / "shipped.rpl"
    shipped.write_text(ONE_PANDA)
    assert main(["learn", "--robot", str(shipped), "-o", str(tmp_path / "x.npz")]) == 2
    assert "def-robot one-panda: a shipped robot has this name" in capsys.readouterr().err


def test_the_look_arplace_weighs_is_taken_from_the_robots_camera(tmp_path):
    from rpl.arplace_locations import perception_of

    world = tmp_path / "world.rpl"
    low = ONE_PANDA.replace("(def-robot one-panda", "(def-robot low-bot").replace(
        ":camera (:position (0.0 0.0 1.4)", ":camera (:link (right panda_link0) :position (-0.12 0.2 0.7)")
    world.write_text(low + "\n" + WORLD.replace("(robot :x -1.8", "(robot :model low-bot :x -1.8"))
    spec = load_world(world)
    assert spec.robot_description.camera.link == ("right", "panda_link0")
    assert perception_of(spec).eye_height == pytest.approx(1.2, abs=1e-6)
    assert perception_of(load_world(EXAMPLES / "worlds" / "two-cups.rpl")).eye_height == 1.4
