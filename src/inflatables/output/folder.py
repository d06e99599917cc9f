"""The output folder of a run: checked before computing, held while the run lasts, written
whole or not at all, and never at the expense of files inflatables did not write.

A run first **reserves** its folder (:func:`reserve`): the folder (or the nearest folder
above it that exists) must be a directory this process can write in, a folder that exists
must be empty or one written by the same inflatables command (our ``inputs.json`` names
the command; a rerun replaces its own outputs, while another command's outputs, a
calibration's ``material.json`` under a design, say, are never replaced: that run is
refused), and no other run may hold it: a lock file ``.NAME.lock`` beside it (a POSIX
lock, released by the system when the process ends, however it ends) is taken for the
whole run, and a second run into the same folder is refused with the process that holds
it. With the lock held, temporary folders of earlier runs that were killed
(``.NAME.inflatables-*`` beside it) are removed.

Outputs are then written into a fresh temporary sibling and **published**
(:meth:`Reservation.publish`): a new folder is renamed into place; into an existing one
the files of the previous run (listed in its ``inputs.json``) are replaced and every other
file is kept. A journal (``.inflatables-publishing.json``) names what is being replaced,
so a run killed while publishing is finished cleanly by the next one. Folders are created
with the permissions the umask gives (not the 700 of a private temporary folder). If
writing fails at the end (a full disk), the outputs are written to a folder in the
system's temporary directory instead and the error says where.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from .. import interrupts

MARKER = "inputs.json"
JOURNAL = ".inflatables-publishing.json"
#: Folders this process holds: POSIX locks do not conflict within one process.
_HELD: set[Path] = set()


class OutputError(RuntimeError):
    """The output folder cannot be used (bad input: nothing was computed or written)."""


class OutputWriteError(RuntimeError):
    """The outputs could not be written where asked; ``rescued`` is where they are."""

    def __init__(self, message: str, rescued: Path | None):
        super().__init__(message)
        self.rescued = rescued


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: Folders written before every command signed its outputs with ``inputs.json`` (the
#: shipped atlases among them): the command, the file that marks them and keys it holds.
_UNSIGNED = (
    ("sweep", "sweep.json", ("bounds", "outcomes", "results_schema")),
    ("design", "design.json", ("targets", "atlas", "reachable")),
)


def _read_json(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def owner(folder: Path) -> str | None:
    """The inflatables command that wrote ``folder`` (``"design"``, ``"export cad"``, ...),
    ``""`` for one of ours that does not say (written by inflatables 0.6 or earlier), or
    None if inflatables did not write it."""
    marker = _read_json(folder / MARKER)
    if marker is not None and marker.get("tool") == "inflatables":
        return str(marker.get("command") or "")
    for command, name, keys in _UNSIGNED:
        data = _read_json(folder / name)
        if data is not None and all(k in data for k in keys):
            return command
    return None


def _is_ours(folder: Path) -> bool:
    return owner(folder) is not None


def _writable_dir(folder: Path, what: str) -> None:
    """Raise OutputError unless entries can be created in the directory ``folder``."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".inflatables-probe-", dir=folder)
    except OSError as exc:
        raise OutputError(f"{what}: cannot write in {folder} ({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def _existing_ancestor(path: Path, what: str) -> Path:
    """The nearest folder at or above ``path`` that exists; OutputError if it is a file."""
    for folder in (path, *path.parents):
        if folder.exists():
            if not folder.is_dir():
                raise OutputError(f"{what}: {folder} is a file, not a folder")
            return folder
    return Path(".")


def check_output_folder(
    out: str | Path, what: str = "--out", command: str | None = None
) -> Path:
    """Fail early (before any computation) unless ``out`` can be written and replaced:
    by the run of ``command`` (an inflatables command's name), a folder written by
    another command is refused, so that its outputs are not replaced."""
    out = Path(out)
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"{what} {out}: exists and is not a folder")
        if any(p.name != JOURNAL for p in out.iterdir()):
            wrote = owner(out)
            if wrote is None:
                raise OutputError(
                    f"{what} {out}: the folder exists, is not empty and was not written by "
                    "inflatables; choose a new folder or empty it"
                )
            if command is not None and wrote and wrote != command:
                listed = _manifest(out)
                files = ", ".join(sorted(listed - {MARKER})[:4]) if listed else "its files"
                raise OutputError(
                    f"{what} {out}: holds the outputs of `inflatables {wrote}` ({files}"
                    f"{', ...' if listed and len(listed) > 5 else ''}), which this "
                    f"`inflatables {command}` run would replace; choose another folder, or "
                    "remove them first"
                )
        _writable_dir(out, f"{what} {out}")
        _writable_dir(out.parent, f"{what} {out}")
    else:
        _writable_dir(_existing_ancestor(out.parent, f"{what} {out}"), f"{what} {out}")
    return out


