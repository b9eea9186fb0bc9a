"""``seahelm scenarios``: the bundled scenarios."""

from __future__ import annotations

from seahelm.scenario import bundled_scenarios, load_scenario

__all__ = ["scenarios"]


def scenarios() -> None:
    """List the bundled scenarios."""
    for name, path in bundled_scenarios().items():
        sc = load_scenario(path)
        print(f"{name:24s} {sc.description}")
