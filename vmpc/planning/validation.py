"""Checks that a run's parts agree, before anything is simulated (and the few that need the first
observation): `validate` for built components, `check_recipe` for `vmpc validate` (configs only, no weights;
the simulator only to reset an explicit task's scene), and the task-name checks against what an env
declares."""

from __future__ import annotations

import numpy as np

from vmpc import registry
from vmpc.errors import CheckpointError, ConfigError, RecipeError, did_you_mean, shown
from vmpc.interfaces import Task, attr_of, capability, offers
from vmpc.planning.config import MpcConfig
from vmpc.planning.task import TaskConfig, check_index, resolve_task
from vmpc.recipe import COMPONENT_SECTIONS


def suite_size(env, suite: str, key: str = "task.suite") -> int | None:
    """How many tasks the env declares for `suite` (suites()), None when it declares none; raises
    ConfigError(key) for a suite it does not have."""
    suites = capability(env, "suites")
    if suites is None:
        return None
    if suite not in suites:
        raise ConfigError(key, f"unknown suite {shown(suite)}{did_you_mean(suite, suites)}")
    return int(suites[suite])


def check_task_names(config: TaskConfig, env) -> None:
    """The task's suite, index and object names against what the env declares (suites(), object_names()),
    without building the suite or simulating; an env that declares nothing is not checked."""
    if config.suite is not None:
        count = suite_size(env, config.suite)
        if count is not None:
            check_index(config.suite, config.index or 0, count)
    elif config.objects:
        names = capability(env, "object_names")
        unknown = [o for o in config.objects if names is not None and o not in names]
        if unknown:
            raise ConfigError("task.objects", f"unknown object '{unknown[0]}'{did_you_mean(unknown[0], names)}")


def check_designated(env, task: Task) -> None:
    """Raise ConfigError('task.designated') if a designated pixel does not show its object in the env's
    current frame (just reset to the task). Envs without object masks are not checked."""
    masks = capability(env, "object_mask")
    if masks is None:
        return
    for p, (pixel, name) in enumerate(zip(np.asarray(task.designated), task.objects, strict=True)):
        mask = masks.get(name)
        if mask is None:
            continue
        row, col = (int(round(float(v))) for v in pixel)
        inside = 0 <= row < mask.shape[0] and 0 <= col < mask.shape[1]
        if inside and mask[row, col]:
            continue
        where = ""
        pixels = capability(env, "object_pixels") or {}  # read only for the message: one ray cast per object
        if name in pixels:
            r, c, visible = (float(v) for v in pixels[name])
            where = (f"; its top centre is at ({r:.0f}, {c:.0f})" if visible else
                     "; it is hidden in this image")
        raise ConfigError("task.designated", f"pixel {p} ({row}, {col}) is not on '{name}' in the first image"
                                             f"{where}{layout_note(env, task)}")


def layout_note(env, task: Task) -> str:
    """Where to see a task's own scene: `reset(seed, task)` lays out the task's objects, in their order, which
    may be another layout than the seed's own scene when the objects differ from it."""
    objects = list(dict.fromkeys(task.objects))
    own = capability(env, "scene_objects", task.seed)
    differs = "" if own is None or list(own) == objects else (
        f": seed {task.seed} alone holds {', '.join(own)}, but a task's objects ({', '.join(objects)}), in their "
        f"order, set the layout")
    return f" (see it with `{scene_command(task)}`{differs})"


def scene_command(task: Task) -> str:
    """The `vmpc scene` command that shows a task's own scene (its seed, laid out with its objects)."""
    return f"vmpc scene RECIPE --seed {task.seed} --objects {','.join(dict.fromkeys(task.objects))}"


def outside_workspace(polygon, pixel) -> bool:
    """Whether `pixel` (row, col) is more than half a pixel outside `polygon` (K, 2) (a task's pixels are
    whole pixels, the polygon's corners are not)."""
    import cv2

    contour = np.asarray(polygon, dtype=np.float32)[:, ::-1].reshape(-1, 1, 2)  # (K, 1, 2) as (x, y)
    return cv2.pointPolygonTest(contour, (float(pixel[1]), float(pixel[0])), True) < -0.75


