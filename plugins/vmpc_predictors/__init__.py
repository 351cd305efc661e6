"""Built-in vmpc predictors: one conv-LSTM trunk (vmpc_predictors.trunk), five heads (vmpc_predictors.heads)."""

from vmpc.hookspecs import ComponentSpec, hookimpl

_HEADS = "vmpc_predictors.heads"


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("predictor", "dna", f"{_HEADS}:DNA",
                      "dynamic neural advection: per-pixel kernels + previous frame (Finn 2016)"),
        ComponentSpec("predictor", "cdna", f"{_HEADS}:CDNA",
                      "convolutional DNA: N whole-image kernels (Finn 2016)"),
        ComponentSpec("predictor", "sna", f"{_HEADS}:SNA",
                      "skip-connection neural advection, paper eq. 2: DNA + skip from the context frame"),
        ComponentSpec("predictor", "sna-transformed", f"{_HEADS}:SNATransformed",
                      "SNA with the context frame moved by its own predicted kernel"),
        ComponentSpec("predictor", "sna-general", f"{_HEADS}:SNAGeneral",
                      "general SNA, paper eq. 1: masks over every past frame in a window"),
        ComponentSpec("predictor", "ensemble", "vmpc_predictors.ensemble:Ensemble",
                      "several trained checkpoints as one: the mean of their pixel maps and frames"),
    ]
