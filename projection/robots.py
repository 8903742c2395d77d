"""Robot descriptions: a mobile manipulator as data (base, arms, grippers, camera).

A `Robot` is what a `(def-robot ...)` form says (`projection.robotfile` reads it; the syntax is
in docs/robots.md): a holonomic round base, arms that are joint chains of URDF bodies mounted on
it, parallel-jaw grippers given by their joints, and a pan-tilt camera. Links and joints are
named as in the URDF; `resolve_arm` turns the names into pybullet indices from a loaded body's
joint table, and `check_robot` does so in a DIRECT client to validate a description. Shipped
descriptions live in `projection/data/robots/NAME.rpl`.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

ROBOTS_DIR = os.path.join(os.path.dirname(__file__), "data", "robots")
"""The shipped robot descriptions, one `NAME.rpl` each."""

DEFAULT_ROBOT = "two-panda"
"""The robot a world without `(robot :model NAME)` has."""

PYBULLET_DATA = "pybullet-data"
"""The URDF source naming a file in pybullet's data directory: `(pybullet-data "PATH")`."""


class RobotError(ValueError):
    """A description that does not fit its URDF: the message and the clause it is about
    (`arm left :chain`, `arm left :gripper`, ...)."""

    def __init__(self, message: str, clause: str):
        super().__init__(message)
        self.clause = clause


@dataclass(frozen=True)
class Base:
    """The holonomic round base: a cylinder from the floor to `height` (m)."""

    drive: str = "holonomic"
    height: float = 0.5


@dataclass(frozen=True)
class Gripper:
    """A parallel-jaw gripper: its finger joints, their open position and the fingers' friction."""

    joints: tuple[str, ...]
    open: float
    friction: float = 1.0


@dataclass(frozen=True)
class Arm:
    """One arm: a URDF body mounted on the base, its joint chain, gripper and tool frame.

    `urdf` is the resolved file path; `mount` the position (base frame, m) of the URDF's root
    link, facing forward; `chain` the (base link, tip link) whose movable joints the arm moves;
    `idle` its tucked configuration; `carry` the tool position (base frame) it holds objects at
    while driving; `ready` the configuration its inverse kinematics starts from, turned towards
    the target (empty: `idle`).
    """

    name: str
    urdf: str
    mount: tuple[float, float, float]
    chain: tuple[str, str]
    gripper: Gripper
    tool_frame: str
    idle: tuple[float, ...]
    carry: tuple[float, float, float]
    ready: tuple[float, ...] = ()

    @property
    def ready_pose(self) -> tuple[float, ...]:
        """The configuration inverse kinematics starts from: `ready`, else `idle`."""
        return self.ready or self.idle


@dataclass(frozen=True)
class Camera:
    """The pan-tilt head camera: its position in the base frame (m), field of view (H, V) in
    degrees, pan and tilt ranges (rad) and joint speed (rad/s). With `link` (an arm's name and
    one of its URDF's links) the head sits on that link, `position` its offset in the link's
    frame, and moves with the arm."""

    position: tuple[float, float, float]
    fov: tuple[float, float]
    pan: tuple[float, float] = (-2.9, 2.9)
    tilt: tuple[float, float] = (-1.2, 0.8)
    speed: float = 2.0
    link: tuple[str, str] | None = None


