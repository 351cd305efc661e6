"""A weighted sum of costs: `cost: {type: weighted-sum, terms: [{type: expected-distance}, {type: approach,
weight: 2}]}`. Each term is any registered cost, built from its own options (everything in the term but
`type` and `weight`, default weight 1); the sum reads the plan when any term does."""

from __future__ import annotations

from typing import Any

from pydantic import Field, field_validator
from torch import Tensor

from vmpc import registry
from vmpc.config import validate_config
from vmpc.errors import ConfigError
from vmpc.interfaces import ComponentConfig, PlanningCost

MAX_TERMS = 16


def split_term(index: int, term: Any) -> tuple[str, float, dict]:
    """(type, weight, the term's own options) of terms[index]; ConfigError naming terms.<index>.<key>."""
    if not isinstance(term, dict):
        raise ConfigError(f"terms.{index}", f"must be a mapping with a 'type' (got {type(term).__name__})")
    options = dict(term)
    name, weight = options.pop("type", None), options.pop("weight", 1.0)
    if not isinstance(name, str):
        raise ConfigError(f"terms.{index}.type", "missing: name a cost (`vmpc list` shows them)")
    if isinstance(weight, bool) or not isinstance(weight, int | float) or not 0 <= weight < float("inf"):
        raise ConfigError(f"terms.{index}.weight", f"must be a finite number >= 0 (got {str(weight)[:40]})")
    return name, float(weight), options


def term_config(index: int, term: Any) -> tuple[float, type, ComponentConfig]:
    """(weight, cost class, its validated config) of terms[index]; ConfigError naming terms.<index>.<key>."""
    name, weight, options = split_term(index, term)
    try:
        cls = registry.get_class("cost", name)
        return weight, cls, validate_config(cls.Config, options)
    except ConfigError as exc:
        raise ConfigError(f"terms.{index}.{exc.key}" if exc.key else f"terms.{index}", exc.message) from None


class WeightedSum(PlanningCost):
    name = "weighted-sum"

    class Config(ComponentConfig):
        terms: list[Any] = Field(..., min_length=1, max_length=MAX_TERMS,
                                 description="the costs summed: each {type: COST, weight: W (default 1), "
                                             "...the cost's own options}")

        @field_validator("terms")
        @classmethod
        def _terms_build(cls, terms: list) -> list:
            for index, term in enumerate(terms):
                term_config(index, term)
            return terms

    def __init__(self, config: WeightedSum.Config):
        self.config = config
        configs = [term_config(i, t) for i, t in enumerate(config.terms)]  # validated once more, built once
        self.terms = [(weight, cls(options)) for weight, cls, options in configs]  # [(weight, cost), ...]
        self.reads_plan = any(cost.reads_plan for _, cost in self.terms)

    def attach(self, env, task) -> None:
        for _, cost in self.terms:
            if cost.reads_plan:
                cost.attach(env, task)

    def __call__(self, pixel_dists, goals, weights=None, *, actions=None, state=None) -> Tensor:  # (B,)
        total = 0.0
        for weight, cost in self.terms:
            plan = {"actions": actions, "state": state} if cost.reads_plan else {}
            total = total + weight * cost(pixel_dists, goals, weights, **plan)
        return total
