"""Action-conditioned video predictors that move designated-pixel distributions (Finn 2016; Ebert 2017).

The public names of the predictors, gathered from the files that define them, read in this order:

1. `config`     `Config`: sizes (a "compact" or "paper" preset plus explicit overrides)
2. `trunk`      `ConvLSTMCell`, and `Trunk`: the shared conv-LSTM encoder-decoder; action and state are tiled
                in at the bottleneck
3. `kernels`    transformations: per-pixel kernels (DNA), whole-image kernels (CDNA), mask compositing, and
                the two frame layouts (`FullFrames`, `PhaseFrames`)
4. `predictor`  `AdvectionPredictor`: the recurrent roll-out: scheduled sampling, pixel maps, predicted states
5. `heads`      the five predictors; each differs only in its heads and in `composite`:
                dna · cdna · sna (eq. 2) · sna-transformed · sna-general (eq. 1)

and `compiled`: torch.compile of the planning step, and whether bf16 is native on a device.
"""

from vmpc_predictors.compiled import COMPILE_MIN_BATCH, CPU_NATIVE_BF16, fast_bf16
from vmpc_predictors.config import ADDED_FIELDS, PRESETS, Config
from vmpc_predictors.heads import (
    CDNA,
    DNA,
    SNA,
    CDNAConfig,
    SNAGeneral,
    SNAGeneralConfig,
    SNATransformed,
    transformed,
)
from vmpc_predictors.kernels import (
    FullFrames,
    PhaseFrames,
    apply_image_kernels,
    apply_pixel_kernels,
    composite,
    renormalise_,
)
from vmpc_predictors.predictor import AdvectionPredictor, Heads, Rollout, StepOutputs, init_identity
from vmpc_predictors.trunk import ConvLSTMCell, PointwiseConv, Trunk, TrunkOutput, broadcast_batch, full_batch

__all__ = [
    "ADDED_FIELDS", "CDNA", "COMPILE_MIN_BATCH", "CPU_NATIVE_BF16", "DNA", "PRESETS", "SNA", "AdvectionPredictor",
    "CDNAConfig", "Config", "ConvLSTMCell", "FullFrames", "Heads", "PhaseFrames", "PointwiseConv", "Rollout",
    "SNAGeneral", "SNAGeneralConfig", "SNATransformed", "StepOutputs", "Trunk", "TrunkOutput",
    "apply_image_kernels", "apply_pixel_kernels", "broadcast_batch", "composite", "fast_bf16", "full_batch",
    "init_identity", "renormalise_", "transformed",
]
