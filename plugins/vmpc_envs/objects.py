"""The object catalogue: a "seen" set for training data and an "unseen" set kept out of it.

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

OBJECT_SETS = {"seen": SEEN, "unseen": UNSEEN}
CATALOGUE = {spec.name: spec for spec in SEEN + UNSEEN}
