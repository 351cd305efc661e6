"""Built-in vmpc optimizers: the cross-entropy method (the paper's) and MPPI as a swappable alternative."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("optimizer", "cem", "vmpc_optimizers.sampling:CEM",
                      "cross-entropy method: refit a full-covariance Gaussian to the elites"),
        ComponentSpec("optimizer", "mppi", "vmpc_optimizers.sampling:MPPI",
                      "MPPI: exponentially cost-weighted mean (and optionally covariance) update"),
    ]
