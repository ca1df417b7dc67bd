"""Data-parallel training on CPU (gloo): two ranks with global batch B against one process
with batch B — the equivalence check of docs/distributed-training.md — plus the shard
order, resume, torchrun, and the refusals.

Tolerances (relative): the loss curves, validation and test MSE within ``RTOL``; the
weights and Adam's moments within ``STATE_RTOL`` of each tensor's largest value. What may
differ is only the order of float additions (each rank sums its half of a batch, gloo
sums the halves): measured here, 1.1e-7 relative on the curves, 1.3e-8 on the test MSE and
1.1e-5 on the moments (Adam's second moment) after 12 steps. Runs broken on purpose — the
ranks' gradients not all-reduced, averaged without their weights, or summed — were off by
1.7e-2 to 1.5e-1 on the curves and by 4 to 5 times the moments' size
(docs/distributed-training.md, "What the equivalence check shows"). Dropout is off
(``dropout=0``): with it, each rank draws its own masks, which is a different, equally
valid, random run.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import safetensors.torch
import torch

from hapdata.errors import ConfigError
from hapdata.model.config import ModelConfig
from hapdata.train import TrainConfig, TrainResult, evaluate, train
from hapdata.train.parallel.distributed import World, world_from_env
from hapdata.train.results import EpochRecord
from tests.train.episodes import make_dataset

RTOL = 1e-4
STATE_RTOL = 1e-3
PARTS = {"train": 25, "val": 3, "test": 4}  # 25: the last batch of 8 has 1 sample


@pytest.fixture(scope="module")
def eq_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """32 tiny episodes, split ``eq`` (train 25 / val 3 / test 4)."""
    return make_dataset(tmp_path_factory.mktemp("eq") / "ds", 32, parts=PARTS, split="eq")


def config(dataset: Path, run: Path, **kw: object) -> TrainConfig:
    base: dict[str, object] = {"epochs": 3, "batch_size": 8, "seed": 5, "threads": 1,
                               "precision": "fp32", "model": ModelConfig(dropout=0.0)}
    base.update(kw)
    return TrainConfig.build(dataset_dir=str(dataset), split="eq", run_dir=str(run),
                       **base)  # type: ignore[arg-type]


def state(run: Path) -> dict[str, torch.Tensor]:
    return safetensors.torch.load_file(run / "last.safetensors")


def close(a: float, b: float, rtol: float = RTOL) -> bool:
    return math.isclose(a, b, rel_tol=rtol)


@pytest.fixture(scope="module")
def one_process(eq_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> TrainResult:
    return train(config(eq_dataset, tmp_path_factory.mktemp("one") / "run"),
                 progress="never")


@pytest.fixture(scope="module")
def two_ranks(eq_dataset: Path, tmp_path_factory: pytest.TempPathFactory
              ) -> tuple[TrainResult, list[EpochRecord]]:
    seen: list[EpochRecord] = []
    out = train(config(eq_dataset, tmp_path_factory.mktemp("two") / "run", nproc=2),
                progress="never", on_epoch=seen.append)
    return out, seen


def test_two_ranks_match_one_process(one_process: TrainResult,
                                     two_ranks: tuple[TrainResult, list[EpochRecord]]) -> None:
    one, (two, seen) = one_process, two_ranks
    assert two.runtime.endswith("2 ranks (gloo)")
    assert [int(r.row["epoch"]) for r in seen] == [1, 2, 3]  # rank 0's records, relayed
    assert len(one.history) == len(two.history) == 3
    for a, b in zip(one.history, two.history, strict=True):
        for key in ("train_loss", "train_mse", "train_mae", "val_loss", "val_mse"):
            assert close(a[key], b[key]), (key, a[key], b[key])
    assert one.history[-1]["train_loss"] < one.history[0]["train_loss"]  # it learns
    assert one.best_epoch == two.best_epoch
    assert one.test is not None
    assert two.test is not None
    assert two.test.episodes == 4
    for key in ("mse", "mae", "loss"):
        assert close(one.test.scores[key], two.test.scores[key]), key
    # the same update rule on the same (averaged, weighted) gradients: weights and moments
    sa, sb = state(one.run_dir), state(two.run_dir)
    assert sa.keys() == sb.keys()
    for key in sa:
        scale = float(sa[key].abs().max()) or 1.0
        assert float((sa[key] - sb[key]).abs().max()) <= STATE_RTOL * scale, key
    # rank 0 alone wrote the run folder: the files a single process writes, no others
    assert sorted(p.name for p in two.run_dir.iterdir()) == \
        sorted(p.name for p in one.run_dir.iterdir())


def test_test_scores_are_all_ranks_samples(two_ranks: tuple[TrainResult, list[EpochRecord]]
                                           ) -> None:
    two, _ = two_ranks
    assert two.test is not None
    alone = evaluate(two.run_dir, "test", progress="never", write=False)  # one process
    for key in ("mse", "mae", "loss", "precision", "recall"):
        a, b = alone.scores[key], two.test.scores[key]
        assert (math.isnan(a) and math.isnan(b)) or close(a, b, 1e-6), key
    saved = json.loads((two.run_dir / "eval-eq-test.json").read_text())
    assert saved["episodes"] == 4
    assert close(saved["scores"]["mse"], two.test.scores["mse"], 1e-12)


@pytest.mark.slow
def test_a_distributed_run_resumes_exactly(eq_dataset: Path, tmp_path: Path,
                                           two_ranks: tuple[TrainResult, list[EpochRecord]]
                                           ) -> None:
    whole, _ = two_ranks
    part = config(eq_dataset, tmp_path / "run", nproc=2, epochs=1)
    assert train(part, progress="never").epochs_done == 1
    rest = train(part.with_fields(epochs=3), resume=True, progress="never")
    assert rest.epochs_done == 3
    sw, sr = state(whole.run_dir), state(rest.run_dir)
    assert all(torch.equal(sw[k], sr[k]) for k in sw)  # gloo's sums are deterministic
    assert [r["val_loss"] for r in rest.history] == [r["val_loss"] for r in whole.history]


@pytest.mark.slow
def test_shard_order_reads_own_shards_and_scores_all(eq_dataset: Path, tmp_path: Path
                                                     ) -> None:
    out = train(config(eq_dataset, tmp_path / "run", nproc=2, shards=4, sampling="shard"),
                progress="never")
    assert out.epochs_done == 3
    assert all(math.isfinite(r["train_loss"]) for r in out.history)
    assert out.test is not None
    alone = evaluate(out.run_dir, "test", progress="never", write=False)
    assert close(alone.scores["mse"], out.test.scores["mse"], 1e-6)
    cache = eq_dataset / ".cache" / "train"
    tops = [p for p in cache.glob("*.json")
            if json.loads(p.read_text()).get("format") == "hapdata.gridstore-shards"]
    assert [json.loads(p.read_text())["shards"] for p in tops] == [4]


@pytest.mark.slow
def test_torchrun_runs_the_same_training(eq_dataset: Path, tmp_path: Path,
                                         two_ranks: tuple[TrainResult, list[EpochRecord]]
                                         ) -> None:
    two, _ = two_ranks
    run = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc-per-node",
         "2", "-m", "hapdata", "train", str(eq_dataset), "--split", "eq", "-o", str(run),
         "--epochs", "3", "--batch-size", "8", "--seed", "5", "--threads", "1",
         "--dropout", "0", "--precision", "fp32", "--no-progress"],
        capture_output=True, text=True, timeout=280, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.count("test MSE") == 1  # rank 0 reports, rank 1 is quiet
    assert "2 ranks (gloo)" in proc.stdout
    st, sw = state(run), state(two.run_dir)
    assert all(torch.equal(st[k], sw[k]) for k in st)  # the --nproc run, bit for bit


def test_world_from_the_torchrun_environment() -> None:
    assert world_from_env({}) is None
    env = {"RANK": "3", "WORLD_SIZE": "4", "LOCAL_RANK": "1", "LOCAL_WORLD_SIZE": "2"}
    assert world_from_env(env) == World(3, 4, 1, 2)
    with pytest.raises(ConfigError, match="inconsistent"):
        world_from_env({**env, "RANK": "4"})
    with pytest.raises(ConfigError, match="malformed"):
        world_from_env({**env, "RANK": "x"})


def test_impossible_distributed_settings_are_refused(eq_dataset: Path, tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ConfigError, match="global batch; it must split evenly over the 3"):
        train(config(eq_dataset, tmp_path / "a", nproc=3), progress="never")
    with pytest.raises(ConfigError, match="need at least 2 shards"):
        train(config(eq_dataset, tmp_path / "b", nproc=2, sampling="shard"),
              progress="never")
    monkeypatch.setenv("WORLD_SIZE", "2")
    monkeypatch.setenv("RANK", "0")
    with pytest.raises(ConfigError, match="torchrun already started the ranks"):
        train(config(eq_dataset, tmp_path / "c", nproc=2), progress="never")
    assert not (tmp_path / "a").exists()
    assert not (tmp_path / "b").exists()


def test_the_command_refuses_an_uneven_batch_in_one_line(eq_dataset: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]
                                                         ) -> None:
    from hapdata.cli.main import main

    code = main(["train", str(eq_dataset), "--split", "eq", "-o", str(tmp_path / "run"),
                 "--nproc", "3", "--batch-size", "8", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 1
    assert err == ("hapdata train: error: --batch-size 8 is the global batch; it must split "
                   "evenly over the 3 ranks\n")