@dataclass(frozen=True)
class Robot:
    """A mobile manipulator: name, base, arms (in their written order), camera, footprint radius."""

    name: str
    base: Base
    arms: tuple[Arm, ...]
    camera: Camera
    radius: float

    @property
    def arm_names(self) -> tuple[str, ...]:
        """The arms' names in their written order."""
        return tuple(a.name for a in self.arms)

    @property
    def arms_by_side(self) -> tuple[str, ...]:
        """The arms' names, the rightmost mount (lowest y in the base frame) first: the order
        a pick-up that names no arm takes a free one in."""
        return tuple(a.name for a in sorted(self.arms, key=lambda a: a.mount[1]))

    def arm(self, name: str) -> Arm:
        """The arm called `name`."""
        for a in self.arms:
            if a.name == name:
                return a
        raise ValueError(f"robot {self.name} has no arm {name!r} (arms: {', '.join(self.arm_names)})")

    def summary(self) -> dict:
        """The description as JSON-ready data (`rpl robots --json`)."""
        return {"name": self.name, "arms": [a.name for a in self.arms],
                "base": {"drive": self.base.drive, "height": self.base.height, "radius": self.radius},
                "chains": {a.name: {"urdf": os.path.basename(a.urdf), "chain": list(a.chain),
                                    "joints": len(a.idle), "gripper": list(a.gripper.joints),
                                    "tool_frame": a.tool_frame} for a in self.arms},
                "camera": {"position": list(self.camera.position), "fov": list(self.camera.fov),
                           **({"link": list(self.camera.link)} if self.camera.link else {})}}

    def data(self) -> dict:
        """The whole description as plain data (`robot_from_data` reads it back)."""
        return dataclasses.asdict(self)


def robot_from_data(data: dict) -> Robot:
    """The Robot of `Robot.data()` (read back from JSON: lists where it had tuples)."""
    def tup(v):
        return tuple(tup(x) for x in v) if isinstance(v, list) else v

    arms = tuple(Arm(**{**{k: tup(v) for k, v in a.items()}, "gripper": Gripper(
        **{k: tup(v) for k, v in a["gripper"].items()})}) for a in data["arms"])
    return Robot(data["name"], Base(**data["base"]), arms,
                 Camera(**{k: tup(v) for k, v in data["camera"].items()}), data["radius"])


def shipped_names() -> tuple[str, ...]:
    """The names of the shipped robot descriptions, sorted."""
    return tuple(sorted(f[:-4] for f in os.listdir(ROBOTS_DIR) if f.endswith(".rpl")))


def pybullet_data_path(relative: str) -> str:
    """The path of a file in pybullet's data directory."""
    import pybullet_data  # small pure-data package, no physics import

    return os.path.join(pybullet_data.getDataPath(), relative)


@dataclass(frozen=True)
class JointInfo:
    """What `resolve_arm` needs of one pybullet joint: its name, whether it moves, its child
    link's name, its parent link's index, its upper limit and whether it turns (not slides)."""

    name: str
    movable: bool
    link: str
    parent: int
    upper: float
    revolute: bool = True


@dataclass(frozen=True)
class ArmIndices:
    """An arm's names resolved to pybullet indices of its body: the chain's movable joints, the
    chain's links (-1 the root), the finger joints and the tool frame's link."""

    joints: tuple[int, ...]
    links: tuple[int, ...]
    fingers: tuple[int, ...]
    tool: int


def joint_infos(p, client: int, body: int) -> list[JointInfo]:
    """The JointInfo of every joint of a loaded body (pybullet module `p`, one query per joint)."""
    infos = [p.getJointInfo(body, j, physicsClientId=client)
             for j in range(p.getNumJoints(body, physicsClientId=client))]
    return [joint_info(i) for i in infos]


def joint_info(info: tuple) -> JointInfo:
    """The JointInfo of one `getJointInfo` answer."""
    return JointInfo(info[1].decode(), info[2] != 4, info[12].decode(), info[16], info[9], info[2] == 0)


