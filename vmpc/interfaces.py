"""The component interfaces every plugin implements (see docs/interfaces.md).

Tensor conventions: batch first; images float32 in [0, 1] as (B, T, 3, H, W) with row 0 at the top;
pixel coordinates (row, col); pixel distributions (B, T, P, H, W), each (H, W) map summing to 1.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar, NamedTuple

import numpy as np

from vmpc.config import KINDS, ComponentConfig, path_field  # noqa: F401  (re-exported: the public names)

try:  # torch is a hard dependency, but keep `vmpc list` importable while it is being installed
    import torch
    from torch import Tensor, nn
except ImportError:  # pragma: no cover
    torch = None
    Tensor = "Tensor"  # type: ignore[misc,assignment]
    nn = None


class Prediction(NamedTuple):
    images: Tensor | None  # (B, T, 3, H, W) predicted frames t+1..t+T (None if asked for with_images=False)
    pixel_dists: Tensor  # (B, T, P, H, W) propagated designated-pixel distributions


_Module = nn.Module if nn is not None else object


class VideoPredictor(_Module):  # kind "predictor"
    """Action-conditioned video predictor that also moves designated-pixel distributions."""

    name: ClassVar[str] = ""
    Config: ClassVar[type[ComponentConfig]] = ComponentConfig
    context_frames: int = 2
    # Optional: what the core checks env, data and sampler against where a predictor says it (on the
    # predictor or on its config; None: not checked): square image size, action and state dimensions.
    image_size: int | None = None
    action_dim: int | None = None
    state_dim: int | None = None
    # Optional: True if forward() also takes images/states/pixel_dists of batch 1 against B action sequences
    # (the planner then passes the shared context once instead of B copies).
    batch_one_context: ClassVar[bool] = False
    # Optional: True if forward() takes `with_images=False` and then returns Prediction(None, pixel_dists):
    # costs read only the pixel maps, so the planner's candidate roll-outs need not store predicted frames.
    can_skip_images: ClassVar[bool] = False
    # Optional: True for a privileged predictor that reads the simulator itself (a ground-truth oracle). The
    # MPC loop then calls attach(env, task) after every reset, before the first forward(); such a predictor
    # needs an env with `can_save_state`.
    needs_env: ClassVar[bool] = False
    # Set by loading a checkpoint (vmpc.weights.build): its metadata, e.g. `training.env`, the env section its
    # data was collected in, which `vmpc run` and `vmpc probe` read. None: not loaded from a checkpoint.
    checkpoint_metadata: dict | None = None

    def attach(self, env, task) -> None:
        """Give a `needs_env` predictor the env (just reset to `task`'s scene) its forward() reads from."""

    def check_planning_env(self, env) -> None:
        """Raise ConfigError (naming the recipe key) where this predictor cannot plan in `env`; the planner's
        validation calls it before anything runs (a setting the env does not support, say)."""

    def forward(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                sampling_prob=0.0) -> Prediction:
        # images (B, C0, 3, H, W) context; states (B, C0, S); actions (B, C0+T-1, A);
        # pixel_dists (B, P, H, W) at the last context frame; ground_truth (B, C0+T-1, 3, H, W) for
        # scheduled sampling with probability `sampling_prob` of feeding the true frame.
        raise NotImplementedError

    def forward_with_states(self, images, states, actions, pixel_dists=None, *, ground_truth=None,
                            ground_truth_states=None, sampling_prob=0.0):
        """What `vmpc train` calls: forward() whose result may also carry `.states` (B, T, S), the predicted
        end-effector states, trained against the true ones with weight `train.state_loss_weight`
        (ground_truth_states (B, C0+T-1, S) feed scheduled sampling like ground_truth). This default predicts
        no states, so only the image and pixel losses train."""
        return self.forward(images, states, actions, pixel_dists, ground_truth=ground_truth,
                            sampling_prob=sampling_prob)


class PlanningCost:  # kind "cost"
    name: ClassVar[str] = ""
    Config: ClassVar[type[ComponentConfig]] = ComponentConfig

    # Optional: a cost that reads the plan itself as well as its predicted maps. The MPC loop calls
    # `attach(env, task)` after each reset, and every call gets the keywords actions (B, T, A), the executed
    # candidates, and state (S,), the end-effector state they start from (`plan_cost` below).
    reads_plan: ClassVar[bool] = False

    def attach(self, env, task) -> None:
        """Give a `reads_plan` cost the env (just reset to `task`'s scene), e.g. to read its camera."""

    def __call__(self, pixel_dists, goals, weights=None) -> Tensor:  # (B,)
        # pixel_dists (B, T, P, H, W); goals (P, 2) float (row, col); weights (P,), default ones.
        raise NotImplementedError


def plan_cost(cost: PlanningCost, pixel_dists, goals, actions, state) -> Tensor:  # (B,)
    """The cost of B candidate plans: the plan's actions (B, T, A) and start state (S,) go only to a cost
    that reads them (`reads_plan`)."""
    if cost.reads_plan:
        return cost(pixel_dists, goals, actions=actions, state=state)
    return cost(pixel_dists, goals)


class ActionSampler:  # kind "sampler"
    name: ClassVar[str] = ""
    Config: ClassVar[type[ComponentConfig]] = ComponentConfig
    dim: int = 0  # real-valued dimensions per distinct step
    # Optional (on the sampler or on its config; None: not checked): how many lift values its actions use,
    # which must not exceed the env's.
    lift_values: int | None = None

    def initial(self, horizon) -> tuple[Tensor, Tensor]:  # mean (T*dim,), cov (T*dim, T*dim)
        raise NotImplementedError

    def sample(self, mean, cov, n, generator) -> Tensor:  # (n, T, dim) real-valued
        raise NotImplementedError

    def to_actions(self, raw) -> Tensor:  # (n, T, A) executable (rounded, clipped)
        raise NotImplementedError

    def shift(self, raw, executed: int, horizon: int) -> tuple[Tensor, int]:  # (T*dim,) -> (T*dim,), int
        """Optional: a raw vector as seen `executed` actions later, its head dropped and its tail filled
        from the initial mean, so that a warm-starting optimizer can carry a plan to the next replanning;
        and how many of the executed actions belong to its new first step (a step that lasts several
        actions is dropped only once all of them ran)."""
        raise NotImplementedError


Objective = Callable[["Tensor"], "Tensor"]  # (n, T, A) actions -> (n,) costs


class Optimizer:  # kind "optimizer"
    name: ClassVar[str] = ""
    Config: ClassVar[type[ComponentConfig]] = ComponentConfig
    # Optional (on the optimizer or on its config; None: not checked): the candidates one planning step
    # predicts at most, which the pre-run check holds against the memory their frames would take.
    samples: int | None = None

    def optimize(self, objective: Objective, sampler: ActionSampler, horizon: int,
                 generator) -> Tensor:  # best action sequence (T, A)
        raise NotImplementedError

    # Optional: the MPC loop tells the optimizer when an episode starts and how much of its last plan was
    # executed, so that one which warm-starts can carry that plan over to the next replanning.
    def reset(self) -> None:
        """A new episode starts: forget whatever was carried over."""

    def advance(self, executed: int) -> None:
        """The first `executed` actions of the last returned plan were executed."""


class Observation(NamedTuple):  # numpy
    image: np.ndarray  # (H, W, 3) uint8, row 0 = top of the picture
    state: np.ndarray  # (S,) end-effector position
    objects: dict  # object name -> (3,) world position


def stationary_pixels(designated, goals) -> np.ndarray:
    """(P, 2), (P, 2) -> (P,) bool: the designated pixels whose goal is their start (they must stay put)."""
    return np.all(np.asarray(designated) == np.asarray(goals), axis=-1)


class Task(NamedTuple):  # one benchmark configuration
    name: str
    seed: int  # the seed fixes the scene layout
    designated: np.ndarray  # (P, 2) start pixels (row, col)
    goals: np.ndarray  # (P, 2) goal pixels; a stationary pixel's goal is its start
    objects: list  # the object each designated pixel sits on (for true final positions)
    # an episode succeeds when the pixels that must move end (on average) at most this far from their goals
    # and each pixel that must stay put moved at most this far; None: vmpc.planning.episode's default for the image size
    success_px: float | None = None

    @property
    def stationary(self) -> np.ndarray:  # (P,) bool
        return stationary_pixels(self.designated, self.goals)


class ScriptedEpisode(NamedTuple):  # numpy; one episode of a probe script (Env.probe_episode)
    seed: int
    obj: str  # the designated object
    frames: np.ndarray  # (T+1, H, W, 3) uint8
    states: np.ndarray  # (T+1, S)
    actions: np.ndarray  # (T, A)
    pixels: np.ndarray  # (T+1, 2) the projection (row, col) of the object's top centre
    visible: np.ndarray  # (T+1,) bool: that pixel shows the object
    positions: np.ndarray  # (T+1, 3) the object's true world position


class Env:  # kind "env"; wraps robosuite
    name: ClassVar[str] = ""
    Config: ClassVar[type[ComponentConfig]] = ComponentConfig

    # Optional: what the core checks the other components against where an env says it (on the env or on
    # its config; None: not checked): the rendered image size, the action dimensions, the lift values.
    image_size: int | None = None
    action_dim: int | None = None
    lift_values: int | None = None

    # Optional, for `vmpc collect`: why the episode so far is unusable (an object left the table, the
    # simulation went unstable), or None; such an episode is dropped and counted.
    def unstable(self) -> str | None:
        return None

    # Optional, for `vmpc collect`: what beyond the Config shapes the data (e.g. the object catalogue),
    # recorded in the dataset manifest as `env_details`. An env that has it must construct without simulating.
    def config_fingerprint(self) -> dict:
        raise NotImplementedError

    def reset(self, seed=None, task=None) -> Observation:
        raise NotImplementedError

    def step(self, action) -> Observation:  # action (A,): dx, dy in metres, lift steps (integer)
        raise NotImplementedError

    def project(self, world_xyz) -> np.ndarray:  # (2,) (row, col) in image pixels
        raise NotImplementedError

    def tasks(self, suite) -> list[Task]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def feasible_actions(self, actions, state):  # (n, T, A) -> (n, T, A), same type (tensor or array)
        """Optional: `actions` as the env would really execute them from `state` (the observation's state
        where the sequences start), e.g. with the clipping step() applies silently. The planner scores and
        executes the projected sequences, so a predictor is never asked about actions the env would not
        perform. The default executes every action as given."""
        return actions

    # Optional capability: the random policy `vmpc collect` records training episodes with. Its options
    # (a recipe's `collect.policy`) are validated by `random_policy_config`; `random_policy(config, seed)`
    # returns one episode's policy, a callable Observation -> (A,) action drawing from its own seeded stream.
    random_policy_config: ClassVar[type[ComponentConfig] | None] = None

    def random_policy(self, config, seed: int):
        raise NotImplementedError

    # Optional capability: the scripted episodes of `vmpc probe`, on held-out seeds. `script` is "push" (the
    # arm pushes straight through the scene's first object: follow), "away" (it moves away and never touches
    # it: stays-put) or "occlusion" (lifted, it passes over it); None where the seed's layout has no room.
    def probe_episode(self, script: str, seed: int, steps: int, context_frames: int) -> ScriptedEpisode | None:
        raise NotImplementedError

    @staticmethod
    def probe_params(params: dict, object_set: str | None = None, single: bool = False) -> dict:
        """Optional: the env params a probe runs in, from those a checkpoint was trained in, with only the scene
        changed (`object_set`: draw scenes from that set; `single`: one object per scene). This default keeps
        the training env as it was."""
        return dict(params)

    # Optional capability, for `mpc.policy: expert`: a scripted pusher that reads the true state.
    def expert_action(self, task) -> np.ndarray:
        """The (A,) action the env's own pusher takes towards `task`'s goals from the current state."""
        raise NotImplementedError

    # Optional capabilities that need no simulation: what `vmpc validate` checks a task against.
    def suites(self) -> dict:
        """Task suite name -> number of tasks (what tasks(suite) would build)."""
        raise NotImplementedError

    def object_names(self) -> list:
        """The objects a scene (and an explicit task's `objects`) may name."""
        raise NotImplementedError

    # Optional capability: where the scene's objects are in the current frame. `vmpc scene` shows them, `vmpc
    # run` refuses a designated pixel that is not on its object, and `vmpc collect` records object_pixels()
    # as training labels for the pixel-tracking loss. An env without them raises NotImplementedError.
    def object_pixels(self) -> dict:
        """Object name -> (3,) float (row, col, visible): the pixel a task would designate on the object
        (for a table-top object, its top centre projected) and 1.0 if the object shows there, else 0.0."""
        raise NotImplementedError

    def object_mask(self) -> dict:
        """Object name -> (H, W) bool: where the object is visible in the current frame."""
        raise NotImplementedError

    # Optional capability: where a goal can be. `vmpc validate` and `vmpc run` refuse a goal outside it, and
    # `vmpc scene` outlines it on its picture.
    def workspace_pixels(self, name: str) -> np.ndarray:
        """(K, 2) float (row, col), a convex polygon's corners in order: the region of the current camera image
        where object `name`'s designated pixel (its top centre) can be pushed to, e.g. the image of the table
        area the arm reaches. Fractional pixels as project() gives them."""
        raise NotImplementedError

    # Optional capability: what a seed's scene holds without a task. `reset(seed, task)` places the task's
    # objects instead (in their order), so a task naming other objects, or only some of them, gets another
    # layout; the designated-pixel check says so when it finds a pixel off its object.
    def scene_objects(self, seed: int) -> list:
        """The objects `reset(seed)` places, in the order that sets their layout."""
        raise NotImplementedError

    # Optional capability: `vmpc collect` with `collect.planner` plans towards these goals to record data.
    # `practice_kinds` names the kinds of task it draws (the first is the default); `collect.practice` picks one.
    practice_kinds: ClassVar[tuple[str, ...]] = ()

    def practice_task(self, seed: int, kind: str | None = None) -> Task:
        """A task of `kind` (one of `practice_kinds`; None: the first) drawn deterministically from `seed`, apart
        from the benchmark suites' (it may reset the env)."""
        raise NotImplementedError

    # Optional capability: the whole simulator state can be saved and restored. Privileged predictors
    # (`sim-oracle`) and the MPC loop's exploitation gap (a chosen plan rolled out in the real simulator)
    # need it.
    can_save_state: ClassVar[bool] = False

    def save_state(self):
        """A picklable snapshot of everything step() depends on (physics, controller, the env's own
        counters, the scene), to restore in this env or in another built from the same config."""
        raise NotImplementedError

    def restore_state(self, state) -> None:
        raise NotImplementedError

    def rollout(self, actions) -> dict:  # actions (T, A) -> object name -> (T+1, 3) world positions
        """Where every scene object is now (row 0) and after each action of `actions`, executed from the
        current state like step() but rendering nothing; the env is left exactly as it was (restore_state).
        Needs `can_save_state`."""
        raise NotImplementedError

    def rollouts(self, actions) -> dict:  # actions (B, T, A) -> object name -> (B, T+1, 3) world positions
        """rollout() of each of B sequences, all from the current state; the env is left as it was. An env
        that simulates many candidates together (what `sim-oracle` asks for) overrides it."""
        results = [self.rollout(plan) for plan in actions]
        return {name: np.stack([result[name] for result in results]) for name in results[0]}


# --- how the core reads what is optional -----------------------------------------------------------------
# Flags, declared values and no-op methods have their default above, so the core reads and calls them like
# any attribute (`predictor.needs_env`, `optimizer.reset()`). An optional method whose default raises
# NotImplementedError is called through `capability`, or asked about first with `offers`. A value that may be
# given on the component or on its config (image_size, action_dim, ...) is read with `attr_of`.


def offers(component, method: str) -> bool:
    """Whether a component (or component class) implements the optional interface method `method` itself,
    rather than lacking it or inheriting the interface's default: for a capability that must be known before
    it is called (building the env to call it, or refusing a probe before any episode runs)."""
    cls = component if isinstance(component, type) else type(component)
    owner = next((c for c in cls.__mro__ if method in vars(c)), None)
    return owner is not None and owner.__module__ != __name__


def capability(component, method: str, *args):
    """component.<method>(*args) for an optional capability, None when the component does not offer it
    (the interface's default raises NotImplementedError; a component not derived from the interface may
    lack the method)."""
    call = getattr(component, method, None)
    if call is None:
        return None
    try:
        return call(*args)
    except NotImplementedError:
        return None


def attr_of(component, name):
    """A value a component declares on itself or on its config (`image_size`, `action_dim`, ...), or None
    when neither says."""
    value = getattr(component, name, None)
    if value is None:
        value = getattr(getattr(component, "config", None), name, None)
    return value


def images_option(predictor, with_images: bool) -> dict:
    """forward()'s keyword for a roll-out whose frames are not needed: {"with_images": False} for a predictor
    that can skip them (`can_skip_images`), else {} (it returns its frames regardless)."""
    return {} if with_images or not predictor.can_skip_images else {"with_images": False}