def check_cache_folder(cache: str | Path, what: str = "--cache") -> Path:
    """Fail early unless ``cache`` is (or can be made) a folder this process can write in."""
    cache = Path(cache)
    if cache.exists():
        if not cache.is_dir():
            raise OutputError(f"{what} {cache}: exists and is not a folder")
        _writable_dir(cache, f"{what} {cache}")
    else:
        _writable_dir(_existing_ancestor(cache.parent, f"{what} {cache}"), f"{what} {cache}")
    return cache


def _manifest(folder: Path) -> set[str] | None:
    """The entries a previous run wrote in ``folder`` (None if it did not list them)."""
    ours: set[str] = set()
    listed = False
    journal = folder / JOURNAL
    if journal.exists():  # a publish that was killed: everything it named is ours
        try:
            ours |= set(json.loads(journal.read_text())["ours"])
            listed = True
        except (OSError, ValueError, KeyError, TypeError):
            pass
    try:
        files = json.loads((folder / MARKER).read_text()).get("files")
    except (OSError, ValueError, AttributeError):
        files = None
    if isinstance(files, list):
        ours |= {str(f) for f in files} | {MARKER}
        listed = True
    return ours if listed else None


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


class Reservation:
    """A locked output folder for one run (see the module docstring)."""

    def __init__(self, out: Path, command: str | None = None):
        self.out = out
        self.command = command  # signed into the outputs' inputs.json (see :meth:`publish`)
        self.kept: list[str] = []  # user files renamed because an output took their name
        self._fd: int | None = None
        self._made: list[Path] = []

    # -- the lock --------------------------------------------------------------------
    @property
    def lock_path(self) -> Path:
        return self.out.parent / f".{self.out.name}.lock"

    def _make_parents(self) -> None:
        missing = [p for p in (self.out.parent, *self.out.parent.parents) if not p.exists()]
        for folder in reversed(missing):
            folder.mkdir(mode=0o777)
            self._made.append(folder)

    def acquire(self) -> Reservation:
        key = self.out.resolve()
        if key in _HELD:
            raise OutputError(
                f"--out {self.out}: another inflatables run (in this process, {os.getpid()}) "
                "is writing this folder; wait for it to finish or choose another folder"
            )
        self._make_parents()
        while True:
            try:
                fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                self._unmake_parents()
                raise OutputError(f"--out {self.out}: cannot lock it ({exc.strerror})") from None
            try:  # a POSIX lock belongs to this process: forked workers do not inherit it
                fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                self._unmake_parents()
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    raise OutputError(
                        f"--out {self.out}: another inflatables run (process {holder}) is "
                        "writing this folder; wait for it to finish or choose another folder"
                    ) from None
                raise OutputError(f"--out {self.out}: cannot lock it ({exc})") from None
            try:  # the file may have been removed by the run that held it: lock the new one
                same = os.fstat(fd).st_ino == os.stat(self.lock_path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd
        _HELD.add(key)
        self._clean_stale()
        return self

    def release(self) -> None:
        if self._fd is not None:
            try:
                self.lock_path.unlink()
            except FileNotFoundError:
                pass
            os.close(self._fd)
            self._fd = None
            _HELD.discard(self.out.resolve())
        self._unmake_parents()

    def _unmake_parents(self) -> None:
        for folder in reversed(self._made):  # only the ones this run made, if still empty
            try:
                folder.rmdir()
            except OSError:
                break
        self._made = []

    def __enter__(self) -> Reservation:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # -- temporaries ----------------------------------------------------------------------
    def _temporary_pattern(self) -> re.Pattern:
        return re.compile(rf"^\.{re.escape(self.out.name)}\.inflatables-\d+-\w+$")

    def _clean_stale(self) -> None:
        """Remove the temporary folders of earlier runs into this folder (they were
        killed: the lock is ours), including those of inflatables 0.1 (``.NAME.xxxxxxxx``
        holding only our files)."""
        pattern = self._temporary_pattern()
        legacy = re.compile(rf"^\.{re.escape(self.out.name)}\.[a-z0-9_]{{8}}$")
        ours = re.compile(r".*\.(csv|png|svg|json|html|vtu|pvd)$|^vtu$")
        for entry in self.out.parent.iterdir():
            if not entry.is_dir():
                continue
            if pattern.match(entry.name) or (
                legacy.match(entry.name) and all(ours.match(p.name) for p in entry.iterdir())
            ):
                shutil.rmtree(entry, ignore_errors=True)

    def _stage(self) -> Path:
        tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.inflatables-{os.getpid()}-",
                                    dir=self.out.parent))  # fmt: skip
        tmp.chmod(0o777 & ~_umask())
        return tmp

    # -- writing ----------------------------------------------------------------------------
    def publish(self, write: Callable[[Path], None]) -> Path:
        """``write(folder)`` the outputs into a temporary folder, then put them in place.

        A failure of ``write`` that is not about the disk (a bug, a bad value) removes the
        temporary folder and propagates. An OSError while writing or publishing writes
        the outputs again into a folder of the system's temporary directory and raises
        :class:`OutputWriteError` saying where.
        """
        tmp = None
        try:
            interrupts.check()  # a run stopped by Ctrl-C or SIGTERM writes nothing
            tmp = self._stage()
            write(tmp)
            self._sign(tmp)
            interrupts.check()
            self._publish(tmp)
            return self.out
        except OSError as exc:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            rescued = self._rescue(write)
            where = f"; the outputs were written to {rescued} instead" if rescued else (
                "; they could not be written anywhere")  # fmt: skip
            raise OutputWriteError(f"could not write {self.out}: {exc}{where}", rescued) from exc
        except BaseException:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _sign(self, folder: Path) -> None:
        """The outputs' ``inputs.json`` (the one ``write`` made, or a new one) names the
        command and lists every file beside it (the manifest a later run replaces)."""
        marker = _read_json(folder / MARKER) if (folder / MARKER).exists() else None
        if marker is None:
            from ..version import __version__

            marker = {"tool": "inflatables", "version": __version__}
        if self.command is not None:
            marker["command"] = self.command
        marker.pop("files", None)
        marker["files"] = sorted(p.name for p in folder.iterdir() if p.name != MARKER)
        (folder / MARKER).write_text(json.dumps(marker, indent=2))

    def _rescue(self, write: Callable[[Path], None]) -> Path | None:
        try:
            folder = Path(tempfile.mkdtemp(prefix=f"inflatables-{self.out.name}-"))
            folder.chmod(0o777 & ~_umask())
            write(folder)
            self._sign(folder)
            return folder
        except OSError:
            return None

    def _publish(self, tmp: Path) -> None:
        out = self.out
        if not out.exists():
            tmp.rename(out)
            return
        new = sorted(p.name for p in tmp.iterdir())
        old = _manifest(out)
        replaced = set(new) if old is None else old
        journal = out / JOURNAL
        journal.write_text(json.dumps({"ours": sorted(replaced | set(new))}))
        for name in sorted(replaced):
            if name != JOURNAL:
                _remove(out / name)
        for name in new:
            dest = out / name
            if dest.exists() or dest.is_symlink():  # a user's file with an output's name
                keep = out / f"{name}.kept"
                i = 1
                while keep.exists():
                    keep, i = out / f"{name}.kept{i}", i + 1
                dest.rename(keep)
                self.kept.append(keep.name)
            (tmp / name).rename(dest)
        journal.unlink()
        tmp.rmdir()


def reserve(out: str | Path, command: str | None = None) -> Reservation:
    """Check ``out`` (:func:`check_output_folder`) and lock it for this run of ``command``
    (the inflatables command's name, signed into the outputs; None: an API caller)."""
    return Reservation(check_output_folder(out, command=command), command).acquire()


def write_atomically(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all: into a temporary file beside it
    (named for this process), then renamed over it; the temporary file is removed if the
    write fails."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            tmp.write_text(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_marker(folder: Path, inputs: dict) -> None:
    """``inputs.json``: the inputs, the provenance, the files written beside it (the
    manifest a later run replaces), and the mark of a folder we wrote. Write it last."""
    files = sorted(p.name for p in folder.iterdir() if p.name != MARKER)
    text = json.dumps({**inputs, "files": files}, indent=2, default=_json_default)
    (folder / MARKER).write_text(text)


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
