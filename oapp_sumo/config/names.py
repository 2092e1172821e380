"""The one rule for names that become folder names (scenario and study names)."""

from __future__ import annotations

import re

NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
NAME_RULE = "letters, digits, '.', '_' or '-', starting with a letter or digit"


def check_name(owner: str, value: object) -> None:
    """Raise ValueError (``owner`` like ``Scenario.name``) unless ``value`` follows the rule."""
    if not isinstance(value, str) or not NAME_RE.match(value):
        raise ValueError(f"{owner} must be {NAME_RULE}, got {value!r}")


def safe_name(text: str, default: str = "scenario") -> str:
    """``text`` made into an allowed name (other characters become '_')."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", text).lstrip("._-")
    return name or default
