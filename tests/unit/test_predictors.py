"""The five built-in predictors: shapes, normalised pixel maps, identity and skip behaviour, learning."""

import warnings
from pathlib import Path

import pytest
import torch
import vmpc_predictors.compiled as compiled_module
from torch.utils.flop_counter import FlopCounterMode
from vmpc_predictors.kernels import spaced_planes
from vmpc_predictors.model import FullFrames, PhaseFrames, Rollout, apply_image_kernels, apply_pixel_kernels
from vmpc_predictors.predictor import chunk_slices
from vmpc_predictors.trunk import TrunkOutput

from vmpc import registry
from vmpc.interfaces import Prediction

NAMES = ["dna", "cdna", "sna", "sna-transformed", "sna-general"]
# A tiny 16x16 model: the behaviour under test does not depend on size.
SMALL = {"widths": [8, 16, 8], "image_size": 16, "lstm_stride": 2, "head_stride": 1, "dna_kernel": 3,
         "autocast": "none"}
C0 = 2


@pytest.fixture(autouse=True)
def one_thread(torch_threads):
    """These models are tiny: one thread is faster than two fighting the other test processes."""
    torch_threads(1)


def inputs(batch=2, frames=3, size=16, points=2, seed=0):
    """Random context frames/states, C0-1+frames actions and one-hot pixel maps at the last context frame."""
    g = torch.Generator().manual_seed(seed)
    images = torch.rand(batch, C0, 3, size, size, generator=g)
    states = torch.rand(batch, C0, 3, generator=g)
    actions = torch.rand(batch, C0 + frames - 1, 3, generator=g) - 0.5
    maps = torch.zeros(batch, points, size, size)
    for p in range(points):
        maps[:, p, 3 + 4 * p, 5 + 3 * p] = 1.0
    return images, states, actions, maps


