"""Benchmark: training at scale — the grid store's build, the data time of an epoch, and
data-parallel training with 1 and 2 ranks (docs/distributed-training.md).

Three measurements, on a folder of synthetic episodes (``hapdata synth`` + ``hapdata
index``; 200 x 200 grids):

``store``
    Build time of the grid store (:mod:`hapdata.train.data.store`) with 1 and 2 build workers
    and 1 or several shards, then the data time of one epoch: every batch of 10 read from
    the store and encoded (the five-category input, the label), as the training loop
    fetches them, without the model — for one process reading the whole store (the
    ``global`` order), and for rank 0 of 2 in the ``shard`` order (half the store). With
    ``--cold`` the store's pages are evicted from the page cache first
    (``posix_fadvise(DONTNEED)`` on its files only), so the epoch reads from the disk.
    ``--copies K`` lists every episode K times under K names (hard links in
    ``DATASET/.copies/<k>/``): a store of K times as many records, for a figure at a scale
    that would take hours to synthesise; decoding an episode costs the same whether or not
    its content is unique, but the K names share their inode and so their page cache (the
    MCAP files are read from memory from the second copy on: say so next to the figure).
``scaling``
    Training samples/s of ``hapdata train`` on the first ``--episodes`` episodes (batch 10,
    the paper's fp32 recipe), one rank (all cores) against ``--nproc 2`` (the cores split:
    one thread each), the second epoch's wall time; prints the ratio. On a machine whose
    cores other work also uses, both figures share them with it: run it under
    ``flock /tmp/hapdata-cpu.lock`` and read the load average printed before and after.

    python benchmarks/train_distributed.py store DATASET --workers 1,2 --shards 1,4
    python benchmarks/train_distributed.py store DATASET --copies 10 --workers 2 --shards 4
    python benchmarks/train_distributed.py scaling DATASET --episodes 200
"""

from __future__ import annotations

import sys

# Run as a script, this folder is sys.path[0], and its inspect.py (the inspect stage's
# benchmark) would shadow the standard library's inspect for numpy and torch.
if sys.path and sys.path[0] == __file__.rsplit("/", 1)[0]:
    sys.path.pop(0)

import argparse
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

BATCH = 10


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def rss_mb() -> str:
    """This process's resident memory now: anonymous (its own) and file pages (mapped store
    pages, which the kernel may drop at will)."""
    fields = dict(line.split(":", 1) for line in
                  Path("/proc/self/status").read_text().splitlines() if ":" in line)
    anon, file = (int(fields.get(k, "0 kB").split()[0]) / 1024 for k in ("RssAnon", "RssFile"))
    return f"RSS {anon:.0f} MB anonymous + {file:.0f} MB file pages"


def episode_list(dataset: Path, copies: int) -> list[Any]:
    """The store's episode files: the index's, each ``copies`` times under its own name."""
    from hapdata.dataset import load_index
    from hapdata.train.data.store import EpisodeFile

    table = load_index(dataset)
    pairs = list(zip(table["episode_id"].astype(str), table["file"].astype(str),
                     strict=True))
    out = []
    for k in range(copies):
        for eid, rel in pairs:
            name = rel
            if k:
                name = f".copies/{k}/{rel}"
                link = dataset / name
                if not link.exists():
                    link.parent.mkdir(parents=True, exist_ok=True)
                    os.link(dataset / rel, link)
            st = (dataset / name).stat()
            # (the id inside the file, so that the build's check holds; the store itself
            # reads records by position)
            out.append(EpisodeFile(eid, name, st.st_size, st.st_mtime_ns))
    return out


def evict(paths: list[Path]) -> None:
    """Drop these files' pages from the page cache (clean pages; others' files untouched)."""
    for path in paths:
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
            os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
        finally:
            os.close(fd)


def epoch_data_s(store: Any, positions: list[int], seed: int) -> tuple[float, float]:
    """Wall and CPU seconds to fetch and encode every batch of an epoch over ``positions``
    (one torch thread: what the data path costs a rank, not two threads' barrier waits on
    a busy machine)."""
    import numpy as np
    import torch

    from hapdata.model.encoding import GridEncoder
    from hapdata.train.data.dataset import batch_order

    torch.set_num_threads(1)
    encoder = GridEncoder("five")
    pos = np.asarray(positions, np.int64)
    t0, c0 = time.perf_counter(), time.process_time()
    for idx in batch_order(len(pos), BATCH, seed):
        grids = torch.from_numpy(store.read(pos[idx]))
        encoder.inputs(grids[:, 0])
        encoder.labels(grids[:, 1])
    return time.perf_counter() - t0, time.process_time() - c0


def store_bench(args: argparse.Namespace) -> None:
    from hapdata.mcapio import read_episode
    from hapdata.train.data.store import build_store, record_bytes

    dataset = Path(args.dataset)
    t0 = time.perf_counter()
    files = episode_list(dataset, args.copies)
    print(f"{len(files)} episodes ({args.copies} name(s) each of {len(files) // args.copies}); "
          f"listed in {time.perf_counter() - t0:.1f} s; load {load()}")
    rows, cols = read_episode(dataset / files[0].file, frames=False).grid.shape
    size_gb = len(files) * record_bytes(rows, cols) / 1e9
    cache = Path(tempfile.mkdtemp(prefix="store-", dir=args.cache))
    try:
        for shards in args.shards:
            for workers in args.workers:
                manifest = cache / f"bench-{shards}-{workers}.json"
                t0, c0 = time.perf_counter(), time.process_time()
                build_store(dataset, files, manifest, rows, cols, progress="never",
                            shards=shards, workers=workers)
                build_s, cpu = time.perf_counter() - t0, time.process_time() - c0
                print(f"build: {shards} shard(s), {workers} worker(s): {build_s:.1f} s wall "
                      f"({cpu:.1f} s CPU in this process"
                      f"{'' if workers == 1 else ', which writes; the workers decode'}; "
                      f"{build_s / len(files) * 1e3:.2f} ms/episode, "
                      f"{len(files) / build_s:.0f} episodes/s), {size_gb:.2f} GB; "
                      f"load {load()}", flush=True)
                keep = workers == args.workers[-1]
                if keep:
                    data_epochs(manifest, shards, args.cold)
                for path in cache.glob(f"bench-{shards}-{workers}*"):
                    path.unlink()
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    print(f"peak RSS {peak_rss_mb():.0f} MB")