def resolve_arm(arm: Arm, root: str, joints: list[JointInfo]) -> ArmIndices:
    """The indices of an arm's chain, gripper and tool frame in a body whose root link is
    `root` and whose joints are `joints`; RobotError names the clause that does not fit."""
    links = {root: -1, **{j.link: i for i, j in enumerate(joints)}}
    known = ", ".join(links)
    base, tip = arm.chain
    for link in (base, tip):
        if link not in links:
            raise RobotError(f"arm {arm.name} :chain: unknown link {link} in {os.path.basename(arm.urdf)} "
                             f"(links: {known})", f"arm {arm.name} :chain")
    path = [links[tip]]
    while path[-1] != links[base] and path[-1] != -1:
        path.append(joints[path[-1]].parent)
    if path[-1] != links[base]:
        raise RobotError(f"arm {arm.name} :chain: {tip} is not below {base}: the chain is not connected",
                         f"arm {arm.name} :chain")
    chain = tuple(reversed(path))
    movable = tuple(i for i in chain[1:] if joints[i].movable)
    bad = next((joints[i] for i in movable if not joints[i].revolute), None)
    if bad is not None:
        raise RobotError(f"arm {arm.name} :chain: joint {bad.name} is not revolute (an arm's "
                         "chain moves revolute joints only)", f"arm {arm.name} :chain")
    if arm.tool_frame not in links:
        raise RobotError(f"arm {arm.name} :tool-frame: unknown link {arm.tool_frame} "
                         f"(links: {known})", f"arm {arm.name} :tool-frame")
    below = [links[arm.tool_frame]]
    while below[-1] not in (links[tip], -1) and not joints[below[-1]].movable:
        below.append(joints[below[-1]].parent)
    if below[-1] != links[tip]:
        raise RobotError(f"arm {arm.name} :tool-frame: {arm.tool_frame} is not fixed below the "
                         f"chain's tip {tip}", f"arm {arm.name} :tool-frame")
    for key, values in (("idle", arm.idle), ("ready", arm.ready)):
        if values and len(values) != len(movable):
            raise RobotError(f"arm {arm.name} :{key} has {len(values)} values for the chain's "
                             f"{len(movable)} joints", f"arm {arm.name} :{key}")
    names = {j.name: i for i, j in enumerate(joints)}
    fingers = []
    for name in arm.gripper.joints:
        if name not in names or not joints[names[name]].movable:
            raise RobotError(f"arm {arm.name} :gripper: no movable joint {name} in "
                             f"{os.path.basename(arm.urdf)} (joints: "
                             f"{', '.join(j.name for j in joints if j.movable)})", f"arm {arm.name} :gripper")
        if arm.gripper.open > joints[names[name]].upper:
            raise RobotError(f"arm {arm.name} :gripper: :open {arm.gripper.open:g} is past joint "
                             f"{name}'s limit {joints[names[name]].upper:g}", f"arm {arm.name} :gripper")
        fingers.append(names[name])
    return ArmIndices(movable, chain, tuple(fingers), links[arm.tool_frame])


def check_robot(robot: Robot) -> dict[str, ArmIndices]:
    """Each arm's indices, resolved against its URDF in a DIRECT pybullet client; RobotError
    names the first clause that does not fit."""
    from projection.bullet import connect_direct, pybullet as p, silenced

    client = connect_direct()
    try:
        resolved = {}
        for arm in robot.arms:
            if not os.path.isfile(arm.urdf):
                raise RobotError(f"arm {arm.name} :urdf: no file {arm.urdf}", f"arm {arm.name} :urdf")
            try:
                with silenced():
                    body = p.loadURDF(arm.urdf, useFixedBase=True, flags=p.URDF_IGNORE_VISUAL_SHAPES,
                                      physicsClientId=client)
            except p.error as e:
                raise RobotError(f"arm {arm.name} :urdf: pybullet cannot load {arm.urdf} ({e})",
                                 f"arm {arm.name} :urdf") from None
            root = p.getBodyInfo(body, physicsClientId=client)[0].decode()
            joints = joint_infos(p, client, body)
            resolved[arm.name] = resolve_arm(arm, root, joints)
            if robot.camera.link is not None and robot.camera.link[0] == arm.name:
                camera_link_index(robot.camera, root, joints)
        if robot.camera.link is not None and robot.camera.link[0] not in resolved:
            raise RobotError(f"camera :link: no arm {robot.camera.link[0]} (arms: "
                             f"{', '.join(robot.arm_names)})", "camera")
        return resolved
    finally:
        p.disconnect(client)


def camera_link_index(camera: Camera, root: str, joints: list[JointInfo]) -> int:
    """The index of the link a camera sits on in its arm's body (-1 the root); RobotError if the
    arm's URDF has no such link."""
    arm, link = camera.link  # type: ignore[misc]
    links = {root: -1, **{j.link: i for i, j in enumerate(joints)}}
    if link not in links:
        raise RobotError(f"camera :link: unknown link {link} of arm {arm} (links: {', '.join(links)})",
                         "camera")
    return links[link]
