"""A seeded fuzzer over what a user types (issue 38): the shipped recipes mutated (wrong types, non-finite and
huge numbers, deep and aliased YAML, duplicate and unknown keys, control characters) and `--set` strings.

Each case goes through what `vmpc validate` runs (read, merge, `--set`, both validation stages, and for a run
recipe the cross-component checks with its checkpoint's stored architecture), at the function level. It must
either pass or raise a VmpcError whose message is one short line, within a time bound; anything else (a
traceback, a long or multi-line message, a slow case) fails with the case that caused it, to replay by seed.
Checkpoints (truncated, flipped bits, malicious pickles) and shards (truncated, flipped bits, an image of
another dtype, each under a manifest whose sha256 matches) go through `checkpoint.load` and `data check`.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import random
import time
import warnings
from functools import partial
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from vmpc.cli.main import cmd_validate
from vmpc.errors import VmpcError
from vmpc.recipe import read_recipe

ROOT = Path(__file__).resolve().parents[2]
RECIPES = sorted(p for p in (ROOT / "recipes").rglob("*.yaml"))
SEED = 38
CASES = 500  # per fuzzer; both together run in about 15 s on the 2-core machine
CASE_SECONDS = 2.0  # a case that takes longer expands something it should have refused
MESSAGE_CHARS = 450  # beyond the recipe's path (an unknown env key lists the 17 valid ones: ~330)


def _bomb(levels: int = 9) -> str:
    names = "abcdefghij"[:levels + 1]
    lines = [f"{names[0]}: &{names[0]} [{', '.join(['lol'] * 9)}]"]
    lines += [f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]" for a, b in zip(names, names[1:], strict=False)]
    return "\n".join(lines) + "\n"


def _values(rng: random.Random) -> list:
    """Python values a YAML document can hold, each wrong somewhere."""
    deep: object = 1
    for _ in range(rng.randint(30, 120)):
        deep = [deep]
    return [None, True, False, 0, -1, 1, 2**31, 2**63, -(2**63) - 1, 10**30, 10**40,
            math.nan, math.inf, -math.inf, 1e308, -1e-308, 0.5, "", "x" * rng.choice([1, 90, 5000]),
            "\x1b[31mred\x1b[0m", "nan", "1e12", "cuda:99", [], [1, "a", None], [[1, 2], [3]], {}, {"a": 1},
            {"type": "no-such"}, deep, list(range(rng.choice([3, 500])))]


def _paths(data, prefix=()) -> list[tuple]:
    """Every key path of a nested mapping (and list positions), the mapping itself included."""
    paths = [prefix]
    if isinstance(data, dict):
        for key, value in data.items():
            paths += _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for i, value in enumerate(data[:4]):
            paths += _paths(value, (*prefix, i))
    return paths


def _set(data, path: tuple, value) -> None:
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


def _mutated_text(rng: random.Random, data: dict) -> str:
    """One recipe, mutated at the value level (then dumped) or at the text level (aliases, depth, keys)."""
    kind = rng.choice(["value", "value", "value", "unknown-key", "drop", "bomb", "deep", "cycle", "duplicate",
                       "tag", "garbage"])
    data = copy.deepcopy(data)
    paths = [p for p in _paths(data) if p]
    if kind == "value" and paths:
        _set(data, rng.choice(paths), rng.choice(_values(rng)))
    elif kind == "unknown-key":
        sections = [p for p in paths if isinstance(_get(data, p), dict)] or [()]
        target = _get(data, rng.choice(sections))
        target[rng.choice(["typo", "samplez", "x" * 300, 7, "\x1b[1m"])] = rng.choice(_values(rng))
    elif kind == "drop" and paths:
        path = rng.choice(paths)
        parent = _get(data, path[:-1])
        if isinstance(parent, dict):
            del parent[path[-1]]
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    if kind == "bomb":
        levels = rng.randint(5, 9)
        text += _bomb(levels) + f"name: *{'abcdefghij'[levels]}\n"
    elif kind == "deep":
        depth = rng.randint(40, 900)
        text += "name: " + "[" * depth + "]" * depth + "\n" if rng.random() < 0.5 else \
            "description:" + "".join("\n" + " " * (i + 1) + "k:" for i in range(depth)) + " 1\n"
    elif kind == "cycle":
        text += "name: &loop [a, *loop]\n"
    elif kind == "duplicate":
        text += f"{rng.choice(list(data) or ['seed'])}: 1\n"
    elif kind == "tag":
        text += rng.choice(["name: !!python/object/apply:os.system ['true']\n", "seed: !!float 1\n",
                            "name: !custom x\n"])
    elif kind == "garbage":
        cut = rng.randint(0, len(text))
        text = text[:cut] + rng.choice(["{", "]", ": :", "\t", "'", "&", "*x", "%YAML 9"]) + text[cut:]
    return text


def _get(data, path: tuple):
    for part in path:
        data = data[part]
    return data


SET_VALUES = ["nan", ".nan", ".inf", "-.inf", "1e999", "1.0e999", "true", "null", "~", "[]", "{}",
              "1180591620717411303424", "-1", "0", "300000000", "1000000000000", "'x'", "[1, [2, [3]]]", "&a [*a]",
              "{a: 1, a: 2}", "!!python/object:os.system x", "'unbalanced", "\x1b[31m", "9" * 5000,
              "[" * 200 + "]" * 200, "2020-13-45", "x" * 10000, "{type: no-such}"]


def _set_item(rng: random.Random, data: dict) -> str:
    paths = [".".join(map(str, p)) for p in _paths(data) if p and all(isinstance(k, str) for k in p)]
    key = rng.choice([*paths, "optimzer.samples", "seed.x", "", "a..b", "extends", "\x1b[1mred", "x" * 500])
    return rng.choice([f"{key}={rng.choice(SET_VALUES)}", key, f"={rng.choice(SET_VALUES)}"])


def _outcome(call, path: Path, what: str) -> str:
    """Run one case; returns "ok" or "error" (a short one-line VmpcError, no warning before it), fails on
    anything else."""
    start = time.perf_counter()
    try:
        with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            call()
        outcome = "ok"
    except VmpcError as exc:
        message = str(exc)
        assert "\n" not in message and "Traceback" not in message, f"{what}: multi-line message: {message[:500]!r}"
        assert len(message) <= len(str(path)) + MESSAGE_CHARS, f"{what}: {len(message)}-char message: {message[:300]!r}"
        assert [str(w.message) for w in seen] == [], f"{what}: warnings before the line"
        outcome = "error"
    except Exception as exc:  # noqa: BLE001  (the point: no other exception may escape)
        pytest.fail(f"{what}: {type(exc).__name__}: {str(exc)[:300]}")
    elapsed = time.perf_counter() - start
    assert elapsed < CASE_SECONDS, f"{what}: took {elapsed:.1f} s"
    return outcome


def _check(path: Path, overrides: list[str], what: str) -> str:
    """Run `vmpc validate`'s function on one case (see _outcome)."""
    return _outcome(lambda: cmd_validate(SimpleNamespace(recipe=str(path), overrides=overrides, show=False)),
                    path, what)


