"""A small U-Net: (B, 4, H, W) RGB-D -> (B, 2, H, W) actionability logits for PullH and PullV."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import torch
from torch import nn


@dataclass(frozen=True)
class UNetConfig:
    """Architecture of the actionability network (a checkpoint only loads into the same config)."""

    base_channels: int = 16
    """Channels of the first level; each level doubles them."""
    levels: int = 4
    """Resolution levels (the image side must be divisible by 2 ** (levels - 1))."""
    depth_scale: float = 0.5
    """Depth (metres) is multiplied by this before entering the network."""
    image_size: int = 128
    """Square input size, pixels (other sizes are refused)."""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, padding=1), nn.GroupNorm(min(8, c_out), c_out), nn.ReLU(),
                         nn.Conv2d(c_out, c_out, 3, padding=1), nn.GroupNorm(min(8, c_out), c_out), nn.ReLU())


class ActionabilityUNet(nn.Module):
    """U-Net with ``levels`` levels; input RGB in [0, 1] plus depth in metres (scaled inside)."""

    def __init__(self, config: UNetConfig = UNetConfig()):
        super().__init__()
        self.config = config
        ch = [config.base_channels * 2 ** i for i in range(config.levels)]
        self.down = nn.ModuleList([_block(4 if i == 0 else ch[i - 1], ch[i]) for i in range(config.levels)])
        self.up = nn.ModuleList([nn.ConvTranspose2d(ch[i], ch[i - 1], 2, stride=2) for i in range(config.levels - 1, 0, -1)])
        self.merge = nn.ModuleList([_block(2 * ch[i - 1], ch[i - 1]) for i in range(config.levels - 1, 0, -1)])
        self.head = nn.Conv2d(ch[0], 2, 1)

    def forward(self, rgbd: torch.Tensor) -> torch.Tensor:
        s = self.config.image_size
        if rgbd.ndim != 4 or tuple(rgbd.shape[1:]) != (4, s, s):
            raise ValueError(f"images of shape {tuple(rgbd.shape)}: expected (B, 4, {s}, {s}) RGB-D "
                             f"(affordance model.image_size={s})")
        x = torch.cat([rgbd[:, :3] - 0.5, rgbd[:, 3:] * self.config.depth_scale - 0.75], dim=1)
        skips = []
        for i, block in enumerate(self.down):
            x = block(x if i == 0 else nn.functional.max_pool2d(x, 2))
            skips.append(x)
        for up, merge, skip in zip(self.up, self.merge, reversed(skips[:-1])):
            x = merge(torch.cat([up(x), skip], dim=1))
        return self.head(x)
