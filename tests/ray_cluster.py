"""A real multi-process Ray cluster on this machine: a head node and worker nodes, each its
own ``ray start`` (raylet, object store, workers), as on a cluster of machines.

Each node is ``ray start --block`` in a session of its own, so that stopping it stops
exactly what it started: SIGTERM to the ``ray start`` process (which stops its raylet,
store and workers), then SIGKILL to its process group if anything is left after a grace
period. Not ``ray stop``: that stops every Ray process of the machine by name, other test
runs' and other users' included.

Every node gets its own free ports and a private ``--temp-dir``, one CPU and a custom
resource named after it (``node_0``, ``node_1``...) so that ``ray.nodes()`` tells them apart.
The workers import hapdata from the checkout under test (``PYTHONPATH``), not from whatever
hapdata the environment has installed.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import hapdata

CHECKOUT = Path(hapdata.__file__).resolve().parents[1]
START_TIMEOUT_S = 90.0  # a node that is not up by then fails the test (busy 2-core machine)
STOP_GRACE_S = 10.0


def free_port() -> int:
    """A TCP port nothing listens on now (the OS's pick)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


@dataclass
class Node:
    name: str  # its custom resource, e.g. "node_0"
    process: subprocess.Popen[bytes]
    log: Path
    node_id: str = ""  # Ray's hex node id, once the node has joined


@dataclass
class LocalCluster:
    address: str  # the head's GCS address, for ray.init(address=...) / --address
    temp_dir: Path
    nodes: list[Node] = field(default_factory=list)

    def node_ids(self) -> dict[str, str]:
        """``{resource name: Ray node id}`` of every node."""
        return {n.name: n.node_id for n in self.nodes}

    def logs(self) -> str:
        """The tail of every node's ``ray start`` output, for a failure message."""
        return "\n".join(f"--- {n.name}:\n" + n.log.read_text(errors="replace")[-2000:]
                         for n in self.nodes if n.log.exists())


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(CHECKOUT), env.get("PYTHONPATH"))
                                        if p)
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    # On SIGTERM a node would first wait (up to 30 s by default) to drain its work for
    # Ray Serve; nothing here serves, so stop at once.
    env["RAY_GRACEFUL_SHUTDOWN_DRAIN_TIMEOUT_S"] = "0"
    env.pop("RAY_ADDRESS", None)
    return env


#: Runs a command with an empty tmpfs mounted over the folder "$0" in a mount namespace of
#: its own: that process tree sees another folder behind the same path, as a node without
#: the shared storage would.
_HIDE = 'mount -t tmpfs hapdata-not-shared "$0" && exec "$@"'


def can_hide_folders() -> bool:
    """Whether this machine lets a node be started with a folder hidden (``unshare -m``
    needs root or user namespaces)."""
    if shutil.which("unshare") is None:
        return False
    with tempfile.TemporaryDirectory() as tmp:
        probe = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                                _HIDE, tmp, "true"], capture_output=True, check=False)
    return probe.returncode == 0


def _start_node(name: str, args: list[str], log: Path, hidden: Path | None = None) -> Node:
    ports = [f"--{opt}={free_port()}" for opt in (
        "node-manager-port", "object-manager-port", "dashboard-agent-listen-port",
        "dashboard-agent-grpc-port", "metrics-export-port", "runtime-env-agent-port")]
    cmd = [sys.executable, "-m", "ray.scripts.scripts", "start", "--block", "--num-cpus=1",
           "--disable-usage-stats", "--resources", json.dumps({name: 1}), *ports, *args]
    if hidden is not None:
        cmd = ["unshare", "-m", "--propagation", "private", "sh", "-c", _HIDE, str(hidden),
               *cmd]
    out: IO[bytes]
    with log.open("wb") as out:
        # Started in / : a worker's own working folder is its node's, never the test's (the
        # executor moves each task to the driver's, which is what is being tested).
        process = subprocess.Popen(cmd, env=_env(), cwd="/", stdout=out,
                                   stderr=subprocess.STDOUT, start_new_session=True)
    return Node(name, process, log)


def _stop_node(node: Node) -> None:
    if node.process.poll() is None:
        node.process.send_signal(signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            node.process.wait(STOP_GRACE_S)
    # Whatever the node left (a raylet or worker that outlived ray start): its own group.
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(node.process.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        node.process.wait(STOP_GRACE_S)


def _wait_for_port(port: int, head: Node, deadline: float) -> None:
    while time.monotonic() < deadline:
        if head.process.poll() is not None:
            raise RuntimeError(f"the head node exited:\n{head.log.read_text(errors='replace')}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 1):
            return
        time.sleep(0.3)
    raise RuntimeError("the head node did not open its port in time")


def _wait_for_nodes(ray: Any, cluster: LocalCluster, deadline: float) -> None:
    """Connect, wait until every node is alive, note their ids, disconnect."""
    ray.init(address=cluster.address, include_dashboard=False, logging_level="WARNING")
    try:
        while True:
            alive = {name: n["NodeID"] for n in ray.nodes() if n["Alive"]
                     for name in n["Resources"] if name.startswith("node_")}
            if len(alive) == len(cluster.nodes):
                for node in cluster.nodes:
                    node.node_id = alive[node.name]
                return
            if time.monotonic() > deadline:
                raise RuntimeError(f"only {sorted(alive)} of {len(cluster.nodes)} nodes came "
                                   f"up in time:\n{cluster.logs()}")
            for node in cluster.nodes:
                if node.process.poll() is not None:
                    raise RuntimeError(f"{node.name} exited:\n{cluster.logs()}")
            time.sleep(0.5)
    finally:
        ray.shutdown()


@contextlib.contextmanager
def local_cluster(n_nodes: int = 2, hidden: dict[str, Path] | None = None
                  ) -> Iterator[LocalCluster]:
    """A head node and ``n_nodes - 1`` nodes joined to it, one CPU each, up and registered;
    every node stopped and its temporary folder removed at the end, whatever happened.
    ``hidden``: ``{node name: folder}``, an existing folder that node sees empty (a tmpfs
    over it, in the node's own mount namespace: see :func:`can_hide_folders`).

    The folder is a short one in the system's temporary folder, not pytest's: Ray puts unix
    sockets in it, and a socket's path may not exceed 107 bytes.
    """
    import ray

    temp_dir = Path(tempfile.mkdtemp(prefix="hapdata-ray-"))
    port = free_port()
    cluster = LocalCluster(f"127.0.0.1:{port}", temp_dir)
    deadline = time.monotonic() + START_TIMEOUT_S
    try:
        head = _start_node("node_0", ["--head", f"--port={port}", f"--temp-dir={temp_dir}",
                                      "--include-dashboard=false"], temp_dir / "node_0.log")
        cluster.nodes.append(head)
        _wait_for_port(port, head, deadline)
        for i in range(1, n_nodes):
            name = f"node_{i}"
            cluster.nodes.append(_start_node(name, [f"--address={cluster.address}"],
                                             temp_dir / f"{name}.log",
                                             (hidden or {}).get(name)))
        _wait_for_nodes(ray, cluster, deadline)
        yield cluster
    finally:
        if ray.is_initialized():
            ray.shutdown()
        for node in reversed(cluster.nodes):
            _stop_node(node)
        shutil.rmtree(temp_dir, ignore_errors=True)
