"""Benchmark: the medirl objective (``hapdata train --objective medirl``): the synthetic check
at full size, and the time of an epoch against an FCN epoch on the same data.

- ``check``: :func:`hapdata.irl.medirl_recovery.medirl_check` with ``--learning`` (a tenth
  carved out for validation) and ``--test`` held-out synthetic demonstrations made by RRT* on
  known social weights w*. Passes when RRT* on the learned cost map is within 15 % of RRT* on
  the true cost in mean μ to the held-out demonstrations and the learned map ranks the free
  cells like the true cost (Spearman ≥ 0.5).
- ``speed``: one epoch of ``hapdata train`` (the FCN, MSE) and one medirl epoch at each
  ``--iterations`` budget and with exact visitations at each ``--exact`` beta, on the same
  split (``--dataset DIR --split set1``), one after the
  other in this process: the wall time of each (training and validation), the medirl epoch's
  time waiting for plans, and the ratio to the FCN epoch. Run it on a quiet machine, under
  ``flock /tmp/hapdata-cpu.lock`` where others share it.

- ``freemap``: the loop without the network, on the check's held-out demonstrations: a free
  cost map per demonstration, descended ``--steps`` times along the trainer's surrogate
  gradient (two plans per step), against RRT* on a flat and on the true cost. It shows
  whether the planner in the loop and the gradient can bring the plans onto a demonstration
  at all (they can: a network that fails the check fails to generalise, not to follow).

- ``heads``: the true cost in the forms a cost head can give (squeezed into ``cost``'s
  (1, 11), scaled to it, in ``logcost``'s form), planned on the check's held-out
  demonstrations: whether a learned map that ranked every cell right could pass (it could:
  the head's form is not what fails).

- ``oracle``: the network taught the true cost itself (regression of the log true cost on the
  check's learning scenes, no planner): its held-out rank correlation and the μ of RRT* on
  its map; what the network and the data allow when the signal is the whole map.

- ``checkmaps``: a finished check's learned maps beside the true cost on held-out scenes
  (``--check ROOT/check -o OUT.png``).

- ``figure``: a learned cost map next to its input grid and the demonstration, with the plan
  RRT* makes on it (``--run RUN --episode FILE -o docs/img/medirl_costmap.png``).

    python -P benchmarks/medirl.py check [--learning 120] [--test 30] [--epochs 30] \\
        [--init-from pretrained:synthetic-paper]
    python -P benchmarks/medirl.py freemap [--learning 60] [--test 20] [--steps 25]
    python -P benchmarks/medirl.py heads [--learning 240] [--test 20]
    python -P benchmarks/medirl.py oracle [--learning 240] [--test 20] [--epochs 25] [--save DIR]
    python -P benchmarks/medirl.py checkmaps --check ROOT/check -o OUT.png
    python -P benchmarks/medirl.py figure --run runs/medirl-set1 --episode E.mcap -o OUT.png
    python -P benchmarks/medirl.py speed --dataset episodes/upo --split set1 \\
        [--iterations 2000,5000,10000] [--exact 80] [--workers 2]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any


def check(args: argparse.Namespace, root: Path) -> None:
    from hapdata.irl.medirl_recovery import MedirlCheckOptions, medirl_check

    options = MedirlCheckOptions(learning=args.learning, test=args.test, seed=args.seed,
                                 head=args.head,
                                 train={"epochs": args.epochs, "batch_size": args.batch_size,
                                        "lr": args.lr, "init_from": args.init_from,
                                        "augment": args.augment, "encoding": args.encoding},
                                 medirl={"iterations": args.iterations, "mass": args.mass,
                                         "bias": args.bias, "repetitions": args.plans,
                                         "lr_final": args.lr_final,
                                         "weight_decay": args.weight_decay,
                                         "visitations": args.visitations, "beta": args.beta})
    t0 = time.perf_counter()
    r = medirl_check(root / "check", options, workers=args.workers, progress="never",
                     resume=args.resume)
    print("| demonstrations (learning / test) | start | epochs (best) | μ on the true cost, m | "
          "μ on the learned map, m | ratio (≤ 1.15) | μ on length, m | Spearman (≥ 0.5) | "
          "fit: learned / length on learning demos, m | learning wall, s | pass |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    estimator = (f"exact visitations, beta {args.beta:g}" if args.visitations == "exact"
                 else f"{args.plans} x {args.iterations} bias {args.bias:g}")
    print(f"| {args.learning} / {args.test} | {args.init_from or 'random'}, {args.head}, "
          f"{args.mass} mass, {estimator}, "
          f"augment {args.augment}, {args.encoding}, lr final "
          f"{args.lr_final:g}, weight decay {args.weight_decay:g} | {r.epochs} "
          f"({r.best_epoch}) | {r.mu_true_m:.3f} | {r.mu_learned_m:.3f} | {r.mu_ratio:.3f} | "
          f"{r.mu_uniform_m:.3f} | {r.spearman:.3f} | {r.mu_learned_fit_m:.3f} / "
          f"{r.mu_uniform_fit_m:.3f} | {r.learn_seconds:.0f} | "
          f"{'yes' if r.passed() else 'no'} |")
    print(f"(whole check {time.perf_counter() - t0:.0f} s)")


def freemap(args: argparse.Namespace, root: Path) -> None:
    import numpy as np
    import torch

    from hapdata.dataset import load_index, load_split
    from hapdata.eval.demonstrations import load_problem
    from hapdata.irl.demos import load_demonstration
    from hapdata.irl.medirl import VisitTask, plan_visits, visitation_grid
    from hapdata.irl.plans import PlanSettings, cost_grid
    from hapdata.irl.weights_check import SPLIT, TRUE_WEIGHTS, RecoveryOptions, make_demonstrations
    from hapdata.train.medirl.trainer import surrogate_loss

    dataset = make_demonstrations(root / "episodes", RecoveryOptions(
        learning=args.learning, test=args.test, seed=args.seed, expert_iterations=10000,
        robot_radius_m=0.2), workers=args.workers,
        progress="never")
    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    t0 = time.perf_counter()
    mus: dict[str, list[float]] = {"flat": [], "true": [], "free": []}
    for i, e in enumerate(sorted(load_split(dataset, SPLIT)["test"])):
        f = str(dataset / by_id[e])
        sample = load_problem(f)
        assert sample.demo_xy_m is not None
        demo = torch.from_numpy(visitation_grid(sample.demo_xy_m, sample.grid, sample.style))
        true_c = cost_grid(load_demonstration(f), TRUE_WEIGHTS,
                           PlanSettings(10000, 0.2)).astype(np.float32)
        seeds = (7919 * i, 7919 * i + 1)
        cost = np.full(sample.grid.shape, 6.0, np.float32)
        for name, c, bias in (("flat", cost, 0.5), ("true", true_c, 0.0)):
            mus[name].append(plan_visits(VisitTask(f, c, seeds, 10000, 0.2, measure=True,
                                                   bias=bias)).mu_m)
        for k in range(args.steps):
            v = plan_visits(VisitTask(f, cost, (100 + 2 * k, 101 + 2 * k), 5000, 0.2,
                                      bias=0.5))
            t = torch.from_numpy(cost)[None].requires_grad_()
            surrogate_loss(t, demo[None], torch.from_numpy(v.visitation)[None],
                           torch.tensor([v.solved])).backward()  # type: ignore[no-untyped-call]
            assert t.grad is not None
            cost = np.clip(cost - float(demo.sum()) * t.grad[0].numpy(), 1, 11).astype(
                np.float32)
        mus["free"].append(plan_visits(VisitTask(f, cost, seeds, 10000, 0.2, measure=True,
                                                 bias=0.5)).mu_m)
    print("| held-out demonstrations | steps | μ flat, m | μ true cost, m | μ free map, m |")
    print("|---|---|---|---|---|")
    m = {k: float(np.nanmean(v)) for k, v in mus.items()}
    print(f"| {args.test} | {args.steps} | {m['flat']:.3f} | {m['true']:.3f} | "
          f"{m['free']:.3f} |")
    print(f"({time.perf_counter() - t0:.0f} s)")


def heads(args: argparse.Namespace, root: Path) -> None:
    """The true cost in the forms a cost head can give, planned on the check's held-out
    demonstrations: what a learned map could reach if it ranked every cell right."""
    import numpy as np

    from hapdata.dataset import load_index, load_split
    from hapdata.executor import WorkerPool
    from hapdata.irl.demos import load_demonstration
    from hapdata.irl.medirl_recovery import MedirlCheckOptions, _test_plans
    from hapdata.irl.plans import PlanSettings, cost_grid
    from hapdata.irl.weights_check import SPLIT, TRUE_WEIGHTS, RecoveryOptions, make_demonstrations
    from hapdata.model.config import COST_RANGE, LOG_COST_RANGE

    dataset = make_demonstrations(root / "episodes", RecoveryOptions(
        learning=args.learning, test=args.test, seed=args.seed, expert_iterations=10000,
        robot_radius_m=0.2), workers=args.workers, progress="never")
    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    files = [dataset / by_id[e] for e in sorted(load_split(dataset, SPLIT)["test"])]
    settings = PlanSettings(iterations=10000, robot_radius_m=0.2)
    true = [cost_grid(load_demonstration(f), TRUE_WEIGHTS, settings) for f in files]
    spread = [float(np.percentile(c, 90) / c.min()) for c in true]

    def log_form(c: np.ndarray) -> np.ndarray:
        z = np.log(c) - np.log(c).mean()
        out: np.ndarray = np.exp(LOG_COST_RANGE * np.tanh(z / LOG_COST_RANGE))
        return out

    forms = {
        "the true cost": true,
        "min-max onto the cost head's (1, 11)": [
            1 + COST_RANGE * (c - c.min()) / (c.max() - c.min()) for c in true],
        "scaled so its cheapest cell is 1, clipped at 11 (the cost head's range)": [
            np.clip(c / c.min(), 1, 1 + COST_RANGE) for c in true],
        "the logcost head's form, exp(3 tanh((log c − mean) / 3))": [log_form(c) for c in true],
    }
    opts = MedirlCheckOptions(seed=args.seed)
    print(f"(the true cost's 90th percentile / its minimum over the window: median "
          f"{np.median(spread):.0f}x over {len(files)} held-out scenes)")
    print("| the true cost, as | μ, uniform samples, m | μ, half from the map, m |")
    print("|---|---|---|")
    with WorkerPool(args.workers) as pool:
        for name, maps in forms.items():
            a = _test_plans(files, maps, opts, pool, "never")
            b = _test_plans(files, maps, opts, pool, "never", bias=0.5)
            print(f"| {name} | {a:.3f} | {b:.3f} |", flush=True)


def oracle(args: argparse.Namespace, root: Path) -> None:
    """The network taught the true cost directly (no planner): MSFCN8's logits regressed on
    the centred log true cost over the free cells of the check's learning scenes, the epoch
    chosen by the rank correlation on the last tenth of them; its held-out Spearman and the
    μ of RRT* on its map (in the ``logcost`` head's form). What the network and the data can
    give when the signal is the whole cost map, not two paths: the bound a medirl run on the
    same demonstrations could reach. ``--save DIR`` writes its weights as a ``best``
    checkpoint (``logcost`` head), for ``check --head logcost --init-from DIR``."""
    import numpy as np
    import torch

    from hapdata.dataset import load_index, load_split
    from hapdata.executor import WorkerPool
    from hapdata.irl.demos import load_demonstration
    from hapdata.irl.medirl_recovery import MedirlCheckOptions, _test_plans, spearman
    from hapdata.irl.plans import PlanSettings, cost_grid
    from hapdata.irl.weights_check import SPLIT, TRUE_WEIGHTS, RecoveryOptions, make_demonstrations
    from hapdata.mcapio import read_episode
    from hapdata.model.checkpoint import save_checkpoint
    from hapdata.model.config import LOG_COST_RANGE, ModelConfig
    from hapdata.model.encoding import GridEncoder
    from hapdata.model.network import build_model
    from hapdata.plan import blocked_cells

    dataset = make_demonstrations(root / "episodes", RecoveryOptions(
        learning=args.learning, test=args.test, seed=args.seed, expert_iterations=10000,
        robot_radius_m=0.2), workers=args.workers, progress="never")
    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    split = load_split(dataset, SPLIT)
    settings = PlanSettings(iterations=10000, robot_radius_m=0.2)

    def load(ids: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[Path]]:
        grids, targets, masks, files = [], [], [], []
        for e in ids:
            f = dataset / by_id[e]
            demo = load_demonstration(f)
            log_c = np.log(cost_grid(demo, TRUE_WEIGHTS, settings))
            free = ~blocked_cells(demo.problem, 0.2, True)
            grids.append(read_episode(f, frames=False).input_grid)
            targets.append(log_c - log_c[free].mean())
            masks.append(free)
            files.append(f)
        return (np.stack(grids), np.stack(targets).astype(np.float32), np.stack(masks),
                files)

    learning = sorted(split["train"])
    cut = len(learning) - max(1, len(learning) // 10)
    x_tr, y_tr, m_tr, _ = load(learning[:cut])
    x_va, y_va, m_va, _ = load(learning[cut:])
    x_te, y_te, m_te, f_te = load(sorted(split["test"]))
    encoder = GridEncoder("five")
    torch.manual_seed(args.seed)
    model = build_model(ModelConfig(head="logcost"))
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)

    def centred(x: np.ndarray, m: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        z = model(encoder.inputs(torch.from_numpy(x)))[:, 0]
        w = torch.from_numpy(m).float()
        return z - (z * w).sum((1, 2), keepdim=True) / w.sum((1, 2), keepdim=True), w

    def rank(x: np.ndarray, y: np.ndarray, m: np.ndarray) -> tuple[float, np.ndarray]:
        model.eval()
        with torch.no_grad():
            z = np.concatenate([centred(x[i:i + 10], m[i:i + 10])[0].numpy()
                                for i in range(0, len(x), 10)])
        return float(np.mean([spearman(z[i][m[i]], y[i][m[i]]) for i in range(len(x))])), z

    t0 = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    best: tuple[float, int, dict[str, torch.Tensor]] = (-2.0, 0, {})
    for epoch in range(1, args.epochs + 1):
        model.train()
        order = rng.permutation(cut)
        for i in range(0, cut, 10):
            b = order[i:i + 10]
            pred, w = centred(x_tr[b], m_tr[b])
            loss = (((pred - torch.from_numpy(y_tr[b])) ** 2) * w).sum() / w.sum()
            optimizer.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            optimizer.step()
        rho_va, _ = rank(x_va, y_va, m_va)
        print(f"epoch {epoch}: validation Spearman {rho_va:.3f}", flush=True)
        if rho_va > best[0]:
            best = (rho_va, epoch, {k: v.clone() for k, v in model.state_dict().items()})
    learn_s = time.perf_counter() - t0
    model.load_state_dict(best[2])
    rho, z = rank(x_te, y_te, m_te)
    if args.save is not None:
        args.save.mkdir(parents=True, exist_ok=True)
        save_checkpoint(args.save, "best", model=model, model_config=model.config,
                        epoch=best[1], train_config={"oracle": True})
    maps = [np.exp(LOG_COST_RANGE * np.tanh(zi / LOG_COST_RANGE)) for zi in z]
    opts = MedirlCheckOptions(seed=args.seed)
    with WorkerPool(args.workers) as pool:
        mu = {bias: _test_plans(f_te, maps, opts, pool, "never", bias=bias)
              for bias in (0.0, 0.5)}
        mu_true = _test_plans(f_te, [np.exp(y) for y in y_te], opts, pool, "never")
        mu_flat = _test_plans(f_te, [np.ones_like(y) for y in y_te], opts, pool, "never")
    print("| learning / held out | epochs (best) | Spearman, held out | μ regressed map, "
          "uniform / half from the map, m | μ true cost, m | μ length, m | learning, s |")
    print("|---|---|---|---|---|---|---|")
    print(f"| {cut} + {len(learning) - cut} / {len(f_te)} | {args.epochs} ({best[1]}) | "
          f"{rho:.3f} | {mu[0.0]:.3f} / {mu[0.5]:.3f} | {mu_true:.3f} | {mu_flat:.3f} | "
          f"{learn_s:.0f} |")


def checkmaps(args: argparse.Namespace, root: Path) -> None:  # noqa: ARG001 (no files)
    """A check's learned maps beside the true cost on its first held-out scenes (``--check
    ROOT/check``, a finished ``check --root ROOT``): input and demonstration, log true cost,
    log learned map."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from hapdata.dataset import load_index, load_split
    from hapdata.irl.demos import load_demonstration
    from hapdata.irl.plans import PlanSettings, cost_grid
    from hapdata.irl.weights_check import SPLIT, TRUE_WEIGHTS
    from hapdata.mcapio import read_episode
    from hapdata.model.loading import load_model

    dataset = args.check / "episodes"
    index = load_index(dataset)
    by_id = dict(zip(index["episode_id"].astype(str), index["file"].astype(str), strict=True))
    ids = sorted(load_split(dataset, SPLIT)["test"])[:args.scenes]
    model = load_model(args.check / "run")
    settings = PlanSettings(iterations=10000, robot_radius_m=0.2)
    fig, axes = plt.subplots(len(ids), 3, figsize=(9, 3.1 * len(ids)), squeeze=False)
    for row, e in zip(axes, ids, strict=True):
        f = dataset / by_id[e]
        episode = read_episode(f, frames=False)
        true = cost_grid(load_demonstration(f), TRUE_WEIGHTS, settings)
        learned = model.predict(episode.input_grid).values
        row[0].imshow(episode.input_grid, cmap="gray")
        row[0].imshow(np.ma.masked_equal(episode.label_grid, 0), cmap="autumn", alpha=0.8)
        row[0].set_title("input and demonstration", fontsize=9)
        for ax, grid, title in ((row[1], true, "true cost (log)"),
                                (row[2], learned, f"learned map (log), {args.title}")):
            im = ax.imshow(np.log(grid), cmap="viridis")
            ax.set_title(title, fontsize=9)
            fig.colorbar(im, ax=ax, fraction=0.046, pad=0.02)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(args.out, dpi=80)
    print(f"wrote {args.out}")


