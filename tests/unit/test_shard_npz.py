"""``write_npz`` writes the same zip entries, byte for byte, as ``np.savez`` (the shard format)."""
from __future__ import annotations

import zipfile

import numpy as np

from perception.dataset.shards import write_npz


def test_write_npz_entries_equal_savez(tmp_path):
    rng = np.random.default_rng(0)
    arrays = {"rgb": rng.integers(0, 255, (3, 8, 6, 3), dtype=np.uint8), "depth": rng.random((3, 8, 6), np.float32),
              "mask": rng.integers(-1, 4, (3, 8, 6)).astype(np.int16), "intrinsics": rng.random((3, 3, 3)),
              "extrinsics": rng.random((6, 4, 4))[::2], "image_id": np.arange(3, dtype=np.int64),
              "empty": np.zeros((0, 8, 6))}
    np.savez(tmp_path / "ref.npz", **arrays)
    write_npz(tmp_path / "new.npz", arrays)
    ref, new = zipfile.ZipFile(tmp_path / "ref.npz"), zipfile.ZipFile(tmp_path / "new.npz")
    assert [(i.filename, i.compress_type, i.file_size) for i in ref.infolist()] == \
        [(i.filename, i.compress_type, i.file_size) for i in new.infolist()]
    assert all(ref.read(n) == new.read(n) for n in ref.namelist())
    with np.load(tmp_path / "new.npz") as loaded:
        for key, value in arrays.items():
            assert loaded[key].dtype == value.dtype and np.array_equal(loaded[key], value)
