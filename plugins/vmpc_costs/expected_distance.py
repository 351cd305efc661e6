"""Paper eq. 3: sum over the horizon of E_{d ~ P_t}||d - g||_2, the Hadamard product of each predicted
pixel map with a Euclidean distance-to-goal grid (px), weighted per designated pixel (equal by default).
A designated pixel that must stay put has its own start as goal; nothing else is special about it."""

from __future__ import annotations

from torch import Tensor

from vmpc.planning.pixel_maps import distance_maps
from vmpc_costs.goal_grid import GoalKernelCost


class ExpectedDistance(GoalKernelCost):
    name = "expected-distance"

    class Config(GoalKernelCost.Config):
        pass

    def goal_kernel(self, goals: Tensor, height: int, width: int) -> Tensor:  # (P, H, W) distance in px
        return distance_maps(goals, (height, width))  # goals (P, 2) float64
