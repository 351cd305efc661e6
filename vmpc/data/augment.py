"""Colour augmentation of training windows: a random hue rotation per window.

The pushing data shows a handful of objects in a handful of colours, so a predictor can learn "the blue
thing moves when pushed" instead of "the thing the arm touches moves". Rotating every frame of a window by
the same random angle about the grey axis of RGB space keeps greys (the white table, the black gripper)
and brightness as they are and moves every colour to another hue, so the moving pixels' colours stop
telling the objects apart. `train.hue_augment` sets the share of windows rotated (0: none, the paper).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

_GREY = torch.full((3,), 1.0 / math.sqrt(3.0))


def hue_rotation(angles: Tensor) -> Tensor:
    """(B,) angles in radians -> (B, 3, 3) rotations of RGB about the grey axis (Rodrigues' formula)."""
    u = _GREY.to(angles)
    cross = torch.tensor([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]]).to(angles) * u[0]
    cos, sin = torch.cos(angles)[:, None, None], torch.sin(angles)[:, None, None]
    return cos * torch.eye(3).to(angles) + (1 - cos) * torch.outer(u, u) + sin * cross


def rotate_hue(image: Tensor, angles: Tensor) -> Tensor:
    """image (B, L, 3, H, W) in [0, 1], angles (B,) -> the same frames, each window's hue turned by its angle."""
    rotated = torch.einsum("bij,bljhw->blihw", hue_rotation(angles).to(image.dtype), image)
    return rotated.clamp_(0.0, 1.0)


def random_hue(image: Tensor, probability: float, generator: torch.Generator | None = None) -> Tensor:
    """Rotate each window's hue by a uniform random angle with `probability`; the others stay as they are.

    Draws from `generator` (default: torch's global RNG, which the training state saves, so a resumed run
    draws the same angles as an uninterrupted one)."""
    if probability <= 0:
        return image
    batch = image.shape[0]
    draws = torch.rand(2, batch, generator=generator)
    angles = torch.where(draws[0] < probability, draws[1] * 2 * math.pi, torch.zeros(batch))
    return rotate_hue(image, angles.to(image.device))
