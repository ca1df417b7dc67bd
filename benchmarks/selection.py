"""Benchmark: what ``hapdata train --select-by mu`` costs an epoch, against the same epoch
selected by validation loss.

Two runs of ``--epochs N`` on the same split, seed and starting weights, one after the other
in this process: the paper's selection (validation loss) and selection by μ (one RRT* plan per
validation episode and epoch on the prediction, ``--iterations``, the prediction scaled by its
maximum, α 30, bias 0.7: ``reproduce upo-real``'s planner). Printed: the wall time per epoch
of each, the ratio, and the validation μ of each epoch. The two runs train the same weights
(the selection only decides which epoch is kept), so the difference is the validation plans.
Run it on a quiet machine, under ``flock /tmp/hapdata-cpu.lock`` where others share it.

    python -P benchmarks/selection.py --dataset episodes/upo --split set1 [--epochs 2] \\
        [--init-from pretrained:synthetic-paper-10k] [--iterations 30000] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dataset", type=Path, required=True)
    parser.add_argument("--split", default="set1")
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--init-from", default="pretrained:synthetic-paper-10k")
    parser.add_argument("--iterations", type=int, default=30000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()

    from hapdata.irl.planned_training import fit
    from hapdata.model.checkpoint import load_checkpoint
    from hapdata.train import SelectionConfig, TrainConfig

    print(f"load average before: {os.getloadavg()[0]:.2f}")
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        for by in ("loss", "mu"):
            selection = SelectionConfig(by=by, iterations=args.iterations,
                                        prediction_scale="max", alpha=30.0)
            config = TrainConfig.build(dataset_dir=str(args.dataset), split=args.split,
                                 run_dir=str(Path(tmp) / by), epochs=args.epochs,
                                 init_from=args.init_from, threads=args.threads,
                                 test_part="-", selection=selection)
            if by == "loss":  # the grid store is built once, outside the timing
                fit(config.with_fields(run_dir=str(Path(tmp) / "warm"), epochs=1),
                    progress="never")
            t0 = time.perf_counter()
            result = fit(config, workers=args.workers, progress="never")
            walls[by] = (time.perf_counter() - t0) / args.epochs
            mus = [f"{r.get('val_mu_m', float('nan')):.3f}" for r in result.history]
            print(f"select by {by}: {walls[by]:.1f} s an epoch ({args.epochs} epochs on "
                  f"{len(result.parts.train)} episodes, {len(result.parts.val)} validated); "
                  f"val μ per epoch: {', '.join(mus)}")
        same = all((load_checkpoint(Path(tmp) / "loss", "last").model_state[k]
                    == load_checkpoint(Path(tmp) / "mu", "last").model_state[k]).all()
                   for k in load_checkpoint(Path(tmp) / "loss", "last").model_state)
    print(f"ratio (by mu / by loss): {walls['mu'] / walls['loss']:.2f}x; the same weights: "
          f"{bool(same)}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
