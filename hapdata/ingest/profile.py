"""Topic profiles: which bag topic plays which scene role, and how frames are formed.

A profile is a TOML file (``docs/ingest-profiles.md``); the built-in ``upo`` profile, the
layout of the authors' bags, ships as ``hapdata/ingest/profiles/upo.toml``. Loading checks
every key, so a typo is an error naming the file and the key, not a silently ignored option.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, NoReturn, cast

from hapdata.errors import FileError, ProfileError
from hapdata.files import read_text
from hapdata.ingest.msgtypes import ROLE_TYPES, normalize_msgtype
from hapdata.scene import IDENTITY, Pose2D

Stamps = Literal["header", "bag"]
Sync = Literal["index", "stamp"]
DataFrame = Literal["fixed", "robot"]
GoalSource = Literal["topic", "last_robot_pose"]
RobotSource = Literal["topic", "tf"]

BUILTIN_PROFILES = ("upo",)
"""Names accepted by :func:`load_profile` besides paths to TOML files."""


@dataclass(frozen=True)
class TopicRole:
    """A scene role (people, obstacles) read from one bag topic."""

    topic: str
    """Bag topic name, exactly as recorded (``people``, ``/scan``)."""
    type: str | None = None
    """Expected message type (``pkg/msg/Type``); None accepts any type the role supports."""
    optional: bool = False
    """If true, a bag without this topic gives an episode without this role."""
    frame: DataFrame = "fixed"
    """``fixed``: data in the profile's fixed frame; ``robot``: relative to the robot's pose
    at the same frame (a laser on the robot), placed by ``mount``."""
    mount: Pose2D = IDENTITY
    """Pose of the sensor in the robot's frame (only with ``frame = "robot"``)."""


@dataclass(frozen=True)
class RobotRole:
    """Where the robot's pose comes from: a pose topic, or a TF frame pair."""

    source: RobotSource = "topic"
    """``topic`` (PoseStamped, Odometry, PoseWithCovarianceStamped) or ``tf``."""
    topic: str = "robot"
    """Pose topic, or the TF topic (``/tf``) for ``source = "tf"``."""
    type: str | None = None
    """Expected message type; None accepts any supported one."""
    child: str = ""
    """TF only: the robot's frame (``base_link``); the parent is the profile's ``frame``."""


@dataclass(frozen=True)
class GoalRole:
    """Where the goal comes from: a pose topic, or the last robot pose of the bag."""

    source: GoalSource = "topic"
    """``topic`` (a PoseStamped) or ``last_robot_pose``."""
    topic: str = "goal"
    """Goal topic (``source = "topic"``)."""
    type: str | None = None
    """Expected message type; None accepts any supported one."""


