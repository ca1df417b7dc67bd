"""``hapdata train DATASET_DIR --split NAME -o RUN_DIR``.

A thin layer over :func:`hapdata.train.train` / :func:`hapdata.train.evaluate`; torch is
imported only when the command runs.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hapdata.cli.options import (
    add_progress_option,
    named_by_options,
    progress_mode,
    shipped_models,
)
from hapdata.cli.output import emit, say
from hapdata.model.config import ARCHITECTURES

if TYPE_CHECKING:
    from hapdata.train import EpochRecord, EvalResult, TrainConfig

# Options that map one-to-one onto TrainConfig / ModelConfig fields (argparse dest -> field).
TRAIN_FIELDS = ("epochs", "batch_size", "lr", "loss", "encoding", "device", "precision",
                "seed", "patience", "threshold", "val_fraction", "train_part", "val_part",
                "test_part", "threads", "cache_dir", "rerun", "init_from", "augment",
                "objective", "nproc", "shards", "sampling")
# Options of the medirl objective (argparse dest -> MedirlConfig field).
MEDIRL_FIELDS = {"plans": "repetitions", "plan_iterations": "iterations",
                 "val_iterations": "val_iterations", "mass": "mass", "lr_final": "lr_final",
                 "weight_decay": "weight_decay", "visitations": "visitations", "beta": "beta"}
# Options of the checkpoint selection (argparse dest -> SelectionConfig field).
SELECT_FIELDS = {"select_by": "by", "select_iterations": "iterations", "select_bias": "bias",
                 "select_scale": "prediction_scale", "select_alpha": "alpha",
                 "select_seeds": "seeds", "select_smooth": "smooth"}
MODEL_FIELDS = ("head", "coarse_width", "fine_width", "dropout", "pool_origin", "architecture")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "train", help="Train the FCN on episodes",
        description="Train the authors' FCN (MSFCN8) on a split of an episode folder. Writes "
                    "RUN_DIR/config.json, metrics.csv, loss.png, best/last checkpoints "
                    "(safetensors + JSON) and, when the split has a test part, "
                    "eval-<split>-test.json. Defaults are the paper's: Adam lr 1e-3, MSE, "
                    "80 epochs, batch 10, dropout 0.1, five-category input.")
    parser.add_argument("dataset", type=Path, metavar="DATASET_DIR",
                        help="episode folder with index.parquet and splits/")
    parser.add_argument("--split", default=None, metavar="NAME",
                        help="split name (splits/NAME.json); with --resume, the run's")
    parser.add_argument("-o", "--out", required=True, type=Path, metavar="RUN_DIR")
    g = parser.add_argument_group("training (paper defaults)")
    g.add_argument("--epochs", type=int, default=None, help="epochs (default 80)")
    g.add_argument("--batch-size", type=int, default=None, help="batch size (default 10)")
    g.add_argument("--lr", type=float, default=None, help="Adam learning rate (default 1e-3)")
    g.add_argument("--loss", choices=("mse", "bce", "dice"), default=None,
                   help="loss (default mse; bce and dice use a sigmoid head)")
    g.add_argument("--encoding", default=None,
                   help="input encoding: five (default), six, multi, multi_dist")
    g.add_argument("--seed", type=int, default=None, help="seed (default 0)")
    g.add_argument("--patience", type=int, default=None,
                   help="stop after N epochs without a better validation loss (default: off)")
    g.add_argument("--threshold", type=float, default=None,
                   help="prediction >= this counts as path for precision/recall (default 0.5)")
    g.add_argument("--augment", choices=("none", "rot90", "dihedral"), default=None,
                   help="training symmetries: none (default, the paper), rot90 (a random "
                        "quarter turn per sample and epoch) or dihedral (turns and mirrors)")
    g.add_argument("--init-from", default=None, metavar="MODEL",
                   help="start from the weights of a network: another run's best, one of "
                        "the authors' published Keras models (.h5), or shipped weights "
                        f"({shipped_models()}) (fine-tuning; the network follows that "
                        "model's unless model options say otherwise)")
    s = parser.add_argument_group("checkpoint selection (hapdata.train.planners)")
    s.add_argument("--select-by", choices=("loss", "mu"), default=None,
                   help="which epoch is best: loss (default, the paper: the lowest validation "
                        "loss) or mu (the lowest mean μ of one RRT* plan per validation "
                        "episode on the prediction; --patience counts it too)")
    s.add_argument("--select-iterations", type=int, default=None,
                   help="--select-by mu: RRT* iterations per validation plan (default 30000)")
    s.add_argument("--select-bias", type=float, default=None,
                   help="--select-by mu: share of samples from the prediction (default 0.7)")
    s.add_argument("--select-scale", choices=("raw", "max"), default=None,
                   help="--select-by mu: the prediction as a cost, as hapdata plan "
                        "--prediction-scale (default raw)")
    s.add_argument("--select-alpha", type=float, default=None,
                   help="--select-by mu: α of the prediction cost, as hapdata plan --alpha "
                        "(default 3)")
    s.add_argument("--select-seeds", type=int, default=None, metavar="N",
                   help="--select-by mu: plans per validation episode and epoch, each seeded "
                        "its own way; an episode's μ is their mean (default 1)")
    s.add_argument("--select-smooth", type=int, default=None, metavar="W",
                   help="--select-by mu: the epoch's score is the mean validation μ of the "
                        "last W epochs, this one included (default 1: its own)")
    d = parser.add_argument_group("data")
    d.add_argument("--train-part", default=None, help="part to learn from (train/learning)")
    d.add_argument("--val-part", default=None,
                   help="part to validate on (val/validation; '-' carves one from learning)")
    d.add_argument("--test-split-part", dest="test_part", default=None, metavar="PART",
                   help="part to test the best weights on after training (default test, if "
                        "the split has one; '-' for none)")
    d.add_argument("--val-fraction", type=float, default=None,
                   help="share of learning carved out for validation when the split has no "
                        "validation part (default 0.1)")
    d.add_argument("--cache-dir", default=None,
                   help="grid store folder (default DATASET_DIR/.cache/train)")
    o = parser.add_argument_group("objective (docs/medirl.md)")
    o.add_argument("--objective", choices=("fcn", "medirl"), default=None,
                   help="fcn (default): regress the path grid (the paper); medirl: learn a "
                        "cost map through RRT* (deep maximum-entropy IRL)")
    o.add_argument("--plans", type=int, default=None, metavar="K",
                   help="medirl: RRT* paths per sample and step (default 2)")
    o.add_argument("--plan-iterations", type=int, default=None,
                   help="medirl: RRT* iterations per learning plan (default 5000)")
    o.add_argument("--val-iterations", type=int, default=None,
                   help="medirl: RRT* iterations per validation plan (default 10000)")
    o.add_argument("--lr-final", type=float, default=None, metavar="SHARE",
                   help="medirl: the last epoch's learning rate as a share of --lr, reached "
                        "along a half cosine (default 1: constant)")
    o.add_argument("--weight-decay", type=float, default=None, metavar="W",
                   help="medirl: AdamW's decoupled weight decay (default 0: Adam)")
    o.add_argument("--mass", choices=("unit", "raw"), default=None,
                   help="medirl: visitations scaled to unit mass (default) or raw, the "
                        "maximum-entropy gradient cell for cell (docs/medirl.md)")
    o.add_argument("--visitations", choices=("rrtstar", "exact"), default=None,
                   help="medirl: the expected visitation of the gradient from RRT* plans "
                        "(default) or exact, the maximum-entropy path distribution's own on "
                        "the grid (docs/medirl.md)")
    o.add_argument("--beta", type=float, default=None,
                   help="medirl --visitations exact: inverse temperature of the path "
                        "distribution, nats per unit of path cost (default 80)")
    o.add_argument("--workers", type=int, default=None,
                   help="medirl and --select-by mu: planning processes (default: every CPU)")
    o.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="medirl and --select-by mu: where the plans run (default local)")
    m = parser.add_argument_group("model variants")
    m.add_argument("--head", choices=("relu", "sigmoid", "cost", "logcost"), default=None,
                   help="output activation (default relu; sigmoid with --loss bce/dice; "
                        "cost with --objective medirl, or logcost: bounded in log space)")
    m.add_argument("--coarse-width", type=int, default=None, help="coarse filters (16)")
    m.add_argument("--fine-width", type=int, default=None, help="fine filters (32)")
    m.add_argument("--dropout", type=float, default=None, help="dropout (0.1)")
    m.add_argument("--pool-origin", type=int, choices=(0, -1), default=None,
                   help="pooling windows start at 0 (default) or -1 (Keras-Theano)")
    m.add_argument("--architecture", choices=ARCHITECTURES, default=None,
                   help="msfcn8 (default, the paper's) or ladder (the coarse branch back to "
                        "the grid in three x2 steps with skips; from an MSFCN8's weights "
                        "with --init-from, its new convs start at identity)")
    r = parser.add_argument_group("runtime")
    r.add_argument("--device", choices=("auto", "cpu", "cuda"), default=None,
                   help="default auto (CUDA when available)")
    r.add_argument("--precision", choices=("auto", "fp32", "bf16", "fp16"), default=None,
                   help="default auto: on CPU bf16 where it has bf16 units (AMX-BF16, "
                        "AVX512-BF16), else fp32; on a GPU bf16 (else fp16) autocast. bf16 on "
                        "a CPU without them warns: emulated, slower than fp32")
    r.add_argument("--threads", type=int, default=None, help="CPU threads (default: torch's)")
    r.add_argument("--rerun", default=None, metavar="FILE.rrd",
                   help="log loss curves and a sample prediction to a Rerun recording")
    r.add_argument("--resume", action="store_true",
                   help="continue RUN_DIR from its last checkpoint (exact on CPU)")
    r.add_argument("--evaluate-only", action="store_true",
                   help="only score RUN_DIR's best checkpoint (or, with --init-from, that "
                        "model's, scores written into RUN_DIR) on --test-split-part (default "
                        "test) of --split (default the run's)")
    add_progress_option(r, help="no progress bars")
    p = parser.add_argument_group("data-parallel training (docs/distributed-training.md)")
    p.add_argument("--nproc", type=int, default=None,
                   help="ranks to start on this machine (default 1; leave it out under "
                        "torchrun): --batch-size is the global batch, split over them")
    p.add_argument("--shards", type=int, default=None,
                   help="shard files of the grid store (default 1: one file)")
    p.add_argument("--sampling", choices=("global", "shard"), default=None,
                   help="data order over the ranks: global (default: the single-process "
                        "order, split) or shard (each rank reads only its shards)")
    parser.set_defaults(handler=run)


def build_config(args: argparse.Namespace) -> TrainConfig:
    """The run's config from the options (on ``--resume``: the saved one, with the options
    given on the command line applied). A bad value given as an option is named by the
    option (``--epochs: expected an integer ≥ 1, got 0``)."""
    names = {"test_part": "--test-split-part"}  # the others: "--" + the field, with dashes
    flags = {f: names.get(f, "--" + f.replace("_", "-")) for f in (*TRAIN_FIELDS, *MODEL_FIELDS)
             if getattr(args, f) is not None}
    flags.update({field: "--" + dest.replace("_", "-") for dest, field in MEDIRL_FIELDS.items()
                  if getattr(args, dest) is not None})
    select = {field: "--" + dest.replace("_", "-") for dest, field in SELECT_FIELDS.items()
              if getattr(args, dest) is not None}  # (field names shared with MedirlConfig)
    shaping = [select[f] for f in ("seeds", "smooth") if f in select]
    if shaping and not args.resume and args.select_by != "mu":  # (the config refuses them)
        from hapdata.errors import UsageError

        raise UsageError(f"{shaping[0]}: an option of --select-by mu; this run selects its "
                         f"best epoch by {args.select_by or 'loss'}")
    with named_by_options(select, ("SelectionConfig",)), named_by_options(
            flags, ("TrainConfig", "DataConfig", "OptimConfig", "RuntimeConfig",
                    "ParallelConfig", "LogConfig", "ModelConfig", "MedirlConfig")):
        config = _build_config(args)
    _refuse_options_of_another_mode(args, config)
    return config


def _refuse_options_of_another_mode(args: argparse.Namespace, config: TrainConfig) -> None:
    """An option of the other objective, or of selection by μ in a run that does not select
    by μ, is a usage error: it would be silently ignored."""
    from hapdata.errors import UsageError

    medirl = [f"--{d.replace('_', '-')}" for d in MEDIRL_FIELDS if getattr(args, d) is not None]
    if medirl and config.objective != "medirl":
        raise UsageError(f"{medirl[0]}: an option of --objective medirl; this run's "
                         f"objective is {config.objective}")
    select = [f"--{d.replace('_', '-')}" for d in SELECT_FIELDS
              if d != "select_by" and getattr(args, d) is not None]
    if select and config.objective == "medirl":
        raise UsageError(f"{select[0]}: an option of --select-by mu; the medirl objective "
                         f"validates by its own plans (--val-iterations)")
    if select and config.selection.by != "mu":
        raise UsageError(f"{select[0]}: an option of --select-by mu; this run selects its "
                         f"best epoch by {config.selection.by}")


def _build_config(args: argparse.Namespace) -> TrainConfig:
    import dataclasses

    from hapdata.errors import UsageError
    from hapdata.model.config import ModelConfig
    from hapdata.model.encoding import encoding_channels
    from hapdata.model.loading import load_weights
    from hapdata.model.reference import resolve_model
    from hapdata.train import MedirlConfig, SelectionConfig, TrainConfig, load_config

    given: dict[str, Any] = {f: getattr(args, f) for f in TRAIN_FIELDS
                             if getattr(args, f) is not None}
    model_given: dict[str, Any] = {f: getattr(args, f) for f in MODEL_FIELDS
                                   if getattr(args, f) is not None}
    medirl_given = {field: getattr(args, dest) for dest, field in MEDIRL_FIELDS.items()
                    if getattr(args, dest) is not None}
    select_given = {field: getattr(args, dest) for dest, field in SELECT_FIELDS.items()
                    if getattr(args, dest) is not None}
    if args.resume:
        saved = load_config(args.out)
        if args.split is not None:
            given["split"] = args.split
        return saved.with_fields(
            run_dir=str(args.out), dataset_dir=str(args.dataset),
            model=dataclasses.replace(saved.model, **model_given),
            medirl=dataclasses.replace(saved.medirl, **medirl_given),
            selection=dataclasses.replace(saved.selection, **select_given), **given)
    if args.split is None:
        raise UsageError("--split NAME is required (the split file splits/NAME.json)")
    medirl = given.get("objective") == "medirl"
    if medirl:  # the planner in the loop runs on the CPU; so does the network (docs/medirl.md)
        given.setdefault("device", "cpu")
        given.setdefault("precision", "fp32")
    if args.init_from is not None:  # the network (and its input) of the model it starts from
        kinds = ("path-prediction", "cost-map") if medirl else ("path-prediction",)
        init = load_weights(resolve_model(args.init_from, kinds=kinds, what="--init-from"))
        given.setdefault("encoding", str(init.train_config.get("encoding", "five")))
        if medirl:  # (a path predictor's features under a cost head, hapdata.train.medirl.init)
            model_given.setdefault("head", "cost")
        return TrainConfig.build(dataset_dir=str(args.dataset), split=args.split,
                                 run_dir=str(args.out),
                                 model=dataclasses.replace(init.model_config, **model_given),
                                 medirl=MedirlConfig(**medirl_given),
                                 selection=SelectionConfig(**select_given), **given)
    encoding = given.get("encoding", "five")
    loss = given.get("loss", "mse")
    model_given.setdefault("head", "cost" if medirl else "relu" if loss == "mse"
                           else "sigmoid")
    model_given.setdefault("in_channels", encoding_channels(encoding))
    return TrainConfig.build(dataset_dir=str(args.dataset), split=args.split,
                             run_dir=str(args.out), model=ModelConfig(**model_given),
                             medirl=MedirlConfig(**medirl_given),
                             selection=SelectionConfig(**select_given), **given)


def _num(value: float) -> str:
    return "nan" if math.isnan(value) else f"{value:.4g}"


def epoch_line(record: EpochRecord) -> str:
    r = record.row
    if "val_precision" not in r:  # a medirl run: its validation loss is μ
        return (f"epoch {int(r['epoch'])}/{record.epochs}  "
                f"train surrogate {_num(r['train_loss'])} visitation mse "
                f"{_num(r['train_mse'])} solved {_num(r['train_solved'])}  |  val mu "
                f"{_num(r['val_loss'])} m (median {_num(r['val_mu_median_m'])})  "
                f"{r['seconds']:.1f} s (plans {r['plan_s']:.1f}, net {r['net_s']:.1f})"
                f"{'  *best' if record.best else ''}")
    smoothed = (f", smoothed {_num(r['val_mu_smooth_m'])}" if "val_mu_smooth_m" in r
                else "")
    planned = (f" mu {_num(r['val_mu_m'])} m (median {_num(r['val_mu_median_m'])}{smoothed})"
               if "val_mu_m" in r else "")
    return (f"epoch {int(r['epoch'])}/{record.epochs}  "
          f"train loss {_num(r['train_loss'])} mse {_num(r['train_mse'])}  |  "
          f"val loss {_num(r['val_loss'])} mse {_num(r['val_mse'])} "
          f"P {_num(r['val_precision'])} R {_num(r['val_recall'])}{planned}  "
          f"{r['seconds']:.1f} s{'  *best' if record.best else ''}")


def eval_lines(result: EvalResult) -> list[str]:
    s = result.scores
    lines = [f"{result.split}/{result.part} ({result.episodes} episodes, {result.checkpoint} "
             f"checkpoint, epoch {result.epoch}): test MSE {_num(s['mse'])}, MAE "
             f"{_num(s['mae'])}, loss {_num(s['loss'])}, precision {_num(s['precision'])}, "
             f"recall {_num(s['recall'])}"]
    if result.path is not None:
        lines.append(f"saved {result.path}")
    return lines


def _eval_record(result: EvalResult | None) -> dict[str, Any] | None:
    if result is None:
        return None
    return {"split": result.split, "part": result.part, "checkpoint": result.checkpoint,
            "epoch": result.epoch, "episodes": result.episodes, "scores": result.scores,
            "path": result.path}


def run(args: argparse.Namespace) -> int:
    from hapdata.train import evaluate

    progress = progress_mode(args)
    if args.evaluate_only:
        part = args.test_part or "test"
        result = evaluate(args.out, part, dataset_dir=args.dataset, split=args.split,
                          device=args.device or "auto", precision=args.precision,
                          cache_dir=args.cache_dir, progress=progress,
                          model_path=args.init_from)
        emit(args, eval_lines(result), test=_eval_record(result))
        return 0
    config = build_config(args)
    on_epoch = lambda record: say(args, epoch_line(record))  # noqa: E731
    if config.objective == "medirl":
        from hapdata.irl.planned_training import fit_medirl  # the planner in the loop

        out = fit_medirl(config, resume=args.resume, workers=args.workers,
                         executor=args.executor, progress=progress, on_epoch=on_epoch)
    else:
        from hapdata.irl.planned_training import fit  # (the validation plans, by mu)

        epoch_log = None
        if config.logging.rerun:
            from hapdata.inspect.training_log import RerunLog  # rerun lives in inspect

            path, name = config.logging.rerun, Path(config.run_dir).name
            epoch_log = lambda: RerunLog(path, name)  # noqa: E731 (made once the run starts)
        out = fit(config, resume=args.resume, workers=args.workers, executor=args.executor,
                  progress=progress, on_epoch=on_epoch, epoch_log=epoch_log)
    if out.rank:  # another rank of a torchrun run: rank 0 reports
        return 0
    for note in out.notes:
        print(f"hapdata train: note: {note}", file=sys.stderr)
    score = ("mu" if config.objective == "medirl" or config.selection.by == "mu"
             else "loss")
    if config.selection.smooth > 1:
        score = f"mu (mean of the last {config.selection.smooth} epochs)"
    lines = [f"{out.runtime}: {out.epochs_done} epoch(s) on {len(out.parts.train)} episodes "
             f"({out.parts.train_part}), validated on {len(out.parts.val)} "
             f"({out.parts.val_part}){'; stopped early' if out.stopped_early else ''}",
             f"best epoch {out.best_epoch}: val {score} {_num(out.best_val_loss)}; run in "
             f"{out.run_dir}"]
    if out.test is not None:
        lines += eval_lines(out.test)
    emit(args, lines, run_dir=out.run_dir, epochs=out.epochs_done, best_epoch=out.best_epoch,
         best_val_loss=out.best_val_loss, stopped_early=out.stopped_early,
         runtime=out.runtime, notes=list(out.notes), test=_eval_record(out.test))
    return 0