def data_epochs(manifest: Path, shards: int, cold: bool) -> None:
    """Data time of an epoch: one process over all of it; rank 0 of 2 over its shards."""
    from hapdata.train.data.store import GridStore, ShardedStore

    data_files = sorted(manifest.parent.glob(f"{manifest.stem}*.grids"))
    views: list[tuple[str, Any]] = []
    if shards == 1:
        views.append(("one process, the whole store", lambda: GridStore(manifest)))
    else:
        views.append(("one process, the whole store", lambda: ShardedStore(manifest)))
        views.append(("rank 0 of 2, shard order (its shards)",
                      lambda: ShardedStore(manifest, [s for s in range(shards) if s % 2 == 0])))
    for label, opener in views:
        if cold:
            evict(data_files)
        t0 = time.perf_counter()
        store = opener()  # (opening checks the CRC: one read of the data)
        open_s = time.perf_counter() - t0
        if cold:
            evict(data_files)
        with store:
            seconds, cpu = epoch_data_s(store, list(range(len(store))), 0)
            memory = rss_mb()  # (the store still mapped)
        print(f"  data time, {label}: {len(store)} samples, epoch {seconds:.1f} s wall, "
              f"{cpu:.1f} s CPU ({seconds / len(store) * 1e3 * BATCH:.2f} / "
              f"{cpu / len(store) * 1e3 * BATCH:.2f} ms per batch of {BATCH}, "
              f"{len(store) / seconds:.0f} samples/s); open + CRC check {open_s:.1f} s"
              f"{'; from the disk (evicted)' if cold else '; page cache warm'}; "
              f"after it: {memory}", flush=True)


def scaling_bench(args: argparse.Namespace) -> None:
    from hapdata.dataset import load_index, write_split
    from hapdata.dataset.split import Split
    from hapdata.train import TrainConfig, train

    dataset = Path(args.dataset)
    ids = load_index(dataset)["episode_id"].astype(str).tolist()[:args.episodes + 2]
    write_split(dataset, Split("bench-scaling", {"train": tuple(ids[:-2]),
                                                 "val": tuple(ids[-2:])}))
    results = {}
    cores = os.cpu_count() or 1
    # (ranks, threads per rank): one process on all cores, one process on one thread (the
    # per-rank cost), and two ranks, the cores split between them
    variants = [(1, cores), (1, 1), (2, 0)]
    with tempfile.TemporaryDirectory(prefix="scaling-", dir=args.cache) as tmp:
        for nproc, threads in variants:
            config = TrainConfig.build(dataset_dir=str(dataset), split="bench-scaling",
                                 run_dir=f"{tmp}/run{nproc}-{threads}", epochs=args.epochs,
                                 batch_size=BATCH, device="cpu", precision="fp32",
                                 test_part="-",
                                 nproc=nproc, threads=threads)
            before = load()
            out = train(config, progress="never")
            seconds = out.history[-1]["seconds"]
            results[nproc, threads] = args.episodes / seconds
            print(f"{nproc} rank(s), {threads or cores // nproc} thread(s) each: epoch "
                  f"{len(out.history)} {seconds:.1f} s for {args.episodes} samples (+2 "
                  f"validated): {results[nproc, threads]:.1f} samples/s ({out.runtime}); "
                  f"load {before} -> {load()}", flush=True)
    print(f"2 ranks / 1 rank on {cores} threads: {results[2, 0] / results[1, cores]:.2f}x; "
          f"2 ranks / 1 rank on 1 thread: {results[2, 0] / results[1, 1]:.2f}x (the 2 ranks "
          f"share the same {cores} cores)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    s = sub.add_parser("store", help="store build time and per-epoch data time")
    s.add_argument("dataset", help="an indexed episode folder (200 x 200 grids)")
    s.add_argument("--copies", type=int, default=1,
                   help="list each episode this many times (hard links)")
    s.add_argument("--workers", default="1,2", help="build workers to time, e.g. 1,2")
    s.add_argument("--shards", default="1,4", help="shard counts to time, e.g. 1,4")
    s.add_argument("--cold", action="store_true",
                   help="evict the store from the page cache before each epoch")
    s.add_argument("--cache", default=None, help="folder for the stores (default: tmp)")
    c = sub.add_parser("scaling", help="training samples/s, 1 rank against 2")
    c.add_argument("dataset", help="an indexed episode folder (200 x 200 grids)")
    c.add_argument("--episodes", type=int, default=200, help="training samples per epoch")
    c.add_argument("--epochs", type=int, default=2, help="epochs (the last one is timed)")
    c.add_argument("--cache", default=None, help="folder for the runs (default: tmp)")
    args = parser.parse_args()
    print(f"load average before: {load()}")
    if args.what == "store":
        args.workers = [int(w) for w in args.workers.split(",")]
        args.shards = [int(v) for v in args.shards.split(",")]
        store_bench(args)
    else:
        scaling_bench(args)
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