def check_goals(env, task: Task) -> None:
    """Raise ConfigError('task.goals') for a goal of a pixel that must move outside the image region where the
    env can push its object to (workspace_pixels, in the env's current scene). Envs without it are not
    checked."""
    for p, (start, goal, name) in enumerate(zip(np.asarray(task.designated), np.asarray(task.goals),
                                                task.objects, strict=True)):
        if np.all(start == goal):
            continue
        polygon = capability(env, "workspace_pixels", name)
        if polygon is None:
            return
        if outside_workspace(polygon, goal):
            (r0, c0), (r1, c1) = np.asarray(polygon).min(0), np.asarray(polygon).max(0)
            raise ConfigError("task.goals", f"goal {p} ({goal[0]:.0f}, {goal[1]:.0f}) is where the arm cannot push "
                                            f"'{name}' to: the table area it can reach spans rows {r0:.0f}-{r1:.0f}, "
                                            f"columns {c0:.0f}-{c1:.0f} of the image (`{scene_command(task)}` "
                                            f"outlines it)")


def check_scene(env, task: Task) -> None:
    """`vmpc validate` of an explicit task: reset the env to its scene (nothing is stepped) and make the checks
    of the first observation that need no predictor: its objects, designated pixels and goals."""
    obs = env.reset(seed=task.seed, task=task)
    check_observation(obs, task, None, env=env)


# --- validation ---------------------------------------------------------------------------------------


def sampler_action_dim(sampler, horizon: int) -> int:
    """A of the sampler's executable actions, from one throw-away sample (its own generator)."""
    import torch

    try:
        mean, cov = sampler.initial(horizon)
    except ConfigError as exc:  # e.g. a repeat that does not divide the horizon
        raise ConfigError(f"sampler.{exc.key}" if exc.key else "sampler", exc.message) from None
    raw = sampler.sample(mean, cov, 1, torch.Generator().manual_seed(0))  # (1, T, dim)
    actions = sampler.to_actions(raw)  # (1, T, A)
    if actions.shape[1] != horizon:
        raise ConfigError("sampler", f"makes {actions.shape[1]}-step plans for a horizon of {horizon}")
    return int(actions.shape[-1])


PLAN_MEMORY_BYTES = 64 * 2**30  # what one planning step may ask for: far above the paper's (200 MB), below a crash


def check_plan_memory(samples, horizon: int, size: int) -> None:
    """Refuse samples x horizon x image size whose predicted frames alone (float32 images and one pixel map,
    4 channels) would not fit PLAN_MEMORY_BYTES, before a planning step allocates them."""
    if samples is None:
        return
    need = int(samples) * horizon * size * size * 4 * 4
    if need > PLAN_MEMORY_BYTES:
        raise ConfigError("optimizer.samples", f"{samples} samples x mpc.horizon {horizon} x {size}x{size} images "
                                               f"need {need / 2**30:.0f} GiB per planning step (at most "
                                               f"{PLAN_MEMORY_BYTES // 2**30} GiB): lower samples or the horizon")


