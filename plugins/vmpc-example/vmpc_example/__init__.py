"""vmpc-example: a third-party vmpc plugin. Registering is one hook returning lazy "module:Class" targets,
so `vmpc list` never imports torch through this package."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("cost", "smooth-expected-distance", "vmpc_example.smooth:SmoothExpectedDistance",
                      "expected distance + penalties on a jerky predicted pixel path and a spread-out map"),
        ComponentSpec("predictor", "global-kernel", "vmpc_example.global_kernel:GlobalKernel",
                      "one learnt kernel per step moves the whole frame and every pixel map (an example)"),
    ]
