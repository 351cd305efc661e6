"""The prior work's cost (Finn & Levine 2017): -log(P_t(g) + eps) summed over the horizon and the designated
pixels (weighted). A fractional goal reads the map by bilinear interpolation of its four neighbours; a goal
outside the image is clamped to the nearest border pixel."""

from __future__ import annotations

import torch
from pydantic import Field
from torch import Tensor

from vmpc_costs.goal_grid import GoalKernelCost


class NegLogProb(GoalKernelCost):
    name = "neg-log-prob"

    class Config(GoalKernelCost.Config):
        eps: float = Field(1e-6, gt=0, description="added to the probability before the log, so zero mass "
                                                   "costs -log(eps) instead of infinity")

    def goal_kernel(self, goals: Tensor, height: int, width: int) -> Tensor:  # (P, H, W) bilinear weights
        kernel = torch.zeros(goals.shape[0], height, width, dtype=torch.float64)
        row = goals[:, 0].clamp(0, height - 1)
        col = goals[:, 1].clamp(0, width - 1)
        row0, col0 = row.floor().long(), col.floor().long()
        frac_row, frac_col = row - row0, col - col0
        row1, col1 = (row0 + 1).clamp(max=height - 1), (col0 + 1).clamp(max=width - 1)
        index = torch.arange(goals.shape[0])
        for r, c, wgt in ((row0, col0, (1 - frac_row) * (1 - frac_col)), (row0, col1, (1 - frac_row) * frac_col),
                          (row1, col0, frac_row * (1 - frac_col)), (row1, col1, frac_row * frac_col)):
            kernel.index_put_((index, r, c), wgt, accumulate=True)  # accumulate: neighbours coincide at borders
        return kernel

    def per_step(self, contracted: Tensor) -> Tensor:  # probability at the goal -> its cost
        return -torch.log(contracted + self.config.eps)
