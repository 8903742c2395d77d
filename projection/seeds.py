"""The seed limit of a projection: every noise stream is seeded from one non-negative integer.

Light on purpose (neither numpy nor pybullet): the command line checks `--seed` with it.
"""

from __future__ import annotations

MAX_SEED = 2**63 - 1
"""The largest seed (numpy's SeedSequence takes non-negative integers)."""


def check_seed(seed: int) -> None:
    """Raise ValueError unless `seed` is an integer in 0..MAX_SEED."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"seed {seed!r} is not an integer in 0..{MAX_SEED}")
