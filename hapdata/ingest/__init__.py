"""hapdata.ingest: ROS bags and published image pairs to MCAP episodes.

``ingest_rosbags(paths, IngestOptions(out_dir, load_profile("upo")))`` turns bags (ROS 1
``.bag``, ROS 2 folders, ``.mcap`` or ``.db3``) into one episode each, in parallel;
``ingest_images(input_dir, labels_dir, ImageOptions(out_dir))`` imports the authors' image
pairs as grid-only episodes. Topic profiles (:mod:`hapdata.ingest.profile`) say which topic
plays which role; ``docs/ingest-profiles.md`` documents their format. rosbags is used only
inside this package.
"""

from hapdata.ingest.frames import FramePairing, pair_frames
from hapdata.ingest.images import ImageOptions, ImagePair, find_pairs, ingest_images, ingest_pair
from hapdata.ingest.outcome import IngestOutcome, IngestReport
from hapdata.ingest.profile import (
    BUILTIN_PROFILES,
    GoalRole,
    Profile,
    RobotRole,
    TopicRole,
    load_profile,
    parse_profile,
)
from hapdata.ingest.rosbag import IngestOptions, ingest_bag, ingest_rosbags
from hapdata.ingest.sources import BagSource, find_sources
from hapdata.ingest.typestore import load_msg_dirs

__all__ = [
    "BUILTIN_PROFILES",
    "BagSource",
    "FramePairing",
    "GoalRole",
    "ImageOptions",
    "ImagePair",
    "IngestOptions",
    "IngestOutcome",
    "IngestReport",
    "Profile",
    "RobotRole",
    "TopicRole",
    "find_pairs",
    "find_sources",
    "ingest_bag",
    "ingest_images",
    "ingest_pair",
    "ingest_rosbags",
    "load_msg_dirs",
    "load_profile",
    "pair_frames",
    "parse_profile",
]
