"""pytest's configuration of the suite: the hypothesis profiles (``ci`` when CI is set, else
``dev``; ``HYPOTHESIS_PROFILE=thorough`` for long runs). The helpers the tests share are in
``helpers.py``."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", max_examples=200, deadline=None, derandomize=True)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.register_profile("thorough", max_examples=5000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
