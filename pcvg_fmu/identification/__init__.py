"""Friction identification (Section 5.2 of Chen et al., 2024)."""
from ._all import *  # noqa: F401,F403  (split into modules below)
from ._all import __all__  # noqa: F401
