"""`ensemble`: several trained predictors as one. Each member rolls out the same action sequences from the
same context; the ensemble's pixel maps (and frames) are the members' means, so an expected-distance cost of
the ensemble is the mean of the members' costs. A plan only one member believes in scores worse than under
that member alone: the planner is fooled less by any one model's mistakes.

    predictor:
      type: ensemble
      checkpoints: [checkpoints/sna-push64.pt, checkpoints/training/sna-v2-practice/sna-push64.pt]
"""

from __future__ import annotations

import json
from typing import ClassVar

import torch
from pydantic import Field, field_validator
from torch import nn

from vmpc.errors import CheckpointError, shown
from vmpc.interfaces import ComponentConfig, Prediction, VideoPredictor, attr_of, images_option, path_field


class Ensemble(VideoPredictor):
    name: ClassVar[str] = "ensemble"
    batch_one_context: ClassVar[bool] = True
    can_skip_images: ClassVar[bool] = True

    class Config(ComponentConfig):
        checkpoints: list[str] = path_field(..., min_length=2, description="predictor checkpoints (two or "
                                            "more) trained on the same env, with the same context frames")
        device: str = Field("cpu", description="torch device every member is built on: cpu, cuda, auto")

        @field_validator("checkpoints")
        @classmethod
        def _distinct(cls, value: list[str]) -> list[str]:
            if len(set(value)) != len(value):
                raise ValueError("each checkpoint once (a repeated member only weighs it more)")
            return value

    def __init__(self, config: Ensemble.Config):
        super().__init__()
        from vmpc import checkpoint
        from vmpc.checkpoint import trained_env

        self.config = config
        device = config.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.members = nn.ModuleList(checkpoint.load(path, device=device) for path in config.checkpoints)
        first, path = self.members[0], config.checkpoints[0]
        for other, other_path in zip(self.members[1:], config.checkpoints[1:], strict=True):
            for field in ("context_frames", "image_size", "action_dim", "state_dim"):
                mine, theirs = attr_of(first, field), attr_of(other, field)
                if mine != theirs:
                    raise CheckpointError(f"{other_path}: its {field} is {theirs}, but {path}'s is {mine}; "
                                          "an ensemble's members must agree")
            mine, theirs = trained_env(first) or {}, trained_env(other) or {}
            differ = sorted(key for key in set(mine) | set(theirs)
                            if json.dumps(mine.get(key)) != json.dumps(theirs.get(key)))
            if differ:
                key = differ[0]
                raise CheckpointError(f"{other_path}: trained on data of another env than {path} "
                                      f"(env.{key} {shown(theirs.get(key))} there, {shown(mine.get(key))} here)")
        self.context_frames = first.context_frames
        self.image_size, self.action_dim, self.state_dim = (attr_of(first, f)
                                                            for f in ("image_size", "action_dim", "state_dim"))
        # what `vmpc run` checks the env against: the members' (equal) training env
        self.checkpoint_metadata = {"training": {"env": trained_env(first)},
                                    "members": [m.checkpoint_metadata for m in self.members]}

    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None, sampling_prob=0.0,
                with_images=True) -> Prediction:
        frames, maps = None, None
        for i, member in enumerate(self.members):
            context, context_states, maps_now = _context_for(member, images, states, pixel_dists,
                                                             actions.shape[0])
            one = member(context, context_states, actions, maps_now, ground_truth=ground_truth,
                         sampling_prob=sampling_prob, **images_option(member, with_images))
            maps = _accumulate(maps, one.pixel_dists, first=i <= 1)
            if with_images and one.images is not None:
                frames = _accumulate(frames, one.images, first=i <= 1)
        count = len(self.members)
        return Prediction(None if frames is None else frames.div_(count), maps.div_(count))


def _accumulate(total, part, first: bool):
    """total + part: a new tensor while `total` may still be a member's own output (which may view its
    inputs), in place once it is the ensemble's."""
    if total is None:
        return part
    return total + part if first else total.add_(part)


def _context_for(member, images, states, pixel_dists, batch: int):
    """The shared context as the member takes it: batch 1 for those that say so, else B copies."""
    if images.shape[0] != 1 or member.batch_one_context:
        return images, states, pixel_dists
    return tuple(None if t is None else t.expand(batch, *t.shape[1:]) for t in (images, states, pixel_dists))

