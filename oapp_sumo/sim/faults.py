"""Failures that are neither the user's input nor a bug of ours (imports nothing heavy: the
CLI catches them)."""

from __future__ import annotations

__all__ = ["PlannerError"]


class PlannerError(Exception):
    """The planner raised or returned something unusable: the planner's fault, reported in
    one line naming it; the run keeps its summary and the CLI exits with status 1."""

    exit_status = 1
