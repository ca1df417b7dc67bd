"""Core types <-> ROS 2 messages (rosbags typestore, CDR).

Builders turn core values into rosbags message objects; parsers turn decoded messages back
into core values and raise ``ValueError`` (with the reason) on a message that does not fit,
so the reader can name the file and topic. Everything is in the ``scene`` frame unless a
function says otherwise. Stamps are nanoseconds (``int``), 0 <= stamp < 2**31 s.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import numpy.typing as npt
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from hapdata.grid import GridSpec
from hapdata.mcapio import topics
from hapdata.mcapio.yaw import quaternion_to_yaw, yaw_to_quaternion
from hapdata.scene import Path2D, People, Pose2D

FloatArray = npt.NDArray[np.float64]

NS_PER_S = 1_000_000_000
MAX_STAMP_NS = 2**31 * NS_PER_S
"""``builtin_interfaces/Time.sec`` is an int32 and MCAP log times are unsigned."""

# sensor_msgs/PointField datatypes
_FLOAT32 = 7
_FLOAT64 = 8
_POINT_DTYPES = {_FLOAT32: "f4", _FLOAT64: "f8"}
# visualization_msgs/Marker constants
_LINE_LIST = 5
_ADD = 0


@functools.cache
def typestore() -> Typestore:
    """The ROS 2 Humble typestore (built once)."""
    return get_typestore(Stores.ROS2_HUMBLE)


def schema_text(typename: str) -> bytes:
    """The ``ros2msg`` schema of ``typename`` for an MCAP schema record.

    ``ros_version=2`` matters: with the ROS 1 flavour Rerun cannot resolve ``time`` and
    leaves every channel undecoded.
    """
    return typestore().generate_msgdef(typename, ros_version=2)[0].encode()


def serialize(message: object, typename: str) -> bytes:
    """Little-endian CDR bytes of a message."""
    return bytes(typestore().serialize_cdr(message, typename))


def deserialize(data: bytes | memoryview, typename: str) -> Any:
    """A message object from CDR bytes (raises rosbags' ``SerdeError`` on bad data)."""
    return typestore().deserialize_cdr(data, typename)


def _new(typename: str, **fields: Any) -> Any:
    return typestore().types[typename](**fields)


# --- building blocks -----------------------------------------------------------------------


def check_stamp(stamp_ns: int, what: str) -> int:
    """``stamp_ns`` if it fits a ROS 2 time and an MCAP log time, else ``ValueError``."""
    if not 0 <= stamp_ns < MAX_STAMP_NS:
        raise ValueError(f"{what}: stamp {stamp_ns} ns is outside [0, 2**31 s)")
    return stamp_ns


def time_msg(stamp_ns: int) -> Any:
    sec, nanosec = divmod(stamp_ns, NS_PER_S)
    return _new("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)


def stamp_of(time: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time``."""
    return int(time.sec) * NS_PER_S + int(time.nanosec)


def header(stamp_ns: int, frame_id: str = topics.SCENE_FRAME) -> Any:
    return _new("std_msgs/msg/Header", stamp=time_msg(stamp_ns), frame_id=frame_id)


def pose_msg(pose: Pose2D) -> Any:
    """A ``geometry_msgs/Pose`` whose yaw decodes exactly (see :mod:`hapdata.mcapio.yaw`)."""
    z, w, carrier = yaw_to_quaternion(pose.yaw_rad)
    return _new(
        "geometry_msgs/msg/Pose",
        position=_new("geometry_msgs/msg/Point", x=pose.x_m, y=pose.y_m, z=carrier),
        orientation=_new("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=z, w=w),
    )


def pose_of(pose: Any) -> Pose2D:
    """The :class:`Pose2D` of a ``geometry_msgs/Pose`` written by :func:`pose_msg`."""
    q = pose.orientation
    if q.x != 0.0 or q.y != 0.0:
        raise ValueError("pose is not planar (quaternion x or y is non-zero)")
    yaw = quaternion_to_yaw(q.z, q.w, pose.position.z)
    return Pose2D(pose.position.x, pose.position.y, yaw)


def transform_msg(pose: Pose2D) -> Any:
    """A ``geometry_msgs/Transform`` equal to ``pose`` (same yaw encoding as :func:`pose_msg`)."""
    z, w, carrier = yaw_to_quaternion(pose.yaw_rad)
    return _new(
        "geometry_msgs/msg/Transform",
        translation=_new("geometry_msgs/msg/Vector3", x=pose.x_m, y=pose.y_m, z=carrier),
        rotation=_new("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=z, w=w),
    )


def transform_of(transform: Any) -> Pose2D:
    q = transform.rotation
    if q.x != 0.0 or q.y != 0.0:
        raise ValueError("transform is not planar (quaternion x or y is non-zero)")
    t = transform.translation
    return Pose2D(t.x, t.y, quaternion_to_yaw(q.z, q.w, t.z))


# --- poses and people ----------------------------------------------------------------------


def pose_stamped(pose: Pose2D, stamp_ns: int) -> Any:
    return _new(topics.POSE_STAMPED, header=header(stamp_ns), pose=pose_msg(pose))


def pose_stamped_of(msg: Any) -> tuple[Pose2D, int]:
    """The pose and stamp (ns) of a ``geometry_msgs/PoseStamped``."""
    return pose_of(msg.pose), stamp_of(msg.header.stamp)


def pose_array(people: People, stamp_ns: int) -> Any:
    """The people's poses as a ``geometry_msgs/PoseArray`` (ids go in :func:`id_array`)."""
    poses = [pose_msg(Pose2D(float(x), float(y), float(yaw)))
             for (x, y), yaw in zip(people.xy_m, people.yaw_rad, strict=True)]
    return _new(topics.POSE_ARRAY, header=header(stamp_ns), poses=poses)


def id_array(ids: npt.NDArray[np.int64]) -> Any:
    """People ids as ``std_msgs/Int64MultiArray``, one dimension labelled ``person``."""
    dim = _new("std_msgs/msg/MultiArrayDimension", label=topics.PEOPLE_IDS_LABEL,
               size=len(ids), stride=len(ids))
    layout = _new("std_msgs/msg/MultiArrayLayout", dim=[dim], data_offset=0)
    return _new(topics.INT64_MULTI_ARRAY, layout=layout,
                data=np.ascontiguousarray(ids, dtype=np.int64))


def people_of(poses: Any, ids: Any) -> People:
    """:class:`People` from a ``PoseArray`` and its parallel ``Int64MultiArray``."""
    if len(ids.data) != len(poses.poses):
        raise ValueError(f"{len(poses.poses)} people poses but {len(ids.data)} ids")
    parsed = [pose_of(p) for p in poses.poses]
    xy = np.array([[p.x_m, p.y_m] for p in parsed], dtype=np.float64).reshape(-1, 2)
    yaw = np.array([p.yaw_rad for p in parsed], dtype=np.float64)
    return People(np.asarray(ids.data, dtype=np.int64), xy, yaw)


# --- grids ---------------------------------------------------------------------------------


def occupancy_grid(grid: npt.NDArray[np.uint8], spec: GridSpec, stamp_ns: int) -> Any:
    """A uint8 raster as ``nav_msgs/OccupancyGrid``, georeferenced in the scene frame.

    The raster's row 0 is the top (largest y); an OccupancyGrid's row 0 is the bottom, at
    its origin (-half_width, -half_height). Rows are flipped and the bytes reinterpreted as
    int8 (lossless: 255 is stored as -1).
    """
    origin = pose_msg(Pose2D(-spec.half_width_m, -spec.half_height_m, 0.0))
    info = _new("nav_msgs/msg/MapMetaData", map_load_time=time_msg(stamp_ns),
                resolution=spec.resolution_m, width=spec.cols, height=spec.rows, origin=origin)
    data = np.ascontiguousarray(np.flipud(grid)).view(np.int8).reshape(-1)
    return _new(topics.OCCUPANCY_GRID, header=header(stamp_ns), info=info, data=data)


def grid_of(msg: Any, spec: GridSpec) -> npt.NDArray[np.uint8]:
    """The uint8 raster (row 0 at the top) of an OccupancyGrid written by :func:`occupancy_grid`."""
    info = msg.info
    if (info.height, info.width) != spec.shape:
        raise ValueError(f"grid is {info.height}x{info.width}, metadata says "
                         f"{spec.rows}x{spec.cols}")
    data = np.asarray(msg.data)
    if data.size != spec.rows * spec.cols:
        raise ValueError(f"grid has {data.size} cells, expected {spec.rows * spec.cols}")
    return np.flipud(data.astype(np.int8, copy=False).view(np.uint8).reshape(spec.shape)).copy()


def image_32fc1(values: npt.NDArray[np.float32], stamp_ns: int) -> Any:
    """A float32 grid (row 0 at the top, as an image) as a 32FC1 ``sensor_msgs/Image``."""
    rows, cols = values.shape
    data = np.ascontiguousarray(values, dtype="<f4").view(np.uint8).reshape(-1)
    return _new(topics.IMAGE, header=header(stamp_ns), height=rows, width=cols,
                encoding=topics.PREDICTION_ENCODING, is_bigendian=0, step=cols * 4, data=data)


def image_values_of(msg: Any, spec: GridSpec) -> npt.NDArray[np.float32]:
    """The float32 grid of a 32FC1 image written by :func:`image_32fc1`."""
    if msg.encoding != topics.PREDICTION_ENCODING:
        raise ValueError(f"prediction image encoding is {msg.encoding!r}, expected "
                         f"{topics.PREDICTION_ENCODING!r}")
    if (msg.height, msg.width) != spec.shape:
        raise ValueError(f"prediction is {msg.height}x{msg.width}, metadata says "
                         f"{spec.rows}x{spec.cols}")
    data = np.asarray(msg.data, dtype=np.uint8)
    if msg.step < msg.width * 4 or data.size != msg.step * msg.height:
        raise ValueError(f"prediction image step {msg.step} / size {data.size} do not fit "
                         f"{msg.height}x{msg.width} floats")
    rows = data.reshape(msg.height, msg.step)[:, : msg.width * 4]
    dtype = ">f4" if msg.is_bigendian else "<f4"
    out: npt.NDArray[np.float32] = np.ascontiguousarray(rows).view(dtype).astype(np.float32)
    return out


# --- points --------------------------------------------------------------------------------


def float32_exact(values: FloatArray) -> bool:
    """Whether every value survives a float64 -> float32 -> float64 trip bit for bit."""
    with np.errstate(over="ignore"):
        back = values.astype(np.float32).astype(np.float64)
    return bool(np.array_equal(back.view(np.uint64), values.view(np.uint64)))


def point_cloud(xy_m: FloatArray, stamp_ns: int, *, float32: bool) -> Any:
    """Planar points ``(N, 2)`` as a ``sensor_msgs/PointCloud2`` with fields x, y, z (z = 0).

    Fields are FLOAT32 if ``float32`` (the caller checked :func:`float32_exact` for every
    message of the channel: Rerun 0.41 cannot decode a channel whose layout changes), else
    FLOAT64.
    """
    n = len(xy_m)
    datatype = _FLOAT32 if float32 else _FLOAT64
    size = 4 if datatype == _FLOAT32 else 8
    xyz = np.zeros((n, 3), dtype=f"<{_POINT_DTYPES[datatype]}")
    xyz[:, :2] = xy_m
    fields = [_new("sensor_msgs/msg/PointField", name=name, offset=i * size, datatype=datatype,
                   count=1) for i, name in enumerate("xyz")]
    return _new(topics.POINT_CLOUD2, header=header(stamp_ns), height=1, width=n, fields=fields,
                is_bigendian=False, point_step=3 * size, row_step=3 * size * n,
                data=xyz.view(np.uint8).reshape(-1), is_dense=True)


def view_points(xy_m: FloatArray, stamp_ns: int) -> Any:
    """A viewer's copy of positions ``(N, 2)`` (people, goal, a path) as a FLOAT32
    ``PointCloud2``, which Rerun draws (it does not draw PoseArray or Path). Rounded to
    float32 and never read back: the exact values are in the topic it copies."""
    return point_cloud(np.asarray(xy_m, np.float64).reshape(-1, 2), stamp_ns, float32=True)


def points_of(msg: Any) -> FloatArray:
    """The float64 ``(N, 2)`` x, y of any PointCloud2 with FLOAT32/FLOAT64 x and y fields."""
    fields = {f.name: f for f in msg.fields}
    n = int(msg.width) * int(msg.height)
    names, formats, offsets = [], [], []
    order = ">" if msg.is_bigendian else "<"
    for name in ("x", "y"):
        field = fields.get(name)
        if field is None:
            raise ValueError(f"point cloud has no {name!r} field")
        if field.datatype not in _POINT_DTYPES:
            raise ValueError(f"point cloud field {name!r} has datatype {field.datatype}, "
                             f"expected FLOAT32 or FLOAT64")
        names.append(name)
        formats.append(order + _POINT_DTYPES[field.datatype])
        offsets.append(int(field.offset))
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                      "itemsize": int(msg.point_step)})
    data = np.asarray(msg.data, dtype=np.uint8)
    if msg.point_step < dtype.itemsize or data.size < n * msg.point_step:
        raise ValueError(f"point cloud data ({data.size} bytes) is too short for {n} points")
    rec = data[: n * msg.point_step].view(dtype)
    return np.stack([rec["x"].astype(np.float64), rec["y"].astype(np.float64)], axis=1)


# --- paths, trees, curves, transforms ------------------------------------------------------


def path_msg(path: Path2D, stamp_ns: int) -> Any:
    """A ``nav_msgs/Path``: one PoseStamped per point (its stamp; identity orientation)."""
    poses = [
        _new(topics.POSE_STAMPED, header=header(int(t)),
             pose=pose_msg(Pose2D(float(x), float(y), 0.0)))
        for (x, y), t in zip(path.xy_m, path.stamps_ns, strict=True)
    ]
    return _new(topics.PATH, header=header(stamp_ns), poses=poses)


def path_of(msg: Any) -> Path2D:
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses],
                  dtype=np.float64).reshape(-1, 2)
    stamps = np.array([stamp_of(p.header.stamp) for p in msg.poses], dtype=np.int64)
    return Path2D(xy, stamps)


