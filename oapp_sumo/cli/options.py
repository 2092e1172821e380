"""Options that more than one command takes, declared once (click decorators)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

Decorator = Callable[[Callable[..., Any]], Callable[..., Any]]


def out_option(
    help: str = "Output folder (default: a new folder under runs/).", metavar: str | None = None
) -> Decorator:
    """``--out DIR`` (parameter ``out_dir``); the command says where its default goes."""
    return click.option(
        "--out",
        "out_dir",
        type=click.Path(path_type=Path),
        default=None,
        metavar=metavar,
        help=help,
    )


def workers_option(
    help: str = "Runs at a time, one process each (default: the number of cores).",
) -> Decorator:
    """``--workers N`` (at least 1; default None: :func:`oapp_sumo.exec.pool.default_workers`)."""
    return click.option("--workers", type=click.IntRange(min=1), default=None, help=help)


quiet_option: Decorator = click.option(
    "--quiet", is_flag=True, help="No progress bar and no summary line."
)
"""``--quiet``: no progress bar and no summary line."""
