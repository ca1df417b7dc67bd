"""hapdata.exports.card: the dataset card's YAML and its licence identifier."""

from __future__ import annotations

import pytest

from hapdata.exports.card import card_text, hub_licence, size_category, yaml_text

FRONT = {
    "license": "bsd-3-clause", "pretty_name": "hapdata set: with a colon",
    "tags": ["hapdata", "yes", "n<1K", "1.5"],
    "configs": [{"config_name": "default",
                 "data_files": [{"split": "train", "path": "data/train-*"}]}],
    "dataset_info": {"features": [{"name": "x", "dtype": "image"}],
                     "splits": [{"name": "train", "num_bytes": 12, "num_examples": 3}],
                     "ratio": 0.25, "flag": True, "none": None, "empty": []},
}


def test_the_yaml_reads_back_as_written() -> None:
    yaml = pytest.importorskip("yaml")
    assert yaml.safe_load(yaml_text(FRONT)) == FRONT


def test_the_card_is_front_matter_then_the_body() -> None:
    text = card_text({"license": "mit"}, "\n# Title\n\ntext\n")
    assert text == "---\nlicense: mit\n---\n\n# Title\n\ntext\n"


@pytest.mark.parametrize(("licences", "expected"), [
    (["BSD-3-Clause (Service Robotics Lab, Universidad Pablo de Olavide)"], "bsd-3-clause"),
    (["BSD-3-Clause", "BSD-3-Clause (x)"], "bsd-3-clause"),
    (["CC0"], "cc0-1.0"),
    (["BSD-3-Clause", "CC0"], "other"),
    (["proprietary, ask us"], "other"),
    ([""], "unknown"),
    ([], "unknown"),
])
def test_hub_licence(licences: list[str], expected: str) -> None:
    assert hub_licence(licences) == expected


def test_size_category() -> None:
    assert [size_category(n) for n in (0, 999, 1000, 10_500, 2_000_000)] == [
        "n<1K", "n<1K", "1K<n<10K", "10K<n<100K", "1M<n<10M"]
