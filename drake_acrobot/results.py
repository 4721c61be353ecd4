"""Output folders that appear whole or not at all, and the CSV/JSON writers.

Everything for one run is written into a hidden temporary folder beside the
target, which is renamed into place only when every file is written. If
anything fails, the temporary folder is removed and an existing target is left
as it was.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from .errors import ProblemError


@contextlib.contextmanager
def atomic_output_dir(out: str | Path) -> Iterator[Path]:
    """Yield a temporary folder; on success it replaces ``out`` in one rename.

    Raises ProblemError if ``out`` exists and is not a folder.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ProblemError(f"output path {out} exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; the result should not be
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        out.rename(old / out.name)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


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


def write_json(path: Path, data: dict) -> Path:
    """Write ``data`` as indented JSON; NaN and infinities become null."""
    path.write_text(json.dumps(_jsonable(data), indent=2) + "\n")
    return path
