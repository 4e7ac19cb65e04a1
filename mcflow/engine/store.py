"""Content-addressed on-disk cache.

Layout of a store root (``./.mcflow`` by default)::

    cas/ab/abcdef...     blobs, named by the XXH3-128 of their bytes
    keys/12/1234...json  records: a node (or frame) key -> the blob it produced
    files/...json        memo of file content hashes by (path, size, mtime, inode)
    runs/<graph>.json    the last run of each graph, for ``mcflow explain``
    locks/, tmp/

Every write goes to ``tmp/``, is fsynced and renamed into place, so a kill at
any instant leaves either the old state or the new one.  Every blob read is
checked against its name; a record carries its own checksum.  A corrupt
entry raises :class:`CorruptEntry` (the engine recomputes it); it is never
returned.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from ..log import warn
from .hashing import hash_bytes, hash_file, hash_path, hash_struct

RECORD_VERSION = 1


class CorruptEntry(Exception):
    """A cache entry failed its checksum (it has been removed)."""

    def __init__(self, what: str, digest: str):
        super().__init__(f"cache entry {what} {digest[:12]} is corrupt")
        self.digest = digest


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


class Store:
    """A content-addressed store rooted at ``root`` (created on first write)."""

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = Path(root) if root is not None else default_root()
        self.root = self.root.absolute()
        self._made: set[Path] = set()

    # -- low level -------------------------------------------------------
    def _dir(self, *parts: str) -> Path:
        d = self.root.joinpath(*parts)
        if d not in self._made:
            d.mkdir(parents=True, exist_ok=True)
            self._made.add(d)
        return d

    def _atomic_write(self, path: Path, data: bytes) -> None:
        tmp = self._dir("tmp") / f"{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        path.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, path)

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
        """Content hash of a file or folder, memoised by (path, size, mtime, inode)."""
        p = Path(path).absolute()
        if p.is_dir():
            return hash_path(p, self.file_hash)
        st = p.stat()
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
    def lock(self, name: str) -> Iterator[None]:
        """Hold an exclusive lock named ``name`` (waits, saying so, if another run holds it)."""
        path = self._dir("locks") / f"{name}.lock"
        with open(path, "a+") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                warn(f"waiting for another mcflow run that holds {path}")
                fcntl.flock(f, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    # -- maintenance -------------------------------------------------------------
    def records(self) -> Iterator[tuple[Path, dict]]:
        keys = self.root / "keys"
        if not keys.is_dir():
            return
        for path in keys.glob("*/*.json"):
            try:
                yield path, json.loads(path.read_bytes())
            except (ValueError, FileNotFoundError):
                yield path, {}

    def stats(self) -> dict:
        """Size in bytes and counts of records and blobs."""
        size = blobs = 0
        cas = self.root / "cas"
        if cas.is_dir():
            for p in cas.glob("*/*"):
                blobs += 1
                size += p.stat().st_size
        nrec = sum(1 for _ in self.records())
        return {"root": str(self.root), "bytes": size, "records": nrec, "blobs": blobs}

    def clean(self, *, older_than_days: float | None = None, max_bytes: int | None = None) -> dict:
        """Remove entries.  No option: everything.  Otherwise records last used more than
        ``older_than_days`` ago, then the least recently used until the blobs fit ``max_bytes``;
        blobs no longer referenced by any record are deleted."""
        before = self.stats()
        if older_than_days is None and max_bytes is None:
            for sub in ("keys", "cas", "runs", "files", "tmp"):
                _rmtree(self.root / sub)
            self._made.clear()
            return {"removed_bytes": before["bytes"], "removed_records": before["records"]}
        recs = sorted(((p.stat().st_mtime, p, b) for p, b in self.records()), key=lambda x: x[0])
        now = time.time()
        keep = []
        for mtime, path, body in recs:
            if older_than_days is not None and now - mtime > older_than_days * 86400:
                self._discard(path)
            else:
                keep.append((mtime, path, body))
        sizes = self._blob_sizes()
        while True:
            live = _referenced(b for _, _, b in keep)
            total = sum(n for d, n in sizes.items() if d in live)
            if max_bytes is None or total <= max_bytes or not keep:
                break
            self._discard(keep.pop(0)[1])
        for d in set(sizes) - live:
            self._discard(self.blob_path(d))
        _rmtree(self.root / "tmp")
        self._made.discard(self.root / "tmp")
        after = self.stats()
        return {"removed_bytes": before["bytes"] - after["bytes"],
                "removed_records": before["records"] - after["records"]}

    def _blob_sizes(self) -> dict[str, int]:
        cas = self.root / "cas"
        return {p.name: p.stat().st_size for p in cas.glob("*/*")} if cas.is_dir() else {}


def _referenced(bodies) -> set[str]:
    live: set[str] = set()
    for b in bodies:
        if b.get("data"):
            live.add(b["data"])
        live.update(d for d, _ in b.get("refs", []))
    return live


def _rmtree(path: Path) -> None:
    import shutil

    shutil.rmtree(path, ignore_errors=True)

