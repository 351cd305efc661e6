"""The compiled compositing of eager planning steps (vmpc_predictors/native.py, composite.c): torch's numbers
to the bit, built once into the cache folder, and planning on the torch code where it cannot be built."""

import contextlib
import os

import pytest
import torch
import vmpc_predictors.native as native
from test_predictors import C0, NAMES, SMALL, inputs, randomise
from vmpc_predictors.kernels import PhaseFrames

from vmpc import registry

AVAILABLE = native._cpu_runs_fma_kernels()  # Linux, x86-64, torch's AVX2 or AVX-512 kernels: CI's hosts
ONLY_THERE = "the compiled compositing is only used on Linux x86-64 with AVX2 and FMA"


@pytest.fixture(autouse=True)
def two_threads(torch_threads):
    """The batch split between two threads, as the planner runs on 2 cores."""
    torch_threads(2)


@pytest.fixture
def fresh_library(tmp_path, monkeypatch):
    """A library built anew into an empty cache folder (and the one built before restored afterwards)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.delenv(native.ENV_VAR, raising=False)
    native.library.cache_clear()
    yield tmp_path / "cache" / "vmpc"
    native.library.cache_clear()


@pytest.fixture(autouse=True)
def head_verdicts():
    """Each test compares torch's head with the C code's anew (the verdicts are kept per process)."""
    native._head_agrees.clear()
    yield
    native._head_agrees.clear()


def planned(model, images, states, actions, maps, use_native: bool, monkeypatch, softmax_in_c=True):
    """The planning roll-out with or without the compiled compositing; how many steps used it, how many of
    their candidates' kernels it normalised itself, and of those how many it computed from the head's rows."""
    calls, logits, rows = [], [], []
    original = native.composite

    def counted(candidates, *args, **kwargs):
        calls.append(1)
        taps = [c.kernels for c in candidates if isinstance(c, native.Taps)]
        logits.extend(1 for kernels in taps if isinstance(kernels, native.TapLogits))
        rows.extend(1 for kernels in taps if isinstance(getattr(kernels, "logits", None), native.HeadRows))
        return original(candidates, *args, **kwargs)

    with monkeypatch.context() as patch, contextlib.nullcontext() if use_native else native.turned_off():
        patch.setattr(native, "composite", counted)
        if not softmax_in_c:
            patch.setattr(native, "torch_exp", lambda: None)
        with torch.inference_mode():
            result = model.forward_with_states(images, states, actions, maps)
    return result, len(calls), len(logits), len(rows)


def test_the_library_builds_where_torch_runs_fma_kernels(fresh_library):
    if not AVAILABLE:
        assert native.library() is None  # (not x86-64, or torch asked for its scalar kernels)
        return
    assert native.library() is not None
    assert [p.name for p in fresh_library.iterdir()] == [f"composite-{native.source_key()}.so"]
    # a build of another version of the sources replaces the one before it (the cache does not grow)
    (fresh_library / f"composite-{native.source_key()}.so").rename(fresh_library / "composite-0123456789abcdef.so")
    (fresh_library / "notes.txt").write_text("not ours")
    native.library.cache_clear()
    assert native.library() is not None
    assert sorted(p.name for p in fresh_library.iterdir()) == [f"composite-{native.source_key()}.so", "notes.txt"]


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("params", [
    {**SMALL, "head_stride": 2, "dna_dilation": 2},  # four phases; taps one block apart
    {**SMALL, "dna_dilation": 3},  # one phase: 5 planes, not a multiple of the 4 computed together
    {**SMALL, "lstm_stride": 4, "head_stride": 4, "dna_dilation": 4, "image_size": 32},  # rows of 8
    {**SMALL, "head_stride": 2, "dna_dilation": 2, "image_size": 64, "lstm_stride": 4, "autocast": "bf16"},
    # 25 and 49 taps: torch sums 16 or more in cascaded runs of 16, which the C code's softmax reproduces
    {**SMALL, "head_stride": 2, "dna_dilation": 2, "dna_kernel": 5, "image_size": 32},
    {**SMALL, "head_stride": 2, "dna_dilation": 2, "dna_kernel": 7, "image_size": 32},
], ids=["s2-d2", "s1-d3", "s4-d4", "s2-bf16", "k5", "k7"])
@pytest.mark.parametrize("softmax_in_c", [True, False], ids=["softmax-in-c", "softmax-in-torch"])
def test_planning_with_it_gives_the_torch_numbers_to_the_bit(name, params, softmax_in_c, monkeypatch):
    model = randomise(registry.create("predictor", name, {**params, "inference_chunk": 0}), scale=0.25)
    size = model.config.image_size
    images, states, actions, maps = inputs(batch=5, frames=4, size=size, points=2)
    images, states, maps = images[:1], states[:1], maps[:1]  # the planner's batch-1 context
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    reference, none, *_ = planned(model, images, states, actions, maps, False, monkeypatch)
    result, calls, normalised, from_rows = planned(model, images, states, actions, maps, True, monkeypatch,
                                                   softmax_in_c)
    assert none == 0
    # cdna's candidates are whole-image transforms, which the C code does not take: it stays on torch
    assert calls == (0 if name == "cdna" else actions.shape[1])
    assert (normalised > 0) == (softmax_in_c and name != "cdna")
    # the head's logits are computed in C where torch's matmul sums in the C code's order (MKL, by shape)
    if softmax_in_c and name != "cdna":
        assert (from_rows > 0) == any(native._head_agrees.values())
        for (shape, stride, *_), agrees in native._head_agrees.items():
            assert agrees == matmul_sums_in_order(model.head, shape, stride), shape
    for field in reference._fields:
        assert torch.equal(getattr(result, field), getattr(reference, field)), field


def test_torch_exp_is_found_where_the_compositing_is_built():
    """The softmax in C calls the function torch's exp runs (MKL's vsExp in the x86-64 wheels)."""
    if not AVAILABLE:
        pytest.skip(ONLY_THERE)
    assert native.torch_exp() is not None


def four_phases() -> tuple[PhaseFrames, torch.Generator]:
    """The planning layout of a small SNA with 2 x 2 phases (16 x 16 frames), and a seeded generator."""
    config = registry.create("predictor", "sna", {**SMALL, "head_stride": 2, "dna_dilation": 2}).config
    return PhaseFrames(config, 16, 16), torch.Generator().manual_seed(0)


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
def test_the_border_it_writes_is_zero_and_the_interior_the_sum():
    frames, g = four_phases()
    current = frames.frame(torch.rand(3, 5, 16, 16, generator=g))
    anchor = frames.frame(torch.rand(1, 5, 16, 16, generator=g))
    kernels = torch.rand(3, 9, 8, 8, generator=g).softmax(1)
    masks = torch.rand(3, 3, 8, 8, generator=g).softmax(1)
    out = native.composite([current, native.Taps(current, kernels), anchor], masks, frames.shift, frames.k)
    expected = torch.zeros_like(out)
    taps = frames._pixel_kernels(current, kernels)
    core = frames.core(expected)
    core.copy_(frames.core(current) * masks[:, None, None, 0] + taps * masks[:, None, None, 1]
               + frames.core(anchor) * masks[:, None, None, 2])
    torch.testing.assert_close(out, expected, atol=1e-6, rtol=1e-6)
    interior = torch.zeros_like(out, dtype=torch.bool)
    frames.core(interior).fill_(True)
    assert (out[~interior] == 0).all()


def test_without_a_compiler_planning_composites_with_torch(fresh_library, monkeypatch):
    if not AVAILABLE:
        pytest.skip(ONLY_THERE)
    monkeypatch.setenv("CC", os.fspath(fresh_library / "no-such-compiler"))
    with pytest.warns(UserWarning, match="compiled compositing .* not available.*eager planning composites "
                                         "with torch"):
        assert native.library() is None
    assert native.library() is None  # asked once per process: one warning
    model = registry.create("predictor", "sna", {**SMALL, "inference_chunk": 0})
    images, states, actions, maps = inputs(batch=2, frames=3)
    frames = PhaseFrames(model.config, 16, 16)
    frame = frames.frame(torch.rand(2, 5, 16, 16))
    assert not native.applies(frame)
    with torch.inference_mode():
        assert model(images, states, actions, maps).pixel_dists.shape == (2, 3, 2, 16, 16)
    assert not fresh_library.exists() or not any(fresh_library.glob("*.so"))


def test_it_is_off_where_the_frames_are_not_float32_rows_of_8_or_eager(fresh_library):
    if not AVAILABLE:
        pytest.skip(ONLY_THERE)
    frame = torch.zeros(2, 5, 4, 12, 12)
    kernels = torch.zeros(2, 25, 8, 8)
    assert native.applies(frame, kernels)
    assert not native.applies(frame.double(), kernels)
    assert not native.applies(frame, kernels.double())
    assert not native.applies(frame, torch.zeros(2, 25, 6, 6))  # rows of 6 floats
    assert not native.applies(frame, torch.zeros(2, 8, 8, 25).permute(0, 3, 1, 2))  # taps not planes
    assert not native.applies(frame.transpose(3, 4))
    with native.turned_off():
        assert not native.applies(frame, kernels)
    assert native.applies(frame, kernels)


def fma_chain(rows: native.HeadRows) -> torch.Tensor:
    """The logits as the C code computes them, in torch: per output, one chain of fused multiply-adds over
    the features in order (torch's addcmul is one on these CPUs), then the bias."""
    features, weight = rows.features, rows.weight
    out = features[:, None, 0] * weight[None, :, 0, None, None]
    for f in range(1, features.shape[1]):
        out = torch.addcmul(out, features[:, None, f], weight[None, :, f, None, None])
    return out + rows.bias[None, :, None, None]


def matmul_sums_in_order(head, shape, stride) -> bool:
    """Whether torch computes this head in the chain's order, on random features of this shape and layout
    (MKL picks its matmul's kernel by shape: where it sums otherwise, the C code must not be used)."""
    features = torch.empty_strided(shape, stride).normal_(generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        return torch.equal(head(features), fma_chain(native.HeadRows(features, head.weight[:, :, 0, 0], head.bias)))


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
@pytest.mark.parametrize("count, rows, width, layout", [
    (16, 28, 32, torch.channels_last), (16, 28, 32, torch.contiguous_format), (12, 5, 40, torch.channels_last),
    (8, 3, 8, torch.contiguous_format), (24, 53, 16, torch.channels_last)], ids=str)
def test_the_head_logits_are_one_chain_of_multiply_adds_per_output(count, rows, width, layout):
    g = torch.Generator().manual_seed(0)
    features = torch.randn(3, count, 6, width, generator=g)
    features = features.contiguous(memory_format=layout)
    head = native.HeadRows(features, torch.randn(rows, count, generator=g), torch.randn(rows, generator=g))
    assert torch.equal(native.head(head), fma_chain(head))
    assert torch.equal(native.head(native.HeadRows(features[:1], head.weight, head.bias)), fma_chain(head)[:1])
    assert torch.equal(native.head(head.rows(2, 3)), fma_chain(head)[:, 2:3])


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
@pytest.mark.parametrize("masks, width", [(3, 32), (2, 8), (6, 16), (1, 24)])
def test_the_masks_are_torch_s_softmax_of_the_head_s_rows(masks, width):
    """With `softmax`, the C head gives torch.softmax over its rows, to the bit (Sleef's exponential, as
    torch's kernel for a dimension that is not the innermost)."""
    assert native.sleef_exp() is not None
    g = torch.Generator().manual_seed(masks)
    features = torch.randn(5, 16, 4, width, generator=g).contiguous(memory_format=torch.channels_last)
    rows = native.HeadRows(features, torch.randn(masks, 16, generator=g) * 2, torch.randn(masks, generator=g))
    assert torch.equal(native.head(rows, softmax=True), torch.softmax(fma_chain(rows), 1))


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
def test_the_head_stays_on_torch_where_its_numbers_differ(monkeypatch):
    model = randomise(registry.create("predictor", "sna", {**SMALL, "inference_chunk": 0}), scale=0.25)
    images, states, actions, maps = inputs(batch=3, frames=4, points=2)
    images, states, maps = images[:1], states[:1], maps[:1]
    actions[:, :C0 - 1] = actions[:1, :C0 - 1]
    reference, *_ = planned(model, images, states, actions, maps, False, monkeypatch)
    chain = native.head
    monkeypatch.setattr(native, "head", lambda rows: chain(rows).nextafter(torch.tensor(1e9)))  # one ulp up
    result, calls, _, from_rows = planned(model, images, states, actions, maps, True, monkeypatch)
    assert calls > 0 and from_rows == 0 and not any(native._head_agrees.values())
    for field in reference._fields:
        assert torch.equal(getattr(result, field), getattr(reference, field)), field


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
def test_kernels_from_head_rows_on_the_torch_path_are_the_same():
    frames, g = four_phases()
    frame = frames.frame(torch.rand(2, 5, 16, 16, generator=g))
    rows = native.HeadRows(torch.randn(2, 8, 8, 8, generator=g), torch.randn(9, 8, generator=g),
                           torch.randn(9, generator=g))
    from_rows = frames._pixel_kernels(frame, native.TapLogits(rows))
    assert torch.equal(from_rows, frames._pixel_kernels(frame, native.TapLogits(native.head(rows))))
    out = native.composite([native.Taps(frame, native.TapLogits(rows))], torch.ones(2, 1, 8, 8), frames.shift,
                           frames.k)
    assert torch.equal(frames.core(out), from_rows)


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
@pytest.mark.parametrize("s, m, size", [(2, 2, 64), (2, 2, 40), (1, 4, 32), (4, 1, 32), (2, 4, 48), (1, 1, 12)])
def test_patches_and_full_frames_are_torch_s_permutations_copied(s, m, size):
    """The C copies between phases and pixels (phases.c) give what `PhaseFrames` gives with torch: rows of
    any width (the vector loops' tails included), a batch-1 frame, and a strided output."""
    params = {**SMALL, "image_size": size, "head_stride": s, "dna_dilation": s, "lstm_stride": s * m}
    frames = PhaseFrames(registry.create("predictor", "sna", params).config, size, size)
    g = torch.Generator().manual_seed(0)
    for batch in (3, 1):
        frame = frames.frame(torch.rand(batch, 5, size, size, generator=g))
        assert native.copies_phases(frames.core(frame))
        out = torch.zeros(batch, 4, 2, size, size)
        with_c = frames.patches(frame, s * m), frames.maps(frame, out=out[:, 1]).clone(), frames.image(frame)
        with native.turned_off():
            with_torch = frames.patches(frame, s * m), frames.maps(frame, out=out[:, 2]).clone(), frames.image(frame)
        for a, b in zip(with_c, with_torch, strict=True):
            assert torch.equal(a, b)
        assert torch.equal(out[:, 0], torch.zeros_like(out[:, 0])) and torch.equal(out[:, 1], out[:, 2])


@pytest.mark.skipif(not AVAILABLE, reason=ONLY_THERE)
def test_the_c_head_and_copies_refuse_what_they_cannot_take():
    frames, g = four_phases()
    features = torch.randn(2, 8, 8, 12, generator=g)  # rows of 12 floats
    with pytest.raises(ValueError, match="rows of 8k floats"):
        native.head(native.HeadRows(features, torch.randn(9, 8), torch.randn(9)))
    with pytest.raises(ValueError, match="matching weight rows"):
        native.head(native.HeadRows(features[..., :8], torch.randn(9, 4), torch.randn(9)))
    head, features = torch.nn.Conv2d(8, 9, 1), torch.randn(2, 8, 8, 8)
    assert native.computes_head(head, features, 3) == matmul_sums_in_order(head, features.shape, features.stride())
    assert not native.computes_head(head.to(torch.bfloat16), torch.randn(2, 8, 8, 8), 3)
    assert not native.computes_head(torch.nn.Conv2d(8, 9, 1, bias=False), torch.randn(2, 8, 8, 8), 3)
    # a batch-1 frame into a result of 2: torch's code broadcasts it, as before
    frame = frames.frame(torch.rand(1, 5, 16, 16, generator=g))
    out = torch.zeros(2, 2, 16, 16)
    frames.maps(frame, out=out)
    assert torch.equal(out[0], out[1]) and torch.equal(out[:1], frames.maps(frame))
