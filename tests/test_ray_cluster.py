"""The batch stages on a real multi-process Ray cluster (a head node and a second node
joined with ``ray start --address``, both on this machine): synth and plan spread over both
nodes, with the local executor's results.

Skipped without Ray (``pip install 'hapdata[ray]'``; CI installs it). ~30-60 s on 2 busy
cores, most of it Ray starting and connecting.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hapdata.executor import BatchReport, Done
from hapdata.mcapio import read_result
from hapdata.plan.batch import make_options, plan_episodes
from hapdata.synth.config import SynthConfig
from hapdata.synth.generate import generate_dataset
from tests.ray_cluster import LocalCluster, can_hide_folders, local_cluster

pytest.importorskip("ray", reason="Ray is not installed (pip install 'hapdata[ray]')")

N_EPISODES = 8
SMALL = SynthConfig(rrt_iterations=2000)


@pytest.fixture(scope="module")
def cluster() -> Iterator[LocalCluster]:
    with local_cluster(n_nodes=2) as running:
        yield running


def tree_bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def nodes_used(report: BatchReport[Any, Any]) -> set[str | None]:
    return {o.node for o in report.outcomes}


def plan_fields(result_file: Path) -> tuple[Any, ...]:
    """A result's content but its timings (which differ between any two runs)."""
    r = read_result(result_file)
    s = r.stats
    path = None if r.path is None else r.path.xy_m.tobytes()
    floats = np.array([s.final_cost, s.path_length_m]).tobytes()  # NaN without a path
    return (r.metadata, s.success, s.iterations, floats, s.cost_curve_cost.tobytes(), path,
            r.tree.segments_xy_m.tobytes())


def test_synth_and_plan_on_two_nodes_give_the_local_results(
        cluster: LocalCluster, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Relative paths, from a working folder the nodes were not started in: each task runs
    # in the driver's folder, as a local pool's processes do.
    monkeypatch.chdir(tmp_path)
    local = generate_dataset("local", N_EPISODES, seed=5, config=SMALL, workers=1,
                             progress="never")
    on_ray = generate_dataset("ray", N_EPISODES, seed=5, config=SMALL, executor="ray",
                              address=cluster.address, progress="never")
    assert local.ok
    assert on_ray.ok, on_ray.batch.summary()
    assert tree_bytes(tmp_path / "local") == tree_bytes(tmp_path / "ray")  # byte for byte
    ids = set(cluster.node_ids().values())
    assert nodes_used(on_ray.batch) == ids, "synth did not run on both nodes"
    assert nodes_used(local.batch) == {None}

    def options(out: str) -> Any:
        return make_options(out, cost="social", iterations=400, seed=2)

    # Both on the episodes the cluster wrote, so that the results name the same inputs.
    plan_local = plan_episodes(["ray"], options("plan-local"), workers=1, progress="never")
    plan_ray = plan_episodes(["ray"], options("plan-ray"), executor="ray",
                             address=cluster.address, progress="never")
    assert plan_local.ok
    assert plan_ray.ok, plan_ray.summary()
    assert nodes_used(plan_ray) == ids, "plan did not run on both nodes"
    names = sorted(p.name for p in (tmp_path / "plan-local").glob("*.mcap"))
    assert len(names) == N_EPISODES
    assert names == sorted(p.name for p in (tmp_path / "plan-ray").glob("*.mcap"))
    for name in names:
        assert plan_fields(tmp_path / "plan-local" / name) == \
            plan_fields(tmp_path / "plan-ray" / name), name
    solved = [o.value.success for o in plan_ray.outcomes if isinstance(o, Done)]
    assert len(solved) == N_EPISODES
    assert any(solved)  # real plans, not only "no path in budget"


@pytest.mark.skipif(not can_hide_folders(), reason="cannot start a node with a folder hidden "
                                                   "(unshare -m needs root)")
def test_a_node_without_the_shared_folder_fails_its_items_and_writes_nothing(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # node_1 sees an empty tmpfs where the driver and node_0 see tmp_path/out: a node
    # without the shared storage, mounted at the same path.
    out = tmp_path / "out"
    out.mkdir()
    monkeypatch.chdir(tmp_path)
    with local_cluster(n_nodes=2, hidden={"node_1": out}) as unshared:
        ids = unshared.node_ids()
        report = generate_dataset("out", N_EPISODES, seed=5, config=SMALL, executor="ray",
                                  address=unshared.address, progress="never")
    outcomes = report.batch.outcomes
    assert {o.node for o in outcomes} == set(ids.values()), "both nodes should have had items"
    for o in outcomes:
        if o.node == ids["node_1"]:
            assert not isinstance(o, Done)
            assert o.error_type == "ConfigError"
            assert "does not see the folder out as the driver does" in o.message
            assert "outputs must be on storage every node mounts at the same path" in o.message
        else:
            assert isinstance(o, Done), o
    written = sorted(p.name for p in out.glob("*.mcap"))
    assert written == sorted(o.value.file for o in outcomes if isinstance(o, Done))
    assert not list(out.glob(".hapdata-probe-*"))  # removed with the batch
