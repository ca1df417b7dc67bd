"""hapdata.model.social: the learned social cost file a run folder holds."""

from __future__ import annotations

from pathlib import Path

import pytest

from hapdata.errors import FileError
from hapdata.model.social import (
    SocialModel,
    load_social_model,
    social_model_path,
    write_social_model,
)
from hapdata.social import SocialShape, SocialWeights


def test_a_social_model_round_trips(tmp_path: Path) -> None:
    model = SocialModel(SocialWeights(0.4, 0.1, 0.2, 0.2, 0.1), SocialShape(sides="both"),
                        {"method": "rtirl"})
    assert not social_model_path(tmp_path).exists()
    write_social_model(tmp_path, model)
    assert load_social_model(tmp_path) == model


@pytest.mark.parametrize(("content", "match"), [
    ("not json", "not JSON"),
    ('{"format": "hapdata.irl-config"}', "not a hapdata social cost"),
    ('{"format": "hapdata.social-cost", "version": 9}', "version 9"),
    ('{"format": "hapdata.social-cost", "version": 1, "weights": {"goal": -1}}',
     "bad social cost"),
    ('{"format": "hapdata.social-cost", "version": 1, "weights": {"speed": 1}}',
     "unknown key 'speed'"),
])
def test_a_bad_file_is_one_line_naming_it(tmp_path: Path, content: str, match: str) -> None:
    social_model_path(tmp_path).write_text(content)
    with pytest.raises(FileError, match=match) as info:
        load_social_model(tmp_path)
    assert str(social_model_path(tmp_path)) in str(info.value)
    assert "\n" not in str(info.value)
