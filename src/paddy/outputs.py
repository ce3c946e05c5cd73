"""Output files written whole or not at all, and output folders that never mix two runs.

`atomic_path` hands out a temporary name beside the target and renames it onto the target
(`os.replace`, atomic within one filesystem) only once the file is complete and synced, so a
reader finds the previous file or the whole new one, never a half-written one. `OutputFolder`
is what a command writes into: it removes the files the command writes before the run and
again if the run fails, so the files a reader finds there are all from one successful run.

Failures to write become `ConfigError` naming the path (the `--out` a user gave is the
setting to fix).
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType
from typing import TextIO

from paddy.errors import ConfigError

TEMP_MARK = ".tmp-"
"""Temporary files are named `.<stem>.tmp-<hex><suffix>` beside their target."""


def _temp_name(path: Path, token: str = "*") -> Path:
    # the suffix stays last, so writers that pick a format from it (savefig) still can
    return path.with_name(f".{path.stem}{TEMP_MARK}{token}{path.suffix}")


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path` for the block to write; renamed onto `path` when the
    block ends normally, removed when it raises.

    An `OSError` (no such folder, not a folder, disk full, ...) becomes a `ConfigError`
    naming `path`.
    """
    path = Path(path)
    temp = _temp_name(path, secrets.token_hex(4))
    try:
        yield temp
        with temp.open("rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(temp, path)
    except OSError as exc:
        _remove(temp)
        raise ConfigError(f"cannot write {path}: {_reason(exc)}") from exc
    except BaseException:
        _remove(temp)
        raise


def _remove(temp: Path) -> None:
    with contextlib.suppress(OSError):  # never there, or its folder is gone: nothing to undo
        temp.unlink()


@contextlib.contextmanager
def atomic_open(path: str | Path, *, newline: str | None = None) -> Iterator[TextIO]:
    """A text file (UTF-8) that appears at `path` only when the block ends normally
    (`atomic_path`); `newline` as for `open` ('' for the csv module)."""
    with atomic_path(path) as temp:
        try:
            fh = temp.open("x", encoding="utf-8", newline=newline)
        except OSError as exc:
            raise ConfigError(f"cannot write {path}: {_reason(exc)}") from exc
        with fh:
            yield fh


def write_text_atomic(path: str | Path, text: str) -> None:
    """`Path.write_text`, but `path` holds the old text or all of `text`, never a part."""
    with atomic_open(path) as fh:
        fh.write(text)


class OutputFolder:
    """The `--out` folder of one command run, holding only that run's files.

    Used as a context manager: entering creates the folder and removes the files of
    `names` (and temporaries a killed run left of them); leaving with an exception removes
    those files again, so a failed run leaves none behind, neither the previous run's nor
    its own partial set. `inputs` (files the run reads, e.g. `out/route.csv` simulated into
    `out/`) are never removed. Other files in the folder are left alone.
    """

    def __init__(self, path: str | Path, names: Iterable[str], *,
                 inputs: Iterable[str | Path] = ()) -> None:
        self.path = Path(path)
        self.names = tuple(names)
        self._inputs = {Path(p).resolve() for p in inputs}

    def __truediv__(self, name: str) -> Path:
        if name not in self.names:
            raise ValueError(f"{name!r} is not one of this command's outputs {self.names}")
        return self.path / name

    def __enter__(self) -> OutputFolder:
        if self.path.exists() and not self.path.is_dir():
            raise ConfigError(f"output folder {self.path} is a file, not a folder")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create output folder {self.path}: {_reason(exc)}") from exc
        self.clear()
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        if kind is not None:
            with contextlib.suppress(ConfigError):  # the run's own error says more
                self.clear()

    def clear(self) -> None:
        """Remove this command's files (not the inputs) and their leftover temporaries."""
        doomed = [self.path / name for name in self.names]
        for name in self.names:
            doomed += self.path.glob(_temp_name(Path(name)).name)
        for path in doomed:
            if path.resolve() in self._inputs:
                continue
            try:
                path.unlink(missing_ok=True)
            except OSError as exc:
                raise ConfigError(
                    f"cannot remove the previous run's {path}: {_reason(exc)}"
                ) from exc
