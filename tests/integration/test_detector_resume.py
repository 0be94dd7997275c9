"""Detector training resumes past a damaged latest checkpoint, and its TensorBoard log keeps every step."""
from __future__ import annotations

import logging

import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from test_detector_training import TINY, one_torch_thread, tiny_dataset  # noqa: F401  (fixtures, tests/integration)

from perception.detector.config import TrainConfig

pytestmark = [pytest.mark.render, pytest.mark.slow]


def test_resume_skips_a_damaged_latest_checkpoint_and_keeps_its_log(tiny_dataset, tmp_path, caplog):  # noqa: F811
    """Regressions: a damaged latest checkpoint stopped the resume; ``purge_step`` = the checkpoint's step
    dropped that step's scalars from the log."""
    from perception.detector.train import train_detector

    cfg = TrainConfig(steps=4, batch_size=1, checkpoint_every=1, warmup_steps=1, image_every=0, log_every=1,
                      min_pixels=4, seed=3)
    full = train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    checkpoints = tmp_path / "checkpoints"
    (checkpoints / "step_0000004.pt").unlink()  # as if killed after step 3's checkpoint ...
    (checkpoints / "step_0000003.pt").write_bytes(b"\0" * 64)  # ... which the disk did not keep
    with caplog.at_level(logging.WARNING, logger="perception.checkpoint_io"):
        resumed = train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    assert "skipping step_0000003.pt" in caplog.text
    assert resumed["losses"] == {3: full["losses"][3], 4: full["losses"][4]}, "resumed from step 2, as unbroken"
    events = EventAccumulator(str(tmp_path / "tensorboard"))
    events.Reload()
    assert [e.step for e in events.Scalars("loss/total")] == [1, 2, 3, 4]
