"""Shared test set-up: the hypothesis profiles the fuzz tests run under.

CI runs the ``ci`` profile (few examples, each under a deadline, so nothing that hangs goes
unnoticed and the suite stays quick). ``LIM2N_FUZZ=long`` (or ``--hypothesis-profile long``)
runs many more examples for a deliberate fuzzing session.
"""

from __future__ import annotations

import os
from datetime import timedelta

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=timedelta(seconds=5),
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long",
    max_examples=2000,
    deadline=timedelta(seconds=30),
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("LIM2N_FUZZ", "ci"))
