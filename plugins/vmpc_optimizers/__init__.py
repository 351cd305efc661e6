"""Built-in vmpc optimizers: the cross-entropy method (the paper's), iCEM and MPPI as swappable alternatives."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("optimizer", "cem", "vmpc_optimizers.sampling:CEM",
                      "cross-entropy method: refit a full-covariance Gaussian to the elites"),
        ComponentSpec("optimizer", "icem", "vmpc_optimizers.icem:ICEM",
                      "iCEM: coloured noise, a shrinking population, kept and shifted elites"),
        ComponentSpec("optimizer", "mppi", "vmpc_optimizers.sampling:MPPI",
                      "MPPI: exponentially cost-weighted mean (and optionally covariance) update"),
    ]
