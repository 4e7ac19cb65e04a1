"""Content-addressed on-disk cache.

Layout of a store root (``./.mcflow`` by default)::

    mcflow-cache.json    the marker: this folder is an mcflow cache (written first)
    cas/ab/abcdef...     blobs, named by the XXH3-128 of their bytes
    keys/12/1234...json  records: a node (or frame) key -> the blob it produced
    files/...json        memo of file content hashes by (path, size, mtime, inode)
    runs/<graph>.json    the last run of each graph, for ``mcflow explain``
    outputs/...json      the files mcflow wrote outside the cache, with their content hashes
    locks/, tmp/

Every write goes to ``tmp/``, is fsynced and renamed into place, so a kill at
any instant leaves either the old state or the new one.  Every blob read is
checked against its name; a record carries its own checksum.  A corrupt
entry raises :class:`CorruptEntry` (the engine recomputes it); it is never
returned.

The store only ever deletes what it can tell it made: names of its own patterns inside its
own folders of a root that carries the marker.  A folder that holds anything else is never
taken for a cache.  Runs hold the store's lock shared; ``clean`` holds it alone, so it never
removes what a run in progress is writing or about to read.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import stat
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from ..log import warn
from ..hashing import hash_bytes, hash_file, hash_path, hash_struct
from .store_maintenance import MARKER, SUBDIRS, TMP_NAME, Maintenance, NotACache, listdir  # noqa: F401 - re-exported

RECORD_VERSION = 1


class CorruptEntry(Exception):
    """A cache entry failed its checksum (it has been removed)."""

    def __init__(self, what: str, digest: str):
        super().__init__(f"cache entry {what} {digest[:12]} is corrupt")
        self.what, self.digest = what, digest

    def __reduce__(self):   # raised in a worker process, re-raised here
        return type(self), (self.what, self.digest)


@dataclass(frozen=True)
class Record:
    """What a key produced: the blob ``data`` plus the blobs it refers to."""

    key: str
    data: str
    kind: str = "value"
    refs: tuple[tuple[str, int], ...] = ()
    extra: dict | None = None




def default_root() -> Path:
    """The store root: ``$MCFLOW_CACHE`` or ``./.mcflow`` of the working directory."""
    env = os.environ.get("MCFLOW_CACHE")
    return Path(env) if env else Path.cwd() / ".mcflow"


class Store(Maintenance):
    """A content-addressed store rooted at ``root`` (created on first write)."""

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = Path(root) if root is not None else default_root()
        self.root = self.root.absolute()
        self._made: set[Path] = set()
        self._claimed = False

    # -- the root ----------------------------------------------------------
    def is_cache(self) -> bool:
        """Whether the root is an mcflow cache: it has the marker, or it is one made before the
        marker existed: nothing but an mcflow cache's folders, holding nothing but names of the
        cache's own patterns, at least one entry among them."""
        if (self.root / MARKER).is_file():
            return True
        try:
            names = {p.name for p in self.root.iterdir()}
        except (FileNotFoundError, NotADirectoryError):
            return False
        return (bool(names) and names <= set(SUBDIRS) and all((self.root / n).is_dir() for n in names)
                and not self._foreign() and (any(self._blobs()) or any(True for _ in self.records())))

    def claim(self) -> None:
        """Make the root a cache (marker first), or refuse a folder that holds anything else."""
        if self._claimed:
            return
        if self.root.exists() and not self.root.is_dir():
            raise NotACache(f"cache {self.root} is a file, not a folder; give a new or empty folder with --cache")
        if not (self.root / MARKER).is_file():
            legacy = self.root.is_dir() and any(self.root.iterdir())
            if legacy and not self.is_cache():
                raise NotACache(f"{self.root} is not an mcflow cache (it holds other files and no {MARKER}); "
                                f"give a new or empty folder with --cache")
            self.root.mkdir(parents=True, exist_ok=True)
            self._claimed = True   # what follows writes into the root
            if legacy:
                self._adopt_outputs()
            body = json.dumps({"mcflow": "cache", "version": RECORD_VERSION}).encode()
            tmp = self.root / f".{MARKER}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
            tmp.write_bytes(body)
            os.replace(tmp, self.root / MARKER)
        self._claimed = True

    # -- low level -------------------------------------------------------
    def _dir(self, *parts: str) -> Path:
        d = self.root.joinpath(*parts)
        if d not in self._made:
            self.claim()
            d.mkdir(parents=True, exist_ok=True)
            self._made.add(d)
        return d

    def _atomic_write(self, path: Path, data: bytes) -> None:
        tmp = self._dir("tmp") / f"{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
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

    def blob_path(self, digest: str) -> Path:
        return self.root / "cas" / digest[:2] / digest

    def _record_path(self, key: str) -> Path:
        return self.root / "keys" / key[:2] / f"{key}.json"

    # -- blobs -------------------------------------------------------------
    def put_blob(self, data: bytes) -> str:
        """Store bytes; return their digest.  Idempotent."""
        digest = hash_bytes(data)
        path = self.blob_path(digest)
        if not path.exists() or path.stat().st_size != len(data):
            self._dir("cas", digest[:2])
            self._atomic_write(path, data)
        return digest

    def get_blob(self, digest: str) -> bytes:
        """Read a blob and verify it; :class:`CorruptEntry` if it does not match."""
        path = self.blob_path(digest)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise CorruptEntry("blob (missing)", digest) from None
        if hash_bytes(data) != digest:
            self._discard(path)
            raise CorruptEntry("blob", digest)
        return data

    def has_blob(self, digest: str, size: int | None = None) -> bool:
        try:
            st = self.blob_path(digest).stat()
        except FileNotFoundError:
            return False
        return size is None or st.st_size == size

    def blob_size(self, digest: str) -> int:
        return self.blob_path(digest).stat().st_size

    def _discard(self, path: Path) -> None:
        with contextlib.suppress(FileNotFoundError):
            path.unlink()

    # -- records -------------------------------------------------------------
    def put_record(self, rec: Record) -> None:
        body = {"v": RECORD_VERSION, "key": rec.key, "data": rec.data, "kind": rec.kind,
                "refs": [list(r) for r in rec.refs], "extra": rec.extra}
        body["check"] = hash_struct(body)
        self._dir("keys", rec.key[:2])
        self._atomic_write(self._record_path(rec.key), json.dumps(body, sort_keys=True).encode())

    def drop_record(self, key: str) -> None:
        """Forget ``key`` (its blobs go at the next ``clean``)."""
        self._discard(self._record_path(key))

    def get_record(self, key: str, *, verify_refs: bool = True) -> Record | None:
        """The record for ``key``, or None if absent, corrupt, or its blobs are gone.

        A record whose data blob is missing or whose referenced blobs have the
        wrong size is treated as absent (and a corrupt record is deleted with a
        warning), so the caller recomputes.
        """
        path = self._record_path(key)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            return None
        try:
            body = json.loads(raw)
            check = body.pop("check")
            ok = check == hash_struct(body) and body.get("key") == key
        except (ValueError, KeyError, TypeError, AttributeError):
            ok = False
        if not ok:
            warn(f"cache record {key[:12]} is corrupt; it will be recomputed")
            self._discard(path)
            return None
        rec = Record(key=key, data=body["data"], kind=body["kind"],
                     refs=tuple((d, int(n)) for d, n in body["refs"]), extra=body["extra"])
        if verify_refs:
            if not self.has_blob(rec.data):
                return None
            for d, n in rec.refs:
                if not self.has_blob(d, n):
                    if self.has_blob(d):
                        warn(f"cache entry {d[:12]} is truncated; it will be recomputed")
                        self._discard(self.blob_path(d))
                    return None
        return rec

    def touch(self, key: str) -> None:
        """Mark a record as used now (for ``clean --older-than``)."""
        with contextlib.suppress(FileNotFoundError):
            os.utime(self._record_path(key))

    # -- files ---------------------------------------------------------------
    def file_hash(self, path: str | os.PathLike) -> str:
        """Content hash of a file or folder, memoised by (path, size, mtime, inode).

        Only regular files and folders are read: a FIFO, socket or device (``/dev/zero``) would
        block or never end, so it raises :class:`ValueError`.
        """
        p = Path(path).absolute()
        st = p.stat()
        if stat.S_ISDIR(st.st_mode):
            return hash_path(p, self.file_hash)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{p} is {_kind(st.st_mode)}, not a file or folder; mcflow reads regular files only")
        stamp = [str(p), st.st_size, st.st_mtime_ns, st.st_ino]
        memo = self.root / "files" / f"{hash_struct(str(p))}.json"
        try:
            m = json.loads(memo.read_bytes())
            if m["stamp"] == stamp:
                return m["hash"]
        except (FileNotFoundError, ValueError, KeyError, TypeError):
            pass
        digest = hash_file(p)
        self._dir("files")
        self._atomic_write(memo, json.dumps({"stamp": stamp, "hash": digest}).encode())
        return digest

    def _adopt_outputs(self) -> None:
        """A cache made before outputs were recorded: its writers' records name the files they
        wrote, with content hashes; those still as written are recorded as mcflow's."""
        for _, body in self.records():
            for path, digest in ((body.get("extra") or {}).get("outputs") or {}).items():
                with contextlib.suppress(OSError, ValueError):
                    if self.file_hash(path) == digest:
                        self.put_output(path, digest)

    # -- what mcflow wrote outside the cache -------------------------------------
    def _output_path(self, path: Path) -> Path:
        return self.root / "outputs" / f"{hash_struct(['mcflow.Output/1', str(path)])}.json"

    def put_output(self, path: str | os.PathLike, digest: str) -> None:
        """Record that mcflow wrote ``path`` with content hash ``digest``."""
        p = Path(path).absolute()
        self._dir("outputs")
        self._atomic_write(self._output_path(p), json.dumps({"path": str(p), "hash": digest}).encode())

    def wrote(self, path: str | os.PathLike) -> bool:
        """Whether ``path`` holds exactly what mcflow last wrote there (by this store's record)."""
        p = Path(path).absolute()
        try:
            m = json.loads(self._output_path(p).read_bytes())
            return m["path"] == str(p) and self.file_hash(p) == m["hash"]
        except (OSError, ValueError, KeyError, TypeError):
            return False

    # -- run manifests ---------------------------------------------------------
    def put_json(self, kind: str, name: str, obj: Any) -> None:
        self._dir(kind)
        self._atomic_write(self.root / kind / f"{name}.json", json.dumps(obj, sort_keys=True).encode())

    def get_json(self, kind: str, name: str) -> Any | None:
        try:
            return json.loads((self.root / kind / f"{name}.json").read_bytes())
        except (FileNotFoundError, ValueError):
            return None

    # -- locking -----------------------------------------------------------------
    @contextlib.contextmanager
    def _flock(self, name: str, mode: int, waiting: str) -> Iterator[None]:
        path = self._dir("locks") / f"{name}.lock"
        with open(path, "a+") as f:
            try:
                fcntl.flock(f, mode | fcntl.LOCK_NB)
            except BlockingIOError:
                warn(waiting.format(path=path))
                fcntl.flock(f, mode)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    def lock(self, name: str) -> contextlib.AbstractContextManager[None]:
        """Hold an exclusive lock named ``name`` (waits, saying so, if another run holds it)."""
        return self._flock(name, fcntl.LOCK_EX, "waiting for another mcflow run that holds {path}")

    @contextlib.contextmanager
    def using(self) -> Iterator[None]:
        """Use the store (shared with other runs, never during a ``clean``); stale temporaries of
        killed runs are removed on the way in."""
        with self._flock("store", fcntl.LOCK_SH, "waiting for `mcflow clean` to finish ({path})"):
            self._remove_stale_tmp()
            yield

    def _remove_stale_tmp(self) -> None:
        from ..atomic import pid_alive

        tmp = self.root / "tmp"
        for p in listdir(tmp):
            m = TMP_NAME.match(p.name)
            if m and not pid_alive(int(m.group(1))):
                self._discard(p)




def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