def randomise(model, seed=1, scale=0.5):
    """Perturb every parameter so that kernels and masks are far from their near-identity start."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn(p.shape, generator=g) * scale)
    return model


def test_all_five_are_registered():
    assert set(NAMES) <= set(registry.names("predictor"))


@pytest.mark.parametrize("name", NAMES)
def test_shape_contract(name):
    model = registry.create("predictor", name, SMALL)
    images, states, actions, maps = inputs(batch=3, frames=4, points=2)
    pred = model(images, states, actions, maps)
    assert isinstance(pred, Prediction)
    assert pred.images.shape == (3, 4, 3, 16, 16)
    assert pred.pixel_dists.shape == (3, 4, 2, 16, 16)
    rollout = model.forward_with_states(images, states, actions, maps)
    assert rollout.states.shape == (3, 4, 3)
    assert torch.allclose(rollout.images, pred.images)
    assert model(images, states, actions).pixel_dists.shape == (3, 4, 0, 16, 16)
    assert 0.0 <= pred.images.min() and pred.images.max() <= 1.0  # composites of frames in [0, 1]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("params", [SMALL, {"autocast": "bf16"}], ids=["small-fp32", "compact-bf16"])
def test_pixel_maps_stay_distributions(name, params):
    model = randomise(registry.create("predictor", name, params))
    size = model.config.image_size
    images, states, actions, maps = inputs(batch=2, frames=3, size=size)
    with torch.no_grad():
        dists = model(images, states, actions, maps).pixel_dists
    assert dists.min() >= 0.0
    assert torch.allclose(dists.sum((-2, -1)), torch.ones(2, 3, 2), atol=1e-5)
    assert (dists[:, -1] < 1.0 - 1e-3).any()  # randomised kernels do spread the mass


@pytest.mark.parametrize("stride", [1, 2])
def test_identity_pixel_kernels_reproduce_the_input(stride):
    x = torch.rand(2, 4, 8, 8)
    identity = torch.zeros(2, 9, 8 // stride, 8 // stride)
    identity[:, 4] = 1.0  # centre tap of a 3x3 kernel
    assert torch.equal(apply_pixel_kernels(x, identity), x)
    shift = torch.zeros_like(identity)
    shift[:, 5] = 1.0  # right-hand tap: each pixel takes its right neighbour's value
    moved = apply_pixel_kernels(x, shift)
    assert torch.equal(moved[..., :-1], x[..., 1:]) and torch.equal(moved[..., -1], torch.zeros(2, 4, 8))


@pytest.mark.parametrize("stride", [1, 2])
def test_dilated_kernels_reach_further(stride):
    x = torch.rand(2, 4, 8, 8)
    shift = torch.zeros(2, 9, 8 // stride, 8 // stride)
    shift[:, 7] = 1.0  # bottom tap of a 3x3 kernel: with dilation 2 it reads two rows down
    moved = apply_pixel_kernels(x, shift, dilation=2)
    assert torch.equal(moved[:, :, :-2], x[:, :, 2:]) and not moved[:, :, -2:].any()
    image_shift = torch.zeros(2, 1, 3, 3)
    image_shift[:, :, 2, 1] = 1.0
    assert torch.equal(apply_image_kernels(x, image_shift, dilation=2)[0], moved)


@pytest.mark.parametrize(("stride", "dilation", "x_batch"), [(1, 1, 3), (2, 1, 3), (2, 2, 1), (4, 3, 3)])
def test_pixel_kernel_gradients_match_finite_differences(stride, dilation, x_batch):
    """The hand-written backward pass against torch's numerical Jacobian (float64), incl. a batch-1 frame."""
    g = torch.Generator().manual_seed(stride + dilation)
    x = torch.rand(x_batch, 2, 8, 8, dtype=torch.float64, generator=g).requires_grad_()
    logits = torch.rand(3, 9, 8 // stride, 8 // stride, dtype=torch.float64, generator=g)
    kernels = torch.softmax(logits, 1).requires_grad_()
    assert torch.autograd.gradcheck(lambda a, b: apply_pixel_kernels(a, b, dilation), (x, kernels))


def test_identity_image_kernels_reproduce_the_input():
    x = torch.rand(3, 4, 8, 8)
    kernels = torch.zeros(3, 2, 5, 5)
    kernels[:, :, 2, 2] = 1.0
    for out in apply_image_kernels(x[:1], kernels):  # batch-1 input is expanded against the kernels
        assert torch.equal(out, x[:1].expand(3, -1, -1, -1))


def force_heads(model, kernel_bias=None, mask_bias=None):
    """Make the per-pixel heads ignore the features: kernels/masks become softmax(bias)."""
    taps = model.config.dna_kernel ** 2
    with torch.no_grad():
        model.head.weight.zero_()
        if mask_bias is not None:
            model.head.bias[:model.num_masks] = mask_bias
        if kernel_bias is not None:
            model.head.bias[model.num_masks:] = kernel_bias.repeat(model.num_kernels)
        if hasattr(model, "image_kernel_head"):
            model.image_kernel_head.weight.zero_()
            if kernel_bias is not None:
                model.image_kernel_head.bias.copy_(kernel_bias.repeat(model.config.num_masks))
    assert model.head.bias.shape[0] == model.num_masks + model.num_kernels * taps


@pytest.mark.parametrize("name", NAMES)
def test_identity_kernels_reproduce_the_last_frame(name):
    model = randomise(registry.create("predictor", name, SMALL))
    centre = torch.full((9,), -30.0)
    centre[4] = 30.0
    force_heads(model, kernel_bias=centre)  # masks stay random: every candidate is the same frame
    images, states, actions, maps = inputs(frames=4)
    if name == "sna-general":  # its window also holds the earlier context frame: make the scene static
        images = images[:, -1:].expand_as(images).contiguous()
    with torch.no_grad():
        pred = model(images, states, actions, maps)
    last = images[:, -1:].expand(-1, 4, -1, -1, -1)
    assert torch.allclose(pred.images, last, atol=1e-5)
    assert torch.allclose(pred.pixel_dists, maps[:, None].expand(-1, 4, -1, -1, -1), atol=1e-5)


@pytest.mark.parametrize("name", ["sna", "sna-transformed"])
def test_sna_skip_mask_one_returns_the_context_frame(name):
    model = randomise(registry.create("predictor", name, SMALL))
    skip = torch.full((model.num_masks,), -40.0)
    skip[-1] = 40.0  # all weight on the skip candidate, M_{N+1}
    centre = torch.full((9,), -30.0)
    centre[4] = 30.0
    # sna: kernels stay random (they must not matter); sna-transformed: its I_0 kernel is the identity
    force_heads(model, kernel_bias=centre if name == "sna-transformed" else None, mask_bias=skip)
    images, states, actions, maps = inputs(frames=4)
    with torch.no_grad():
        pred = model(images, states, actions, maps)
    assert torch.allclose(pred.images, images[:, -1:].expand(-1, 4, -1, -1, -1), atol=1e-6)
    assert torch.allclose(pred.pixel_dists, maps[:, None].expand(-1, 4, -1, -1, -1), atol=1e-6)


def test_sna_general_oldest_frame_reuses_the_first_image():
    model = randomise(registry.create("predictor", "sna-general", {**SMALL, "window": 3}))
    oldest = torch.full((model.num_masks,), -40.0)
    oldest[0] = 40.0  # the untransformed oldest frame of the window, j = t - 2
    force_heads(model, mask_bias=oldest)
    images, states, actions, maps = inputs(frames=5)
    with torch.no_grad():
        pred = model(images, states, actions, maps)
    # the window over frames j = t-2..t: the first prediction's window reaches before the first context frame
    # (negative j reuse the first image, the SNA anchor = last context frame); the second one's oldest frame is
    # the earlier real context frame; later ones reach back to the model's own predictions
    assert torch.allclose(pred.images[:, 0], images[:, -1], atol=1e-6)
    assert torch.allclose(pred.images[:, 1], images[:, 0], atol=1e-6)
    assert (images[:, 0] - images[:, -1]).abs().max() > 0.1  # (so the two checks above differ)
    assert torch.allclose(pred.images[:, 2], images[:, -1], atol=1e-6)
    assert torch.allclose(pred.images[:, 3], pred.images[:, 0], atol=1e-6)
    assert torch.allclose(pred.pixel_dists[:, 2], maps, atol=1e-6)


def test_scheduled_sampling_feeds_true_frames():
    model = randomise(registry.create("predictor", "sna", SMALL))
    images, states, actions, _ = inputs(frames=3)
    truth = torch.rand(2, C0 + 2, 3, 16, 16)
    other = truth.clone()
    other[:, C0] = 1.0 - other[:, C0]  # a different true frame C0
    with torch.no_grad():
        own = model(images, states, actions).images
        never = model(images, states, actions, ground_truth=other, sampling_prob=0.0).images
        a = model(images, states, actions, ground_truth=truth, sampling_prob=1.0).images
        b = model(images, states, actions, ground_truth=other, sampling_prob=1.0).images
    assert torch.equal(own, never)
    assert torch.equal(a[:, 0], b[:, 0])  # the first prediction comes from the real context
    assert (a[:, 1] - b[:, 1]).abs().max() > 1e-3  # the second one from ground-truth frame C0
    assert (a[:, 1] - own[:, 1]).abs().max() > 1e-3


@pytest.mark.parametrize("name", ["sna", "cdna"])
def test_batch_one_context_matches_an_expanded_batch(name):
    # Weights perturbed less than elsewhere: at 0.5 this roll-out amplifies float rounding (which depends on
    # the batch size and on memory alignment) to ~4e-3 in 3 steps, at 0.25 it stays ~1e-6.
    model = randomise(registry.create("predictor", name, SMALL), scale=0.25)
    images, states, actions, maps = inputs(batch=4, frames=3)
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]  # the same past, different plans
    with torch.no_grad():
        shared = model(images[:1], states[:1], actions, maps[:1])
        expanded = model(images[:1].expand(4, -1, -1, -1, -1), states[:1].expand(4, -1, -1), actions,
                         maps[:1].expand(4, -1, -1, -1))
    assert torch.allclose(shared.images, expanded.images, atol=1e-4)
    assert torch.allclose(shared.pixel_dists, expanded.pixel_dists, atol=1e-4)
    assert (shared.images[0] - shared.images[1]).abs().max() > 1e-2  # the plans do differ


