"""Where ``oapp-sumo run`` writes: a fresh run folder, filled in a temporary sibling and
moved into place when the run ends, so that a folder holds one run's files, never a mix.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.run_folder import CONFIG_FILE, ENCOUNTER_FILE, SUMMARY_FILE, TRACE_FILE

#: the files a run writes into its folder (``--fcd`` must not name one of them)
RUN_OUTPUTS = (TRACE_FILE, SUMMARY_FILE, CONFIG_FILE, "ssm.xml", ENCOUNTER_FILE)


def check_new_out(out: Path) -> None:
    """Refuse an ``--out`` that already holds something (a run never overwrites one)."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise UserError(f"--out: {out} exists; choose a new --out or remove it")


def check_out_usable(out: Path, option: str = "--out") -> None:
    """Refuse a folder that cannot be made: below a file, on a read-only or virtual file
    system (``/proc``), without permission. The folders above it are created; a probe
    folder is made beside it and removed again, so a run fails now, not at its end."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"{option}: {out} is a file, not a folder; choose a new {option}")
    parent = out.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = parent / f".{out.name}.probe-{os.getpid()}"
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        where = f" ({exc.filename})" if exc.filename and str(exc.filename) != str(out) else ""
        raise UserError(
            f"{option}: {out}: cannot create a folder there: {exc.strerror or exc}{where}"
        ) from None


def check_fcd_target(fcd_path: Path, out: Path) -> None:
    """Refuse an ``--fcd`` that would overwrite one of the run's own outputs."""
    fcd = Path(fcd_path).absolute()
    if fcd.parent.resolve() == Path(out).absolute().resolve() and fcd.name in RUN_OUTPUTS:
        raise UserError(
            f"--fcd: value '{fcd_path}' is not allowed; {fcd.name} is one of the run's own "
            f"outputs in {out} ({', '.join(RUN_OUTPUTS)}); choose another file name"
        )


def _is_within(path: Path, folder: Path) -> bool:
    try:
        path.absolute().relative_to(folder.absolute())
    except ValueError:
        return False
    return True


def staged_path(path: Path | None, out: Path, stage: Path) -> Path | None:
    """``path`` as it is while the run writes into ``stage`` instead of ``out``."""
    if path is None or not _is_within(path, out):
        return path
    return stage / Path(path).absolute().relative_to(Path(out).absolute())


def _retarget(value: Any, old: list[str], new: list[str]) -> Any:
    if isinstance(value, dict):
        return {k: _retarget(v, old, new) for k, v in value.items()}
    if isinstance(value, list):
        return [_retarget(v, old, new) for v in value]
    if isinstance(value, str):
        for o, n in zip(old, new, strict=True):
            if value == o or value.startswith(o + os.sep):
                return n + value[len(o) :]
    return value


def _name_final_folder(stage: Path, out: Path) -> None:
    """Rewrite the paths ``config.yaml`` records in ``stage`` to name ``out``."""
    cfg = stage / CONFIG_FILE
    if not cfg.is_file():
        return
    data = yaml.safe_load(cfg.read_text(encoding="utf-8"))
    old = [str(stage.absolute()), str(stage)]
    new = [str(out.absolute()), str(out)]
    cfg.write_text(yaml.safe_dump(_retarget(data, old, new), sort_keys=False), encoding="utf-8")


def _free(out: Path) -> bool:
    """Whether ``out`` may be taken (absent; an empty folder is removed)."""
    if out.is_dir() and not out.is_symlink():
        with contextlib.suppress(OSError):
            out.rmdir()  # only succeeds if empty
    return not os.path.lexists(out)


@contextlib.contextmanager
def staged_run_folder(out: Path) -> Iterator[Path]:
    """Yield a temporary sibling ``.<name>.tmp-<pid>`` of ``out`` to write the run into.

    When the block ends it becomes ``out``; after a failure too (the summary says how the
    run ended), unless something took ``out`` meanwhile or nothing was written.
    """
    out = Path(out)
    check_new_out(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = out.parent / f".{out.name}.tmp-{os.getpid()}"
    if stage.exists():
        shutil.rmtree(stage)
    stage.mkdir()
    try:
        yield stage
    except BaseException:
        if any(stage.iterdir()) and _free(out):
            _name_final_folder(stage, out)
            os.rename(stage, out)
        else:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    _name_final_folder(stage, out)
    if not _free(out):
        raise UserError(f"--out: {out} appeared during the run; the run's files are in {stage}")
    os.rename(stage, out)
