"""Built-in vmpc action samplers: Gaussian over (dx, dy) per step, optionally with a rounded lift dimension."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("sampler", "continuous", "vmpc_samplers.gaussian:Continuous",
                      "Gaussian (dx, dy) per step in metres, clipped; lift always 0"),
        ComponentSpec("sampler", "hybrid-lift", "vmpc_samplers.gaussian:HybridLift",
                      "Gaussian (dx, dy, lift) per step; lift rounded to an integer in 0..lift_values-1"),
    ]