def tf_message(transforms: list[tuple[str, str, Pose2D]], stamp_ns: int) -> Any:
    """A ``tf2_msgs/TFMessage`` of ``(parent, child, pose of child in parent)``."""
    items = [
        _new("geometry_msgs/msg/TransformStamped", header=header(stamp_ns, parent),
             child_frame_id=child, transform=transform_msg(pose))
        for parent, child, pose in transforms
    ]
    return _new(topics.TF_MESSAGE, transforms=items)


def tf_pose_of(msg: Any, parent: str, child: str) -> Pose2D | None:
    """The pose of ``child`` in ``parent`` from a TFMessage, or None if it is not there."""
    for item in msg.transforms:
        if item.header.frame_id == parent and item.child_frame_id == child:
            return transform_of(item.transform)
    return None


def line_list(segments_xy_m: npt.NDArray[np.float64], stamp_ns: int) -> Any:
    """Segments ``(E, 2, 2)`` as a ``visualization_msgs/Marker`` LINE_LIST (2E points)."""
    points = [_new("geometry_msgs/msg/Point", x=float(x), y=float(y), z=0.0)
              for x, y in segments_xy_m.reshape(-1, 2)]
    color = _new("std_msgs/msg/ColorRGBA", r=0.2, g=0.6, b=1.0, a=0.6)
    return _new(
        topics.MARKER, header=header(stamp_ns), ns=topics.TREE_NAMESPACE, id=0,
        type=_LINE_LIST, action=_ADD, pose=pose_msg(Pose2D(0.0, 0.0)),
        scale=_new("geometry_msgs/msg/Vector3", x=0.01, y=0.0, z=0.0), color=color,
        lifetime=_new("builtin_interfaces/msg/Duration", sec=0, nanosec=0), frame_locked=False,
        points=points, colors=[], texture_resource="",
        texture=_new("sensor_msgs/msg/CompressedImage", header=header(0), format="",
                     data=np.zeros(0, np.uint8)),
        uv_coordinates=[], text="", mesh_resource="",
        mesh_file=_new("visualization_msgs/msg/MeshFile", filename="",
                       data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )


def segments_of(msg: Any) -> FloatArray:
    if len(msg.points) % 2:
        raise ValueError(f"LINE_LIST marker has an odd number of points ({len(msg.points)})")
    xy = np.array([[p.x, p.y] for p in msg.points], dtype=np.float64)
    return xy.reshape(-1, 2, 2)


def float64_table(rows: list[FloatArray], labels: tuple[str, str]) -> Any:
    """Equal-length float64 series as a row-major ``std_msgs/Float64MultiArray``."""
    n = len(rows[0]) if rows else 0
    dims = [
        _new("std_msgs/msg/MultiArrayDimension", label=labels[0], size=len(rows),
             stride=len(rows) * n),
        _new("std_msgs/msg/MultiArrayDimension", label=labels[1], size=n, stride=n),
    ]
    data = np.concatenate(rows).astype("<f8") if rows else np.zeros(0)
    layout = _new("std_msgs/msg/MultiArrayLayout", dim=dims, data_offset=0)
    return _new(topics.FLOAT64_MULTI_ARRAY, layout=layout, data=data)


def curve_point(cost: float, time_s: float) -> Any:
    """One point of a cost curve as a ``std_msgs/Float64MultiArray`` ``[cost, time_s]`` (one
    dimension, labelled :data:`~hapdata.mcapio.topics.COST_CURVE_POINT_LABEL`)."""
    dim = _new("std_msgs/msg/MultiArrayDimension", label=topics.COST_CURVE_POINT_LABEL,
               size=2, stride=2)
    layout = _new("std_msgs/msg/MultiArrayLayout", dim=[dim], data_offset=0)
    return _new(topics.FLOAT64_MULTI_ARRAY, layout=layout,
                data=np.array([cost, time_s], dtype="<f8"))


def curve_point_of(msg: Any) -> tuple[float, float]:
    """``(cost, time_s)`` of a :func:`curve_point` message."""
    data = np.asarray(msg.data, dtype=np.float64)
    if len(msg.layout.dim) != 1 or data.size != 2:
        raise ValueError(f"expected a Float64MultiArray [cost, time_s], got {data.size} values")
    return float(data[0]), float(data[1])


def float64_table_of(msg: Any, series: int) -> FloatArray:
    """The ``(series, N)`` float64 table of :func:`float64_table`."""
    dims = msg.layout.dim
    data = np.asarray(msg.data, dtype=np.float64)
    if len(dims) != 2 or dims[0].size != series or data.size != series * dims[1].size:
        raise ValueError(f"expected a {series} x N Float64MultiArray")
    return data.reshape(series, -1)
