"""One episode into a Rerun recording: :func:`log_episode`.

In the scene frame, in metres: the input grid (class colours) as a grid map; over it, as
lines and points that cover only where they are, the first-frame scene as the network sees
it (each person a 0.3 m disc with its front triangle, the goal's 0.2 m disc and heading,
the start pose, the obstacle points), the demonstrated path (or, for a grid pair without
one, the label's path cells), the episode's name above the window, and the time series of
frames (the robot frame moving, people and laser points per frame, distances to the goal
and to the closest person, speed). Names and ids are kept as labels but not drawn (select
a marker to read its label), so no text covers a marker. In pixels: the input and label
grids as class-id images under the annotation context.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import rerun as rr

from hapdata.episode import Episode
from hapdata.grid import GridSpec, RasterStyle
from hapdata.inspect import entities as ent
from hapdata.inspect.chart import Series, draw_chart, png, stacked, text_strip
from hapdata.inspect.compat import segmentation_image
from hapdata.inspect.context import log_context
from hapdata.inspect.geometry import (
    Z_MARKS,
    Z_ROBOT,
    circles,
    front_triangles,
    grid_map,
    headings,
    inside_window,
    picture,
    planar_quaternions,
    pose_arrays,
    xyz,
)
from hapdata.inspect.palette import CLASS_ID, COLOR, class_ids, class_rgba, label_overlay
from hapdata.inspect.placement import Logged, Placement, Sender
from hapdata.scene import Frame, People, Pose2D, Scene

FloatArray = npt.NDArray[np.float64]

CENTRE_RADIUS_M = 0.04
"""Radius of the dot at a person's, the goal's or the robot's centre."""
OUTLINE_RADIUS_UI = -1.0
"""Half the width of the disc and triangle outlines: 1 UI point (negative: screen units),
thin at any zoom, so the raster's filled disc under it stays visible."""
OBSTACLE_RADIUS_M = 0.025
"""Radius of an obstacle point (half a cell)."""
PATH_RADIUS_UI = -4.0
"""Half the width of the demonstrated path: 4 UI points, wider than any plan drawn over it,
so a plan that follows it leaves its white edges visible."""
ROBOT_ARROW_M = 0.4
GOAL_ARROW_M = 0.4
ROBOT_RADIUS_M = 0.20
"""Radius of the robot's footprint: the planners' default ``robot_radius_m`` (what they
keep clear of obstacles)."""
ROBOT_HEADING_M = 0.45
"""Length of the robot's heading line, from its centre (past the footprint)."""
ROBOT_LINE_UI = -1.5
"""Half the width of the robot's footprint and heading: 1.5 UI points (3 wide), wider than
every plan, so it reads over them."""
SPEED_WINDOW_S = 1.0
"""The robot's speed is the path length over this window of distinct stamps, divided by
the time it spans: the authors' bags repeat a stamp on up to 40 % of their frames (and
repeat positions), so frame-to-frame differences are mostly 0/0 or spikes."""
TITLE_GAP_M = 0.1
"""Gap between the window's top edge and the episode's name drawn above it, metres."""
TITLE_PIXELS = (400, 22)
"""Width and height of the name's picture, pixels (drawn the window's width)."""
TITLE_HEIGHT_M = 10.0 * TITLE_PIXELS[1] / TITLE_PIXELS[0]
"""Height of the name's picture over a 10 m window, metres."""


INPUT_DRAW_ORDER = 10.0
"""Draw order of the input grid in the pixel view (the label's is one more: on top)."""

Indexes = list[rr.TimeColumn] | None
"""Where a row goes: time columns, or None for static data."""


def _outlines(send: Sender, entity: str, indexes: Indexes, people: People,
              style: RasterStyle) -> None:
    """Each person as the raster draws them: the disc's outline and the front triangle."""
    discs = circles(people.xy_m, style.person_radius_m)
    fronts = front_triangles(people.xy_m, people.yaw_rad, base_m=style.front_base_m,
                             apex_m=style.front_apex_m, z=Z_MARKS + 0.005)
    n = len(discs)
    send.put(entity, indexes, rr.LineStrips3D(
        [*discs, *fronts], radii=OUTLINE_RADIUS_UI,
        class_ids=[CLASS_ID["person"]] * n + [CLASS_ID["person_front"]] * n,
        show_labels=False))
    send.put(entity, indexes, rr.Points3D(
        xyz(people.xy_m), radii=CENTRE_RADIUS_M, class_ids=CLASS_ID["person"],
        labels=[f"person {i}" for i in people.ids.tolist()], show_labels=False))


