"""Designated-pixel tracking between replannings: where is each designated pixel in the frame just reached?

The paper carries the chosen plan's predicted pixel map over as the next P_0 (`mpc.pixel_tracking: model`).
That map never sees the real frame: when the model predicts a push that does not happen, P_0 moves on
without the object, and every later plan aims from a pixel the object is not on. `appearance` corrects the
carried map with the camera: the patch around each designated pixel in the first frame is its template; in
the frame just reached, a posterior over pixels is the prior (the model's carried map and the last P_0, both
widened by a Gaussian, plus a small floor everywhere) times how well the patch at each pixel matches the
template. Where the best match is good (the object visible), P_0 becomes a one-hot map at its sub-pixel
position; where nothing matches (the arm covers the object), the model's map is kept, as in the paper.

Images only, no simulator state: it tracks objects that look different from what surrounds them (the
pushing scenes' solid-coloured objects on a plain table), not textureless or look-alike ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class AppearanceTracker:
    """Template tracking of designated pixels (see the module docstring). Images (H, W, 3) uint8."""

    radius: int = 1  # template half-size: (2r+1)^2 pixels around each designated pixel (larger ones take in
    # the surroundings, which the arm changes as it comes near)
    match_rms: float = 0.05  # colour difference (RMS, images in [0, 1]) of a match one unit less likely
    accept_rms: float = 0.12  # the best match must differ from its template by less than this (RMS)
    prior_sigma_px: float = 2.0  # how far the prior's maps are widened
    broad_sigma_px: float = 8.0  # and a broad share around the last P_0 (ties on a plain face go to it)
    floor: float = 1e-6  # prior mass per pixel anywhere in the image (re-finds an object the maps lost)

    def start(self, frame, designated) -> None:
        """Take each designated pixel's template from `frame` (the reset image)."""
        import torch

        from vmpc.pixel_maps import one_hot_pixels

        index = one_hot_pixels(designated, frame.shape[:2]).reshape(len(designated), -1).argmax(1)  # (P,)
        self._templates = self._patches(frame)[torch.from_numpy(index)]  # (P, 3k^2)

    def _patches(self, frame):  # (H, W, 3) uint8 -> (H*W, 3k^2) float patches, edges replicated
        import torch
        import torch.nn.functional as F

        image = torch.from_numpy(np.ascontiguousarray(frame)).permute(2, 0, 1)[None].float() / 255.0
        image = F.pad(image, [self.radius] * 4, mode="replicate")
        return F.unfold(image, 2 * self.radius + 1)[0].T  # (H*W, 3k^2)

    def mismatch(self, frame):
        """(P, H, W) mean squared colour difference between each template and the patch at every pixel."""
        patches = self._patches(frame)  # (HW, D)
        d = patches.shape[1]
        sq = ((patches**2).sum(1)[None] - 2 * self._templates @ patches.T
              + (self._templates**2).sum(1)[:, None]) / d  # (P, HW)
        return sq.clamp_min(0).reshape(len(self._templates), *frame.shape[:2])

    def correct(self, frame, predicted, previous):
        """The next P_0 (P, H, W) for `frame`, from the model's carried maps `predicted` and the last P_0
        `previous` (torch (P, H, W)); and per designated pixel whether the camera's match was used."""
        import torch

        from vmpc.pixel_maps import expected_positions, point_maps

        mismatch = self.mismatch(frame)  # (P, H, W)
        predicted_cpu, previous_cpu = predicted.float().cpu(), previous.float().cpu()
        prior = (0.4 * _widen(predicted_cpu, self.prior_sigma_px) + 0.4 * _widen(previous_cpu, self.prior_sigma_px)
                 + 0.2 * _widen(previous_cpu, self.broad_sigma_px) + self.floor)
        log_post = torch.log(prior) - mismatch / (2 * self.match_rms**2)
        p, h, w = mismatch.shape
        mode = log_post.reshape(p, -1).argmax(1)  # (P,)
        rows, cols = mode // w, mode % w
        accepted = mismatch.reshape(p, -1)[torch.arange(p), mode] <= self.accept_rms**2
        # sub-pixel: the posterior's mean over the 3 x 3 pixels around its mode
        post = torch.exp(log_post - log_post.reshape(p, -1).max(1).values[:, None, None])
        window = torch.zeros_like(post)
        for i in range(p):
            r0, r1, c0, c1 = max(rows[i] - 1, 0), min(rows[i] + 2, h), max(cols[i] - 1, 0), min(cols[i] + 2, w)
            window[i, r0:r1, c0:c1] = post[i, r0:r1, c0:c1]
        found = point_maps(expected_positions(window), (h, w))  # (P, H, W)
        out = torch.where(accepted[:, None, None], found, predicted_cpu)
        return out.to(device=predicted.device, dtype=predicted.dtype), accepted.numpy()


def _widen(maps, sigma_px: float):  # (P, H, W) -> the maps convolved with a Gaussian, each summing to 1
    import torch
    import torch.nn.functional as F

    radius = max(1, int(np.ceil(3 * sigma_px)))
    x = torch.arange(-radius, radius + 1, dtype=torch.float32)
    kernel = torch.exp(-(x**2) / (2 * sigma_px**2))
    kernel = kernel / kernel.sum()
    out = maps[:, None]  # (P, 1, H, W)
    out = F.conv2d(F.pad(out, [radius, radius, 0, 0]), kernel.view(1, 1, 1, -1))
    out = F.conv2d(F.pad(out, [0, 0, radius, radius]), kernel.view(1, 1, -1, 1))[:, 0]
    return out / out.sum(dim=(-2, -1), keepdim=True).clamp_min(1e-12)
