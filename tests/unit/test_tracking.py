"""Appearance tracking of designated pixels (vmpc.tracking) on hand-made frames: a blue square on a plain table."""

import numpy as np
import pytest
import torch

from vmpc.pixel_maps import expected_positions, point_maps
from vmpc.tracking import AppearanceTracker

SIZE = 64
TABLE = (235, 235, 225)


def frame(object_at=None, arm_at=None):
    """(64, 64, 3) uint8: a 6 x 6 blue square with its top-left corner at `object_at`, a red 10 x 10 'arm'."""
    image = np.empty((SIZE, SIZE, 3), np.uint8)
    image[:] = TABLE
    if object_at is not None:
        r, c = object_at
        image[r:r + 6, c:c + 6] = (25, 75, 240)
        image[r + 4:r + 6, c:c + 6] = (15, 45, 150)  # a darker side, so the square is not one colour
    if arm_at is not None:
        r, c = arm_at
        image[r:r + 10, c:c + 10] = (200, 20, 20)
    return image


def maps_at(*pixels):
    return point_maps(torch.tensor(pixels, dtype=torch.float32), (SIZE, SIZE))  # (P, H, W)


def position(maps):
    return expected_positions(maps).numpy()


@pytest.fixture
def tracker():
    t = AppearanceTracker()
    t.start(frame(object_at=(20, 20)), [[22.0, 22.0]])  # on the blue face of the square
    return t


def test_an_object_the_model_moved_but_that_stayed_is_found_where_it_is(tracker):
    # the model predicts a push of 8 px that did not happen: P_0 goes back onto the object
    out, matched = tracker.correct(frame(object_at=(20, 20)), maps_at([22.0, 30.0]), maps_at([22.0, 22.0]))
    assert matched.tolist() == [True]
    np.testing.assert_allclose(position(out), [[22.0, 22.0]], atol=0.5)
    assert out.sum().item() == pytest.approx(1.0, abs=1e-5)


def test_an_object_that_moved_as_predicted_keeps_the_predicted_pixel(tracker):
    out, matched = tracker.correct(frame(object_at=(20, 25)), maps_at([22.0, 27.0]), maps_at([22.0, 22.0]))
    assert matched.tolist() == [True]
    np.testing.assert_allclose(position(out), [[22.0, 27.0]], atol=1.0)


def test_an_object_pushed_where_the_model_did_not_expect_is_found(tracker):
    # the object moved 5 px; the model believed it stayed put
    out, matched = tracker.correct(frame(object_at=(20, 25)), maps_at([22.0, 22.0]), maps_at([22.0, 22.0]))
    assert matched.tolist() == [True]
    np.testing.assert_allclose(position(out), [[22.0, 27.0]], atol=1.5)


def test_an_object_the_arm_covers_keeps_the_models_map(tracker):
    predicted = maps_at([22.0, 26.0])
    out, matched = tracker.correct(frame(object_at=(20, 20), arm_at=(17, 17)), predicted, maps_at([22.0, 22.0]))
    assert matched.tolist() == [False]
    torch.testing.assert_close(out, predicted)


def test_the_arm_is_not_mistaken_for_the_object():
    t = AppearanceTracker()
    t.start(frame(object_at=(20, 20)), [[22.0, 22.0]])
    # the object is gone from view (covered) and the arm sits where the model says the object is
    out, matched = t.correct(frame(arm_at=(17, 17)), maps_at([22.0, 22.0]), maps_at([22.0, 22.0]))
    assert matched.tolist() == [False]


def test_several_pixels_are_tracked_independently():
    t = AppearanceTracker()
    start = frame(object_at=(20, 20))
    start[40:46, 40:46] = (240, 220, 20)  # a yellow square too
    t.start(start, [[22.0, 22.0], [42.0, 42.0]])
    now = frame(object_at=(20, 24))
    now[40:46, 40:46] = (240, 220, 20)
    out, matched = t.correct(now, maps_at([22.0, 22.0], [42.0, 48.0]), maps_at([22.0, 22.0], [42.0, 42.0]))
    assert matched.tolist() == [True, True]
    np.testing.assert_allclose(position(out), [[22.0, 26.0], [42.0, 42.0]], atol=1.5)


def test_the_template_matches_exactly_only_where_it_was_taken(tracker):
    mismatch = tracker.mismatch(frame(object_at=(20, 20)))  # (P, H, W)
    assert mismatch.shape == (1, SIZE, SIZE)
    assert mismatch[0, 22, 22].item() == pytest.approx(0.0, abs=1e-9)
    assert mismatch[0, 5, 5].item() > 0.1  # plain table
