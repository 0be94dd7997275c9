"""Affordance pieces without simulation: PR-AUC, pull directions, normals, the U-Net's shapes and errors."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.affordance.interactions import pull_direction, surface_normals
from perception.affordance.metrics import pr_auc
from perception.affordance.model import ActionabilityUNet, UNetConfig


def test_pr_auc_exact_values():
    assert pr_auc(np.array([0.9, 0.8, 0.1]), np.array([1, 1, 0])) == pytest.approx(1.0)
    # ranks: pos at 1 and 3 -> precision 1 and 2/3
    assert pr_auc(np.array([0.9, 0.8, 0.1]), np.array([1, 0, 1])) == pytest.approx((1 + 2 / 3) / 2)
    assert np.isnan(pr_auc(np.array([0.5]), np.array([0])))


def test_pull_directions():
    assert np.allclose(pull_direction("PullH", np.array([-0.8, 0.0, 0.6])), [-1.0, 0.0, 0.0])
    assert np.allclose(pull_direction("PullV", np.array([-1.0, 0.0, 0.0])), [0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match="PullX"):
        pull_direction("PullX", np.zeros(3))


def test_normals_of_a_plane_face_the_eye():
    ys, zs = np.meshgrid(np.linspace(0, 1, 8), np.linspace(1, 0, 8))
    points = np.stack([np.zeros_like(ys), ys, zs], axis=-1)  # the plane x = 0
    n = surface_normals(points, np.ones((8, 8), bool), eye=np.array([-2.0, 0.5, 0.5]))
    assert np.allclose(n[3, 3], [-1.0, 0.0, 0.0])


def test_unet_shapes_and_wrong_size():
    model = ActionabilityUNet(UNetConfig(base_channels=4, levels=3, image_size=32))
    assert model(torch.zeros(2, 4, 32, 32)).shape == (2, 2, 32, 32)
    with pytest.raises(ValueError, match=r"expected \(B, 4, 32, 32\)"):
        model(torch.zeros(1, 3, 32, 32))
