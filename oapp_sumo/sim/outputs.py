"""Where ``oapp-sumo run`` writes: a fresh run folder, filled in a temporary sibling and
moved into place when the run ends, so that a folder holds one run's files, never a mix.
"""

from __future__ import annotations

import contextlib
import gzip
import os
import shutil
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from oapp_sumo.config.loader import UserError
from oapp_sumo.config.run_folder import CONFIG_FILE, ENCOUNTER_FILE, SUMMARY_FILE, TRACE_FILE
from oapp_sumo.sim.interrupt import signals_held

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
        with signals_held():  # a second Ctrl-C waits until the folder is in place
            if any(stage.iterdir()) and _free(out):
                _name_final_folder(stage, out)
                os.rename(stage, out)
            else:
                shutil.rmtree(stage, ignore_errors=True)
        raise
    with signals_held():  # a signal now is handled once the folder is in place
        _name_final_folder(stage, out)
        if not _free(out):
            raise UserError(f"--out: {out} appeared during the run; the run's files are in {stage}")
        os.rename(stage, out)


#: [bytes] space set aside for ``summary.json`` when a run starts, so that a disk that fills
#: up during the run still takes the summary
SUMMARY_RESERVE_BYTES = 16 * 1024


def reserve(path: Path, size: int = SUMMARY_RESERVE_BYTES) -> Path:
    """Set ``size`` bytes aside for ``path`` in a hidden sibling (written and synced, so
    the blocks are allocated); :func:`write_reserved` writes into them."""
    spare = path.with_name(f".{path.name}.reserve")
    with spare.open("wb") as f:
        f.write(b" " * size)
        f.flush()
        os.fsync(f.fileno())
    return spare


def write_reserved(path: Path, text: str) -> None:
    """Write ``path`` into the space :func:`reserve` set aside (overwritten in place, cut
    to length, renamed): it needs no free space if the text fits. Without a reservation, or
    if the text is larger, it is written as usual."""
    data = text.encode("utf-8")
    spare = path.with_name(f".{path.name}.reserve")
    if spare.is_file() and len(data) <= spare.stat().st_size:
        with spare.open("r+b") as f:
            f.write(data)
            f.truncate(len(data))
        os.replace(spare, path)
        return
    path.write_bytes(data)
    spare.unlink(missing_ok=True)


def fcd_problem(path: Path) -> str | None:
    """What is wrong with the FCD file SUMO wrote at ``path`` (None: it is complete).

    SUMO does not report a write error (a full disk) of its outputs; a complete file ends
    as its format does: ``</fcd-export>`` (.xml, and .xml.gz decompressed to its end), a
    newline (.csv), the ``PAR1`` footer (.parquet)."""
    path = Path(path)
    if path.exists() and not path.is_file():
        return "it is not a regular file, so it cannot be checked"
    if not path.is_file():
        return "SUMO wrote no file"
    size = path.stat().st_size
    name = str(path)
    try:
        if name.endswith(".xml.gz"):
            tail = b""
            with gzip.open(path, "rb") as f:
                while block := f.read(1 << 20):
                    tail = (tail + block)[-64:]
        else:
            with path.open("rb") as f:
                f.seek(max(size - 64, 0))
                tail = f.read()
    except (OSError, EOFError, zlib.error) as exc:
        return f"it cannot be read to its end ({exc})"
    if name.endswith((".xml", ".xml.gz")):
        ok = tail.rstrip().endswith(b"</fcd-export>")
    elif name.endswith(".csv"):
        ok = tail.endswith(b"\n")
    else:  # .parquet
        ok = tail.endswith(b"PAR1")
    return None if ok else f"it ends after {size} bytes, incomplete (a full disk?)"
