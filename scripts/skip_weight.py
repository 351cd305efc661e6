"""How much an SNA-family predictor composes from its skip (the context frame) in scripted pushes.

    .venv/bin/python scripts/skip_weight.py checkpoints/sna-push64.pt [--episodes 8] [--out skip.json]

For the follow probe's held-out pushes (vmpc/evaluation/probes.py, seen and unseen objects) it records, at every
predicted frame, the weight of the last compositing mask (the skip candidate: I_0 for sna, the transformed
I_0 for sna-transformed) at the object's true pixel, at its start pixel, and over the whole image. A weight
near 1 at the start pixel would keep the object's designated-pixel mass where it was; near 0 means the
prediction there is made from the moved previous frame, as a DNA's is.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def _block(pixel, stride: int, size: int) -> tuple[int, int]:
    row, col = (int(np.clip(round(float(v)), 0, size - 1)) // stride for v in pixel)
    return row, col


def skip_weights(predictor, env, episodes: int, recorded: list) -> list[dict]:
    from vmpc.evaluation import probes

    c0 = predictor.context_frames
    rows = []
    pushes = probes.scripted_episodes(env, "push", 14, c0)
    for episode in probes.held_out_episodes(pushes, probes.HELD_OUT_SEED, episodes,
                                            lambda e: probes.shows_object(e, c0), "skip weight"):
        recorded.clear()
        probes.predict_maps(predictor, episode, c0)
        size = episode.frames.shape[1]
        at_true, at_start, image = [], [], []
        # the roll-out's step t composes frame t + 1; frames before c0 are replaced by the real context
        for frame, masks in enumerate(recorded[c0 - 1:], start=c0):  # masks (1, M, h, w); skip: the last
            stride = size // masks.shape[-1]
            skip = masks[0, -1]
            at_true.append(float(skip[_block(episode.pixels[frame], stride, size)]))
            at_start.append(float(skip[_block(episode.pixels[c0 - 1], stride, size)]))
            image.append(float(skip.mean()))
        rows.append({"seed": episode.seed, "object": episode.obj,
                     "moved_px": float(np.linalg.norm(episode.pixels[-1] - episode.pixels[c0 - 1])),
                     "at_true_pixel": at_true, "at_start_pixel": at_start, "image_mean": image})
    return rows


def main() -> int:
    import torch

    from vmpc import checkpoint
    from vmpc.evaluation import probes

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("checkpoint")
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", default=None, help="JSON file for the per-step weights")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    predictor = checkpoint.load(args.checkpoint)
    if predictor.name not in ("sna", "sna-transformed"):
        parser.error(f"{args.checkpoint}: a '{predictor.name}' predictor; only sna and sna-transformed compose "
                     "from a skip to the context frame")
    recorded: list = []  # the masks of every roll-out step, in order
    cls = type(predictor)
    heads = cls.heads

    def recording_heads(self, out):
        predicted = heads(self, out)
        recorded.append(predicted.masks.detach().float())
        return predicted

    cls.heads = recording_heads
    result = {"checkpoint": args.checkpoint}
    for object_set in ("seen", "unseen"):
        env = probes.probe_env(predictor, args.checkpoint, object_set=object_set)
        rows = skip_weights(predictor, env, args.episodes, recorded)
        means = {key: float(np.mean([np.mean(r[key]) for r in rows]))
                 for key in ("at_true_pixel", "at_start_pixel", "image_mean")}
        result[object_set] = {"episodes": rows, "mean": means}
        print(f"{object_set}: skip weight at the true pixel {means['at_true_pixel']:.4f}, at the start pixel "
              f"{means['at_start_pixel']:.4f}, over the image {means['image_mean']:.4f} "
              f"({len(rows)} pushes, their predicted frames)", flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
