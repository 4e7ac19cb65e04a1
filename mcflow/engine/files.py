"""Where a store keeps its bytes: a local folder, or any fsspec URL (``file://``, ``s3://``, ``gcs://``,
``memory://``...).

Both give the store the same few operations on paths relative to its root (``cas/ab/abcd...``),
with the same guarantees:

- a write is visible only when whole: a local folder writes to ``tmp/``, fsyncs and renames; an
  fsspec filesystem with a local disk (``file://``) does the same through fsspec; an object store
  (and ``memory://``) puts the whole object at once, which these stores make atomic;
- concurrent writers of one path are safe: each writes its own temporary name (host, pid and a
  random part) and the last rename or put wins, whole; the store only ever writes the same bytes
  under one name (content-addressed blobs, records of deterministic keys), so either is right.

Locks exist only where the files are on a local disk (``fcntl.flock``); a store on an object store
needs none for runs: nothing a run writes is ever rewritten with other bytes.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import uuid
from pathlib import Path
from typing import Iterator

from ..atomic import host_tag

ATOMIC_PUT = ("memory", "s3", "s3a", "gcs", "gs", "az", "abfs", "abfss", "adl", "oss", "r2")


def temp_name(name: str) -> str:
    """A temporary name for ``name`` in a store's ``tmp/``, owned by this process on this host."""
    return f"{name}.{host_tag()}-{os.getpid()}.{uuid.uuid4().hex[:8]}"


def is_url(root) -> bool:
    return isinstance(root, str) and "://" in root


def open_files(root) -> "LocalFiles | FsspecFiles":
    """The files under ``root``: a path (a local folder) or an fsspec URL."""
    return FsspecFiles(root) if is_url(root) else LocalFiles(Path(root).absolute())


class LocalFiles:
    """A folder on this machine (or a shared filesystem mounted here)."""

    def __init__(self, root: Path):
        self.root = root
        self.local: Path | None = root
        self.url = str(root)

    def _p(self, rel: str) -> Path:
        return self.root / rel if rel else self.root

    def kind(self) -> str:
        """'missing', 'dir' or 'file': what the root is."""
        p = self.root
        return "dir" if p.is_dir() else "file" if p.exists() else "missing"

    def read(self, rel: str) -> bytes:
        return self._p(rel).read_bytes()

    def write(self, rel: str, data: bytes) -> None:
        path = self._p(rel)
        tmp = self.root / "tmp" / temp_name(path.name)
        try:
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            path.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise

    def size(self, rel: str) -> int:
        return self._p(rel).stat().st_size

    def mtime(self, rel: str) -> float:
        return self._p(rel).stat().st_mtime

    def touch(self, rel: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            os.utime(self._p(rel))

    def delete(self, rel: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            self._p(rel).unlink()

    def names(self, rel: str) -> list[str]:
        try:
            return sorted(p.name for p in self._p(rel).iterdir())
        except (FileNotFoundError, NotADirectoryError):
            return []

    def isdir(self, rel: str) -> bool:
        return self._p(rel).is_dir()

    def isfile(self, rel: str) -> bool:
        return self._p(rel).is_file()

    def mkdir(self, rel: str) -> None:
        self._p(rel).mkdir(parents=True, exist_ok=True)

    def rmdir(self, rel: str) -> None:
        with contextlib.suppress(OSError):
            self._p(rel).rmdir()   # only when empty

    @contextlib.contextmanager
    def flock(self, rel: str, mode: int, on_wait) -> Iterator[None]:
        path = self._p(rel)
        with open(path, "a+") as f:
            try:
                fcntl.flock(f, mode | fcntl.LOCK_NB)
            except BlockingIOError:
                on_wait(path)
                fcntl.flock(f, mode)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)


class FsspecFiles:
    """Any filesystem fsspec can open, by URL."""

    def __init__(self, url: str):
        try:
            import fsspec
        except ImportError:   # pragma: no cover - a dependency of mcflow
            raise ValueError(f"cache {url}: a URL cache needs the fsspec package (pip install fsspec)") from None
        try:
            self.fs, path = fsspec.core.url_to_fs(url)
        except Exception as e:   # fsspec's filesystems raise what they like for a bad URL or a missing driver
            raise ValueError(f"cache {url}: {type(e).__name__}: {e}") from None
        protocols = self.fs.protocol if isinstance(self.fs.protocol, tuple) else (self.fs.protocol,)
        self.base = path.rstrip("/") or "/"
        self.local = Path(self.base) if {"file", "local"} & set(protocols) else None
        self.atomic_put = self.local is None and bool(set(ATOMIC_PUT) & set(protocols))
        if self.local is None and not self.atomic_put:
            raise ValueError(f"cache {url}: mcflow cannot tell whether {protocols[0]}:// writes a file whole or "
                             f"not at all; use a local or shared folder, or an object store "
                             f"({', '.join(p + '://' for p in ATOMIC_PUT[:5])}...)")
        self.url = url

    def _p(self, rel: str) -> str:
        return f"{self.base}/{rel}" if rel else self.base

    def kind(self) -> str:
        if self.fs.isdir(self.base):
            return "dir"
        return "file" if self.fs.exists(self.base) else "missing"

    def read(self, rel: str) -> bytes:
        try:
            return self.fs.cat_file(self._p(rel))
        except IsADirectoryError:
            raise FileNotFoundError(self._p(rel)) from None

    def write(self, rel: str, data: bytes) -> None:
        path = self._p(rel)
        if self.atomic_put:   # one put: the object appears whole or not at all
            self.fs.pipe_file(path, data)
            return
        tmp = self._p("tmp/" + temp_name(path.rsplit("/", 1)[-1]))
        try:
            with self.fs.open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            self.fs.makedirs(path.rsplit("/", 1)[0], exist_ok=True)
            self.fs.mv(tmp, path)   # a rename on a local disk
        except BaseException:
            with contextlib.suppress(OSError):
                self.fs.rm_file(tmp)
            raise

    def size(self, rel: str) -> int:
        return int(self.fs.size(self._p(rel)))

    def mtime(self, rel: str) -> float:
        return self.fs.modified(self._p(rel)).timestamp()

    def touch(self, rel: str) -> None:
        path = self._p(rel)
        try:
            self.fs.touch(path, truncate=False)
        except NotImplementedError:   # an object store: a rewrite of the same bytes is the touch
            with contextlib.suppress(FileNotFoundError):
                self.fs.pipe_file(path, self.fs.cat_file(path))
        except FileNotFoundError:
            pass

    def delete(self, rel: str) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.fs.rm_file(self._p(rel))

    def names(self, rel: str) -> list[str]:
        try:
            entries = self.fs.ls(self._p(rel), detail=False)
        except (FileNotFoundError, NotADirectoryError):
            return []
        base = self._p(rel).rstrip("/")
        return sorted(e.rstrip("/").rsplit("/", 1)[-1] for e in entries if e.rstrip("/") != base)

    def isdir(self, rel: str) -> bool:
        return self.fs.isdir(self._p(rel))

    def isfile(self, rel: str) -> bool:
        return self.fs.isfile(self._p(rel))

    def mkdir(self, rel: str) -> None:
        self.fs.makedirs(self._p(rel), exist_ok=True)

    def rmdir(self, rel: str) -> None:
        with contextlib.suppress(OSError):
            self.fs.rmdir(self._p(rel))

    def flock(self, rel: str, mode: int, on_wait):
        if self.local is not None:
            return LocalFiles(self.local).flock(rel, mode, on_wait)
        return contextlib.nullcontext()
