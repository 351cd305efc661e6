"""Built-in vmpc costs: the prior work's negative log-probability, the paper's expected distance (eq. 3), an
approach term that brings the arm to the object, and a weighted sum of costs."""

from vmpc.hookspecs import ComponentSpec, hookimpl


@hookimpl
def vmpc_components():
    return [
        ComponentSpec("cost", "expected-distance", "vmpc_costs.expected_distance:ExpectedDistance",
                      "paper eq. 3: expected Euclidean distance (px) of each designated pixel to its goal"),
        ComponentSpec("cost", "neg-log-prob", "vmpc_costs.neg_log_prob:NegLogProb",
                      "prior work: -log probability that each designated pixel is at its goal"),
        ComponentSpec("cost", "approach", "vmpc_costs.approach:Approach",
                      "how close the plan takes the end-effector to the pushing point behind each pixel (px)"),
        ComponentSpec("cost", "weighted-sum", "vmpc_costs.weighted_sum:WeightedSum",
                      "a weighted sum of costs, each with its own options"),
    ]