@pytest.fixture(scope="module")
def shipped():
    for path in RECIPES:  # warm up (not timed): the first validation imports torch and reads the checkpoints
        with contextlib.suppress(VmpcError), contextlib.redirect_stdout(io.StringIO()):
            cmd_validate(SimpleNamespace(recipe=str(path), overrides=[], show=False))
    return {path: read_recipe(path) for path in RECIPES}


def test_mutated_recipes_are_refused_in_one_line(tmp_path, shipped):
    rng = random.Random(SEED)
    outcomes = {"ok": 0, "error": 0}
    start = time.perf_counter()
    for case in range(CASES):
        source = rng.choice(RECIPES)
        text = _mutated_text(rng, shipped[source])
        path = tmp_path / f"case-{case:03d}.yaml"
        path.write_text(text)
        outcomes[_check(path, [], f"case {case} (seed {SEED}, from {source.name}, {path})")] += 1
    # a fuzzer that only ever hits the first check tests little: most cases fail, some still pass
    assert outcomes["error"] > CASES // 2 and outcomes["ok"] > 0, outcomes
    assert time.perf_counter() - start < 30


def test_set_strings_are_refused_in_one_line(shipped):
    rng = random.Random(SEED + 1)
    outcomes = {"ok": 0, "error": 0}
    start = time.perf_counter()
    for case in range(CASES):
        source = rng.choice(RECIPES)
        items = [_set_item(rng, shipped[source]) for _ in range(rng.randint(1, 2))]
        outcomes[_check(source, items, f"--set case {case} (seed {SEED + 1}): {source.name} {items!r:.300}")] += 1
    assert outcomes["error"] > CASES // 2, outcomes
    assert time.perf_counter() - start < 30


