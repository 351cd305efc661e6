"""Designated-pixel tracking between replannings: where is each designated pixel in the frame just reached?

The paper carries the chosen plan's predicted pixel map over as the next P_0 (`mpc.pixel_tracking: model`).
That map never sees the real frame: when the model predicts a push that does not happen, P_0 moves on
without the object, and every later plan aims from a pixel the object is not on. `appearance` corrects the
carried map with the camera: the patch around each designated pixel in the first frame is its template; in
the frame just reached, a posterior over pixels is the prior (the model's carried map and the last P_0, both
widened by a Gaussian, plus a small floor everywhere) times how well the patch at each pixel matches the
template. Where the best match is good (the object visible), P_0 becomes a one-hot map at its sub-pixel
position; where nothing matches (the arm covers the object), the model's map is kept, as in the paper.

`colour` tracks the object under each designated pixel instead of the patch around it: the connected region
of the designated pixel's first-frame colour that holds it is the object's blob, and the pixel is followed as
the blob's centroid plus its first-frame offset from it. A 3 x 3 patch on a plain face matches anywhere on that
face, and one on an object's rim straddles a silhouette that shifts as the object moves; a blob's centroid
does neither. Of the blobs of that colour in the frame reached, the one holding most of the prior's mass is
the object; where it is much smaller or larger than at the start (the arm covers part of it, or it merged
with something of its colour), the model's map is kept, as above.

Images only, no simulator state: both track objects that look different from what surrounds them (the
pushing scenes' solid-coloured objects on a plain table), not textureless or look-alike ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vmpc.planning.pixel_maps import expected_positions, one_hot_pixels, point_maps


@dataclass(kw_only=True)
class _CameraPrior:
    """Where a designated pixel is likely before the camera is read, shared by the trackers: the model's carried
    maps and the last P_0, each widened, a broad share around the last P_0 and a small floor everywhere."""

    prior_sigma_px: float = 2.0  # how far the prior's maps are widened
    broad_sigma_px: float = 8.0  # and a broad share around the last P_0 (ties on a plain face go to it)
    floor: float = 1e-6  # prior mass per pixel anywhere in the image (re-finds an object the maps lost)

    def prior(self, predicted, previous):  # torch (P, H, W) each, on the CPU -> (P, H, W)
        return (0.4 * _widen(predicted, self.prior_sigma_px) + 0.4 * _widen(previous, self.prior_sigma_px)
                + 0.2 * _widen(previous, self.broad_sigma_px) + self.floor)


@dataclass
class AppearanceTracker(_CameraPrior):
    """Template tracking of designated pixels (see the module docstring). Images (H, W, 3) uint8."""

    radius: int = 1  # template half-size: (2r+1)^2 pixels around each designated pixel (larger ones take in
    # the surroundings, which the arm changes as it comes near)
    match_rms: float = 0.05  # colour difference (RMS, images in [0, 1]) of a match one unit less likely
    accept_rms: float = 0.12  # the best match must differ from its template by less than this (RMS)

    def start(self, frame, designated) -> None:
        """Take each designated pixel's template from `frame` (the reset image)."""
        import torch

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

        mismatch = self.mismatch(frame)  # (P, H, W)
        predicted_cpu = predicted.float().cpu()
        prior = self.prior(predicted_cpu, previous.float().cpu())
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


@dataclass
class ColourTracker(_CameraPrior):
    """Blob tracking of designated pixels (see the module docstring). Images (H, W, 3) uint8."""

    colour_rms: float = 0.15  # a pixel belongs to a blob when its colour differs from the designated pixel's
    # first-frame colour by at most this (RMS over the channels, images in [0, 1])
    min_area: float = 0.5  # the blob found must cover at least this share of its first-frame area ...
    max_area: float = 2.0  # ... and at most this multiple of it
    max_start_share: float = 0.1  # a first-frame blob larger than this share of the image is not an object (the
    # pixel sits on the table or the background): that pixel is never tracked, the model's map always kept
    # (the prior picks among blobs of the same colour)

    def start(self, frame, designated) -> None:
        """Take each designated pixel's colour, blob area and offset from the blob's centroid from `frame`."""
        image, labelled = _image(frame), {}
        height, width = frame.shape[:2]
        self._colours, self._areas, self._offsets = [], [], []
        for row, col in np.asarray(designated, dtype=np.float64).reshape(-1, 2):
            r, c = min(max(int(round(row)), 0), height - 1), min(max(int(round(col)), 0), width - 1)
            colour = image[:, r, c]
            labels = self._labels(image, colour, labelled)
            rows, cols = np.nonzero(labels == labels[r, c])
            area = len(rows)
            self._colours.append(colour)
            self._areas.append(area if area <= self.max_start_share * height * width else 0)
            self._offsets.append((row - rows.mean(), col - cols.mean()))

    def _labels(self, image, colour, labelled: dict):  # (3, H, W) floats, (3,) -> (H, W) blob_labels
        """The regions of `colour` in `image`, computed once per colour (`labelled` caches them for one frame:
        the pixels of a designated patch share their object's colour)."""
        key = colour.tobytes()
        if key not in labelled:
            labelled[key] = blob_labels(np.sqrt(((image - colour[:, None, None]) ** 2).mean(0)) <= self.colour_rms)
        return labelled[key]

    def correct(self, frame, predicted, previous):
        """As AppearanceTracker.correct: the next P_0 (P, H, W) and whether each pixel's blob was used."""
        import torch

        image, labelled = _image(frame), {}
        predicted_cpu = predicted.float().cpu()
        prior = self.prior(predicted_cpu, previous.float().cpu()).numpy()
        out, accepted = predicted_cpu.clone(), np.zeros(len(self._colours), dtype=bool)
        for i, (colour, area0, offset) in enumerate(zip(self._colours, self._areas, self._offsets, strict=True)):
            if area0 == 0:
                continue
            labels = self._labels(image, colour, labelled)
            if labels.max() == 0:
                continue
            mass = np.bincount(labels.ravel(), weights=prior[i].ravel())
            mass[0] = -1.0  # not a blob
            rows, cols = np.nonzero(labels == mass.argmax())
            if not self.min_area * area0 <= len(rows) <= self.max_area * area0:
                continue
            found = np.array([[rows.mean() + offset[0], cols.mean() + offset[1]]], dtype=np.float32)
            out[i] = point_maps(torch.from_numpy(found), frame.shape[:2])[0]
            accepted[i] = True
        return out.to(device=predicted.device, dtype=predicted.dtype), accepted


def blob_labels(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool -> (H, W) int labels of its 8-connected regions (1, 2, ...; 0 outside the mask)."""
    import torch
    import torch.nn.functional as F

    height, width = mask.shape
    keep = torch.from_numpy(np.ascontiguousarray(mask)).float()
    labels = torch.arange(1, height * width + 1, dtype=torch.float32).view(height, width) * keep
    while True:  # every pixel takes its region's largest index: one step of the region's longest path per pass
        grown = F.max_pool2d(labels[None, None], 3, stride=1, padding=1)[0, 0] * keep
        if torch.equal(grown, labels):
            break
        labels = grown
    found, compact = np.unique(labels.numpy().astype(np.int64), return_inverse=True)
    return compact.reshape(height, width) + int(found[0] != 0)  # 0 stays the outside


TRACKERS = {"appearance": AppearanceTracker, "colour": ColourTracker}


def _image(frame):  # (H, W, 3) uint8 -> (3, H, W) float64 in [0, 1]
    return np.asarray(frame, dtype=np.float64).transpose(2, 0, 1) / 255.0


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
