"""Affordance training resumes past a damaged latest checkpoint, and its TensorBoard log keeps every step."""
from __future__ import annotations

import logging

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from test_affordance_parts import _synthetic_dataset  # tests/unit is on sys.path under pytest

from perception.affordance.model import UNetConfig
from perception.affordance.train import AffordanceTrainConfig, train_affordance


def scalar_steps(logdir, tag: str) -> list[int]:
    """The steps of ``tag`` in a TensorBoard log, as TensorBoard shows them (a restart's purge applied)."""
    events = EventAccumulator(str(logdir))
    events.Reload()
    return [e.step for e in events.Scalars(tag)]


@pytest.fixture
def one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_resume_skips_a_damaged_latest_checkpoint_and_keeps_its_log(tmp_path, caplog, one_torch_thread):
    """Regressions: a damaged latest checkpoint stopped the resume; ``purge_step`` = the checkpoint's step
    dropped that step's scalars from the log."""
    root = _synthetic_dataset(tmp_path / "data")
    model, cfg = UNetConfig(base_channels=4, levels=2, image_size=16), AffordanceTrainConfig(
        steps=6, batch_size=2, checkpoint_every=2, log_every=1)
    full = train_affordance(root, tmp_path / "full", model, cfg, progress=False)
    run = tmp_path / "run"
    train_affordance(root, run, model, cfg, progress=False)
    checkpoints = run / "checkpoints"
    (checkpoints / "step_0000006.pt").unlink()  # as if killed after step 4's checkpoint ...
    damaged = checkpoints / "step_0000004.pt"
    damaged.write_bytes(damaged.read_bytes()[:1000])  # ... which was cut short
    with caplog.at_level(logging.WARNING, logger="perception.checkpoint_io"):
        resumed = train_affordance(root, run, model, cfg, progress=False)
    assert "skipping step_0000004.pt" in caplog.text and "not a readable torch checkpoint" in caplog.text
    assert sorted(resumed["losses"]) == [3, 4, 5, 6], "resumed from step 2"
    assert all(resumed["losses"][s] == full["losses"][s] for s in (3, 4, 5, 6)), "the same steps as unbroken"
    assert scalar_steps(run / "tensorboard", "loss/bce") == [1, 2, 3, 4, 5, 6]