FILE_CASES = 60  # per file kind: truncated, flipped bytes, foreign content


def _damaged(rng: random.Random, raw: bytes) -> tuple[str, bytes]:
    kind = rng.choice(["truncated", "flipped"])
    if kind == "truncated":
        return kind, raw[:rng.randrange(len(raw))]
    damaged = bytearray(raw)
    for _ in range(rng.randint(1, 8)):
        damaged[rng.randrange(len(damaged))] ^= 1 << rng.randrange(8)
    return kind, bytes(damaged)


def test_damaged_and_malicious_checkpoints_are_refused_in_one_line(tmp_path):
    import pickle

    from test_checkpoint import Planted, trained_like

    from vmpc import checkpoint, weights

    raw = checkpoint.save(trained_like(), tmp_path / "good.pt", {}).read_bytes()
    rng = random.Random(SEED + 2)
    outcomes = {"ok": 0, "error": 0}
    for case in range(FILE_CASES):
        path = tmp_path / f"case-{case:03d}.pt"
        if case % 6 == 5:  # a pickle that would run something, raw or in torch's zip
            kind, payload = "malicious", {"format": weights.FORMAT, "x": Planted(tmp_path / "ran")}
            path.write_bytes(pickle.dumps(payload, protocol=rng.choice([2, 4, 5])))
        else:
            kind, text = _damaged(rng, raw)
            path.write_bytes(text)
        outcomes[_outcome(partial(checkpoint.load, path), path, f"checkpoint case {case} ({kind}, {path})")] += 1
    assert not (tmp_path / "ran").exists()
    assert outcomes["error"] > FILE_CASES // 2, outcomes


def test_damaged_shards_are_refused_in_one_line_even_with_a_matching_manifest(tmp_path):
    import h5py
    import numpy as np
    from test_data import write_dataset

    from vmpc.data import check as data_check
    from vmpc.data import shards as data

    rng = random.Random(SEED + 3)
    outcomes = {"ok": 0, "error": 0}
    for case in range(FILE_CASES):
        folder = tmp_path / f"case-{case:03d}"
        write_dataset(folder, [[1, 2], [3]])
        shard = folder / "shard-00000.h5"
        if case % 4 == 3:  # well-formed HDF5 whose image is of another dtype
            kind = "float image"
            with h5py.File(shard, "r+") as f:
                image = f["data/demo_1/obs/image"][()]
                del f["data/demo_1/obs/image"]
                f["data/demo_1/obs"].create_dataset("image", data=image.astype(np.float32) / 255)
        else:
            kind, text = _damaged(rng, shard.read_bytes())
            shard.write_bytes(text)
        manifest = json.loads((folder / data.MANIFEST).read_text())  # the damage past the sha256 check
        manifest["shards"][shard.name].update(sha256=data.sha256_file(shard), bytes=shard.stat().st_size)
        data.write_manifest(folder / data.MANIFEST, manifest)
        outcomes[_outcome(partial(data_check.check_dataset, folder), folder,
                          f"shard case {case} ({kind}, {shard})")] += 1
    assert outcomes["error"] > FILE_CASES // 2, outcomes