def validate(env, task: Task | None, mpc: MpcConfig, predictor=None, sampler=None, cost=None,
             optimizer=None) -> None:
    """Check that the components and the task agree, before any simulation. Raises ConfigError (one line).
    task None: the component checks only (`vmpc validate` of a suite task, which needs the simulator)."""
    if task is not None:
        designated, goals = np.asarray(task.designated), np.asarray(task.goals)
        if designated.ndim != 2 or designated.shape[-1] != 2 or len(designated) == 0:
            raise ConfigError("task.designated", f"must be a non-empty list of [row, col] (got shape "
                                                 f"{designated.shape})")
        if goals.shape != designated.shape:
            raise ConfigError("task.goals", f"needs one [row, col] per designated pixel (got {len(goals)} "
                                            f"goals for {len(designated)} designated pixels)")
        if len(task.objects) != len(designated):
            raise ConfigError("task.objects", f"needs one object per designated pixel (got "
                                              f"{len(task.objects)} for {len(designated)})")
        if np.all(designated == goals):
            raise ConfigError("task.goals", "every goal equals its start: at least one pixel must move")
    if sampler is None:
        raise ConfigError("sampler", "missing: both policies draw actions from a sampler")
    if mpc.policy == "expert" and env is not None and not offers(env, "expert_action"):
        raise ConfigError("mpc.policy", f"'expert' needs an env with a scripted pusher (expert_action); "
                                        f"env '{attr_of(env, 'name')}' has none")
    if mpc.policy == "plan":
        for section, component in (("predictor", predictor), ("cost", cost), ("optimizer", optimizer)):
            if component is None:
                raise ConfigError(section, "missing: policy 'plan' needs a predictor, a cost and an optimizer")

    env_size = attr_of(env, "image_size")
    model_size = attr_of(predictor, "image_size") if mpc.policy == "plan" else None
    if env_size is not None and model_size is not None and int(env_size) != int(model_size):
        raise ConfigError("env.image_size", f"is {env_size} but the predictor works on {model_size}x{model_size}"
                                            f" images")
    if mpc.policy == "plan":
        from vmpc.checkpoint import check_env  # lazy: torch

        check_env(predictor, env)  # a checkpoint plans only in the world its data was collected in
        check = getattr(predictor, "check_planning_env", None)  # absent on a config-only stand-in
        if env is not None and callable(check):
            check(env)
    size = env_size if env_size is not None else model_size
    if size is not None and task is not None:
        for key, pixels in (("task.designated", designated), ("task.goals", goals)):
            outside = [p.tolist() for p in pixels if not (0 <= p[0] < size and 0 <= p[1] < size)]
            if outside:
                raise ConfigError(key, f"pixel {outside[0]} is outside the {size}x{size} image")

    if mpc.policy == "plan" and size is not None:
        check_plan_memory(attr_of(optimizer, "samples"), mpc.horizon, int(size))
    action_dim = sampler_action_dim(sampler, mpc.horizon)
    for section, component in (("env", env), ("predictor", predictor if mpc.policy == "plan" else None)):
        expected = attr_of(component, "action_dim")
        if expected is not None and int(expected) != action_dim:
            raise ConfigError("sampler", f"emits {action_dim}-dimensional actions but the {section} takes "
                                         f"{expected}")
    env_lifts, sampler_lifts = attr_of(env, "lift_values"), attr_of(sampler, "lift_values")
    if env_lifts is not None and sampler_lifts is not None and int(sampler_lifts) > int(env_lifts):
        raise ConfigError("sampler.lift_values", f"is {sampler_lifts} but the env has only {env_lifts} lift values")
    if mpc.policy == "plan" and env is not None and attr_of(cost, "reads_plan") \
            and not offers(env, "project"):
        raise ConfigError("cost", f"'{attr_of(cost, 'name')}' reads the plan in the camera's image, which needs an "
                                  f"env that projects world points (Env.project); env "
                                  f"'{attr_of(env, 'name') or type(env).__name__}' does not")
    saves_state = bool(attr_of(env, "can_save_state"))
    if env is not None and not saves_state:
        if mpc.policy == "plan" and attr_of(predictor, "needs_env"):
            raise ConfigError("env.type", f"env '{attr_of(env, 'name') or type(env).__name__}' cannot save and "
                                          f"restore its simulator state, which predictor "
                                          f"'{attr_of(predictor, 'name')}' needs (it rolls plans out in the "
                                          f"simulator)")
        if mpc.exploitation_gap:
            raise ConfigError("mpc.exploitation_gap", f"needs an env that can save and restore its simulator "
                                                      f"state ('{attr_of(env, 'name') or type(env).__name__}' "
                                                      f"cannot); leave it unset or false")


def check_devices(recipe) -> None:
    """Refuse a component whose `device` option (e.g. predictor.device=cuda) names a torch device this machine
    lacks, before anything is built on it: ConfigError naming `<section>.device`."""
    import torch

    for section in (s for s in COMPONENT_SECTIONS if s in recipe.data):
        device = getattr(recipe.config(section), "device", None)
        if not isinstance(device, str) or not device.startswith("cuda"):
            continue
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        index = int(device.partition(":")[2] or 0)
        if index >= count:
            have = f"only {count} CUDA device{'s' if count > 1 else ''} (cuda:0..cuda:{count - 1})" if count \
                else "no CUDA device torch can use"
            raise ConfigError(f"{section}.device", f"is {device} but this machine has {have}: use cpu or auto")