def speed(args: argparse.Namespace, root: Path) -> None:
    """An FCN epoch and one medirl epoch per estimator, ``--repeat`` times in turn (so a
    shared machine's load falls on both alike); each row one medirl epoch against the FCN
    epoch of the same round, then the medians."""
    import resource
    import statistics

    from hapdata.irl.planned_training import fit_medirl
    from hapdata.model.config import ModelConfig
    from hapdata.train import MedirlConfig, TrainConfig, train

    base: dict[str, Any] = {"dataset_dir": str(args.dataset), "split": args.split, "epochs": 1,
            "device": "cpu", "precision": "fp32", "threads": args.threads,
            "test_part": "-"}
    # A first, untimed pass builds (or checks) the grid store and loads the kernels.
    train(TrainConfig.build(run_dir=str(root / "warm"), **base), progress="never")
    runs: list[tuple[str, dict[str, Any]]] = [
        (f"RRT*, {args.plans} x {i:,} iterations", {"repetitions": args.plans,
                                                   "iterations": i})
        for i in (int(i) for i in args.iterations.split(",") if i)]
    runs += [(f"exact, beta {b:g}", {"visitations": "exact", "beta": b})
             for b in (float(b) for b in args.exact.split(",") if b)]
    print("| round | estimator | FCN epoch, s | medirl epoch, s | of it the visitations, s | "
          "network, s | ratio to the FCN epoch | validation μ after 1 epoch, m | peak RSS "
          "main / largest worker, MB |")
    print("|---|---|---|---|---|---|---|---|---|", flush=True)
    ratios: dict[str, list[float]] = {name: [] for name, _ in runs}
    for rnd in range(1, args.repeat + 1):
        t0 = time.perf_counter()
        fcn = train(TrainConfig.build(run_dir=str(root / f"fcn-{rnd}"), **base), progress="never")
        fcn_s = time.perf_counter() - t0
        if rnd == 1:
            print(f"(FCN: {len(fcn.parts.train)} learning, {len(fcn.parts.val)} validation "
                  f"episodes)")
        for k, (name, medirl) in enumerate(runs):
            config = TrainConfig.build(run_dir=str(root / f"medirl-{rnd}-{k}"), objective="medirl",
                                 model=ModelConfig(head="cost"),
                                 medirl=MedirlConfig(mass=args.mass, **medirl), **base)
            t0 = time.perf_counter()
            out = fit_medirl(config, workers=args.workers, progress="never")
            wall = time.perf_counter() - t0
            row = out.history[-1]
            # (ru_maxrss: kB on Linux; the children's is the largest worker's so far)
            main_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            child_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
            ratios[name].append(wall / fcn_s)
            print(f"| {rnd} | {name} | {fcn_s:.1f} | {wall:.1f} | {row['plan_s']:.1f} | "
                  f"{row['net_s']:.1f} | {wall / fcn_s:.2f} | {row['val_loss']:.3f} | "
                  f"{main_mb:.0f} / {child_mb:.0f} |", flush=True)
    for name, values in ratios.items():
        print(f"{name}: median ratio {statistics.median(values):.2f} over {len(values)} "
              f"rounds")


