"""What keeps a sweep's results from being lost: one sweep per results folder, and
interrupts that cannot cut the writing of the table short.

- **The folder lock.** A sweep holds ``DIR/.sweep.lock`` (an OS file lock, released when the
  process ends, however it ends) while it runs: a second sweep into ``DIR`` at the same
  time is refused. ``DIR/sweep.json`` records which sweep the folder holds (its name and
  base scenario); a later sweep into it is refused unless it is the same sweep and
  ``resume`` is given, or ``force`` is (the earlier ``runs.parquet`` is then kept beside,
  as ``runs.replaced-<UTC time>.parquet``; a resumed sweep whose runs changed keeps it as
  ``runs.before-resume-<UTC time>.parquet``).
- **Interrupts** (``interrupts.interrupt_once``): while a sweep runs, the first SIGINT or
  SIGTERM stops it (as Ctrl-C); any further one is ignored until the finished runs are
  written.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

from ..config.sweep_file import Sweep
from ..model.errors import ScenarioError
from ..run.files import SWEEP_RUNS, SWEEP_SPEC

LOCK = ".sweep.lock"


class FolderInUse(ScenarioError):
    """A results folder that holds another sweep, or one running now (exit 2)."""


def sweep_identity(sweep: Sweep) -> str:
    """What makes a later sweep the *same* sweep: its name and base scenario (an edited
    sweep or base file stays the same sweep; its changed runs are run again on resume)."""
    return hashlib.sha256(json.dumps([sweep.name, sweep.base]).encode()).hexdigest()[:16]


def runs_digest(sweep: Sweep) -> str:
    """The digest of a sweep's run keys (equal: exactly the same runs)."""
    return hashlib.sha256(" ".join(sorted(r.key for r in sweep.runs)).encode()).hexdigest()[:16]


def _recorded(out_dir: Path) -> tuple[str | None, str, str | None]:
    """The identity, name and runs digest ``out_dir/sweep.json`` records (None: unreadable)."""
    try:
        doc = json.loads((out_dir / SWEEP_SPEC).read_text(encoding="utf-8"))
        name = str(doc["name"])
        identity = doc.get("identity") or sweep_identity(Sweep(name, str(doc["base"])))
        return identity, name, doc.get("runs_digest")
    except (OSError, ValueError, KeyError, TypeError):
        return None, "?", None


def _has_results(out_dir: Path) -> bool:
    runs = out_dir / "runs"
    return (out_dir / SWEEP_RUNS).is_file() or (runs.is_dir() and any(runs.iterdir()))


def _keep_beside(out_dir: Path, why: str, move: bool) -> None:
    """Keep the current runs.parquet as ``runs.<why>-<UTC time>.parquet``."""
    old = out_dir / SWEEP_RUNS
    if not old.is_file():
        return
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = out_dir / f"runs.{why}-{stamp}.parquet"
    if move:
        os.replace(old, target)
    else:
        shutil.copy2(old, target)


def check_owner(out_dir: Path, sweep: Sweep, resume: bool, force: bool) -> None:
    """FolderInUse unless ``sweep`` may write into ``out_dir`` (see the module's text). A
    table another sweep (or an earlier version of this one) wrote is kept beside."""
    if not _has_results(out_dir) and not (out_dir / SWEEP_SPEC).is_file():
        return
    theirs, name, their_runs = _recorded(out_dir)
    same = theirs == sweep_identity(sweep)
    if force:
        if not (resume and same):
            _keep_beside(out_dir, "replaced", move=True)
        return
    if theirs is None:
        raise FolderInUse(
            f"{out_dir}: holds results of no readable sweep.json; give another --out, or "
            "--force to write there anyway"
        )
    if not same:
        raise FolderInUse(
            f"{out_dir}: holds another sweep ({name!r}); give another --out, or --force to "
            "replace it (its runs.parquet is kept beside)"
        )
    if not resume and _has_results(out_dir):
        raise FolderInUse(
            f"{out_dir}: holds this sweep already; --resume finishes it, --force runs it again"
        )
    if their_runs != runs_digest(sweep):  # an edited sweep: its new table drops old rows
        _keep_beside(out_dir, "before-resume", move=False)


@contextlib.contextmanager
def folder_lock(out_dir: Path) -> Iterator[None]:
    """Hold ``out_dir``'s sweep lock; FolderInUse when another process holds it."""
    import fcntl

    out_dir.mkdir(parents=True, exist_ok=True)
    fd = os.open(out_dir / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderInUse(
                f"{out_dir}: another sweep is running in this folder now; wait for it to "
                "end, or give another --out"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        os.close(fd)  # closing releases the lock
