"""Built-in vmpc costs: the prior work's negative log-probability and the paper's expected distance (eq. 3)."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("cost", "expected-distance", "vmpc_costs.expected_distance:ExpectedDistance",
                      "paper eq. 3: expected Euclidean distance (px) of each designated pixel to its goal"),
        ComponentSpec("cost", "neg-log-prob", "vmpc_costs.neg_log_prob:NegLogProb",
                      "prior work: -log probability that each designated pixel is at its goal"),
    ]
