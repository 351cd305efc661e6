"""Thread counts follow the cores that other work leaves free."""

from __future__ import annotations

import os

import pytest
import torch

from vmpc.errors import ConfigError
from vmpc.runtime import threads


@pytest.fixture
def machine(monkeypatch):
    def set_machine(cores: int, load: float):
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(cores)))
        monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    return set_machine


@pytest.mark.parametrize(("cores", "load", "free"), [(2, 0.1, 2), (2, 0.9, 1), (2, 1.6, 1), (2, 5.0, 1),
                                                     (16, 3.4, 13), (16, 0.0, 16)])
def test_free_cores_are_the_cores_less_the_load(machine, cores, load, free):
    machine(cores, load)
    assert threads.free_cores() == free


def test_workers_share_the_free_cores(machine):
    machine(16, 4.0)
    assert threads.cores_per_worker(4) == 3
    assert threads.cores_per_worker(32) == 1


def test_set_threads_defaults_to_the_free_cores_and_takes_an_explicit_count(machine):
    before = torch.get_num_threads()
    try:
        machine(2, 1.2)
        assert threads.set_threads(None) == 1 and torch.get_num_threads() == 1
        assert threads.set_threads(2) == 2 and torch.get_num_threads() == 2
        with pytest.raises(ConfigError, match="--threads"):
            threads.set_threads(0)
    finally:
        torch.set_num_threads(before)