class ConfigOnly:
    """A component not built, known by its validated config and its class's capability flags (what
    `validate` reads through `attr_of`)."""

    _FLAGS = ("name", "needs_env", "can_save_state")
    checkpoint_metadata = None  # set where the config names a checkpoint

    def __init__(self, config, cls=None):
        self.config = config
        for flag in self._FLAGS:
            if cls is not None and hasattr(cls, flag):
                setattr(self, flag, getattr(cls, flag))


def check_recipe(recipe) -> None:
    """`vmpc validate` of a run recipe: the cross-component checks of `vmpc run` that need no model weights
    (the env and the predictor are judged by their configs; with a checkpoint, by the architecture it
    stores), and for an explicit task the checks of its reset scene (check_scene: the simulator starts, nothing
    is stepped). Raises RecipeError naming the file and key."""
    from vmpc import weights  # lazy: torch

    mpc: MpcConfig = recipe.config("mpc")
    task_config: TaskConfig = recipe.config("task")
    planning = mpc.policy == "plan"
    try:
        check_devices(recipe)
        task = resolve_task(task_config, None) if task_config.suite is None else None
        # Sections the recipe lacks stay None: `validate` says which one is missing.
        parts = {section: recipe.build(section) if section in recipe.data else None
                 for section in ("sampler", "cost", "optimizer")}
        predictor = None
        if planning and "predictor" in recipe.data:
            config = recipe.config("predictor")
            if getattr(config, "checkpoint", None):  # the file's architecture, refusing a recipe that differs
                try:
                    ckpt = weights.read(config.checkpoint, expect_name=recipe.data["predictor"]["type"])
                    config = weights.resolve_config(type(config), config, ckpt, config.checkpoint)
                except CheckpointError as exc:
                    raise ConfigError("predictor.checkpoint", str(exc)) from None
            predictor = ConfigOnly(config, section_class(recipe, "predictor"))
            if getattr(config, "checkpoint", None):
                predictor.checkpoint_metadata = ckpt.get("metadata")  # the env its data came from
        # an env is built lazily: reading its config and what it declares starts no simulator
        env = recipe.build("env") if "env" in recipe.data else None
        try:
            validate(env, task, mpc, predictor=predictor, **parts)
            if env is not None:
                check_task_names(task_config, env)
                if task is not None:  # the only check that starts the simulator: an explicit task's scene
                    check_scene(env, task)
        finally:
            if env is not None:
                env.close()
    except ConfigError as exc:
        raise prefixed(recipe, exc) from None


def section_class(recipe, section):
    return registry.get_class(section, recipe.data[section]["type"])


def check_observation(obs, task: Task, predictor, key="env", env=None):
    """Checks only a real observation can answer: the task's objects are in the scene; image size and state
    dimension match the predictor (None for the random policy)."""
    absent = [name for name in task.objects if name not in obs.objects]
    if absent:
        raise ConfigError("task.objects", f"'{absent[0]}' is not in the scene (objects: "
                                          f"{', '.join(obs.objects) or 'none'})")
    if env is not None:
        check_designated(env, task)
        check_goals(env, task)
    if predictor is None:
        return
    size = attr_of(predictor, "image_size")
    h, w = obs.image.shape[:2]
    if size is not None and (h, w) != (int(size), int(size)):
        raise ConfigError(key, f"renders {h}x{w} images but the predictor works on {size}x{size}")
    state_dim = attr_of(predictor, "state_dim")
    if state_dim is not None and int(state_dim) != len(obs.state):
        raise ConfigError(key, f"state has {len(obs.state)} dimensions but the predictor takes {state_dim}")


def prefixed(recipe, exc: ConfigError) -> RecipeError:
    return RecipeError(f"{recipe.path}: {exc}")
