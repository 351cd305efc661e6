"""The object catalogue: a "seen" set for training data, an "unseen" set kept out of it, and a "varied" set
that only widens training data (more sizes and proportions of the seen set's boxes and cylinders).

Pure data (no robosuite import) so that config validation can check names cheaply. Sizes are MuJoCo
half-sizes in metres; colours avoid the Sawyer's red and black and the white table.
"""

from __future__ import annotations

from typing import NamedTuple


class ObjectSpec(NamedTuple):
    name: str
    shape: str  # box | cylinder | ball | capsule (robosuite's primitive objects)
    size_m: tuple  # box: (hx, hy, hz); cylinder/capsule: (radius, half_length); ball: (radius,)
    rgba: tuple
    density: float = 400.0  # kg/m^3: light enough for a pushing gripper, heavy enough not to skid away

    @property
    def half_height_m(self) -> float:
        if self.shape == "box":
            return self.size_m[2]
        if self.shape == "capsule":
            return self.size_m[1] + self.size_m[0]
        if self.shape == "ball":
            return self.size_m[0]
        return self.size_m[1]

    @property
    def footprint_radius_m(self) -> float:
        """Radius of a circle around the object's footprint: what placement keeps apart."""
        if self.shape == "box":
            return (self.size_m[0] ** 2 + self.size_m[1] ** 2) ** 0.5
        return self.size_m[0]


SEEN = (
    ObjectSpec("cube", "box", (0.03, 0.03, 0.03), (0.10, 0.30, 0.95, 1)),
    ObjectSpec("block", "box", (0.045, 0.025, 0.028), (0.10, 0.75, 0.20, 1)),
    ObjectSpec("cylinder", "cylinder", (0.03, 0.03), (0.95, 0.85, 0.10, 1)),
    ObjectSpec("small-cube", "box", (0.024, 0.024, 0.024), (0.10, 0.85, 0.90, 1)),
)

UNSEEN = (
    ObjectSpec("ball", "ball", (0.032,), (0.60, 0.20, 0.85, 1), density=250.0),
    ObjectSpec("capsule", "capsule", (0.026, 0.012), (1.00, 0.45, 0.80, 1)),
    ObjectSpec("disk", "cylinder", (0.042, 0.016), (0.60, 0.95, 0.20, 1)),
    ObjectSpec("long-box", "box", (0.055, 0.02, 0.022), (0.95, 0.60, 0.10, 1)),
)

# Training-only: the seen set's two shapes (box, cylinder) in other sizes, proportions and colours. No ball, no
# capsule, no flat disk, no box longer than twice its width: the unseen objects stay unlike anything trained on.
# The simulator holds these only in envs that draw from them (`model_objects`), so the scenes of every other
# env, and their physics, are the same with or without this set.
VARIED = (
    ObjectSpec("big-cube", "box", (0.037, 0.037, 0.026), (0.15, 0.20, 0.55, 1)),
    ObjectSpec("flat-box", "box", (0.035, 0.028, 0.015), (0.50, 0.33, 0.18, 1)),
    ObjectSpec("short-block", "box", (0.040, 0.030, 0.020), (0.00, 0.55, 0.50, 1)),
    ObjectSpec("slim-cylinder", "cylinder", (0.021, 0.030), (0.45, 0.55, 0.75, 1)),
    ObjectSpec("wide-cylinder", "cylinder", (0.036, 0.022), (0.55, 0.55, 0.10, 1)),
    ObjectSpec("small-cylinder", "cylinder", (0.020, 0.020), (0.20, 0.80, 0.55, 1)),
)

OBJECT_SETS = {"seen": SEEN, "unseen": UNSEEN, "varied": VARIED}
CATALOGUE = {spec.name: spec for spec in SEEN + UNSEEN + VARIED}


def model_objects(object_set: str, objects=None) -> tuple:
    """The ObjectSpecs the simulator of an env holds: the seen and unseen sets, and the varied set only where
    the env draws from it (`object_set: varied`) or names one of its objects."""
    varied = {spec.name for spec in VARIED}
    if object_set == "varied" or any(name in varied for name in objects or ()):
        return SEEN + UNSEEN + VARIED
    return SEEN + UNSEEN
