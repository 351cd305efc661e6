"""Paper eq. 3: sum over the horizon of E_{d ~ P_t}||d - g||_2, the Hadamard product of each predicted
pixel map with a Euclidean distance-to-goal grid (px), weighted per designated pixel (equal by default).
A designated pixel that must stay put has its own start as goal; nothing else is special about it."""

from __future__ import annotations

from torch import Tensor

from vmpc_costs.goal_grid import GoalKernelCost, pixel_grid


class ExpectedDistance(GoalKernelCost):
    name = "expected-distance"

    class Config(GoalKernelCost.Config):
        pass

    def goal_kernel(self, goals: Tensor, height: int, width: int) -> Tensor:  # (P, H, W) distance in px
        rows, cols = pixel_grid(height, width)
        d_row = rows[None] - goals[:, 0, None, None]  # (P, H, 1)
        d_col = cols[None] - goals[:, 1, None, None]  # (P, 1, W)
        return (d_row**2 + d_col**2).sqrt()
