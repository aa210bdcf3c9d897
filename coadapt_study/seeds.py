"""Seed bounds: what stable-baselines3 accepts, and the room derived seeds need.

SB3 seeds numpy's legacy ``RandomState`` (and the env's), which takes 0 .. 2**32 - 1. Seeds derived from a
command's ``--seed`` must stay inside that range too: every block of a session trains from the
session's seed (:data:`SESSION_SEED_MAX`), as the PPO-only baseline of that seed does, so that a
session and its baseline are paired; a simulation's participants use ``seed * 1000 + index``
(:data:`SIMULATION_SEED_MAX`). Commands check their seeds against these bounds before anything runs.
"""

from __future__ import annotations

#: The largest seed SB3 accepts.
SEED_MAX = 2**32 - 1
#: The largest seed of a session (every block is seeded with it).
SESSION_SEED_MAX = SEED_MAX
#: The largest simulated cohort (participant ids P01..P999).
MAX_COHORT = 999
#: Participant ``i``'s session seed is ``seed * SIMULATION_SEED_STRIDE + i``.
SIMULATION_SEED_STRIDE = 1000
#: The largest ``--seed`` of a simulation: every participant's session seed within SESSION_SEED_MAX.
SIMULATION_SEED_MAX = (SESSION_SEED_MAX - (MAX_COHORT - 1)) // SIMULATION_SEED_STRIDE
