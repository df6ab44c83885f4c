"""A sweep's grid (:mod:`marsecli.stages.sweep`): its seeds parsed, its tasks listed once each
(controller × trajectory × subject × seed), and the entries given more than once."""

import math
from itertools import product

from marsecli.control import catalogue
from marsecli.errors import InputError
from marsecli.settings import MAX_SEED

__all__ = ["MAX_TASKS", "parse_seeds", "seed_text", "sweep_grid"]

#: The most tasks one sweep's grid may hold (split a larger study into several sweeps).
MAX_TASKS = 100_000


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``0,3,7`` and ranges ``0-199`` (inclusive), comma-separated, in order (a seed
    given twice is there twice: the grid merges it); at most :data:`MAX_TASKS` of them."""
    spans: list[tuple[int, int]] = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        first, dash, last = part.partition("-")
        try:
            low, high = int(first), int(last if dash else first)
        except ValueError:
            raise InputError(
                f"the seeds are whole numbers from 0 to {MAX_SEED} and ranges like 0-199, not "
                f"'{text}'",
                remedy="seeds",
            ) from None
        if low < 0 or high < 0 or high > MAX_SEED:
            raise InputError(
                f"the seed {low if low < 0 else high} is out of range; seeds "
                f"run from 0 to {MAX_SEED}",
                remedy="seeds",
            )
        if high < low:
            raise InputError(f"the seed range {part} runs backwards; write {high}-{low}")
        spans.append((low, high))
    if not spans:
        raise InputError("a sweep needs at least one seed", remedy="seeds")
    count = sum(high - low + 1 for low, high in spans)
    if count > MAX_TASKS:
        raise InputError(
            f"the seeds '{text}' are {count}; a sweep runs at most {MAX_TASKS} tasks "
            "(split it into several sweeps)",
            remedy="seeds",
        )
    return [seed for low, high in spans for seed in range(low, high + 1)]


def _unique(values: list) -> tuple[list, list]:
    """``values`` without repeats (first appearance kept) and the repeated ones."""
    seen: set = set()
    repeated = [v for v in values if v in seen or seen.add(v)]
    return list(dict.fromkeys(values)), list(dict.fromkeys(repeated))


def sweep_grid(
    controllers: list[str], trajectories: list[str], subjects: list[str], seeds: list[int]
) -> tuple[list[dict], dict]:
    """The grid's tasks and the entries given more than once (merged: each runs once; repeated
    seeds as ranges)."""
    for controller in controllers:  # an unknown name is refused with the nearest
        catalogue.entry(controller)
    if not (controllers and trajectories and subjects and seeds):
        raise InputError("a sweep needs at least one controller, trajectory, subject and seed")
    axes, merged = {}, {}
    for name, values in (
        ("controllers", controllers),
        ("trajectories", trajectories),
        ("subjects", subjects),
        ("seeds", seeds),
    ):
        axes[name], repeated = _unique(list(values))
        if repeated:
            merged[name] = seed_text(repeated) if name == "seeds" else repeated
    size = math.prod(len(v) for v in axes.values())
    if size > MAX_TASKS:
        raise InputError(
            f"the grid has {size} tasks ({' x '.join(str(len(v)) for v in axes.values())}); a "
            f"sweep runs at most {MAX_TASKS} (split it into several sweeps)"
        )
    grid = [
        {
            "task": f"{c}|{t}|{s}|{seed}",
            "controller": c,
            "trajectory": t,
            "subject": s,
            "seed": seed,
        }
        for c, t, s, seed in product(*axes.values())
    ]
    return grid, merged


def seed_text(seeds: list[int]) -> str:
    """Seeds as sorted ranges (``0-3,7``), each once: the grid attribute stays small for any
    grid."""
    spans: list[list[int]] = []
    for seed in sorted(set(seeds)):
        if spans and seed == spans[-1][1] + 1:
            spans[-1][1] = seed
        else:
            spans.append([seed, seed])
    return ",".join(str(a) if a == b else f"{a}-{b}" for a, b in spans)
