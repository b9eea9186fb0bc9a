"""The console on stderr that the commands print progress and outcomes to."""

from rich.console import Console

__all__ = ["console"]

console = Console(stderr=True)
