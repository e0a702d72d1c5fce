"""read_mcap over every layout the mcap Writer produces: chunked or not, zstd/lz4/none,
indexed or not (fixtures written here by the package's own Writer, as in mcap's tests)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.writer import CompressionType, IndexType, Writer

from ingest.errors import DataFormatError
from ingest.readers.mcap_file import read_mcap

LAYOUTS = {
    "chunked-zstd-indexed": {"compression": CompressionType.ZSTD},
    "chunked-lz4-indexed": {"compression": CompressionType.LZ4},
    "chunked-uncompressed": {"compression": CompressionType.NONE},
    "unchunked": {"use_chunking": False},
    "unindexed-no-summary": {
        "index_types": IndexType.NONE,
        "use_statistics": False,
        "use_summary_offsets": False,
        "repeat_channels": False,
        "repeat_schemas": False,
    },  # fmt: skip
}


def write_json_mcap(path, rng, **options):
    """30 messages on /supply {"i": current, "nested": {"v": [volts, ...]}}, 10 ms apart."""
    current = rng.uniform(0.0, 2.0, 30)
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=512, **options)  # small chunks: several per file
        writer.start(profile="", library="test")
        schema = writer.register_schema("Supply", "jsonschema", b"{}")
        channel = writer.register_channel("/supply", "json", schema)
        for k, value in enumerate(current):
            stamp = 1_700_000_000_000_000_000 + k * 10_000_000
            body = {"i": float(value), "nested": {"v": [float(2 * value), 0.0]}}
            writer.add_message(channel, stamp, json.dumps(body).encode(), stamp)
        writer.finish()
    return current


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_every_layout_reads_the_same_samples(tmp_path, rng, layout):
    path = tmp_path / f"{layout}.mcap"
    current = write_json_mcap(path, rng, **LAYOUTS[layout])
    raw = read_mcap(path, ["/supply:i", "/supply:nested.v[0]"])
    np.testing.assert_array_equal(raw.columns["/supply:i"], current)  # JSON floats round-trip
    np.testing.assert_array_equal(raw.columns["/supply:nested.v[0]"], 2 * current)
    np.testing.assert_allclose(raw.times["/supply:i"], np.arange(30) * 0.01, rtol=0, atol=1e-12)


def test_unknown_topic_lists_the_topics(tmp_path, rng):
    path = tmp_path / "a.mcap"
    write_json_mcap(path, rng)
    with pytest.raises(DataFormatError, match=r"field '/imu:x': no such topic; topics: /supply$"):
        read_mcap(path, ["/imu:x"])


def test_missing_field_is_named(tmp_path, rng):
    path = tmp_path / "a.mcap"
    write_json_mcap(path, rng)
    with pytest.raises(
        DataFormatError, match=r"field '/supply:nested\.w': message has no such field"
    ):
        read_mcap(path, ["/supply:nested.w"])


def test_truncated_file_is_caught(tmp_path, rng):
    path = tmp_path / "a.mcap"
    write_json_mcap(path, rng)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:-30])  # footer and closing magic cut off
    with pytest.raises(DataFormatError, match="not a readable MCAP file"):
        read_mcap(cut, ["/supply:i"])
