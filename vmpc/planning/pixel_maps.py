"""Designated-pixel maps: one-hot and point maps at given pixels, the expected position under a map, and the
expected distance of its mass from a target (what the `expected-distance` cost plans with and training reports)."""

from __future__ import annotations

import numpy as np


def one_hot_pixels(designated, size_hw) -> np.ndarray:
    """(P, H, W) float32 maps, each 1 at its (rounded) designated pixel."""
    h, w = size_hw
    maps = np.zeros((len(designated), h, w), dtype=np.float32)
    for p, (row, col) in enumerate(np.asarray(designated)):
        maps[p, int(np.clip(round(row), 0, h - 1)), int(np.clip(round(col), 0, w - 1))] = 1.0
    return maps


def point_maps(pixels, size_hw, sigma_px: float = 0.0):
    """Pixel maps (..., H, W) that sum to 1, centred on float `pixels` (..., 2) (row, col), a torch tensor.

    sigma_px 0: one-hot, split bilinearly over the 4 nearest pixels, so the expected position is the pixel
    itself; sigma_px > 0: a Gaussian of that std. Centres are clamped into the image first, so every map
    keeps its mass."""
    import torch

    h, w = size_hw
    pixels = pixels.to(torch.float32)
    row = pixels[..., 0].clamp(0, h - 1)[..., None, None]  # (..., 1, 1)
    col = pixels[..., 1].clamp(0, w - 1)[..., None, None]
    rows = torch.arange(h, dtype=torch.float32, device=pixels.device)[:, None]  # (H, 1)
    cols = torch.arange(w, dtype=torch.float32, device=pixels.device)[None, :]  # (1, W)
    if sigma_px > 0:
        maps = torch.exp(-((rows - row) ** 2 + (cols - col) ** 2) / (2 * sigma_px**2))
    else:  # tent weights: 1 - distance along each axis, zero beyond one pixel
        maps = (1 - (rows - row).abs()).clamp_min(0) * (1 - (cols - col).abs()).clamp_min(0)
    return maps / maps.sum(dim=(-2, -1), keepdim=True)  # (..., H, W)


def expected_positions(maps):
    """(..., H, W) maps -> (..., 2) expected (row, col) under each map: float32 for a torch tensor (float64 if
    it is float64), float64 for a numpy array (what the drawing and the probes pass)."""
    import torch  # lazy: torch

    if isinstance(maps, np.ndarray):
        return expected_positions(torch.from_numpy(np.asarray(maps, np.float64))).numpy()
    h, w = maps.shape[-2:]
    maps = maps if maps.dtype == torch.float64 else maps.float()
    mass = maps.sum(dim=(-2, -1)).clamp_min(1e-12)
    rows = torch.arange(h, dtype=maps.dtype, device=maps.device)
    cols = torch.arange(w, dtype=maps.dtype, device=maps.device)
    return torch.stack([(maps.sum(-1) * rows).sum(-1) / mass, (maps.sum(-2) * cols).sum(-1) / mass], -1)


def distance_maps(pixels, size_hw):
    """(..., 2) float (row, col) pixels, a torch tensor -> (..., H, W): every image pixel's Euclidean distance
    (px) from its pixel, in the pixels' dtype."""
    import torch  # lazy: torch

    h, w = size_hw
    rows = torch.arange(h, dtype=pixels.dtype, device=pixels.device)[:, None]  # (H, 1)
    cols = torch.arange(w, dtype=pixels.dtype, device=pixels.device)[None, :]  # (1, W)
    return ((rows - pixels[..., 0, None, None]) ** 2 + (cols - pixels[..., 1, None, None]) ** 2).sqrt()


def expected_distance_px(maps, targets):
    """Expected Euclidean distance (px) of each map's mass from its target (paper eq. 3's per-step term):
    maps (..., H, W), targets (..., 2) row, col -> (...,)."""
    grid = distance_maps(targets.to(maps.dtype), maps.shape[-2:])  # (..., H, W)
    return (maps * grid).sum((-2, -1)) / maps.sum((-2, -1)).clamp_min(1e-12)
