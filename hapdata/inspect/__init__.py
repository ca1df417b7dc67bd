"""hapdata.inspect: episodes, planning results and training runs in the Rerun viewer.

``log_episode(episode, stream)``, ``log_result(result, stream, episode=...)`` and
``log_run(run_dir, stream)`` log one item to any ``rerun.RecordingStream`` (a notebook's
too), in the scene frame and in metres; ``log_comparison`` an episode's results side by
side (μ and the social metrics, the cost curves); ``inspect_paths(paths, stream)`` does what
``hapdata inspect PATH...`` does: finds the episodes, results and runs under the paths,
logs them into one recording (an ``episode`` slot per episode) and sends the
:func:`default_blueprint`. ``open_stream(ViewerOptions(...))`` makes a stream that saves to
an ``.rrd``, spawns the viewer or serves the web viewer. Entity paths and timelines are in
:mod:`hapdata.inspect.entities`; ``docs/inspect.md`` has the table. rerun is imported in
this package only, and any rerun-sdk from 0.24 to 0.41 does (:mod:`hapdata.inspect.compat`:
importing the package without it, or with another version, raises one line saying so).
"""

from hapdata.inspect.compat import check_rerun as _check_rerun

_check_rerun("hapdata.inspect")

from hapdata.inspect.blueprint import Contents, default_blueprint  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.comparison import Compared, log_comparison  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.context import annotation_context, log_context  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.episode import log_episode  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.placement import Logged, Placement  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.result import log_result, result_name  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.run import is_run_dir, log_run  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.session import InspectReport, inspect_paths, inspect_sources, log_sources  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.sources import Slot, Sources, find_sources, plan_slots  # noqa: E402 (after the check: rerun is imported below)
from hapdata.inspect.viewer import Viewer, ViewerOptions, open_stream, serve_forever  # noqa: E402 (after the check: rerun is imported below)

__all__ = [
    "Compared",
    "Contents",
    "InspectReport",
    "Logged",
    "Placement",
    "Slot",
    "Sources",
    "Viewer",
    "ViewerOptions",
    "annotation_context",
    "default_blueprint",
    "find_sources",
    "inspect_paths",
    "inspect_sources",
    "is_run_dir",
    "log_comparison",
    "log_context",
    "log_episode",
    "log_result",
    "log_run",
    "log_sources",
    "open_stream",
    "plan_slots",
    "result_name",
    "serve_forever",
]
