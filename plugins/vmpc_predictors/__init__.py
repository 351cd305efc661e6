"""Built-in vmpc predictors: one conv-LSTM trunk (vmpc_predictors.model), five heads."""

from vmpc.hookspecs import ComponentSpec, hookimpl

_MODEL = "vmpc_predictors.model"


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("predictor", "dna", f"{_MODEL}:DNA",
                      "dynamic neural advection: per-pixel kernels + previous frame (Finn 2016)"),
        ComponentSpec("predictor", "cdna", f"{_MODEL}:CDNA",
                      "convolutional DNA: N whole-image kernels (Finn 2016)"),
        ComponentSpec("predictor", "sna", f"{_MODEL}:SNA",
                      "skip-connection neural advection, paper eq. 2: DNA + skip from the context frame"),
        ComponentSpec("predictor", "sna-transformed", f"{_MODEL}:SNATransformed",
                      "SNA with the context frame moved by its own predicted kernel"),
        ComponentSpec("predictor", "sna-general", f"{_MODEL}:SNAGeneral",
                      "general SNA, paper eq. 1: masks over every past frame in a window"),
    ]
