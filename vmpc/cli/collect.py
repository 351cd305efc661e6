"""`vmpc collect RECIPE`: random-pushing (or planned) episodes into a dataset folder of HDF5 shards."""

from __future__ import annotations

import signal

from vmpc.data.check import check_dataset, format_stats
from vmpc.data.collect import check_collect_recipe, collect, format_summary
from vmpc.outputs import claim
from vmpc.recipe import with_options
from vmpc.runtime.compiling import compile_by_default
from vmpc.runtime.log import show_progress


def main_collect(recipe, args) -> int:
    """`vmpc collect RECIPE [--episodes N] [--workers N] [--out DIR]`."""
    recipe = with_options(recipe, "collect", args, ("episodes", "workers"), paths=("out",))
    config, policy = check_collect_recipe(recipe)
    claim(config.out, "collect", force=getattr(args, "force", False), resume=True,
          key="--out" if getattr(args, "out", None) else "collect.out")
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        with compile_by_default(True):  # a planner (collect.planner) plans many times: compiling pays
            print(format_summary(collect(dict(recipe.data["env"]), config, policy=policy, progress=show_progress())))
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


def main_data_check(args) -> int:
    """`vmpc data check DIR`: verify a dataset and print its statistics. A damaged dataset raises DataError
    (the CLI prints the one-line message and exits 2)."""
    print(format_stats(check_dataset(args.dir)))
    return 0


def _interrupt(signum, frame):
    """SIGTERM stops a collection like Ctrl-C: finished episodes are written, workers are shut down quietly."""
    raise KeyboardInterrupt
