"""The report's statistics: paired tests and intervals per approach against the baseline
(hapdata.eval.summary), in paired.csv, intervals.csv, report.json and summary.md."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hapdata.cli.main import main
from hapdata.eval import EvalOptions, evaluate_results
from hapdata.eval.bootstrap import BootstrapOptions, bootstrap_intervals, wilson_interval
from hapdata.eval.summary import INTERVAL_COLUMNS, PAIRED_COLUMNS, intervals, paired
from hapdata.eval.wilcoxon import holm, signed_rank_test

N = 60


def metrics_table() -> pd.DataFrame:
    """A ``metrics.csv``-shaped table of 60 episodes and four approaches: ``base``; ``good``
    (μ 0.1 m lower on average); ``same`` (exactly the baseline's values); ``noisy`` (no
    shift). ``good`` fails two episodes, ``base`` one."""
    rng = np.random.default_rng(11)
    base_mu = rng.exponential(0.3, N)
    base_f = rng.exponential(2.0, N)
    approaches = {"base": (base_mu, base_f),
                  "good": (np.maximum(base_mu - 0.1 + rng.normal(0, 0.05, N), 0.01),
                           base_f * 0.8),
                  "same": (base_mu.copy(), base_f.copy()),
                  "noisy": (base_mu + rng.normal(0, 0.1, N), base_f + rng.normal(0, 0.5, N))}
    rows = []
    for name, (mu, f) in approaches.items():
        for i in range(N):
            failed = (name == "good" and i in (3, 7)) or (name == "base" and i == 5)
            rows.append({"test_set": "s", "approach": name, "episode_id": f"ep{i:02d}",
                         "success": 0.0 if failed else 1.0,
                         "mu_m": math.nan if failed else mu[i],
                         "feature_diff_m": math.nan if failed else f[i],
                         "path_length_m": 5.0 + mu[i], "intimate_share": 0.0,
                         "personal_share": 0.1, "social_cost": f[i]})
    return pd.DataFrame(rows)


FAST = BootstrapOptions(resamples=2000)


def test_paired_statistics_are_those_of_the_episode_differences() -> None:
    table = metrics_table()
    pairs = paired(table, "base", bootstrap=FAST)
    assert list(pairs.columns) == list(PAIRED_COLUMNS)
    row = pairs[(pairs["approach"] == "good") & (pairs["metric"] == "mu_m")].iloc[0]
    # the episodes both solved: 60 minus base's failure (5) minus good's two (3, 7)
    assert row["n"] == 57
    t = table.set_index(["approach", "episode_id"])["mu_m"]
    common = [f"ep{i:02d}" for i in range(N) if i not in (3, 5, 7)]
    d = t["good"][common].to_numpy() - t["base"][common].to_numpy()
    test = signed_rank_test(d)
    assert row["p_value"] == test.p_value
    assert row["wilcoxon_method"] == "normal"  # more than 50 differences
    assert row["p_value"] == pytest.approx(
        stats.wilcoxon(d, method="asymptotic", correction=True).pvalue, rel=1e-9)
    assert row["p_value"] < 1e-6
    ci = bootstrap_intervals(d, ("mean", "median"), FAST)
    assert (row["mean_diff_lo"], row["mean_diff_hi"]) == ci["mean"]
    assert (row["median_diff_lo"], row["median_diff_hi"]) == ci["median"]
    assert row["mean_diff_lo"] < row["mean_diff"] < row["mean_diff_hi"] < 0
    better = int(np.count_nonzero(d < 0))
    assert row["better_share"] == better / 57
    assert (row["better_share_lo"], row["better_share_hi"]) == wilson_interval(better, 57)


def test_a_copy_of_the_baseline_has_no_test_and_a_point_interval() -> None:
    pairs = paired(metrics_table(), "base", bootstrap=FAST)
    same = pairs[(pairs["approach"] == "same") & (pairs["metric"] == "mu_m")].iloc[0]
    assert same["wilcoxon_n"] == 0
    assert same["wilcoxon_method"] == "none"
    assert math.isnan(same["p_value"])
    assert math.isnan(same["p_holm"])
    assert (same["mean_diff_lo"], same["mean_diff_hi"]) == (0.0, 0.0)
    assert same["better_share"] == 0.0
    assert same["better_share_hi"] > 0.05  # 0 of 59 is not "never" (Wilson)


def test_holm_adjusts_over_the_approaches_of_one_metric() -> None:
    pairs = paired(metrics_table(), "base", bootstrap=FAST)
    for metric, part in pairs.groupby("metric"):
        expected = holm(part["p_value"].to_numpy(np.float64))
        np.testing.assert_array_equal(part["p_holm"].to_numpy(np.float64), expected,
                                      err_msg=str(metric))
    mu = {r["approach"]: r for r in pairs[pairs["metric"] == "mu_m"].to_dict("records")}
    # two tests in the μ family (same has none): the smaller p doubled at most
    assert mu["good"]["p_holm"] == pytest.approx(2 * mu["good"]["p_value"])
    assert mu["noisy"]["p_holm"] >= mu["noisy"]["p_value"]


def test_intervals_of_each_approach() -> None:
    table = metrics_table()
    spread = intervals(table, baseline="base", bootstrap=FAST)
    assert list(spread.columns) == list(INTERVAL_COLUMNS)
    assert list(dict.fromkeys(spread["approach"])) == ["base", "good", "same", "noisy"]
    row = spread[(spread["approach"] == "good") & (spread["metric"] == "mu_m")].iloc[0]
    values = table.loc[table["approach"] == "good", "mu_m"].dropna().to_numpy()
    assert row["n"] == 58
    ci = bootstrap_intervals(values, ("mean", "median"), FAST)
    assert (row["mean_lo"], row["mean_hi"]) == ci["mean"]
    assert (row["median_lo"], row["median_hi"]) == ci["median"]
    assert row["mean_lo"] < row["mean"] < row["mean_hi"]
    assert row["median_lo"] <= row["median"] <= row["median_hi"]


def test_the_report_carries_the_statistics(planned: tuple[list[Path], list[Path]],
                                           tmp_path: Path) -> None:
    _, dirs = planned
    options = EvalOptions(tmp_path / "r", baseline="rrtstar-length",
                          bootstrap=BootstrapOptions(resamples=500, seed=3))
    report = evaluate_results(dirs, options, progress="never")
    out = tmp_path / "r"
    pairs = pd.read_csv(out / "paired.csv")
    assert list(pairs.columns) == list(PAIRED_COLUMNS)
    mu = pairs[pairs["metric"] == "mu_m"].iloc[0]
    assert mu["n"] == 3
    # both planners find the same path on ep0: a zero difference, dropped, and the normal
    # approximation for the two left
    assert mu["wilcoxon_n"] == 2
    assert mu["wilcoxon_method"] == "normal"
    assert 0 < mu["p_value"] <= 1
    spread = pd.read_csv(out / "intervals.csv")
    assert set(spread["approach"]) == {"rrtstar-social", "rrtstar-length"}
    assert set(spread["metric"]) == {"mu_m", "feature_diff_m"}
    assert (out / "intervals.csv") in report.files
    record = json.loads((out / "report.json").read_text())
    assert record["options"]["bootstrap"] == {"resamples": 500, "seed": 3, "level": 0.95,
                                              "method": "BCa"}
    assert record["statistics"]["baseline"] == "rrtstar-length"
    assert record["statistics"]["wilcoxon"]["exact_max_n"] == 50
    comparisons = record["comparisons"]
    assert {(c["approach"], c["metric"]) for c in comparisons} == {
        ("rrtstar-social", "mu_m"), ("rrtstar-social", "feature_diff_m")}
    assert comparisons[0]["p_value"] == pytest.approx(mu["p_value"])
    md = (out / "summary.md").read_text()
    assert "Baseline: **rrtstar-length**, named by `--baseline`" in md
    assert "BCa bootstrap intervals (500 resamples, seed 3)" in md
    assert "Wilcoxon p (Holm)" in md
    assert "bootstrap intervals of each approach's mean and median" in md
    # the same options give the same numbers, byte for byte
    evaluate_results(dirs, EvalOptions(tmp_path / "r2", baseline="rrtstar-length",
                                       bootstrap=BootstrapOptions(resamples=500, seed=3)),
                     progress="never")
    for name in ("paired.csv", "intervals.csv", "summary.md"):
        assert (out / name).read_bytes() == (tmp_path / "r2" / name).read_bytes(), name


def test_without_a_baseline_there_are_intervals_and_no_tests(
        planned: tuple[list[Path], list[Path]], tmp_path: Path) -> None:
    _, dirs = planned
    report = evaluate_results(dirs, EvalOptions(tmp_path / "r"), progress="never")
    assert report.paired is None
    assert not (tmp_path / "r" / "paired.csv").exists()
    assert len(pd.read_csv(tmp_path / "r" / "intervals.csv")) == 4
    record = json.loads((tmp_path / "r" / "report.json").read_text())
    assert record["comparisons"] == []
    md = (tmp_path / "r" / "summary.md").read_text()
    assert "Baseline:" not in md
    assert "Wilcoxon" not in md


def test_the_cli_prints_the_share_better_with_its_interval_and_p(
        planned: tuple[list[Path], list[Path]], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    _, dirs = planned
    code = main(["eval", *map(str, dirs), "-o", str(tmp_path / "r"), "--baseline",
                 "rrtstar-social", "--workers", "1", "--no-progress"])
    assert code == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if " vs " in x)
    assert "rrtstar-length vs rrtstar-social: μ better on" in line
    assert "of 3 episodes (CI [" in line
    assert "Wilcoxon p" in line


def test_the_statistics_run_without_scipy() -> None:
    """scipy is the tests' reference, not a dependency: with scipy made unimportable
    (numba, which looks for it, does without), the report's statistics still run."""
    code = ("import sys, numpy as np\n"
            "sys.modules['scipy'] = None  # `import scipy` now raises ImportError\n"
            "from hapdata.eval.summary import paired\n"
            "from hapdata.eval.wilcoxon import signed_rank_test\n"
            "from hapdata.eval.bootstrap import bootstrap_intervals\n"
            "print(signed_rank_test(np.arange(1.0, 60.0)).method,\n"
            "      bootstrap_intervals(np.arange(10.0), ('mean',))['mean'][0] < 4.5)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["normal", "True"]
