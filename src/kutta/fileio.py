"""Atomic file writes (a reader never sees a half-written file, a killed writer leaves none)
and the one reader of kutta's TOML files.

Each writer writes to a temporary file in the destination's directory, flushes it to disk
and renames it over the destination, which is atomic on POSIX file systems.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
import tomllib
import zipfile
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import numpy as np

from kutta.errors import ParameterError, SimulationError


def _file_mode() -> int:
    """The mode ``open()`` gives a new file here: 0666 less the process's umask."""
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


_FILE_MODE = _file_mode()


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on a clean exit, rename it onto ``path``.

    ``mode`` is ``"w"`` (text, UTF-8) or ``"wb"``. If the block raises, the temporary
    file is removed and ``path`` is left as it was.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _FILE_MODE)  # mkstemp makes 0600; results are for others to read too
        encoding = None if "b" in mode else "utf-8"
        with os.fdopen(fd, mode, encoding=encoding) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp_name)
        raise


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_open(path, "w") as handle:
        handle.write(text)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_open(path, "wb") as handle:
        handle.write(data)


def write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write ``obj`` as indented, strict JSON to ``path`` atomically.

    Raises:
        SimulationError: if ``obj`` holds NaN or an infinity (strict JSON has neither; a
            non-finite result is a failed computation, not a number to record). Nothing
            is written; the message names the first such entry.
    """
    try:
        text = json.dumps(obj, indent=2, sort_keys=True, allow_nan=False)
    except ValueError:
        where = _non_finite_entry(obj, "")
        raise SimulationError(
            f"refusing to write {path}: {where or 'an entry'} is not a finite number"
        ) from None
    write_text(path, text + "\n")


def _non_finite_entry(obj: Any, where: str) -> str | None:
    """The key path (``a.b[2]``) of the first NaN or infinity in ``obj``, or None."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return where or "the value"
    if isinstance(obj, dict):
        for key, value in obj.items():
            found = _non_finite_entry(value, f"{where}.{key}" if where else str(key))
            if found:
                return found
    if isinstance(obj, list | tuple):
        for index, value in enumerate(obj):
            found = _non_finite_entry(value, f"{where}[{index}]")
            if found:
                return found
    return None


def append_text(path: str | os.PathLike[str], text: str) -> None:
    """Append ``text`` to the log file ``path`` in one write (no fsync).

    For logs that are also rewritten atomically from a checkpoint (``metrics.csv``): a
    writer killed mid-append leaves at most a torn last line, which the next atomic
    rewrite replaces.
    """
    with open(path, "a", encoding="utf-8") as handle:
        handle.write(text)


def read_json_object(path: str | os.PathLike[str], description: str = "file") -> dict[str, Any]:
    """The JSON object in ``path``; ParameterError naming the file if it is not one."""
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ParameterError(f"cannot read the {description} {path}: {error}") from None
    if not isinstance(value, dict):
        raise ParameterError(f"the {description} {path} must hold a JSON object")
    return value


def save_npz(path: str | os.PathLike[str], **arrays: Any) -> None:
    """Save arrays to a compressed ``.npz`` file atomically (no pickled objects)."""
    _write_npz(path, np.savez_compressed, arrays)


def save_npz_stored(path: str | os.PathLike[str], **arrays: Any) -> None:
    """:func:`save_npz` without compression: for large arrays written often (a replay
    buffer of 300k transitions: 0.03 s instead of 0.9 s, 15 MB instead of 12 MB), read
    back by the same :func:`load_npz`."""
    _write_npz(path, np.savez, arrays)


def _write_npz(path: str | os.PathLike[str], save: Any, arrays: dict[str, Any]) -> None:
    buffer = io.BytesIO()
    save(buffer, **arrays)
    write_bytes(path, buffer.getvalue())


def load_npz(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Load every array of an ``.npz`` file into memory, refusing pickled objects.

    Raises:
        ParameterError: naming the file, if it is missing, truncated, not an ``.npz``
            archive, or holds object (pickled) arrays.
    """
    try:
        with open(path, "rb") as handle:  # closed on every error below, too
            data = np.load(handle, allow_pickle=False)
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise ValueError("a single .npy array, not an .npz archive")
            with data:
                return {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise ParameterError(f"{path} does not exist") from None
    except ValueError as error:
        if "pickle" in str(error) or "Object arrays" in str(error):
            reason = "not an .npz archive of plain arrays (object or pickled data is refused)"
        else:
            reason = f"not a readable .npz archive ({error})"
        raise ParameterError(f"{path} is {reason}") from None
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as error:
        raise ParameterError(f"{path} is damaged or truncated ({error})") from None


def read_toml(path: str | os.PathLike[str], description: str) -> dict[str, Any]:
    """The TOML document at ``path`` as a dictionary.

    Raises ParameterError if the file does not exist (``"<description> <path> does not
    exist"``) or is not valid UTF-8 TOML.
    """
    file = Path(path)
    try:
        return tomllib.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"{description} {file} does not exist") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ParameterError(f"{file}: not a valid TOML file ({error})") from None


def read_toml_table(
    path: str | os.PathLike[str], table: str, description: str, contents: str
) -> dict[str, Any]:
    """The ``[table]`` table of the TOML file at ``path`` (see :func:`read_toml`).

    Raises ParameterError ``"<path>: expected a [table] table <contents>"`` if the file
    has no such table.
    """
    values = read_toml(path, description).get(table)
    if not isinstance(values, dict):
        raise ParameterError(f"{Path(path)}: expected a [{table}] table {contents}")
    return values
