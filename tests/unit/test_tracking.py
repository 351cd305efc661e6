"""Appearance and colour tracking of designated pixels (vmpc.planning.tracking) on hand-made frames: a blue square on a
plain table."""

import numpy as np
import pytest
import torch

from vmpc.planning.pixel_maps import expected_positions, point_maps
from vmpc.planning.tracking import AppearanceTracker, ColourTracker, blob_labels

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


@pytest.fixture
def colour():
    t = ColourTracker()
    t.start(frame(object_at=(20, 20)), [[21.0, 23.0]])  # on the blue face, 1 px from its top edge
    return t


def test_a_colour_blob_is_followed_with_the_pixels_offset_from_its_centre(colour):
    # the model believed the square stayed put; it moved 3 rows and 5 columns
    out, matched = colour.correct(frame(object_at=(23, 25)), maps_at([21.0, 23.0]), maps_at([21.0, 23.0]))
    assert matched.tolist() == [True]
    np.testing.assert_allclose(position(out), [[24.0, 28.0]], atol=1e-4)  # the same place on the moved face
    assert out.sum().item() == pytest.approx(1.0, abs=1e-5)


def test_a_plain_face_gives_a_colour_blob_its_position_where_a_patch_ties():
    # the patch at the pixel is all blue, and so is every patch of the face: the template cannot say where
    # on the face the pixel went, the blob's centroid can
    start, now = frame(object_at=(20, 20)), frame(object_at=(20, 24))
    start[20:26, 20:26] = now[20:26, 24:30] = (25, 75, 240)  # plain squares, no darker side
    start[26:30, 20:26] = now[26:30, 24:30] = (25, 75, 240)  # 10 rows tall
    appearance, colour = AppearanceTracker(), ColourTracker()
    for t in (appearance, colour):
        t.start(start, [[24.0, 22.0]])
    moved_by_colour, _ = colour.correct(now, maps_at([24.0, 22.0]), maps_at([24.0, 22.0]))
    np.testing.assert_allclose(position(moved_by_colour), [[24.0, 26.0]], atol=1e-4)
    moved_by_patch, _ = appearance.correct(now, maps_at([24.0, 22.0]), maps_at([24.0, 22.0]))
    assert position(moved_by_patch)[0, 1] < 25.5  # the tie went towards the prior, short of the move


def test_of_two_blobs_of_the_colour_the_one_the_prior_points_at_is_the_object(colour):
    now = frame(object_at=(20, 26))
    now[44:48, 44:50] = (25, 75, 240)  # a look-alike far away, the face alone
    out, matched = colour.correct(now, maps_at([21.0, 29.0]), maps_at([21.0, 23.0]))
    assert matched.tolist() == [True]
    np.testing.assert_allclose(position(out), [[21.0, 29.0]], atol=1e-4)
    # with the prior on the look-alike, that one is taken: the prior decides, not the blob's size
    out, _ = colour.correct(now, maps_at([45.0, 47.0]), maps_at([45.0, 47.0]))
    np.testing.assert_allclose(position(out), [[45.0, 47.0]], atol=1e-4)


def test_a_half_covered_blob_keeps_the_models_map(colour):
    predicted = maps_at([21.0, 27.0])
    covered = frame(object_at=(20, 20), arm_at=(17, 13))  # the arm covers the face's left 3 columns of 6
    covered[21:24, 20:26] = (200, 20, 20)
    out, matched = colour.correct(covered, predicted, maps_at([21.0, 23.0]))
    assert matched.tolist() == [False]
    torch.testing.assert_close(out, predicted)
    out, matched = colour.correct(frame(), predicted, maps_at([21.0, 23.0]))  # the square is gone
    assert matched.tolist() == [False]


def test_a_pixel_on_the_table_is_never_tracked_by_colour():
    t = ColourTracker()
    t.start(frame(object_at=(20, 20)), [[50.0, 50.0], [21.0, 23.0]])  # the table, then the square
    predicted = maps_at([50.0, 52.0], [21.0, 23.0])
    out, matched = t.correct(frame(object_at=(20, 22)), predicted, maps_at([50.0, 50.0], [21.0, 23.0]))
    assert matched.tolist() == [False, True]
    torch.testing.assert_close(out[0], predicted[0])
    np.testing.assert_allclose(position(out)[1], [21.0, 25.0], atol=1e-4)


def test_blob_labels_are_8_connected_regions():
    mask = np.zeros((8, 8), bool)
    mask[0:2, 0:2] = True
    mask[2, 2] = True  # touches the first square at a corner only
    mask[5:7, 5:8] = True
    labels = blob_labels(mask)
    assert labels[~mask].tolist() == [0] * int((~mask).sum())
    assert labels[0, 0] == labels[1, 1] == labels[2, 2] != labels[5, 5] > 0
    assert len(np.unique(labels[mask])) == 2
    full = blob_labels(np.ones((4, 4), bool))  # no outside at all: one region, labelled 1
    assert full.tolist() == [[1] * 4] * 4