def test_compact_costs_at_most_0_15_gflop_per_frame():
    model = registry.create("predictor", "sna", {"autocast": "none"})
    images, states, actions, maps = inputs(batch=1, frames=5, size=64)
    with torch.no_grad(), FlopCounterMode(display=False) as counter:
        model(images, states, actions, maps)
    per_frame = counter.get_total_flops() / actions.shape[1]  # every step predicts one frame
    assert 0.01e9 < per_frame <= 0.15e9


def moving_squares(batch, frames, size=16):
    """A 4x4 square moving one pixel per frame in the direction its action says."""
    images = torch.full((batch, frames, 3, size, size), 0.1)
    actions = torch.zeros(batch, frames, 3)
    states = torch.zeros(batch, frames, 3)
    for b in range(batch):
        dr, dc = [(0, 1), (1, 0), (0, -1), (-1, 0)][b % 4]
        for t in range(frames):
            r, c = 5 + dr * t, 5 + dc * t
            images[b, t, :, r:r + 4, c:c + 4] = 0.9
            actions[b, t, :2] = torch.tensor([dr, dc])
            states[b, t, :2] = torch.tensor([r, c]) / size
    return images, states, actions


@pytest.mark.parametrize("name", ["sna", "cdna"])
def test_overfits_a_tiny_batch(name):
    torch.manual_seed(0)
    model = registry.create("predictor", name, SMALL)
    images, states, actions = moving_squares(4, 6)
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(100):
        rollout = model.forward_with_states(images[:, :C0], states[:, :C0], actions[:, :5],
                                            ground_truth=images, ground_truth_states=states,
                                            sampling_prob=0.2)
        loss = ((rollout.images - images[:, C0:]) ** 2).mean() \
            + ((rollout.states - states[:, C0:]) ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert min(losses[-5:]) < losses[0] / 10


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("params", [
    {**SMALL, "head_stride": 2, "dna_dilation": 2},  # phases with taps 1 block apart
    {**SMALL, "lstm_stride": 4, "head_stride": 4, "dna_dilation": 4, "image_size": 32},
    {**SMALL, "dna_dilation": 3},  # stride 1: a single phase
    {"autocast": "none"},  # the compact preset
], ids=["s2-d2", "s4-d4", "s1-d3", "compact"])
def test_planning_layout_matches_the_reference(name, params, monkeypatch):
    """Without autograd frames are stored as padded pixel phases: the numbers must be those of the
    full-frame roll-out that training differentiates."""
    model = randomise(registry.create("predictor", name, {**params, "inference_chunk": 0}), scale=0.25)
    size = model.config.image_size
    images, states, actions, maps = inputs(batch=3, frames=4, size=size, points=2)
    images, states, maps = images[:1], states[:1], maps[:1]  # the planner's batch-1 context
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    phase_steps = count_calls(monkeypatch, PhaseFrames, "composite")
    with torch.enable_grad():  # the reference: full frames
        reference = model.forward_with_states(images, states, actions, maps)
    assert phase_steps == []
    with torch.inference_mode():
        planned = model.forward_with_states(images, states, actions, maps)
    assert len(phase_steps) == actions.shape[1]  # every step ran in the phase layout
    assert planned.images.shape == reference.images.shape == (3, 4, 3, size, size)
    torch.testing.assert_close(planned.images, reference.images.detach(), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(planned.pixel_dists, reference.pixel_dists.detach(), atol=1e-6, rtol=1e-4)
    torch.testing.assert_close(planned.states, reference.states.detach(), atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize(("head_stride", "dilation", "patch"), [(2, 2, 4), (1, 3, 2), (2, 4, 2), (4, 4, 8)])
def test_the_phase_layout_gives_the_trunk_the_image_patches_exactly(head_stride, dilation, patch):
    """The trunk's input straight from a phase frame is F.pixel_unshuffle of the full image, bit for bit."""
    config = registry.get_class("predictor", "sna").Config(
        **{**SMALL, "image_size": 32, "head_stride": head_stride, "dna_dilation": dilation, "lstm_stride": patch})
    full = torch.randn(2, 5, 32, 32)
    phases = PhaseFrames(config, 32, 32)
    expected = torch.nn.functional.pixel_unshuffle(full[:, :3], patch)
    assert torch.equal(FullFrames(config, 32, 32).patches(full, patch), expected)
    assert torch.equal(phases.patches(phases.frame(full), patch), expected)


def count_calls(monkeypatch, cls, method) -> list:
    calls, original = [], getattr(cls, method)

    def counted(self, *args, **kwargs):
        calls.append(type(self))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(cls, method, counted)
    return calls


@pytest.mark.parametrize(("batch", "chunk", "sizes"), [(60, 50, [60]), (74, 50, [74]), (75, 50, [38, 37]),
                                                     (200, 50, [50] * 4), (130, 50, [44, 43, 43]),
                                                     (5, 2, [2, 2, 1]), (1, 50, [1])])
def test_chunks_are_equal_parts_of_at_most_one_and_a_half_chunks(batch, chunk, sizes):
    parts = chunk_slices(batch, chunk)
    assert [p.stop - p.start for p in parts] == sizes
    assert parts[0].start == 0 and parts[-1].stop == batch
    assert all(a.stop == b.start for a, b in zip(parts[:-1], parts[1:], strict=True))
    assert max(sizes) <= 1.5 * chunk


def test_kernel_taps_are_the_softmax_of_their_logits():
    """The written-out softmax over the taps equals torch's, also for logits far from 0."""
    model = randomise(registry.create("predictor", "sna", {"autocast": "none"}))
    features = torch.randn(3, model.config.widths[-1], 32, 32) * 30
    out = TrunkOutput(features, torch.zeros(3, 1))
    heads = model.heads(out)
    logits = model.head(features)[:, model.num_masks:].unflatten(1, (model.num_kernels, -1))
    expected = torch.softmax(logits, 2)
    torch.testing.assert_close(torch.stack(heads.kernels, 1), expected, atol=1e-6, rtol=1e-5)
    assert torch.isfinite(logits).all() and logits.abs().max() > 50  # (a range where exp overflows unshifted)


def test_spaced_planes_are_the_same_values_a_cache_line_apart():
    """`spaced_planes`: the planes of a view equal the input's; each starts 64 bytes past the previous one's
    end, so that planes of 4 KiB do not all start on the same cache sets."""
    x = torch.randn(3, 25, 32, 32)
    spaced = spaced_planes(x)
    assert torch.equal(spaced, x)
    assert spaced.stride() == (25 * (32 * 32 + 16), 32 * 32 + 16, 32, 1)
    assert spaced_planes(x.double()).stride()[-3] == 32 * 32 + 8


def test_planning_chunks_are_separate_predictions():
    """inference_chunk 2 over 5 sequences: each slice of the output is that chunk predicted on its own."""
    model = randomise(registry.create("predictor", "sna", {"autocast": "none", "inference_chunk": 2}))
    images, states, actions, maps = inputs(batch=5, frames=3, size=64, points=2)
    images, states, maps = images[:1], states[:1], maps[:1]
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    with torch.inference_mode():
        chunked = model(images, states, actions, maps)
        model.config.inference_chunk = 0
        parts = [model(images, states, actions[lo:lo + 2], maps) for lo in (0, 2, 4)]
    assert chunked.pixel_dists.shape == (5, 3, 2, 64, 64)
    torch.testing.assert_close(chunked.images, torch.cat([p.images for p in parts]), atol=0, rtol=0)
    torch.testing.assert_close(chunked.pixel_dists, torch.cat([p.pixel_dists for p in parts]), atol=0, rtol=0)


def test_stride_not_dividing_the_dilation_plans_on_full_frames(monkeypatch):
    """head_stride 2 with undilated taps: a tap crosses phases, so planning keeps the reference layout."""
    model = randomise(registry.create("predictor", "sna", {**SMALL, "head_stride": 2, "dna_dilation": 1,
                                                           "inference_chunk": 0}))
    images, states, actions, maps = inputs(batch=3, frames=3)
    with torch.enable_grad():
        reference = model(images, states, actions, maps)
    steps = count_calls(monkeypatch, FullFrames, "composite")
    with torch.inference_mode():
        planned = model(images, states, actions, maps)
    assert steps and set(steps) == {FullFrames}
    torch.testing.assert_close(planned.pixel_dists, reference.pixel_dists.detach(), atol=1e-6, rtol=1e-4)


def compiled_counts():
    from torch._dynamo.utils import counters

    return counters["stats"]["unique_graphs"]


@pytest.mark.parametrize(("name", "autocast"), [(name, "none") for name in NAMES] + [("sna", "bf16")])
def test_compiled_planning_steps_equal_eager(name, autocast, monkeypatch):
    """Chunks of >= COMPILE_MIN_BATCH sequences run their predicted steps through torch.compile (inductor):
    the numbers are the eager ones (bf16: to its rounding), every step ran in one compiled graph without
    graph breaks, and smaller chunks stay eager."""
    from torch._dynamo.utils import counters

    torch._dynamo.reset()  # a fresh cache: no earlier test's graphs, no recompile limit reached
    counters.clear()
    monkeypatch.setattr(compiled_module, "_COMPILE_FAILED", False)
    model = randomise(registry.create("predictor", name, {**SMALL, "head_stride": 2, "dna_dilation": 2,
                                                          "inference_chunk": 0, "autocast": autocast}),
                      scale=0.25)
    images, states, actions, maps = inputs(batch=compiled_module.COMPILE_MIN_BATCH, frames=4, points=2)
    images, states, maps = images[:1], states[:1], maps[:1]
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    steps = count_calls(monkeypatch, type(model), "_guarded_compiled")
    with torch.inference_mode():
        model.config.compile = False
        eager = model.forward_with_states(images, states, actions, maps)
        assert steps == []
        model.config.compile = True
        model.forward_with_states(images, states, actions[:-1], maps)  # batch 7: below the minimum
        assert steps == []
        graphs = compiled_counts()
        compiled = model.forward_with_states(images, states, actions, maps)
        assert len(steps) == 4  # every step that predicts a frame
        shorter = model.forward_with_states(images, states, actions[:, :-2], maps)  # a shrinking horizon's
    # one graph for all of them, the shorter roll-out's too (nothing it is given holds the horizon)
    assert compiled_counts() == graphs + 1 and not counters["graph_break"]
    assert len(steps) == 4 + 2
    torch.testing.assert_close(shorter.pixel_dists, compiled.pixel_dists[:, :-2], atol=0, rtol=0)
    assert not compiled_module.compile_failed()
    if autocast == "none":
        torch.testing.assert_close(compiled.images, eager.images, atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(compiled.pixel_dists, eager.pixel_dists, atol=1e-6, rtol=1e-4)
        torch.testing.assert_close(compiled.states, eager.states, atol=1e-5, rtol=1e-5)
        return
    # bf16: the compiled graph rounds to bf16 in other places than eager does, so neither equals the other;
    # it must be as close to the float32 numbers as eager bf16 is (random weights amplify rounding: eager
    # bf16 is 0.008-0.05 off in the images here; the trained sna checkpoint: pixel expectations 0.1 px)
    with torch.inference_mode():
        model.config.compile, model.config.autocast = False, "none"
        exact = model.forward_with_states(images, states, actions, maps)
    for field in Rollout._fields:
        error = {name: (getattr(result, field) - getattr(exact, field)).abs().max().item()
                 for name, result in (("compiled", compiled), ("eager", eager))}
        assert 0 < error["compiled"] <= 2 * error["eager"] + 1e-3, (field, error)


def test_planning_stays_eager_when_compiling_fails(monkeypatch):
    """No C++ compiler, an unsupported backend: one warning, eager numbers, no second try."""
    monkeypatch.setattr(compiled_module, "_COMPILE_FAILED", False)

    compiled = []

    def broken_compile(fn, **kwargs):
        compiled.append(fn)

        def run(*args):
            raise RuntimeError("no compiler here\nsecond line")
        return run

    monkeypatch.setattr(compiled_module.torch, "compile", broken_compile)
    model = randomise(registry.create("predictor", "sna", {**SMALL, "head_stride": 2, "dna_dilation": 2,
                                                           "inference_chunk": 0, "compile": True}), scale=0.25)
    images, states, actions, maps = inputs(batch=compiled_module.COMPILE_MIN_BATCH, frames=3, points=2)
    with torch.inference_mode():
        with pytest.warns(UserWarning, match="torch.compile of the planning step failed .*no compiler here"):
            planned = model(images, states, actions, maps)
        again = model(images, states, actions, maps)  # still asked to compile: no second try, no second warning
        model.config.compile = False
        eager = model(images, states, actions, maps)
    assert compiled_module.compile_failed() and len(compiled) == 1
    torch.testing.assert_close(planned.pixel_dists, eager.pixel_dists, atol=0, rtol=0)
    torch.testing.assert_close(again.pixel_dists, eager.pixel_dists, atol=0, rtol=0)


@pytest.mark.parametrize("name", ["sna", "sna-general"])
@pytest.mark.parametrize("mode", ["eager", "compiled", "fallback", "full-frames"])
def test_with_images_false_gives_the_same_pixel_maps_and_no_images(name, mode, monkeypatch):
    """The planner's candidates: no predicted frames stored, the pixel maps unchanged - eager, compiled,
    eager again after a compile failure (whose later steps need the image the compiled step did not store),
    and on full frames (a stride that does not divide the dilation). 9 frames: sna-general's 4 rotating
    buffers are each reused."""
    torch._dynamo.reset()
    monkeypatch.setattr(compiled_module, "_COMPILE_FAILED", False)
    if mode == "fallback":
        def broken_compile(fn, **kwargs):
            def run(*args):
                raise RuntimeError("no compiler here")
            return run

        monkeypatch.setattr(compiled_module.torch, "compile", broken_compile)
    dilation = 1 if mode == "full-frames" else 2
    model = randomise(registry.create("predictor", name, {**SMALL, "head_stride": 2, "dna_dilation": dilation,
                                                          "inference_chunk": 8}), scale=0.25)
    images, states, actions, maps = inputs(batch=16, frames=9, points=2)  # two chunks of 8
    images, states, maps = images[:1], states[:1], maps[:1]
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    with torch.inference_mode(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fallback's one warning
        model.config.compile = False
        reference = model(images, states, actions, maps)
        model.config.compile = mode in ("compiled", "fallback")
        maps_only = model(images, states, actions, maps, with_images=False)
        full = model(images, states, actions, maps)
    assert maps_only.images is None and full.images is not None
    assert compiled_module.compile_failed() == (mode == "fallback")
    torch.testing.assert_close(maps_only.pixel_dists, full.pixel_dists, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(maps_only.pixel_dists, reference.pixel_dists, atol=1e-6, rtol=1e-4)
    torch.testing.assert_close(full.images, reference.images, atol=1e-5, rtol=1e-5)


def test_sna_without_its_skip_is_a_softmax_without_the_skip_logit_in_training_and_planning():
    model = randomise(registry.create("predictor", "sna", {**SMALL, "compile": False}), scale=0.25)
    images, states, actions, maps = inputs(batch=8, frames=3)
    skip = model.num_masks - 1  # the last mask weighs the anchor I_0

    def predict(config_update, grad):
        model.config = model.config.model_copy(update=config_update)
        with torch.set_grad_enabled(grad):
            pred = model(images, states, actions, maps)
        return pred.images.detach(), pred.pixel_dists.detach()

    for grad in (True, False):  # full frames (training), pixel phases (planning)
        learned = predict({"skip": "learned"}, grad)
        off = predict({"skip": "dropped"}, grad)
        with torch.no_grad():
            bias = model.head.bias[skip].item()
            model.head.bias[skip] = -1e4  # the skip's logit gone: its mask is 0
        suppressed = predict({"skip": "learned"}, grad)
        with torch.no_grad():
            model.head.bias[skip] = bias
        for a, b, c in zip(off, suppressed, learned, strict=True):
            assert torch.allclose(a, b, atol=1e-5)
            assert (a - c).abs().max() > 1e-3  # the skip did weigh something
    assert "skip" in type(model.config).runtime_fields  # a recipe may set it for a trained checkpoint


def test_a_predictor_says_whether_it_autocasts_to_bf16(monkeypatch):
    def runs(autocast):
        return registry.create("predictor", "sna", {**SMALL, "autocast": autocast}).runs_bf16("cpu")

    assert not runs("none") and runs("bf16")
    monkeypatch.setattr(compiled_module, "CPU_NATIVE_BF16", True)
    assert runs("auto")
    monkeypatch.setattr(compiled_module, "CPU_NATIVE_BF16", False)
    assert not runs("auto")


def test_bf16_is_not_native_where_onednn_is_held_to_an_isa_without_it(monkeypatch):
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "avx2")
    assert not compiled_module._cpu_has_native_bf16()
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", "AVX512_CORE")
    assert not compiled_module._cpu_has_native_bf16()
    monkeypatch.delenv("ONEDNN_MAX_CPU_ISA")
    flags = Path("/proc/cpuinfo").read_text()
    assert compiled_module._cpu_has_native_bf16() == ("amx_bf16" in flags or "avx512_bf16" in flags)
