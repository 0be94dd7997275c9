"""Atomic, resumable dataset shards and the ``manifest.json`` that lists them.

A shard is a folder ``shards/shard_XXXXX/`` written under a temporary name and renamed in one step, so a
killed job leaves complete shards or none; a rerun skips complete shards and removes stale temporaries.
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import time
import zipfile
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from perception.config_checks import strict_dumps

SUMMARY = "summary.json"


def config_hash(config: dict, length: int = 16) -> str:
    """Stable sha256 (``length`` hex digits) of a JSON-serialisable config: the project's one config hash
    (manifests, the pipeline's stage folders and episode fingerprints)."""
    return hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode()).hexdigest()[:length]


def shard_dir(out_dir: Path, index: int) -> Path:
    return Path(out_dir) / "shards" / f"shard_{index:05d}"


def is_complete(out_dir: Path, index: int) -> bool:
    """A shard is complete once its folder exists under its final name (the rename is the commit)."""
    return (shard_dir(out_dir, index) / SUMMARY).is_file()


def write_shard(out_dir: Path, index: int, arrays: dict[str, np.ndarray], documents: dict[str, dict]) -> Path:
    """Write ``arrays`` to ``frames.npz`` (uncompressed: writes stay cheap beside rendering) and each
    document to ``<name>.json``, then commit the shard by renaming its folder. ``documents`` must hold
    ``summary``."""
    final = shard_dir(out_dir, index)
    tmp = final.with_name(f".{final.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    write_npz(tmp / "frames.npz", arrays)
    for name, doc in documents.items():
        (tmp / f"{name}.json").write_text(strict_dumps(doc))
    if final.exists():  # a complete shard from a concurrent run: keep it, it has the same content
        shutil.rmtree(tmp)
        return final
    os.replace(tmp, final)
    return final


class ShardWriter:
    """``write_shard`` on one background thread, so a shard's files are written while the next one renders.

    ``submit`` first waits for the shard before (so at most one shard's arrays wait in memory beside the one
    rendering) and re-raises its error; ``close`` (or leaving the ``with``) waits for the last one. A killed
    job leaves the shard being written as a temporary, which ``remove_stale`` deletes on the rerun."""

    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="shard-writer")
        self._pending: Future | None = None
        self.seconds = 0.0
        """Seconds the thread spent writing, summed."""

    def submit(self, out_dir: Path, index: int, arrays: dict[str, np.ndarray], documents: dict[str, dict]) -> Path:
        """Queue the shard (the caller must not change ``arrays`` or ``documents`` any more); returns the
        folder it will have."""
        self.wait()
        self._pending = self._pool.submit(self._write, out_dir, index, arrays, documents)
        return shard_dir(out_dir, index)

    def _write(self, *args) -> Path:
        start = time.perf_counter()
        try:
            return write_shard(*args)
        finally:
            self.seconds += time.perf_counter() - start

    def wait(self) -> None:
        """Wait until the queued shard is written; re-raises its error."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def close(self) -> None:
        try:
            self.wait()
        finally:
            self._pool.shutdown()

    def __enter__(self) -> ShardWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez(path, **arrays)`` with the same zip layout (stored, zip64 entries ``<key>.npy``), but each
    C-contiguous array's buffer goes to the zip as it is, where ``np.lib.format.write_array`` copies it
    into a bytes object first."""
    with zipfile.ZipFile(path, mode="w", compression=zipfile.ZIP_STORED, allowZip64=True) as zipf:
        for key, value in arrays.items():
            value = np.asanyarray(value)
            with zipf.open(key + ".npy", "w", force_zip64=True) as fid:
                if value.flags.c_contiguous and not value.dtype.hasobject and value.size:
                    np.lib.format.write_array_header_1_0(fid, np.lib.format.header_data_from_array_1_0(value))
                    fid.write(memoryview(value).cast("B"))
                else:
                    np.lib.format.write_array(fid, value)


def remove_stale(out_dir: Path, index: int) -> list[Path]:
    """Delete temporaries of shard ``index`` left by killed runs (only one process renders a given shard,
    so other shards' temporaries, possibly in progress, are left alone); returns what was removed."""
    root = Path(out_dir) / "shards"
    stale = sorted(root.glob(f".shard_{index:05d}.tmp-*")) if root.is_dir() else []
    for path in stale:
        shutil.rmtree(path, ignore_errors=True)
    return stale


def update_manifest(out_dir: Path, config: dict, num_shards: int) -> dict:
    """Rescan the complete shards and rewrite ``manifest.json`` atomically (under a lock for parallel shards).

    A manifest of another config whose job completed no shard (it failed early) is replaced, and the objects
    it generated are removed, so a corrected rerun starts over; with complete shards it raises ``ValueError``
    naming the manifest and what to do."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    digest = config_hash(config)
    with open(out_dir / ".manifest.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        path = out_dir / "manifest.json"
        if path.is_file():
            old = json.loads(path.read_text()).get("config_hash")
            done = sorted((out_dir / "shards").glob(f"shard_*/{SUMMARY}"))
            if old != digest and done:
                raise ValueError(f"{path}: config_hash {old!r} differs from this run's {digest!r} and "
                                 f"{len(done)} of its shards are complete; use another out_dir, or delete "
                                 f"{out_dir} to start over")
            if old != digest:  # an unfinished job of another config: its generated objects may differ
                shutil.rmtree(out_dir / "objects", ignore_errors=True)
        shards = []
        for i in range(num_shards):
            if is_complete(out_dir, i):
                summary = json.loads((shard_dir(out_dir, i) / SUMMARY).read_text())
                shards.append({"index": i, "path": str(shard_dir(out_dir, i).relative_to(out_dir)), **summary})
        manifest = {
            "config_hash": digest,
            "config": config,
            "num_shards": num_shards,
            "complete": len(shards) == num_shards,
            "frames": sum(s["frames"] for s in shards),
            "objects": sorted({o for s in shards for o in s["objects"]}),
            "shards": shards,
        }
        tmp = path.with_name(f".manifest.json.tmp-{os.getpid()}")
        tmp.write_text(strict_dumps(manifest, indent=1))
        os.replace(tmp, path)
    return manifest