def figure(args: argparse.Namespace, root: Path) -> None:  # noqa: ARG001 (no files)
    import numpy as np
    from matplotlib.figure import Figure

    from hapdata.irl.medirl import VisitTask, plan_visits
    from hapdata.mcapio import read_episode
    from hapdata.model.loading import load_model

    episode = read_episode(args.episode, frames=False)
    cost = load_model(args.run).predict(episode.input_grid).values
    plan = plan_visits(VisitTask(str(args.episode), cost, (0,), 30000, 0.2, measure=True,
                                 bias=args.bias))
    ext = (-5.0, 5.0, -5.0, 5.0)  # the window, metres (x right, y up)
    fig = Figure(figsize=(12, 4.3), dpi=110)
    panels: tuple[tuple[str, Any, str, Any], ...] = (
        ("input grid (grey levels)", episode.input_grid, "gray", None),
        ("learned cost map, per metre (its RRT* plan in magenta)", cost, "magma", plan),
        ("demonstration (label)", episode.label_grid, "gray", None))
    for k, (name, img, cmap, visits) in enumerate(panels):
        ax = fig.add_subplot(1, 3, k + 1)
        title = name
        shown = ax.imshow(img, cmap=cmap, extent=ext)
        if visits is not None:
            mask = np.ma.masked_where(visits.visitation < 0.5, visits.visitation)
            ax.imshow(mask, cmap="cool", extent=ext, alpha=0.9, vmin=0, vmax=1)
            fig.colorbar(shown, ax=ax, fraction=0.046, pad=0.04)
            title += f"\nμ to the demonstration {visits.mu_m:.2f} m"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x, m")
    fig.suptitle(f"{episode.episode_id}: {Path(args.run).name}", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    c = sub.add_parser("check")
    c.add_argument("--learning", type=int, default=120)
    c.add_argument("--test", type=int, default=30)
    c.add_argument("--epochs", type=int, default=30)
    c.add_argument("--batch-size", type=int, default=6)
    c.add_argument("--lr", type=float, default=1e-3)
    c.add_argument("--iterations", type=int, default=5000)
    c.add_argument("--bias", type=float, default=0.5,
                   help="share of the learning plans' samples drawn from the map")
    c.add_argument("--plans", type=int, default=2, help="learning plans per demonstration (K)")
    c.add_argument("--visitations", default="rrtstar", choices=("rrtstar", "exact"),
                   help="the expected visitation from RRT* plans or exact (docs/medirl.md)")
    c.add_argument("--beta", type=float, default=80.0,
                   help="--visitations exact: the path distribution's inverse temperature")
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--head", default="cost", choices=("cost", "logcost"))
    c.add_argument("--mass", default="unit", choices=("unit", "raw"))
    c.add_argument("--lr-final", type=float, default=1.0, help="the last epoch's share of --lr")
    c.add_argument("--weight-decay", type=float, default=0.0, help="AdamW's weight decay")
    c.add_argument("--encoding", default="five", help="input encoding (five, six, multi, ...)")
    c.add_argument("--augment", default="none", choices=("none", "rot90", "dihedral"),
                   help="training symmetries (the expert's cost is symmetric under all eight)")
    c.add_argument("--resume", action="store_true", help="continue the run in --root, or "
                   "measure it again when it is complete")
    c.add_argument("--init-from", default="", help="start from a run's weights (a path "
                   "predictor's: its features, the cost head from zero), e.g. "
                   "pretrained:synthetic-paper")
    s = sub.add_parser("speed")
    s.add_argument("--dataset", type=Path, required=True)
    s.add_argument("--split", default="set1")
    s.add_argument("--iterations", default="2000,5000,10000",
                   help="RRT* budgets of the learning plans, one medirl epoch each ('' none)")
    s.add_argument("--exact", default="",
                   help="betas of --visitations exact, one medirl epoch each (e.g. 80)")
    s.add_argument("--mass", default="unit", choices=("unit", "raw"))
    s.add_argument("--repeat", type=int, default=1, help="rounds of FCN and medirl epochs")
    s.add_argument("--plans", type=int, default=2)
    s.add_argument("--threads", type=int, default=1)
    m = sub.add_parser("freemap")
    m.add_argument("--learning", type=int, default=60)
    m.add_argument("--test", type=int, default=20)
    m.add_argument("--steps", type=int, default=25)
    m.add_argument("--seed", type=int, default=0)
    o = sub.add_parser("oracle")
    o.add_argument("--learning", type=int, default=240)
    o.add_argument("--test", type=int, default=20)
    o.add_argument("--epochs", type=int, default=25)
    o.add_argument("--seed", type=int, default=0)
    o.add_argument("--save", type=Path, default=None,
                   help="write the regressed network as DIR/best (a logcost checkpoint)")
    h = sub.add_parser("heads")
    h.add_argument("--learning", type=int, default=240)
    h.add_argument("--test", type=int, default=20)
    h.add_argument("--seed", type=int, default=0)
    k = sub.add_parser("checkmaps")
    k.add_argument("--check", type=Path, required=True, help="ROOT/check of a finished check")
    k.add_argument("--scenes", type=int, default=3)
    k.add_argument("--title", default="")
    k.add_argument("-o", "--out", type=Path, required=True)
    f = sub.add_parser("figure")
    f.add_argument("--run", type=Path, required=True)
    f.add_argument("--episode", type=Path, required=True)
    f.add_argument("--bias", type=float, default=0.5)
    f.add_argument("-o", "--out", type=Path, required=True)
    for p in (c, s, m, o, h, k, f):
        p.add_argument("--workers", type=int, default=2)
        p.add_argument("--root", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.root or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        jobs = {"check": check, "speed": speed, "freemap": freemap, "heads": heads,
                "oracle": oracle, "checkmaps": checkmaps, "figure": figure}
        jobs[args.what](args, root)


if __name__ == "__main__":
    main()