def _pose_marker(send: Sender, entity: str, indexes: Indexes, *, pose: Pose2D,
                 name: str, label: str, arrow_m: float, radius_m: float = 0.0) -> None:
    origin = xyz([[pose.x_m, pose.y_m]])
    send.put(entity, indexes, rr.Points3D(origin, radii=CENTRE_RADIUS_M,
                                          class_ids=CLASS_ID[name], labels=[label],
                                          show_labels=False))
    send.put(entity, indexes, rr.Arrows3D(origins=origin, vectors=headings([pose.yaw_rad],
                                                                           arrow_m),
                                          class_ids=CLASS_ID[name], radii=0.025,
                                          show_labels=False))
    if radius_m > 0:
        send.put(entity, indexes, rr.LineStrips3D(
            circles([pose.xy_m], radius_m), radii=OUTLINE_RADIUS_UI, class_ids=CLASS_ID[name],
            show_labels=False))


def log_scene(send: Sender, base: str, indexes: Indexes, scene: Scene,
              style: RasterStyle, *, grid: GridSpec | None = None) -> None:
    """The first-frame scene under ``base`` (``<base>/obstacles``, ``people``, ``goal``,
    ``robot``): at ``indexes``, or static when None (a run's sample). With ``grid``, only the
    obstacle points inside its window (the laser reaches beyond it)."""
    obstacles = scene.obstacles_xy_m
    if grid is not None:
        obstacles = obstacles[inside_window(obstacles, grid)]
    send.put(f"{base}/obstacles", indexes, rr.Points3D(
        xyz(obstacles), radii=OBSTACLE_RADIUS_M, class_ids=CLASS_ID["obstacle"]))
    _outlines(send, f"{base}/people", indexes, scene.people, style)
    _pose_marker(send, f"{base}/goal", indexes, pose=scene.goal, name="goal",
                 label="goal", arrow_m=GOAL_ARROW_M, radius_m=style.goal_radius_m)
    start = [np.column_stack([scene.robot.apply(strip[:, :2]), strip[:, 2]])
             for strip in robot_footprint()]
    send.put(f"{base}/robot", indexes, rr.LineStrips3D(
        start, radii=ROBOT_LINE_UI / 2, class_ids=CLASS_ID["robot"], labels=["start"],
        show_labels=False))



def label_points(label_ids: npt.NDArray[np.uint8], grid: GridSpec) -> FloatArray:
    """Scene-frame centres ``(N, 2)`` of the label's path cells (image order: row 0 at +y)."""
    rows, cols = np.nonzero(label_ids == CLASS_ID["path"])
    x = -grid.half_width_m + (cols + 0.5) * grid.resolution_m
    y = grid.half_height_m - (rows + 0.5) * grid.resolution_m
    out: FloatArray = np.column_stack([x, y]).astype(np.float64)
    return out


def smoothed_speed(offsets_ns: npt.ArrayLike, xy_m: npt.ArrayLike,
                   window_s: float = SPEED_WINDOW_S) -> FloatArray:
    """Per frame, the robot's speed (m/s) over the distinct stamps around it.

    Frames sharing a stamp are one sample (their last position); each sample's speed is the
    path length through the samples within ``window_s / 2`` on either side divided by the
    time they span (NaN for a lone sample); every frame gets its stamp's value.
    """
    t = np.asarray(offsets_ns, np.int64)
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    if len(t) == 0:
        return np.zeros(0)
    stamps = np.unique(t)
    order = np.argsort(t, kind="stable")
    pos = xy[order][np.searchsorted(t[order], stamps, side="right") - 1]
    travelled = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pos, axis=0),
                                                                axis=1))])
    half = int(window_s * 1e9 / 2)
    lo = np.searchsorted(stamps, stamps - half, side="left")
    hi = np.searchsorted(stamps, stamps + half, side="right") - 1
    span = (stamps[hi] - stamps[lo]) / 1e9
    speed = np.full(len(stamps), math.nan)
    ok = span > 0
    speed[ok] = (travelled[hi] - travelled[lo])[ok] / span[ok]
    out: FloatArray = speed[np.searchsorted(stamps, t)]
    return out


