"""The predictors' sizes: a "compact" or "paper" preset, filled in for the fields a config leaves unset."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from vmpc.interfaces import ComponentConfig, path_field

PRESETS = {
    # ~0.04 GFLOP per predicted 64x64 frame (FlopCounterMode). On CPU this model's cost is memory traffic,
    # not FLOPs, so the conv-LSTMs run at 16x16 and 8x8 and kernels/masks are predicted once per 2x2 pixel
    # block (see docs/predictors.md for the measurements behind these choices).
    # Its 5 x 5 kernels are dilated 2x, so they reach +-4 px like the paper's 9 x 9 (one 0.035 m step moves
    # the arm ~5 px at 64x64) at under a third of the cost.
    "compact": dict(widths=(16, 32, 16), kernel_size=3, dna_kernel=5, dna_dilation=2, num_masks=2,
                    lstm_stride=4, head_stride=2),
    # The authors' Sawyer configuration: 5 conv-LSTMs (16, 32, 64, 32, 16) 5x5 from 32x32 down to an 8x8
    # bottleneck, 9x9 DNA kernels predicted for every pixel of the 64x64 frame.
    "paper": dict(widths=(16, 32, 64, 32, 16), kernel_size=5, dna_kernel=9, dna_dilation=1, num_masks=2,
                  lstm_stride=2, head_stride=1),
}

# Architecture fields added after checkpoint API version 1 was fixed, with the value that reproduces the older
# behaviour for checkpoints whose stored config lacks them.
ADDED_FIELDS = {"dna_dilation": 1}


class Config(ComponentConfig):
    added_fields: ClassVar[dict] = ADDED_FIELDS  # read by vmpc.checkpoint for stored configs
    # how to run the model, not what it is: a recipe may set them for a checkpoint (read by vmpc.checkpoint)
    runtime_fields: ClassVar[tuple[str, ...]] = ("autocast", "device", "inference_chunk", "compile")

    size: Literal["compact", "paper"] = Field("compact", description="preset for the fields left unset")
    widths: tuple[int, ...] | None = Field(
        None, description="conv-LSTM widths, encoder -> bottleneck -> decoder; odd length, each encoder "
                          "level halves the resolution")
    kernel_size: int | None = Field(None, ge=1, description="conv-LSTM kernel size (odd)")
    dna_kernel: int | None = Field(None, ge=1, description="side k of the k x k DNA / CDNA kernels (odd)")
    dna_dilation: int | None = Field(None, ge=1, description="spacing of the kernel taps in pixels: k x k taps "
                                                             "with dilation d reach +-d(k-1)/2 px")
    num_masks: int | None = Field(None, ge=1, description="N: transformed images per step (DNA-family: the "
                                                          "previous frame + N-1 per-pixel kernels)")
    lstm_stride: int | None = Field(None, ge=1, description="the first conv-LSTM runs at image_size / "
                                                            "lstm_stride (a power of 2)")
    head_stride: int | None = Field(None, ge=1, description="kernels and masks are predicted once per s x s "
                                                            "pixel block (1: every pixel, as in the paper)")
    image_size: int = Field(64, ge=8, description="H = W of the frames, in pixels")
    action_dim: int = Field(3, ge=1)
    state_dim: int = Field(3, ge=1)
    context_frames: int = Field(2, ge=1, description="real frames the prediction is conditioned on")
    layer_norm: bool = True
    autocast: Literal["none", "bf16", "auto"] = Field(
        "auto", description="bf16 autocast of the trunk and heads (kernels, compositing and pixel maps stay "
                            "float32); auto: bf16 on CUDA and on CPUs with native bf16 (AMX, AVX512-BF16), "
                            "where it is several times faster, float32 elsewhere (emulated bf16 is slower)")
    device: str = Field("cpu", description="torch device the predictor is built on: cpu, cuda, auto")
    inference_chunk: int = Field(50, ge=0, description="without autograd (planning), predict about this many "
                                                       "action sequences at a time, to bound memory: equal "
                                                       "parts of at most 1.5 x this (0: all at once)")
    compile: bool | None = Field(None, description="planning (no autograd, >= 8 action sequences a chunk): run "
                                                   "the predicted steps through torch.compile, which fuses the "
                                                   "kernel taps and compositing (tens of seconds to compile once "
                                                   "per shape; eager if compiling fails); null: as the command "
                                                   "decides (vmpc run: eager; vmpc bench, collect: compiled)")
    checkpoint: str | None = path_field(None, description="trained weights (.pt from vmpc.checkpoint.save); "
                                                          "the architecture then comes from the file")

    @field_validator("kernel_size", "dna_kernel")
    @classmethod
    def _odd(cls, v):
        if v is not None and v % 2 == 0:
            raise ValueError(f"must be odd (got {v})")
        return v

    @field_validator("widths")
    @classmethod
    def _odd_length(cls, v):
        if v is not None and (len(v) % 2 == 0 or len(v) < 3 or min(v) < 1):
            raise ValueError(f"must be an odd number (>= 3) of positive widths (got {list(v)})")
        return v

    @model_validator(mode="after")
    def _fill_from_preset(self):
        # Resolved here so a checkpoint's config dump holds concrete sizes, not a preset name whose
        # meaning could change later.
        for key, value in PRESETS[self.size].items():
            if getattr(self, key) is None:
                object.__setattr__(self, key, value)
        for key in ("lstm_stride", "head_stride"):
            value = getattr(self, key)
            if value & (value - 1):
                raise ValueError(f"{key} must be a power of 2 (got {value})")
        if self.head_stride > self.lstm_stride:
            raise ValueError(f"head_stride must be <= lstm_stride (got {self.head_stride} > "
                             f"{self.lstm_stride})")
        divisor = self.lstm_stride * 2 ** (len(self.widths) // 2)
        if self.image_size % divisor:
            raise ValueError(f"image_size must be divisible by {divisor} (lstm_stride x 2^encoder levels) "
                             f"(got {self.image_size})")
        return self
