"""The recurrent roll-out shared by all five predictors: trunk + heads, scheduled sampling, pixel maps,
predicted states, and the planning path (no autograd) that writes into its result and compiles its steps.

Every predicted frame is a mask-weighted sum of transformed past frames. The pixel maps P (B, P, H, W) are
stacked onto the image as extra channels, so they get exactly the image's kernels and masks, and are then
renormalised to sum to 1.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple

import torch
from torch import Tensor, nn

from vmpc.interfaces import Prediction, VideoPredictor
from vmpc.runtime.compiling import compiles
from vmpc.runtime.malloc import keep_freed_memory
from vmpc_predictors.compiled import COMPILE_MIN_BATCH, compile_failed, compile_step, fast_bf16, run_guarded
from vmpc_predictors.config import Config
from vmpc_predictors.kernels import FullFrames, PhaseFrames
from vmpc_predictors.trunk import PointwiseConv, Trunk, TrunkOutput, broadcast_batch, full_batch


class Rollout(NamedTuple):
    images: Tensor  # (B, T, 3, H, W) predicted frames C0 .. C0+T-1
    pixel_dists: Tensor  # (B, T, P, H, W)
    states: Tensor  # (B, T, S) predicted states at the same frames (for the training state loss)


class StepOutputs(NamedTuple):
    """Where a compiled planning step writes its results (see `_planning_step`)."""

    frame: Tensor  # (B, 3+P, s*s, h+2r, w+2r) a zero-bordered phase frame; the step writes its interior
    image: Tensor | None  # (B, 3, H, W); None: not stored
    maps: Tensor  # (B, P, H, W)


class Heads(NamedTuple):
    masks: Tensor  # (B, M, H/s, W/s), softmax over M
    kernels: list  # per-pixel kernels, each (B, k*k, H/s, W/s), softmax over k*k (or `native.TapLogits`)


@dataclass
class _Carry:
    """What one step of a roll-out hands the next."""

    frame: Tensor | None = None  # the current frame (3+P channels) as `frames` stores it
    state: Tensor | None = None  # (B|1, S)
    memory: list | None = None  # the trunk's per-layer (h, c); None before the first step
    anchor: Tensor | None = None  # I_0: the latest real frame
    history: list = field(default_factory=list)  # past frames, oldest first, ending with the current one
    buffers: list | None = None  # compiled planning: the zero-bordered frames its steps write into
    outputs: StepOutputs | None = None  # compiled planning: where a step writes its image and maps (below)


class AdvectionPredictor(VideoPredictor):
    """Trunk + heads. A subclass says how many masks and per-pixel kernels it needs (`head_sizes`) and how
    it composites the next frame (`composite`); one 1x1 conv predicts all of them.

    Step k (k = 0 .. C0+T-2) takes frame k, state k and action k and predicts frame k+1 and state k+1.
    Frames k < C0 are real; later ones are the model's own predictions (or, under scheduled sampling,
    ground truth with probability `sampling_prob` per sample). The "anchor" I_0 of the skip connections is
    the latest real frame, min(k, C0-1): the last context frame once planning begins, never a future frame.
    """

    Config: ClassVar[type[Config]] = Config
    batch_one_context: ClassVar[bool] = True
    can_skip_images: ClassVar[bool] = True
    history_frames: ClassVar[int] = 1  # past frames the compositing looks at (sna-general: its window)

    def __init__(self, config: Config):
        super().__init__()
        keep_freed_memory()  # a step's buffers are reused, not page-faulted in again (vmpc/runtime/malloc.py)
        self.config = config  # with `checkpoint`, vmpc.weights.build resolved it and loads the weights
        self.context_frames = config.context_frames
        self.trunk = Trunk(config)
        feat, bott = config.widths[-1], config.widths[len(config.widths) // 2]
        self.state_head = nn.Sequential(  # residual next state from state, action and the pooled bottleneck
            nn.Linear(config.state_dim + config.action_dim + bott, 32), nn.ReLU(),
            nn.Linear(32, config.state_dim))
        self.num_masks, self.num_kernels = self.head_sizes(config)
        taps = config.dna_kernel ** 2
        self.head = PointwiseConv(feat, self.num_masks + self.num_kernels * taps)
        init_identity(self.head.bias.data[self.num_masks:].view(self.num_kernels, taps), config.dna_kernel)
        self.build_extra_heads(feat, bott)
        device = config.device
        if device == "auto":
            device = "cuda" if torch.cuda.is_available() else "cpu"
        self.to(device)
        self._compiled = None  # torch.compile of `_planning_step`, made on first use
        self.checkpoint_metadata = {}

    # --- what a subclass defines ----------------------------------------------------------------------------
    def head_sizes(self, config: Config) -> tuple[int, int]:
        """(masks, per-pixel kernels) predicted each step."""
        raise NotImplementedError

    def build_extra_heads(self, features: int, bottleneck: int) -> None:
        """Heads beyond the per-pixel ones (CDNA's whole-image kernels)."""

    def composite(self, out: TrunkOutput, current: Tensor, anchor: Tensor, history: list[Tensor],
                  frames: FullFrames) -> Tensor:
        """Next frame from the trunk output, the current frame, the anchor I_0 and the window of past frames
        (oldest first, ending with `current`), each (B or 1, 3+P, H, W) as stored by `frames`, whose
        methods do the transforming and compositing."""
        raise NotImplementedError

    # --- the per-pixel heads --------------------------------------------------------------------------------
    def heads(self, out: TrunkOutput, frames: FullFrames | None = None) -> Heads:
        """Masks and per-pixel kernels from the trunk's features; `frames`: the layout the kernels are for
        (the planning layout may hand them on as logits, which its compositing normalises)."""
        frames = frames or FullFrames
        with torch.autocast(out.features.device.type, enabled=False):  # bf16 logits: visibly worse kernels
            # masks: one per s x s block, (B, M, H/s, W/s), a softmax over M
            masks, kernels = frames.head_outputs(self.head, out.features.float(), self.num_masks)
        if isinstance(kernels, Tensor):  # (B, K*k*k, H/s, W/s); else the head's rows, computed where read
            batch, _, height, width = kernels.shape
            kernels = kernels.reshape(batch, self.num_kernels, self.config.dna_kernel ** 2, height, width)
        return Heads(masks, frames.kernels(kernels))

    # --- the roll-out ---------------------------------------------------------------------------------------
    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                sampling_prob=0.0, with_images=True) -> Prediction:
        """`with_images=False`: Prediction(None, pixel_dists); without autograd the roll-out then stores no
        predicted frames (the planner's candidates: their costs read only the pixel maps)."""
        self._check_lengths(images, states, actions)
        chunk, batch = self.config.inference_chunk, actions.shape[0]
        parts = [slice(0, batch)] if torch.is_grad_enabled() or not chunk else chunk_slices(batch, chunk)
        if len(parts) == 1:
            rollout = self.forward_with_states(images, states, actions, pixel_dists, ground_truth=ground_truth,
                                               sampling_prob=sampling_prob, with_images=with_images)
            return Prediction(rollout.images if with_images else None, rollout.pixel_dists)
        # Planning: about `chunk` action sequences at a time bound the memory of a step; every chunk writes
        # its slice of the preallocated output.
        out = self._empty_rollout(images, states, actions, pixel_dists, with_images)
        for part in parts:
            inputs = [t if t is None or t.shape[0] == 1 else t[part]  # batch 1 is shared by all chunks
                      for t in (images, states, pixel_dists, ground_truth)]
            self.forward_with_states(inputs[0], inputs[1], actions[part], inputs[2], ground_truth=inputs[3],
                                     sampling_prob=sampling_prob, with_images=with_images,
                                     out=Rollout(*(None if t is None else t[part] for t in out)))
        return Prediction(out.images, out.pixel_dists)

    def _check_lengths(self, images, states, actions) -> None:
        c0 = self.context_frames
        if images.shape[1] < c0 or states.shape[1] < c0 or actions.shape[1] < c0:
            raise ValueError(f"need {c0} context frames and states and >= {c0} actions (got "
                             f"{images.shape[1]}, {states.shape[1]}, {actions.shape[1]})")

    def _empty_rollout(self, images, states, actions, pixel_dists, with_images=True) -> Rollout:
        batch, steps = actions.shape[0], actions.shape[1] - self.context_frames + 1
        maps = 0 if pixel_dists is None else pixel_dists.shape[1]
        size = images.shape[-2:]
        dtype = torch.promote_types(images.dtype, torch.float32)  # what the float32 compositing returns
        return Rollout(images.new_empty(batch, steps, 3, *size, dtype=dtype) if with_images else None,
                       images.new_empty(batch, steps, maps, *size, dtype=dtype),
                       states.new_empty(batch, steps, states.shape[-1], dtype=torch.float32))

    def forward_with_states(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                            ground_truth_states=None, sampling_prob=0.0, out: Rollout | None = None,
                            with_images=True) -> Rollout:
        """images (B|1, C0, 3, H, W); states (B|1, C0, S); actions (B, C0+T-1, A);
        pixel_dists (B|1, P, H, W) at frame C0-1 or None; ground_truth (B, >=C0+T-1, 3, H, W) true frames
        0.. and ground_truth_states (B, >=C0+T-1, S) for scheduled sampling. Images of batch 1 are
        expanded against a batch of action sequences only where they first differ. `out`: tensors of the
        result's shapes to write it into. `with_images=False`: planning stores no predicted frames (the
        result's images are None; with autograd they are kept regardless)."""
        self._check_lengths(images, states, actions)
        c0 = self.context_frames
        batch, steps = actions.shape[:2]
        if pixel_dists is None:
            pixel_dists = images.new_zeros(images.shape[0], 0, *images.shape[-2:])
        # While the past actions are shared by the whole batch, the warm-up runs once at batch 1.
        shared = images.shape[0] == 1 and bool((actions[:, :c0 - 1] == actions[:1, :c0 - 1]).all())
        use_truth = None
        if ground_truth is not None and sampling_prob > 0:
            use_truth = torch.rand(steps, batch, device=actions.device) < sampling_prob  # per step, per sample
        # Without autograd the frames are stored as pixel phases (same numbers, fewer copies).
        planning = not torch.is_grad_enabled() and use_truth is None and PhaseFrames.applies(self.config)
        frames = (PhaseFrames if planning else FullFrames)(self.config, *images.shape[-2:])
        if planning:  # each step writes its frame into the result (autograd needs the list and a stack)
            out = out if out is not None else self._empty_rollout(images, states, actions, pixel_dists,
                                                                   with_images)
        kept = Rollout([], [], [])  # full frames: the predicted images, pixel maps and states, to stack
        carry = _Carry()
        for k in range(steps):
            if k < c0:
                self._read_context(carry, images[:, k], states[:, k], pixel_dists, frames)
            elif use_truth is not None:
                self._sample(carry, ground_truth, ground_truth_states, use_truth, k)
            action = actions[:1, k] if shared and k < c0 - 1 else actions[:, k]
            t = k - (c0 - 1)  # index of the predicted frame; < 0: a context frame's own prediction
            # From the last context frame on, every planning step is one compiled graph (which also cuts the
            # trunk's patches from the frame's pixel phases, and unpacks the images and maps it stores).
            compiled = (self._compiled_step() if planning and t >= 0 and carry.memory is not None
                        and batch >= COMPILE_MIN_BATCH else None)
            if compiled is not None:
                self._run_compiled(compiled, carry, action, frames, out, t)
                continue
            self._run_eager(carry, action, frames)
            if planning:
                self._write_planned(carry, frames, out, t)
            else:
                self._keep(carry, frames, kept, t)
        return out if planning else self._stacked(kept, out)

    def _window(self, carry: _Carry) -> list[Tensor]:
        """The `history_frames` frames the compositing looks at, oldest first (frames before I_0 are I_0)."""
        return ([carry.anchor] * self.history_frames + carry.history)[-self.history_frames:]

    @staticmethod
    def _read_context(carry: _Carry, image, state, pixel_dists, frames: FullFrames) -> None:
        """A real context frame and state become the current ones, and the anchor I_0."""
        carry.state = state
        # Pixel maps are only known at the last context frame; earlier context frames carry the same
        # P_0 (so that sna-general's window over them moves probability mass, not zeros).
        carry.frame = frames.frame(torch.cat(broadcast_batch(image, pixel_dists.to(image.dtype)), 1))
        carry.anchor = carry.frame
        if carry.history:  # the real context frame replaces the model's guess of it
            carry.history[-1] = carry.frame
        else:
            carry.history = [carry.frame]

    @staticmethod
    def _sample(carry: _Carry, ground_truth, ground_truth_states, use_truth, k) -> None:
        """Scheduled sampling: per sample, the true frame (and state) instead of the model's own."""
        frame, pick = carry.frame, use_truth[k][:, None]
        image = torch.where(pick[:, :, None, None], ground_truth[:, k].to(frame.dtype), frame[:, :3])
        carry.frame = torch.cat([image, frame[:, 3:]], 1)
        if ground_truth_states is not None:
            carry.state = torch.where(pick, ground_truth_states[:, k].to(carry.state.dtype), carry.state)
        carry.history[-1] = carry.frame

    def _run_compiled(self, compiled, carry: _Carry, action, frames: PhaseFrames, out: Rollout, t) -> None:
        """Predicted frame t through the compiled planning step, written into `out`.

        A graph is compiled for one set of shapes and strides, so its inputs come at the full batch and
        contiguous: at the last context frame the state, frame window and first-layer memory are still the
        shared batch-1 context."""
        batch = action.shape[0]  # (the full batch: from the last context frame on, no action is shared)
        memory = [(full_batch(h, batch), full_batch(c, batch)) for h, c in carry.memory]
        window = [full_batch(f, batch) for f in self._window(carry)]  # (no copy once a frame is the model's own)
        if carry.buffers is None:
            # Frames rotate through zero-bordered buffers that the compiled step writes the interior of; one
            # more than the window, so that no buffer is written while a step still reads it.
            carry.buffers = [torch.zeros_like(window[-1], dtype=out.pixel_dists.dtype)  # float32, as eager
                             for _ in range(self.history_frames + 1)]
            # A step's image and maps go to buffers of their own, then into the result: a view of the
            # result has strides that hold its horizon, and a graph compiled for one horizon is not reused
            # for another (a shrinking horizon's plans would each compile anew).
            carry.outputs = StepOutputs(None, None if out.images is None else torch.empty_like(out.images[:, 0]),
                                        torch.empty_like(out.pixel_dists[:, 0]))
        carry.frame = carry.buffers[t % len(carry.buffers)]
        into = carry.outputs._replace(frame=carry.frame)
        # (window[-1] is the current frame)
        # (a contiguous action: a column of the plan's actions has the horizon in its strides too)
        carry.state, carry.memory = compiled(full_batch(carry.state, batch), action.contiguous(), memory,
                                             window[-1], carry.anchor, window, frames, into)
        out.pixel_dists[:, t] = into.maps
        if into.image is not None:
            out.images[:, t] = into.image
        carry.history = (carry.history + [carry.frame])[-self.history_frames:]
        out.states[:, t] = carry.state

    def _run_eager(self, carry: _Carry, action, frames: FullFrames) -> None:
        """One step of the roll-out, eager: the carried frame, state and memory move on one frame."""
        carry.frame, carry.state, carry.memory = self._step(carry.state, action, carry.memory, carry.frame,
                                                            carry.anchor, self._window(carry), frames)
        carry.history = (carry.history + [carry.frame])[-self.history_frames:]

    @staticmethod
    def _write_planned(carry: _Carry, frames: PhaseFrames, out: Rollout, t) -> None:
        """Planning: predicted frame t's image, pixel maps and state, written into `out`."""
        if t < 0:  # a context frame's own prediction is not used: the next step reads the real one
            return
        if out.images is not None:
            frames.image(carry.frame, out=out.images[:, t])
        frames.maps(carry.frame, out=out.pixel_dists[:, t])
        out.states[:, t] = carry.state

    @staticmethod
    def _keep(carry: _Carry, frames: FullFrames, kept: Rollout, t) -> None:
        """Full frames: predicted frame t's image, pixel maps and state kept."""
        if t >= 0:
            kept.images.append(frames.image(carry.frame))
            kept.pixel_dists.append(frames.maps(carry.frame))
            kept.states.append(carry.state)

    @staticmethod
    def _stacked(kept: Rollout, out: Rollout | None) -> Rollout:
        """The kept frames as one Rollout, copied into `out` where one is given."""
        rollout = Rollout(*(torch.stack(part, 1) for part in kept))
        if out is None:
            return rollout
        for result, part in zip(out, rollout, strict=True):
            if result is not None:  # (no images with_images=False)
                result.copy_(part)
        return out

    def _step(self, state, action, memory, frame, anchor, window, frames):
        """One step of the roll-out: frame k, state k, action k -> frame k+1, state k+1, new memory."""
        patches = frames.patches(frame, self.config.lstm_stride)  # the trunk's input, straight from the frame
        with self._autocast(action.device):  # trunk and heads; the compositing itself runs in float32
            trunk_out, memory = self.trunk(patches, state, action, memory)
            frame = self.composite(trunk_out, frame, anchor, window, frames)  # next frame, 3+P channels
        frames.renormalise_(frame)
        pooled = trunk_out.bottleneck.float().mean((-2, -1))
        state_in = torch.cat(broadcast_batch(state.float(), action.float(), pooled), 1)
        state = broadcast_batch(state, state_in)[0] + self.state_head(state_in)  # residual next state
        return frame, state, memory

    def _planning_step(self, state, action, memory, frame, anchor, window, frames, into: StepOutputs):
        """`_step` from a padded phase frame, writing in place: the new frame into the interior of the
        zero-bordered `into.frame`, its image and pixel maps as full frames into `into.image` and `into.maps`
        (views of the result); -> (state, memory). Writing into the result (not returning tensors to copy
        there) and leaving the border alone (not padding again) each save a pass over the frame."""
        frame, state, memory = self._step(state, action, memory, frame, anchor, window, frames)
        frames.core(into.frame).copy_(frames.core(frame))
        if into.image is not None:
            frames.image(frame, out=into.image)
        frames.maps(frame, out=into.maps)
        return state, memory

    def _compiled_step(self):
        """`_planning_step` through torch.compile (config `compile`; null: as the command chose), or None: not
        asked for, or compiling failed once in this process (then roll-outs stay eager, with one warning)."""
        if not compiles(self.config.compile) or compile_failed():
            return None
        if self._compiled is None:
            self._compiled = compile_step(self._planning_step)
        return self._guarded_compiled

    def _guarded_compiled(self, *args):
        return run_guarded(self._compiled, self._planning_step, *args)

    def runs_bf16(self, device) -> bool:
        """Whether the predictor autocasts to bf16 on `device` (`autocast`: `bf16`, or `auto` where bf16 is
        native); the kernels, compositing and pixel maps stay float32 either way."""
        return self.config.autocast == "bf16" or (self.config.autocast == "auto" and fast_bf16(device))

    def _autocast(self, device):
        if self.runs_bf16(device):
            return torch.autocast(torch.device(device).type, dtype=torch.bfloat16)
        return contextlib.nullcontext()


def chunk_slices(batch: int, chunk: int) -> list[slice]:
    """`batch` split into round(batch / chunk) (at least 1) parts of equal size (the first ones one larger):
    each at most 1.5 x `chunk`, and no small remainder, which would pay a step's fixed costs for a few
    sequences (60 at chunks of 50: one part of 60, not 50 and 10)."""
    parts = max(1, (2 * batch + chunk) // (2 * chunk))  # round half up
    size, extra = divmod(batch, parts)
    bounds = [i * size + min(i, extra) for i in range(parts + 1)]
    return [slice(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]


def init_identity(bias: Tensor, k: int) -> None:
    """bias (n, k*k): favour the centre tap, so softmax kernels start close to the identity."""
    bias.zero_()
    bias[:, (k * k) // 2] = 4.0
