"""Every session.yaml example of the README loads, on its raw files, into what it promises.

The examples and their data: ``support.readme_examples`` (README.md, tests/data/readme/NAME/).
The expected values in each expect.yaml were read by hand from the raw files.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from support.readme_examples import readme_examples

from ingest.session import load_session
from ingest.yaml_loader import load_yaml

EXAMPLES = readme_examples()
# Values in expect.yaml are written with 6 significant digits, as read off the raw files.
VALUE_RTOL = 1e-5


def test_the_readme_has_examples() -> None:
    names = [example.name for example in EXAMPLES]
    assert names, "README.md has no <!-- example: NAME --> manifest blocks"
    assert len(names) == len(set(names)), f"example names repeat: {names}"


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.name for e in EXAMPLES])
def test_readme_example_loads_as_promised(example, tmp_path: Path) -> None:
    assert (example.folder / "expect.yaml").is_file(), f"no data for README example {example.name}"
    folder = tmp_path / example.name
    shutil.copytree(example.folder, folder)
    (folder / "session.yaml").write_text(example.manifest, encoding="utf-8")
    expect = load_yaml((folder / "expect.yaml").read_text(encoding="utf-8"))
    recording = load_session(folder).recording
    assert set(recording.channels) == set(expect["channels"])
    for channel, promise in expect["channels"].items():
        trace = recording[channel]
        assert trace.values.size == promise["samples"], channel
        if "unit" in promise:
            assert trace.unit == promise["unit"], channel
        for key, index in (("first", 0), ("last", -1)):
            if key in promise:
                np.testing.assert_allclose(trace.values[index], promise[key], rtol=VALUE_RTOL)
