"""The training objective and its metrics: image MSE/PSNR against copying the last frame, the state
loss, and the pixel-tracking distance of the designated-pixel maps moved by the predictor."""

from __future__ import annotations

import math
import time

import torch

from vmpc.data.windows import to_model_batch
from vmpc.planning.pixel_maps import expected_distance_px, point_maps


def psnr(mse: float) -> float:
    """Peak signal-to-noise ratio (dB) of images in [0, 1] from their mean squared error."""
    return 10.0 * math.log10(1.0 / max(mse, 1e-10))


class WindowLoss(torch.nn.Module):
    """The training objective as one module, so that DistributedDataParallel wraps a single forward().

    Predicts each window from the predictor's context frames; returns the loss, the image MSE, the state
    MSE (for predictors that also predict the end-effector state) and the copy-last-frame baseline."""

    def __init__(self, predictor, state_loss_weight: float = 0.0, bf16: bool = False,
                 pixel_loss_weight: float = 0.0):
        super().__init__()
        self.predictor = predictor
        self.state_loss_weight = state_loss_weight
        self.pixel_loss_weight = pixel_loss_weight
        self.bf16 = bf16

    def forward(self, image, state, actions, sampling_prob: float = 0.0, pixels=None) -> dict:
        # image (B, L, 3, H, W), state (B, L, S), actions (B, L, A); pixels (B, L, K, 3) row, col, visible
        c0 = self.predictor.context_frames
        target = image[:, c0:]  # (B, T, 3, H, W), T = L - C0
        track = pixels is not None and bool(pixels[:, c0 - 1, :, 2].any())
        p0 = start_maps(pixels[:, c0 - 1], image.shape[-2:]) if track else None  # (B, K, H, W)
        # The action at the last frame moves the arm past the window: L frames need L - 1 actions.
        inputs = (image[:, :c0], state[:, :c0], actions[:, :-1], p0)
        with torch.autocast(image.device.type, dtype=torch.bfloat16, enabled=self.bf16):
            pred = self.predictor.forward_with_states(*inputs, ground_truth=image, ground_truth_states=state,
                                                      sampling_prob=sampling_prob)
        image_mse = torch.mean((pred.images.float() - target) ** 2)
        out = {"loss": image_mse, "mse": image_mse.detach()}
        pred_states = getattr(pred, "states", None)
        if pred_states is not None:
            state_mse = torch.mean((pred_states.float() - state[:, c0:]) ** 2)
            out["loss"] = image_mse + self.state_loss_weight * state_mse
            out["state_mse"] = state_mse.detach()
        if track:
            start = pixels[:, c0 - 1]  # (B, K, 3)
            dist_px = expected_distance_px(pred.pixel_dists.float(), pixels[:, c0:, :, :2])  # (B, T, K)
            valid = start[:, None, :, 2].expand_as(dist_px) > 0  # tracked from a visible start pixel
            pixel_dist = dist_px[valid].mean()
            out["pixel_dist_px"] = pixel_dist.detach()
            # stays put: the start pixel itself, to read the loss against
            out["copy_pixel_dist_px"] = torch.linalg.vector_norm(
                pixels[:, c0:, :, :2] - start[:, None, :, :2], dim=-1)[valid].mean()
            if self.pixel_loss_weight > 0:
                out["loss"] = out["loss"] + self.pixel_loss_weight * pixel_dist
        out["copy_last_mse"] = torch.mean((image[:, c0 - 1:c0] - target) ** 2)  # last context frame held still
        return out


def start_maps(labels, size_hw) -> torch.Tensor:
    """(B, K, 3) row, col, visible -> (B, K, H, W) one-hot maps at the visible pixels; an invisible label
    gets a uniform map (carried along, never scored)."""
    h, w = size_hw
    one_hot = point_maps(labels[..., :2].round(), size_hw)  # (B, K, H, W): an integer pixel gets all the mass
    visible = labels[..., 2, None, None] > 0
    return torch.where(visible, one_hot, torch.full_like(one_hot, 1.0 / (h * w)))


@torch.no_grad()
def evaluate(objective: WindowLoss, windows: dict, batch_size: int, device) -> dict:
    """Validation MSE/PSNR of free-running prediction (no ground truth fed) and of the copy-last baseline."""
    was_training = objective.training
    objective.eval()
    n = windows["image"].shape[0]
    sums = {"mse": 0.0, "copy_last_mse": 0.0}
    tracked, tracked_n = {}, {}
    for start in range(0, n, batch_size):
        chunk = to_model_batch({k: v[start:start + batch_size] for k, v in windows.items()}, device)
        out = objective(chunk["image"], chunk["state"], chunk["actions"], 0.0, chunk.get("pixels"))
        for key in sums:
            sums[key] += float(out[key]) * chunk["image"].shape[0]
        for key in ("pixel_dist_px", "copy_pixel_dist_px"):  # (chunks without a visible label add nothing)
            if key in out:
                tracked[key] = tracked.get(key, 0.0) + float(out[key]) * chunk["image"].shape[0]
                tracked_n[key] = tracked_n.get(key, 0) + chunk["image"].shape[0]
    objective.train(was_training)
    mse, copy_mse = sums["mse"] / n, sums["copy_last_mse"] / n
    metrics = {"mse": mse, "psnr": psnr(mse), "copy_last_mse": copy_mse, "copy_last_psnr": psnr(copy_mse)}
    metrics.update({key: value / tracked_n[key] for key, value in tracked.items()})
    return metrics


class RunningMeans:
    """Means of the step metrics since the last report, and the iterations per second over that span."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.sums, self.steps, self.since = {}, 0, time.time()

    def add(self, out: dict) -> None:
        for key in ("mse", "state_mse", "copy_last_mse", "pixel_dist_px", "copy_pixel_dist_px"):
            if key in out:  # summed as tensors: no device sync per step
                self.sums[key] = self.sums.get(key, 0.0) + out[key].detach().float()
        self.steps += 1

    def scalars(self, prefix: str) -> dict:
        means = {key: float(value) / self.steps for key, value in self.sums.items()}
        scalars = {f"{prefix}/{key}": value for key, value in means.items()}
        scalars[f"{prefix}/psnr"] = psnr(means["mse"])
        scalars[f"{prefix}/copy_last_psnr"] = psnr(means["copy_last_mse"])
        scalars[f"{prefix}/it_per_s"] = self.steps / max(time.time() - self.since, 1e-9)
        self.reset()
        return scalars
