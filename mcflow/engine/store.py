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
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from ..log import warn
from ..hashing import hash_bytes, hash_file, hash_path, hash_struct
from .files import LocalFiles, is_url, open_files
from .store_maintenance import MARKER, SUBDIRS, TMP_NAME, Maintenance, NotACache  # noqa: F401 - re-exported

RECORD_VERSION = 1
_CLAIMING = threading.RLock()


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




def default_root() -> Path | str:
    """The store root: ``$MCFLOW_CACHE`` (a folder or an fsspec URL) or ``./.mcflow`` of the working directory."""
    env = os.environ.get("MCFLOW_CACHE")
    return (env if is_url(env) else Path(env)) if env else Path.cwd() / ".mcflow"


class Store(Maintenance):
    """A content-addressed store rooted at ``root``: a folder, or an fsspec URL (see
    :mod:`mcflow.engine.files`); created on first write."""

    def __init__(self, root: str | os.PathLike | None = None):
        root = root if root is not None else default_root()
        self.files = open_files(root if is_url(root) else Path(root).absolute())
        # A folder's root is its Path; a URL cache's is its URL (its local path for file://).
        self.root: Path | str = self.files.local if isinstance(self.files, LocalFiles) else self.files.url
        self._made: set[str] = set()
        self._claimed = False

    @property
    def local_root(self) -> Path | None:
        """The folder on this machine that holds the cache, if there is one (not on an object store)."""
        return self.files.local

    # -- the root ----------------------------------------------------------
    def is_cache(self) -> bool:
        """Whether the root is an mcflow cache: it has the marker, or it is one made before the
        marker existed: nothing but an mcflow cache's folders, holding nothing but names of the
        cache's own patterns, at least one entry among them."""
        if self.files.isfile(MARKER):
            return True
        names = set(self.files.names(""))
        return (bool(names) and names <= set(SUBDIRS) and all(self.files.isdir(n) for n in names)
                and not self._foreign() and (any(self._blobs()) or any(True for _ in self.records())))

    def claim(self) -> None:
        """Make the root a cache (marker first), or refuse a folder that holds anything else."""
        if self._claimed:
            return
        with _CLAIMING:   # threads sharing this store wait until the marker is written
            if not self._claimed:
                self._claim()

    def _claim(self) -> None:
        kind = self.files.kind()
        if kind == "file":
            raise NotACache(f"cache {self.root} is a file, not a folder; give a new or empty folder with --cache")
        if not self.files.isfile(MARKER):
            # A root holding only tmp/ with mcflow's temporaries is a cache another writer is making.
            making = all(TMP_NAME.match(n) for n in self.files.names("tmp"))
            legacy = kind == "dir" and bool(set(self.files.names("")) - ({"tmp"} if making else set()))
            if legacy and not self.is_cache():
                raise NotACache(f"{self.root} is not an mcflow cache (it holds other files and no {MARKER}); "
                                f"give a new or empty folder with --cache")
            self.files.mkdir("")
            self.files.mkdir("tmp")
            self._claimed = True   # what follows writes into the root
            if legacy:
                self._adopt_outputs()
            self.files.write(MARKER, json.dumps({"mcflow": "cache", "version": RECORD_VERSION}).encode())
        self._claimed = True

    # -- low level -------------------------------------------------------
    def _dir(self, *parts: str) -> str:
        d = "/".join(parts)
        if d not in self._made:
            self.claim()
            self.files.mkdir(d)
            self._made.add(d)
        return d

    def _atomic_write(self, rel: str, data: bytes) -> None:
        self._dir("tmp")
        self.files.write(rel, data)

    def blob_path(self, digest: str) -> Path:
        """Where blob ``digest`` lies on this machine (a cache on an object store has no such path)."""
        if self.local_root is None:
            raise ValueError(f"cache {self.root} is not a folder on this machine")
        return self.local_root / self._blob_rel(digest)

    @staticmethod
    def _blob_rel(digest: str) -> str:
        return f"cas/{digest[:2]}/{digest}"

    @staticmethod
    def _record_rel(key: str) -> str:
        return f"keys/{key[:2]}/{key}.json"

    # -- blobs -------------------------------------------------------------
    def put_blob(self, data: bytes) -> str:
        """Store bytes; return their digest.  Idempotent."""
        digest = hash_bytes(data)
        if not self.has_blob(digest, len(data)):
            self._dir("cas", digest[:2])
            self._atomic_write(self._blob_rel(digest), data)
        return digest

    def get_blob(self, digest: str) -> bytes:
        """Read a blob and verify it; :class:`CorruptEntry` if it does not match."""
        rel = self._blob_rel(digest)
        try:
            data = self.files.read(rel)
        except FileNotFoundError:
            raise CorruptEntry("blob (missing)", digest) from None
        if hash_bytes(data) != digest:
            self._discard(rel)
            raise CorruptEntry("blob", digest)
        return data

    def has_blob(self, digest: str, size: int | None = None) -> bool:
        try:
            n = self.files.size(self._blob_rel(digest))
        except FileNotFoundError:
            return False
        return size is None or n == size

    def blob_size(self, digest: str) -> int:
        return self.files.size(self._blob_rel(digest))

    def _discard(self, rel: str) -> None:
        self.files.delete(rel)

    # -- records -------------------------------------------------------------
    def put_record(self, rec: Record) -> None:
        body = {"v": RECORD_VERSION, "key": rec.key, "data": rec.data, "kind": rec.kind,
                "refs": [list(r) for r in rec.refs], "extra": rec.extra}
        body["check"] = hash_struct(body)
        self._dir("keys", rec.key[:2])
        self._atomic_write(self._record_rel(rec.key), json.dumps(body, sort_keys=True).encode())

    def drop_record(self, key: str) -> None:
        """Forget ``key`` (its blobs go at the next ``clean``)."""
        self._discard(self._record_rel(key))

    def get_record(self, key: str, *, verify_refs: bool = True) -> Record | None:
        """The record for ``key``, or None if absent, corrupt, or its blobs are gone.

        A record whose data blob is missing or whose referenced blobs have the
        wrong size is treated as absent (and a corrupt record is deleted with a
        warning), so the caller recomputes.
        """
        rel = self._record_rel(key)
        try:
            raw = self.files.read(rel)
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
            self._discard(rel)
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
                        self._discard(self._blob_rel(d))
                    return None
        return rec

    def touch(self, key: str) -> None:
        """Mark a record as used now (for ``clean --older-than``)."""
        self.files.touch(self._record_rel(key))

    # -- files ---------------------------------------------------------------
    def file_hash(self, path: str | os.PathLike) -> str:
        """Content hash of a file or folder (on this machine), memoised by (path, size, mtime, inode).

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
        memo = f"files/{hash_struct(str(p))}.json"
        try:
            m = json.loads(self.files.read(memo))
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
    @staticmethod
    def _output_rel(path: Path) -> str:
        return f"outputs/{hash_struct(['mcflow.Output/1', str(path)])}.json"

    def put_output(self, path: str | os.PathLike, digest: str) -> None:
        """Record that mcflow wrote ``path`` with content hash ``digest``."""
        p = Path(path).absolute()
        self._dir("outputs")
        self._atomic_write(self._output_rel(p), json.dumps({"path": str(p), "hash": digest}).encode())

    def wrote(self, path: str | os.PathLike) -> bool:
        """Whether ``path`` holds exactly what mcflow last wrote there (by this store's record)."""
        p = Path(path).absolute()
        try:
            m = json.loads(self.files.read(self._output_rel(p)))
            return m["path"] == str(p) and self.file_hash(p) == m["hash"]
        except (OSError, ValueError, KeyError, TypeError):
            return False

    # -- run manifests ---------------------------------------------------------
    def put_json(self, kind: str, name: str, obj: Any) -> None:
        self._dir(kind)
        self._atomic_write(f"{kind}/{name}.json", json.dumps(obj, sort_keys=True).encode())

    def get_json(self, kind: str, name: str) -> Any | None:
        try:
            return json.loads(self.files.read(f"{kind}/{name}.json"))
        except (FileNotFoundError, ValueError):
            return None

    # -- locking -----------------------------------------------------------------
    def _flock(self, name: str, mode: int, waiting: str):
        rel = f"{self._dir('locks')}/{name}.lock"
        return self.files.flock(rel, mode, lambda path: warn(waiting.format(path=path)))

    def lock(self, name: str) -> contextlib.AbstractContextManager[None]:
        """Hold an exclusive lock named ``name`` (waits, saying so, if another run holds it); a cache
        on an object store has no locks (see :mod:`mcflow.engine.files`)."""
        return self._flock(name, fcntl.LOCK_EX, "waiting for another mcflow run that holds {path}")

    @contextlib.contextmanager
    def using(self) -> Iterator[None]:
        """Use the store (shared with other runs, never during a ``clean``); stale temporaries of
        killed runs of this host are removed on the way in."""
        with self._flock("store", fcntl.LOCK_SH, "waiting for `mcflow clean` to finish ({path})"):
            self._remove_stale_tmp()
            yield

    def _remove_stale_tmp(self) -> None:
        from ..atomic import host_tag, pid_alive

        for name in self.files.names("tmp"):
            m = TMP_NAME.match(name)
            if m and (m.group(1) or host_tag()) == host_tag() and not pid_alive(int(m.group(2))):
                self._discard(f"tmp/{name}")   # another host's temporaries are its own to remove


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