def _partitioned(arrays: list[FloatArray]) -> tuple[FloatArray, list[int]]:
    lengths = [len(a) for a in arrays]
    flat = np.concatenate(arrays) if arrays else np.zeros((0, 2))
    return flat.reshape(-1, 2), lengths


def _closest(robot_xy: FloatArray, people_xy: FloatArray, counts: list[int]) -> FloatArray:
    """Per frame, the distance from the robot to the closest person (NaN with nobody)."""
    n = np.asarray(counts, np.int64)
    out = np.full(len(n), math.nan)
    if len(people_xy) == 0:
        return out
    owner = np.repeat(np.arange(len(n)), n)
    dist = np.linalg.norm(people_xy - robot_xy[owner], axis=1)
    starts = np.cumsum(n) - n
    some = n > 0
    out[some] = np.minimum.reduceat(dist, starts[some])
    return out


def robot_footprint(z: float = Z_ROBOT) -> list[FloatArray]:
    """The robot in its own frame: its footprint's outline (:data:`ROBOT_RADIUS_M`) and its
    heading, a line from the centre along +x."""
    heading = np.array([[0.0, 0.0, z], [ROBOT_HEADING_M, 0.0, z]])
    return [*circles([[0.0, 0.0]], ROBOT_RADIUS_M, z=z), heading]


def _robot_body(send: Sender, entity: str, indexes: Indexes) -> None:
    """The robot drawn in its frame (moved per frame by ``world/robot``'s transform), above
    every path, in the robot's colour."""
    send.put(entity, indexes, rr.LineStrips3D(robot_footprint(), radii=ROBOT_LINE_UI,
                                              class_ids=CLASS_ID["robot"],
                                              labels=["robot"], show_labels=False))
    send.put(entity, indexes, rr.Points3D([[0.0, 0.0, Z_ROBOT]], radii=CENTRE_RADIUS_M * 1.5,
                                          class_ids=CLASS_ID["robot"], show_labels=False))


