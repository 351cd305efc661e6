"""Hue-rotation augmentation of training windows (vmpc.data.augment)."""

import math

import torch

from vmpc.data.augment import hue_rotation, random_hue, rotate_hue


def test_rotation_keeps_greys_and_turns_primaries():
    m = hue_rotation(torch.tensor([0.0, 2 * math.pi / 3, 1.0]))
    assert torch.allclose(m[0], torch.eye(3), atol=1e-6)
    grey = torch.tensor([0.4, 0.4, 0.4])
    for rot in m:
        assert torch.allclose(rot @ grey, grey, atol=1e-6)
        assert torch.allclose(rot @ rot.T, torch.eye(3), atol=1e-6)  # a rotation: brightness sum kept
    red = torch.tensor([1.0, 0.0, 0.0])
    assert torch.allclose(m[1] @ red, torch.tensor([0.0, 1.0, 0.0]), atol=1e-6)  # 120 degrees: red -> green


def test_rotate_hue_applies_one_angle_per_window_to_every_frame():
    image = torch.rand(2, 4, 3, 5, 5)
    out = rotate_hue(image.clone(), torch.tensor([0.0, 2 * math.pi / 3]))
    assert torch.allclose(out[0], image[0], atol=1e-6)
    assert torch.allclose(out[1], image[1][:, [2, 0, 1]], atol=1e-6)  # channels shifted in every frame
    assert out.min() >= 0 and out.max() <= 1


def test_random_hue_probability():
    image = torch.rand(64, 2, 3, 4, 4)
    assert random_hue(image, 0.0) is image
    gen = torch.Generator().manual_seed(0)
    out = random_hue(image.clone(), 0.5, gen)
    changed = [(out[i] - image[i]).abs().max() > 1e-4 for i in range(64)]
    assert 16 < sum(changed) < 48
    again = random_hue(image.clone(), 0.5, torch.Generator().manual_seed(0))
    assert torch.equal(out, again)  # the same generator state, the same angles