@dataclass(frozen=True)
class Profile:
    """How to read one kind of bag."""

    name: str
    """Short name, stored in each episode's ``scenario_params``."""
    robot: RobotRole
    """The robot's pose over time (the demonstrated path)."""
    goal: GoalRole = field(default_factory=GoalRole)
    """The goal of the demonstration."""
    people: TopicRole | None = None
    """People (id, position, heading); None: the bags have no people."""
    obstacles: TopicRole | None = None
    """Obstacle points; None: the bags have no obstacle sensor."""
    frame: str = "odom"
    """The bag's fixed frame: every ``fixed`` role is expressed in it (header frame ids are
    checked against it; empty ids are accepted)."""
    stamps: Stamps = "header"
    """Time of a message: its ``header`` stamp, or the ``bag`` (receive) time."""
    sync: Sync = "stamp"
    """How frames pair messages: ``index`` (the i-th message of each topic, as the authors'
    capture node does) or ``stamp`` (the latest message at or before each robot stamp)."""
    scenario_regex: str = ""
    """Regex searched in the source name; its first group (or whole match) is the scenario."""
    licence: str = ""
    """Licence of the data (``--licence`` overrides it)."""
    description: str = ""
    """One line about the data this profile fits."""

    def scenario_of(self, source_name: str) -> str:
        """The scenario id of a source name ('' when the regex is empty or does not match)."""
        if not self.scenario_regex:
            return ""
        match = re.search(self.scenario_regex, source_name)
        if match is None:
            return ""
        return match.group(1) if match.groups() else match.group(0)

    def topics(self) -> dict[str, str]:
        """Bag topic to role name, for every role read from a topic."""
        out = {self.robot.topic: "robot"}
        if self.goal.source == "topic":
            out[self.goal.topic] = "goal"
        if self.people is not None:
            out[self.people.topic] = "people"
        if self.obstacles is not None:
            out[self.obstacles.topic] = "obstacles"
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-able form (the TOML layout)."""
        def role(r: TopicRole | None) -> dict[str, Any] | None:
            if r is None:
                return None
            return {"topic": r.topic, "type": r.type, "optional": r.optional, "frame": r.frame,
                    "mount": [r.mount.x_m, r.mount.y_m, r.mount.yaw_rad]}
        return {
            "name": self.name, "description": self.description, "frame": self.frame,
            "stamps": self.stamps, "sync": self.sync, "scenario_regex": self.scenario_regex,
            "licence": self.licence,
            "robot": {"source": self.robot.source, "topic": self.robot.topic,
                      "type": self.robot.type, "child": self.robot.child},
            "goal": {"source": self.goal.source, "topic": self.goal.topic,
                     "type": self.goal.type},
            "people": role(self.people), "obstacles": role(self.obstacles),
        }


# --- loading -------------------------------------------------------------------------------

_TOP_KEYS = {"name", "description", "frame", "stamps", "sync", "scenario_regex", "licence",
             "robot", "goal", "people", "obstacles"}
_ROLE_KEYS = {"topic", "type", "optional", "frame", "mount"}
_ROBOT_KEYS = {"source", "topic", "type", "child"}
_GOAL_KEYS = {"source", "topic", "type"}


class _Checker:
    """Typed access to a TOML table that names the file and key in every error."""

    def __init__(self, origin: str, table: dict[str, Any], where: str, keys: set[str]) -> None:
        self.origin = origin
        self.table = table
        self.where = where
        if unknown := sorted(set(table) - keys):
            self.fail(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(keys))})")

    def fail(self, reason: str) -> NoReturn:
        raise ProfileError(f"{self.origin}: {self.where}{reason}")

    def string(self, key: str, default: str | None = None) -> str:
        value = self.table.get(key, default)
        if not isinstance(value, str):
            if value is None:
                self.fail(f"missing key {key!r}")
            self.fail(f"{key!r} must be a string, got {value!r}")
        return value

    def choice(self, key: str, choices: tuple[str, ...], default: str) -> str:
        value = self.string(key, default)
        if value not in choices:
            self.fail(f"{key!r} must be one of {', '.join(choices)}, got {value!r}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.table.get(key, default)
        if not isinstance(value, bool):
            self.fail(f"{key!r} must be true or false, got {value!r}")
        return value

    def msgtype(self, role: str) -> str | None:
        if "type" not in self.table:
            return None
        value = normalize_msgtype(self.string("type"))
        if value not in ROLE_TYPES[role]:
            self.fail(f"type {value!r} is not supported for {role} "
                      f"(supported: {', '.join(ROLE_TYPES[role])})")
        return value

    def table_of(self, key: str) -> dict[str, Any] | None:
        value = self.table.get(key)
        if value is None:
            return None
        if not isinstance(value, dict):
            self.fail(f"{key!r} must be a table ([{key}])")
        return value


def _topic_role(origin: str, name: str, table: dict[str, Any] | None) -> TopicRole | None:
    if table is None:
        return None
    c = _Checker(origin, table, f"[{name}] ", _ROLE_KEYS)
    mount = IDENTITY
    if "mount" in table:
        raw = table["mount"]
        if (not isinstance(raw, list) or len(raw) != 3
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in raw)):
            c.fail(f"'mount' must be [x_m, y_m, yaw_rad], got {raw!r}")
        try:
            mount = Pose2D(*(float(v) for v in raw))
        except ValueError as exc:
            c.fail(f"'mount': {exc}")
    frame = c.choice("frame", ("fixed", "robot"), "fixed")
    if frame == "fixed" and "mount" in table:
        c.fail("'mount' needs frame = \"robot\"")
    return TopicRole(topic=c.string("topic"), type=c.msgtype(name),
                     optional=c.boolean("optional", False), frame=cast(DataFrame, frame),
                     mount=mount)


def parse_profile(data: dict[str, Any], origin: str = "<profile>") -> Profile:
    """A profile from parsed TOML; ``origin`` names the file in errors."""
    top = _Checker(origin, data, "", _TOP_KEYS)
    robot_t = top.table_of("robot")
    if robot_t is None:
        top.fail("missing table [robot]")
    rc = _Checker(origin, robot_t, "[robot] ", _ROBOT_KEYS)
    source = rc.choice("source", ("topic", "tf"), "topic")
    if source == "tf":
        robot = RobotRole(source="tf", topic=rc.string("topic", "/tf"), child=rc.string("child"))
        if "type" in rc.table and rc.msgtype("robot") != "tf2_msgs/msg/TFMessage":
            rc.fail("source = \"tf\" reads tf2_msgs/msg/TFMessage")
    else:
        if "child" in rc.table:
            rc.fail("'child' needs source = \"tf\"")
        robot = RobotRole(source="topic", topic=rc.string("topic"), type=rc.msgtype("robot"))
        if robot.type == "tf2_msgs/msg/TFMessage":
            rc.fail("a TFMessage topic needs source = \"tf\" and child = \"<robot frame>\"")

    goal_t = top.table_of("goal") or {}
    gc = _Checker(origin, goal_t, "[goal] ", _GOAL_KEYS)
    gsource = gc.choice("source", ("topic", "last_robot_pose"), "topic")
    if gsource == "topic":
        goal = GoalRole(source="topic", topic=gc.string("topic", "goal"), type=gc.msgtype("goal"))
    else:
        if "topic" in goal_t or "type" in goal_t:
            gc.fail("source = \"last_robot_pose\" reads no topic")
        goal = GoalRole(source="last_robot_pose", topic="")

    scenario_regex = top.string("scenario_regex", "")
    try:
        re.compile(scenario_regex)
    except re.error as exc:
        top.fail(f"'scenario_regex' is not a valid regex: {exc}")

    profile = Profile(
        name=top.string("name"),
        robot=robot,
        goal=goal,
        people=_topic_role(origin, "people", top.table_of("people")),
        obstacles=_topic_role(origin, "obstacles", top.table_of("obstacles")),
        frame=top.string("frame", "odom"),
        stamps=cast(Stamps, top.choice("stamps", ("header", "bag"), "header")),
        sync=cast(Sync, top.choice("sync", ("index", "stamp"), "stamp")),
        scenario_regex=scenario_regex,
        licence=top.string("licence", ""),
        description=top.string("description", ""),
    )
    topics = [robot.topic, goal.topic if goal.source == "topic" else None,
              profile.people.topic if profile.people else None,
              profile.obstacles.topic if profile.obstacles else None]
    named = [t for t in topics if t is not None]
    if len(set(named)) != len(named):
        top.fail(f"one topic serves two roles: {named}")
    return profile


def load_profile(spec: str | Path) -> Profile:
    """A built-in profile by name (``upo``) or a profile TOML file by path."""
    if isinstance(spec, str) and spec in BUILTIN_PROFILES:
        res = resources.files("hapdata.ingest").joinpath("profiles", f"{spec}.toml")
        return parse_profile(tomllib.loads(res.read_text(encoding="utf-8")), f"<builtin {spec}>")
    path = Path(spec)
    try:
        text = read_text(path, what="the profile")
    except FileError as exc:
        names = ", ".join(BUILTIN_PROFILES)
        raise ProfileError(f"{exc}; built-in profiles: {names}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProfileError(f"{path}: not valid TOML: {exc}") from exc
    return parse_profile(data, str(path))