def _frames(send: Sender, prefix: str, at: Placement, frames: tuple[Frame, ...], *,
            goal: Pose2D | None, arrow_m: float, grid: GridSpec) -> int:
    """Log the time series; return its duration in nanoseconds."""
    n = len(frames)
    stamps = np.array([f.stamp_ns for f in frames], np.int64)
    offsets = stamps - stamps[0]
    rows = at.rows(np.arange(n), offsets)
    single = at.start()

    robot_xy, robot_yaw = pose_arrays([f.robot for f in frames])
    send.columns(ent.join(prefix, ent.ROBOT), rows, rr.Transform3D.columns(
        translation=xyz(robot_xy, 0.0), quaternion=planar_quaternions(robot_yaw)))
    _robot_body(send, ent.join(prefix, ent.ROBOT_BODY), single)

    people_xy, people_n = _partitioned([f.people.xy_m for f in frames])
    people_yaw = np.concatenate([f.people.yaw_rad for f in frames])
    labels = [f"person {i}" for f in frames for i in f.people.ids.tolist()]
    positions = xyz(people_xy)
    people = ent.join(prefix, ent.FRAME_PEOPLE)
    send.columns(people, rows, [
        *rr.Points3D.columns(positions=positions, labels=labels).partition(people_n),
        *rr.Arrows3D.columns(origins=positions,
                             vectors=headings(people_yaw, arrow_m)).partition(people_n),
    ])
    # What is the same in every frame is static (one row, not one per frame).
    send.static(people, rr.Points3D.from_fields(radii=CENTRE_RADIUS_M,
                                                class_ids=CLASS_ID["person"],
                                                show_labels=False))
    send.static(people, rr.Arrows3D.from_fields(class_ids=CLASS_ID["person_front"],
                                                radii=0.015, show_labels=False))

    laser = ent.join(prefix, ent.FRAME_OBSTACLES)
    # Only the points inside the window: the laser reaches beyond it, where there is no
    # grid under them (they would spill onto the view's background).
    laser_xy, laser_n = _partitioned([f.obstacles_xy_m[inside_window(f.obstacles_xy_m, grid)]
                                      for f in frames])
    send.columns(laser, rows, rr.Points3D.columns(
        positions=xyz(laser_xy).astype(np.float32)).partition(laser_n))
    send.static(laser, rr.Points3D.from_fields(radii=OBSTACLE_RADIUS_M * 0.8,
                                               class_ids=CLASS_ID["laser"]))

    # On the `episode` timeline every frame of the slot has the slot's index, and the last
    # frame would win: show the first one there (the start the plans were made from).
    first = at.on_episode()
    send.columns(ent.join(prefix, ent.ROBOT), first, rr.Transform3D.columns(
        translation=xyz(robot_xy[:1], 0.0), quaternion=planar_quaternions(robot_yaw[:1])))
    first_people = xyz(frames[0].people.xy_m)
    send.columns(people, first, [
        *rr.Points3D.columns(positions=first_people,
                             labels=[f"person {i}" for i in frames[0].people.ids.tolist()]
                             ).partition([len(first_people)]),
        *rr.Arrows3D.columns(origins=first_people, vectors=headings(
            frames[0].people.yaw_rad, arrow_m)).partition([len(first_people)])])
    send.columns(laser, first, rr.Points3D.columns(
        positions=xyz(laser_xy[:laser_n[0]]).astype(np.float32)).partition(laser_n[:1]))

    # One NaN after the last frame, in the gap before the next slot: a time-series view
    # then draws each episode's curve on its own instead of joining it to the next one's.
    end = int(offsets.max(initial=0))
    series_rows = at.rows(np.append(np.arange(n), n - 1),
                          np.append(offsets, end + ent.EPISODE_GAP_NS // 2))

    def series(entity: str, values: FloatArray) -> None:
        send.columns(ent.join(prefix, entity), series_rows,
                     rr.Scalars.columns(scalars=np.append(values, math.nan)))

    to_goal = (np.linalg.norm(robot_xy - goal.xy_m, axis=1) if goal is not None
               else np.full(n, math.nan))
    closest = _closest(robot_xy, people_xy, people_n)
    speed = smoothed_speed(offsets, robot_xy)
    if goal is not None:
        series(ent.DISTANCE_TO_GOAL, to_goal)
    series(ent.CLOSEST_PERSON, closest)
    series(ent.SPEED, speed)
    send.row(ent.join(prefix, ent.SERIES_CHART), single, rr.EncodedImage(
        contents=series_chart(offsets / 1e9, to_goal, closest, speed), media_type="image/png"))
    return end


SERIES_CHART_SIZE = (480, 200)
"""Size of each panel of the episode's distances-and-speed chart, pixels."""


def series_chart(t_s: npt.ArrayLike, to_goal_m: npt.ArrayLike, closest_m: npt.ArrayLike,
                 speed_m_s: npt.ArrayLike) -> bytes:
    """The episode's distances (to the goal, to the closest person) and the robot's speed
    against its own time, two panels one above the other (the view beside the table is
    taller than wide), their legends in the titles."""
    distances = draw_chart(
        [Series("to the goal", t_s, to_goal_m, COLOR["goal"]),
         Series("to the closest person", t_s, closest_m, COLOR["person"])],
        title="distance (m): to the goal (green), to the closest person (orange)",
        x_label="time in the episode (s)", y_label="distance (m)", size=SERIES_CHART_SIZE,
        legend=False, y_from_zero=True)
    speed = draw_chart([Series("robot speed", t_s, speed_m_s, COLOR["robot"])],
                       title="robot speed (m/s)", x_label="time in the episode (s)",
                       y_label="speed (m/s)", size=SERIES_CHART_SIZE, legend=False,
                       y_from_zero=True)
    return png(stacked([distances, speed]))


def _series_styles(send: Sender, prefix: str) -> None:
    for entity, name, color in ((ent.DISTANCE_TO_GOAL, "to the goal (m)", COLOR["goal"]),
                                (ent.CLOSEST_PERSON, "to the closest person (m)",
                                 COLOR["person"]),
                                (ent.SPEED, "robot speed (m/s)", COLOR["robot"])):
        send.static(ent.join(prefix, entity), rr.SeriesLines(names=name, colors=color))


def episode_markdown(episode: Episode) -> str:
    """The episode's metadata and scene, as a Markdown table (the info panel)."""
    md = episode.metadata
    rows = [("source", f"{md.source} ({md.source_kind})"), ("scenario", md.scenario or "-"),
            ("frames", f"{len(episode.frames)} ({episode.duration_s:.1f} s)"),
            ("grid", f"{episode.grid.rows} x {episode.grid.cols} cells of "
                     f"{episode.grid.resolution_m:g} m")]
    scene = episode.scene
    if scene is not None:
        goal = scene.goal
        rows += [("people", str(len(scene.people))),
                 ("obstacle points", str(len(scene.obstacles_xy_m))),
                 ("goal", f"({goal.x_m:.2f}, {goal.y_m:.2f}) m, "
                          f"{math.degrees(goal.yaw_rad):.0f} deg")]
    if episode.path is not None:
        rows.append(("demonstrated path", f"{len(episode.path)} points, "
                                          f"{episode.path.length_m:.2f} m"))
    rows.append(("licence", md.licence or "-"))
    body = "\n".join(f"| {k} | {v} |" for k, v in rows)
    return f"### Episode `{md.episode_id}`\n\n| | |\n|---|---|\n{body}\n"


def episode_title(episode: Episode, at: Placement) -> str:
    """The name drawn above the episode's window: ``episode 3: <id>``, numbered from 0 like
    the ``episode`` timeline."""
    return f"episode {at.episode}: {episode.metadata.episode_id}"


def log_episode(episode: Episode, stream: rr.RecordingStream, *, prefix: str = "",
                at: Placement | None = None, frames: bool = True,
                context: bool = True) -> Logged:
    """Log one episode to ``stream`` in its slot ``at`` (default: the first slot).

    ``prefix`` puts every entity under ``/<prefix>/`` (several episodes side by side in one
    recording); ``frames=False`` leaves out the time series; ``context=False`` skips the
    static annotation context (already logged). The entity paths are in
    :mod:`hapdata.inspect.entities` and ``docs/inspect.md``. Returns what was logged and the
    slot after this episode's.
    """
    at = at if at is not None else Placement()
    send = Sender(stream)
    if context:
        log_context(stream, prefix=prefix)
    start = at.start()
    grid, style = episode.grid, episode.style
    input_ids = class_ids(episode.input_grid, style)
    label_ids = class_ids(episode.label_grid, style)
    send.row(ent.join(prefix, ent.INPUT_GRID), start, grid_map(class_rgba(input_ids), grid))
    # The label over the input (a higher draw order), its path at half opacity and every
    # other cell transparent: the input shows through everywhere, tinted on the path.
    send.row(ent.join(prefix, ent.PIXEL_INPUT), start,
             segmentation_image(input_ids, draw_order=INPUT_DRAW_ORDER))
    send.row(ent.join(prefix, ent.PIXEL_LABEL), start,
             segmentation_image(label_overlay(label_ids), opacity=0.5,
                                draw_order=INPUT_DRAW_ORDER + 1.0))
    send.row(ent.join(prefix, ent.EPISODE_INFO), start,
             rr.TextDocument(episode_markdown(episode), media_type="text/markdown"))
    title = episode_title(episode, at)
    strip = text_strip(title, width=TITLE_PIXELS[0], height=TITLE_PIXELS[1])
    send.row(ent.join(prefix, ent.TITLE), start, picture(
        strip, left_m=-grid.half_width_m, bottom_m=grid.half_height_m + TITLE_GAP_M,
        width_m=2 * grid.half_width_m))

    counts = {"frames": 0, "people": 0, "obstacle_points": 0, "path_points": 0}
    scene = episode.scene
    if scene is not None:
        log_scene(send, ent.join(prefix, "world/scene"), start, scene, style, grid=grid)
        counts["people"] = len(scene.people)
        counts["obstacle_points"] = len(scene.obstacles_xy_m)
    if episode.path is not None:
        send.row(ent.join(prefix, ent.DEMO_PATH), start, rr.LineStrips3D(
            [xyz(episode.path.xy_m)], radii=PATH_RADIUS_UI, class_ids=CLASS_ID["path"],
            colors=[COLOR["path"]], labels=["demonstration"], show_labels=False))
        counts["path_points"] = len(episode.path)
    else:
        cells = label_points(label_ids, grid)
        if len(cells):
            send.row(ent.join(prefix, ent.LABEL_GRID), start, rr.Points3D(
                xyz(cells), radii=grid.resolution_m / 2, class_ids=CLASS_ID["path"]))
    duration_ns = 0
    if frames and episode.frames:
        _series_styles(send, prefix)
        duration_ns = _frames(send, prefix, at, episode.frames,
                              goal=scene.goal if scene is not None else None,
                              arrow_m=style.front_apex_m, grid=grid)
        counts["frames"] = len(episode.frames)
    return Logged(frozenset(send.entities), at.after(counts["frames"], duration_ns), counts)
