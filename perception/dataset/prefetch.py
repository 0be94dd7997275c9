"""Objects generated (or real-size copies prepared), loaded and their meshes read on a background thread
while the one before renders."""
from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

from perception.assets.description import ObjectDescription
from perception.assets.loader import load_partnet_mobility
from perception.world.articulation import read_meshes


class ObjectPrefetch:
    """``job.object_folder``, ``load_partnet_mobility`` and ``read_meshes`` of objects ``indices`` (render
    order) on one thread, at most ``ahead`` objects before the one asked for; ``self(i)`` waits for object
    i's (description, meshes) (``CabinetWorld(desc, config, meshes)``).

    Generation and real-size copies are deterministic and atomic (temporary folder + rename), so making them
    early changes no file; ``close`` drops what was not started and waits for what was."""

    def __init__(self, job, indices: list[int], objects_dir: Path, ahead: int = 1) -> None:
        self._job, self._indices, self._dir, self._ahead = job, list(indices), Path(objects_dir), ahead
        self._position = {i: k for k, i in enumerate(self._indices)}
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="object-prefetch")
        self._futures: dict[int, Future] = {}
        self._queue_until(ahead)

    def _queue_until(self, position: int) -> None:
        for i in self._indices[len(self._futures):position + 1]:
            self._futures[i] = self._pool.submit(self._load, i)

    def _load(self, i: int) -> tuple[ObjectDescription, dict]:
        desc = load_partnet_mobility(self._job.object_folder(i, self._dir))
        return desc, read_meshes(desc)

    def __call__(self, i: int) -> tuple[ObjectDescription, dict]:
        self._queue_until(self._position[i] + self._ahead)
        return self._futures[i].result()

    def close(self) -> None:
        for future in self._futures.values():
            future.cancel()
        self._pool.shutdown(wait=True)

    def __enter__(self) -> ObjectPrefetch:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
