"""Output folders that never destroy a user's files, and the CSV/JSON writers.

A run's files are written into a hidden temporary folder and moved into place only when every
file is written; if anything fails (an error, Ctrl-C, SIGTERM), the temporary folder is removed
and the target is left as it was. What ``--out`` may be (:class:`OutputFolder`):

* a folder that does not exist yet: created, whole, in one rename;
* an earlier drake-acrobot output (it holds the ``.drake-acrobot.json`` list of its files, and
  nothing else): replaced whole, in one atomic exchange (Linux ``renameat2``);
* an empty folder: the files are moved into it;
* a folder holding anything else (a user's files): refused, unless ``force``: then the run's
  files are moved into it one by one, replacing only files of the same names; every other
  file stays.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import math
import os
import shutil
import signal
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from .errors import OutputError

MARKER = ".drake-acrobot.json"
"""The file in every output folder that lists its files (so a later run may replace it)."""


def _foreign(folder: Path) -> list[str]:
    """The entries of ``folder`` that no earlier drake-acrobot run wrote (all of them if it
    holds no list of its outputs): empty for an earlier output and nothing else."""
    entries = sorted(p.name for p in folder.iterdir())
    try:
        listed = set(json.loads((folder / MARKER).read_text())["files"]) | {MARKER}
    except (OSError, ValueError, KeyError, TypeError):
        return entries
    return [name for name in entries if name not in listed]


def _short(text: str, most: int = 80) -> str:
    """``text`` cut to ``most`` characters for an error message."""
    return text if len(text) <= most else text[:most] + "..."


def _contains(folder: Path, path: Path) -> bool:
    """Whether ``path`` is ``folder`` or lies inside it."""
    try:
        path.relative_to(folder)
        return True
    except ValueError:
        return False


class OutputFolder:
    """Where a run writes, checked when made (so bad input fails before any work).

    ``mode`` is "new" (the folder does not exist), "replace" (an earlier drake-acrobot output,
    swapped whole), "into" (an empty folder, the current one, or with ``force`` a user's: the
    files are moved into it one by one). Raises OutputError (one sentence) for a path that
    cannot be an output folder or a user's folder without ``force``.
    """

    def __init__(self, out: str | os.PathLike, *, force: bool = False, option: str = "--out"):
        text = os.fspath(out)
        if not text.strip():
            raise OutputError(f"{option} must name a folder, got an empty path")
        self.path = Path(os.path.abspath(text))
        self.force = force
        try:
            self._inspect(option, text)
        except OSError as err:
            raise OutputError(f"cannot write {option} {_short(text)}: {err.strerror or err}"
                              ) from None
        self.tmp = self._make_tmp(option, text)

    def _inspect(self, option: str, shown: str) -> None:
        """Set ``mode`` and ``empty`` from what the folder holds now."""
        path, force = self.path, self.force
        if path.exists() and not path.is_dir():
            raise OutputError(f"{option} {shown} exists and is not a folder")
        if path.is_dir():
            try:
                entries = sorted(p.name for p in path.iterdir())
            except OSError as err:
                raise OutputError(f"cannot read {option} {shown}: {err.strerror}") from None
            inside = _contains(path, Path(os.getcwd()))
            foreign = _foreign(path)
            self.empty = not entries
            if not entries:
                self.mode = "into"
            elif not foreign and not inside:
                self.mode = "replace"
            elif force:
                self.mode = "into"
            else:
                what = ("an earlier drake-acrobot output holding the current folder" if not
                        foreign else
                        f"files that are not an earlier drake-acrobot output ({foreign[0]!r}"
                        f"{f' and {len(foreign) - 1} more' if len(foreign) > 1 else ''})")
                raise OutputError(f"{option} {shown} holds {what}; choose a new folder, or pass "
                                  "--force to write into it (its other files are kept)")
        else:
            self.mode, self.empty = "new", True

    def for_failure(self) -> OutputFolder:
        """Where a failed run's ``result.json`` goes without destroying anything: this folder if
        it is new or was empty, else (its temporary folder discarded) the sibling folder
        ``<name>.failed`` (replaced if an earlier failure's, else ``<name>.failed-2``, ...)."""
        if self.empty:
            return self
        self.discard()
        for k in range(1, 1000):
            suffix = ".failed" if k == 1 else f".failed-{k}"
            try:
                return OutputFolder(self.path.with_name(self.path.name + suffix))
            except OutputError:
                continue
        raise OutputError(f"no free folder for the failed run's result beside {self.path}")

    def _make_tmp(self, option: str, shown: str) -> Path:
        """The hidden temporary folder the run writes into; made now, so that a folder that
        cannot be written fails before any work."""
        path = self.path
        where = path if self.mode == "into" else path.parent
        try:
            where.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{path.name or 'out'}.tmp-", dir=where))
        except OSError as err:
            raise OutputError(f"cannot write {option} {_short(shown)}: {err.strerror or err}"
                              ) from None
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; the result should not be
        return tmp

    def discard(self) -> None:
        """Remove the temporary folder (a failed or interrupted run)."""
        shutil.rmtree(self.tmp, ignore_errors=True)

    def commit(self) -> Path:
        """Move the temporary folder's files into place (see the class docstring), with
        SIGINT and SIGTERM held until it is done; no temporaries stay behind either way."""
        files = sorted(p.name for p in self.tmp.iterdir())
        (self.tmp / MARKER).write_text(json.dumps({"tool": "drake-acrobot", "files": files})
                                       + "\n")
        held = {signal.SIGINT, signal.SIGTERM}
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            if self.mode == "new":
                os.rename(self.tmp, self.path)
            elif self.mode == "replace":
                _exchange(self.tmp, self.path)
                shutil.rmtree(self.tmp, ignore_errors=True)  # now the earlier output
            else:
                listed = set(files)
                old = self.path / MARKER
                if old.exists():  # keep listing what earlier runs wrote here
                    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
                        listed |= set(json.loads(old.read_text())["files"])
                (self.tmp / MARKER).write_text(json.dumps(
                    {"tool": "drake-acrobot", "files": sorted(listed)}) + "\n")
                for name in files + [MARKER]:
                    target = self.path / name
                    if target.is_dir() and not (self.tmp / name).is_dir():
                        raise OutputError(f"{target} is a folder; it was left as it is")
                    os.replace(self.tmp / name, target)
        except OSError as err:
            raise OutputError(f"cannot write {self.path}: {err.strerror or err}") from None
        finally:
            if self.tmp.exists():
                shutil.rmtree(self.tmp, ignore_errors=True)
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        return self.path


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> None:
    """Swap two folders atomically (Linux ``renameat2(RENAME_EXCHANGE)``); where that is not
    available, two renames (``b`` aside, ``a`` into place, the old one back where ``a`` was)."""
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None:
        if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
            raise OSError(code, os.strerror(code), str(b))
    aside = a.with_name(a.name + "-old")
    os.rename(b, aside)
    try:
        os.rename(a, b)
    except OSError:
        os.rename(aside, b)
        raise
    os.rename(aside, a)


@contextlib.contextmanager
def atomic_output_dir(out: str | os.PathLike | OutputFolder, *, force: bool = False
                      ) -> Iterator[Path]:
    """Yield a temporary folder; when the block ends without error its files go into ``out``
    (an :class:`OutputFolder`, or a path checked as one now); on any error or interrupt the
    temporary folder is removed and ``out`` is left as it was."""
    folder = out if isinstance(out, OutputFolder) else OutputFolder(out, force=force)
    try:
        yield folder.tmp
    except BaseException:
        folder.discard()
        raise
    folder.commit()


SWEEP = "sweep.json"
STORE = "cases.jsonl"


class SweepFolder:
    """The output folder of a resumable sweep: made (or found) at once, so that every case's
    result can be kept in it as it arrives (``store``, JSON lines); the sweep's other files go
    in whole at the end (:meth:`finish`). ``identity`` (plain JSON: the chain, the controller,
    the protocol) is kept in ``sweep.json``: the same command on the same folder resumes the
    sweep; a folder holding another sweep, another command's output or a user's files is
    refused (the last unless ``force``)."""

    def __init__(self, out: str | os.PathLike, identity: dict, *, force: bool = False,
                 option: str = "--out"):
        text = os.fspath(out)
        if not text.strip():
            raise OutputError(f"{option} must name a folder, got an empty path")
        self.path = Path(os.path.abspath(text))
        identity = json.loads(json.dumps(_jsonable(identity)))
        try:
            self.resumed = self._open(identity, force, option, text)
        except OSError as err:
            raise OutputError(f"cannot write {option} {_short(text)}: {err.strerror or err}"
                              ) from None

    def _open(self, identity, force, option, shown) -> bool:
        path = self.path
        if path.exists() and not path.is_dir():
            raise OutputError(f"{option} {shown} exists and is not a folder")
        if path.is_dir() and any(path.iterdir()):
            foreign = _foreign(path)
            if (path / SWEEP).exists() and not foreign:
                if json.loads((path / SWEEP).read_text()) != identity:
                    raise OutputError(f"{option} {shown} holds a sweep of another chain, "
                                      "controller or protocol; choose a new folder")
                return True
            if not foreign:
                raise OutputError(f"{option} {shown} holds an earlier drake-acrobot output of "
                                  "another command; choose a new folder")
            if not force:
                raise OutputError(f"{option} {shown} holds files that are not an earlier "
                                  f"drake-acrobot output ({foreign[0]!r}); choose a new "
                                  "folder, or pass --force to write into it (its other files "
                                  "are kept)")
        path.mkdir(parents=True, exist_ok=True)
        (path / SWEEP).write_text(json.dumps(identity, indent=2) + "\n")
        self._mark(incomplete=True)
        return False

    @property
    def store(self) -> Path:
        return self.path / STORE

    def _mark(self, incomplete: bool, files: Sequence[str] = ()) -> None:
        listed = {SWEEP, STORE, *files}
        old = self.path / MARKER
        if old.exists():
            with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
                listed |= set(json.loads(old.read_text())["files"])
        marker = {"tool": "drake-acrobot", "files": sorted(listed), "incomplete": incomplete}
        tmp = self.path / f".{MARKER}.tmp"
        tmp.write_text(json.dumps(marker) + "\n")
        os.replace(tmp, old)

    @contextlib.contextmanager
    def finish(self) -> Iterator[Path]:
        """Yield a temporary folder inside the sweep's; its files are moved in, each whole,
        when the block ends without error, and the sweep is marked complete."""
        tmp = Path(tempfile.mkdtemp(prefix=".finish.tmp-", dir=self.path))
        try:
            yield tmp
            names = sorted(p.name for p in tmp.iterdir())
            for name in names:
                os.replace(tmp / name, self.path / name)
            self._mark(incomplete=False, files=names)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


def state_header(n_links: int, actuated_joints: Sequence[int] = ()) -> list[str]:
    """``t, q1..qn, v1..vn, u<j>..`` column names."""
    cols = ["t"] + [f"q{i}" for i in range(1, n_links + 1)]
    cols += [f"v{i}" for i in range(1, n_links + 1)]
    return cols + [f"u{j}" for j in actuated_joints]


def write_csv(path: Path, header: Sequence[str], columns: Sequence[np.ndarray]) -> Path:
    """Write equal-length columns (1-D or 2-D arrays stacked side by side) as CSV."""
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    if data.shape[1] != len(header):
        raise ValueError(f"{len(header)} header names for {data.shape[1]} columns")
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.10g")
    return path


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf
    return value


def write_csv_rows(path: Path, rows: Sequence[dict]) -> Path:
    """Write dicts as CSV, a column per key of the first (lists joined by spaces)."""
    import csv

    columns = list(rows[0]) if rows else []
    with open(path, "w", newline="", encoding="utf-8") as out:
        writer = csv.writer(out)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([" ".join(f"{v:.6g}" for v in row[c]) if isinstance(row[c], list)
                             else row[c] for c in columns])
    return path


def write_json(path: Path, data: dict) -> Path:
    """Write ``data`` as indented JSON; NaN and infinities become null."""
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")
    return path
