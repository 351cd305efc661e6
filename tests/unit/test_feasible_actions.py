"""sawyer-push's feasible_actions: the (dx, dy) its step() would really command (no simulator needed)."""

import numpy as np
import torch

from vmpc import registry


def make_env():
    return registry.create("env", "sawyer-push", {})


def path(start_xy, actions):  # (T, 3) -> (T+1, 2) commanded end-effector xy
    return np.concatenate([[start_xy], start_xy + np.cumsum(np.asarray(actions)[:, :2], axis=0)])


def test_projection_keeps_the_whole_path_in_the_workspace_and_steps_within_the_clip():
    env = make_env()
    (x0, x1), (y0, y1) = env.workspace_xy
    rng = np.random.default_rng(0)
    actions = np.concatenate([rng.normal(0, 0.08, (64, 12, 2)), rng.integers(0, 4, (64, 12, 1))], -1)
    for start in ([0.0, 0.0], [x1 - 0.01, y0 + 0.005], [x0, y1]):
        state = np.array([*start, 0.83])
        projected = env.feasible_actions(actions, state)
        assert isinstance(projected, np.ndarray) and projected.shape == actions.shape
        assert np.abs(projected[..., :2]).max() <= env.max_step_m + 1e-12
        np.testing.assert_array_equal(projected[..., 2], actions[..., 2])  # lift passes through
        for seq in projected:
            xy = path(np.array(start), seq)
            assert xy[:, 0].min() >= x0 - 1e-9 and xy[:, 0].max() <= x1 + 1e-9
            assert xy[:, 1].min() >= y0 - 1e-9 and xy[:, 1].max() <= y1 + 1e-9
        # the same recursion step() applies: p_t+1 = clip(p_t + clip(d_t))
        p = np.array(start)
        for t in range(actions.shape[1]):
            target = np.clip(p + np.clip(actions[0, t, :2], -env.max_step_m, env.max_step_m), (x0, y0), (x1, y1))
            np.testing.assert_allclose(projected[0, t, :2], target - p, atol=1e-12)
            p = target
    assert not np.allclose(env.feasible_actions(actions, np.array([x1, y1, 0.8])), actions)  # it did clip


def test_projection_is_the_identity_for_actions_in_range_and_keeps_tensors_tensors():
    env = make_env()
    actions = torch.tensor([[[0.02, -0.03, 0.0], [0.03, 0.0, 2.0], [-0.035, 0.035, 1.0]]], dtype=torch.float32)
    projected = env.feasible_actions(actions, np.array([0.0, 0.0, 0.83]))
    assert isinstance(projected, torch.Tensor) and projected.dtype == torch.float32
    assert torch.equal(projected, actions) and projected is not actions
    # a push from the workspace's +x edge outwards becomes zero, back inwards stays as it was
    edge = np.array([env.workspace_xy[0][1], 0.0, 0.83])
    out = env.feasible_actions(torch.tensor([[[0.03, 0.0, 0.0], [-0.02, 0.01, 0.0]]]), edge)
    torch.testing.assert_close(out, torch.tensor([[[0.0, 0.0, 0.0], [-0.02, 0.01, 0.0]]]))
