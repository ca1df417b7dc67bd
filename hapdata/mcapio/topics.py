"""The well-known strings of hapdata's MCAP files: topics, schemas, records, frames.

See ``docs/episode-format.md`` for what each topic carries and when it is written.
"""

from __future__ import annotations

from typing import Final

# --- MCAP profile and encodings ------------------------------------------------------------

PROFILE: Final = "ros2"
"""MCAP header profile: ROS 2 messages."""
SCHEMA_ENCODING: Final = "ros2msg"
"""Schema records hold ROS 2 ``.msg`` definitions (``generate_msgdef(ros_version=2)``)."""
MESSAGE_ENCODING: Final = "cdr"
"""Messages are little-endian CDR, as ``ros2 bag`` writes them."""

# --- metadata records ----------------------------------------------------------------------

EPISODE_RECORD: Final = "hapdata.episode"
"""Name of the metadata record that makes an MCAP a hapdata episode."""
RESULT_RECORD: Final = "hapdata.result"
"""Name of the metadata record that makes an MCAP a hapdata planning result."""

# --- frame ids -----------------------------------------------------------------------------

SCENE_FRAME: Final = "scene"
"""The scene frame: the robot's pose at the first frame of the demonstration."""
ROBOT_FRAME: Final = "base_link"
"""The robot's body frame, placed in ``scene`` per frame on ``/tf``."""

# --- ROS 2 message types (MCAP schema names) -----------------------------------------------

OCCUPANCY_GRID: Final = "nav_msgs/msg/OccupancyGrid"
POINT_CLOUD2: Final = "sensor_msgs/msg/PointCloud2"
POSE_STAMPED: Final = "geometry_msgs/msg/PoseStamped"
POSE_ARRAY: Final = "geometry_msgs/msg/PoseArray"
INT64_MULTI_ARRAY: Final = "std_msgs/msg/Int64MultiArray"
FLOAT64_MULTI_ARRAY: Final = "std_msgs/msg/Float64MultiArray"
PATH: Final = "nav_msgs/msg/Path"
TF_MESSAGE: Final = "tf2_msgs/msg/TFMessage"
IMAGE: Final = "sensor_msgs/msg/Image"
MARKER: Final = "visualization_msgs/msg/Marker"

# --- episode topics ------------------------------------------------------------------------

INPUT_GRID: Final = "/scene/input_grid"
LABEL_GRID: Final = "/scene/label_grid"
SCENE_OBSTACLES: Final = "/scene/obstacles"
SCENE_PEOPLE: Final = "/scene/people"
SCENE_PEOPLE_IDS: Final = "/scene/people_ids"
SCENE_ROBOT: Final = "/scene/robot"
SCENE_GOAL: Final = "/scene/goal"
DEMO_PATH: Final = "/demonstration/path"
FRAME_ROBOT: Final = "/frames/robot"
FRAME_PEOPLE: Final = "/frames/people"
FRAME_PEOPLE_IDS: Final = "/frames/people_ids"
FRAME_OBSTACLES: Final = "/frames/obstacles"
TF_STATIC: Final = "/tf_static"
TF: Final = "/tf"

# Copies for viewers that draw no PoseArray or Path (Rerun 0.41 draws a PointCloud2, but
# only reflection-decodes PoseArray, Path and Marker): positions only, float32, never read.
SCENE_PEOPLE_POINTS: Final = "/scene/people_points"
SCENE_GOAL_POINT: Final = "/scene/goal_point"
DEMO_PATH_POINTS: Final = "/demonstration/path_points"
FRAME_PEOPLE_POINTS: Final = "/frames/people_points"

SCENE_TOPICS: Final = (SCENE_OBSTACLES, SCENE_PEOPLE, SCENE_PEOPLE_IDS, SCENE_ROBOT, SCENE_GOAL)
"""Written (and then required) when the episode has a scene."""
FRAME_TOPICS: Final = (FRAME_ROBOT, FRAME_PEOPLE, FRAME_PEOPLE_IDS, FRAME_OBSTACLES)
"""One message per frame each (MCAP ``sequence`` = frame index), required when frames exist."""

EPISODE_TOPICS: Final[dict[str, str]] = {
    INPUT_GRID: OCCUPANCY_GRID,
    LABEL_GRID: OCCUPANCY_GRID,
    SCENE_OBSTACLES: POINT_CLOUD2,
    SCENE_PEOPLE: POSE_ARRAY,
    SCENE_PEOPLE_IDS: INT64_MULTI_ARRAY,
    SCENE_ROBOT: POSE_STAMPED,
    SCENE_GOAL: POSE_STAMPED,
    DEMO_PATH: PATH,
    FRAME_ROBOT: POSE_STAMPED,
    FRAME_PEOPLE: POSE_ARRAY,
    FRAME_PEOPLE_IDS: INT64_MULTI_ARRAY,
    FRAME_OBSTACLES: POINT_CLOUD2,
    TF_STATIC: TF_MESSAGE,
    TF: TF_MESSAGE,
    SCENE_PEOPLE_POINTS: POINT_CLOUD2,
    SCENE_GOAL_POINT: POINT_CLOUD2,
    DEMO_PATH_POINTS: POINT_CLOUD2,
    FRAME_PEOPLE_POINTS: POINT_CLOUD2,
}
"""Every episode topic and its message type."""

VIEW_TOPICS: Final = (SCENE_PEOPLE_POINTS, SCENE_GOAL_POINT, DEMO_PATH_POINTS,
                      FRAME_PEOPLE_POINTS)
"""The viewers' copies (positions as points): written with what they copy, never required
or read (the reader takes the people, goal and path from their own topics)."""

# --- results topics ------------------------------------------------------------------------

RESULT_PREDICTION: Final = "/result/prediction"
RESULT_PATH: Final = "/result/path"
RESULT_TREE: Final = "/result/tree"
RESULT_COST_CURVE: Final = "/result/cost_curve"
"""One message per point of the cost curve, ``[cost, time_s]``, logged at the result's stamp
plus ``time_s`` (results written before: one 2 x N table at the stamp)."""
RESULT_PATH_POINTS: Final = "/result/path_points"
"""The planned path's points, for Rerun (as ``/demonstration/path_points``)."""

RESULT_TOPICS: Final[dict[str, str]] = {
    RESULT_PREDICTION: IMAGE,
    RESULT_PATH: PATH,
    RESULT_TREE: MARKER,
    RESULT_COST_CURVE: FLOAT64_MULTI_ARRAY,
    RESULT_PATH_POINTS: POINT_CLOUD2,
}
"""Every results topic and its message type."""

# --- labels inside messages ----------------------------------------------------------------

PEOPLE_IDS_LABEL: Final = "person"
"""``MultiArrayDimension.label`` of the people-id arrays."""
COST_CURVE_LABELS: Final = ("series", "sample")
"""Dimensions of the cost curve array of results written before the curve was a series
(one message: 2 series (time_s, cost) x N samples); read, no longer written."""
COST_CURVE_POINT_LABEL: Final = "cost,time_s"
"""``MultiArrayDimension.label`` of a cost-curve point (one message per point)."""
TREE_NAMESPACE: Final = "tree"
"""``Marker.ns`` of the planner tree."""
PREDICTION_ENCODING: Final = "32FC1"
"""``Image.encoding`` of the prediction grid."""
