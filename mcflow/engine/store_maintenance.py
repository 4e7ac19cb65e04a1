"""Keeping a store tidy: its records and blobs listed, its size, and ``clean`` (whole or by age and
size), deleting only what the store can tell it made. Mixed into :class:`mcflow.engine.store.Store`.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import re
import time
from typing import Iterator

from ..log import warn

MARKER = "mcflow-cache.json"
SUBDIRS = ("cas", "keys", "files", "runs", "outputs", "locks", "tmp")
HEX = re.compile(r"^[0-9a-f]{32}$")
HEX2 = re.compile(r"^[0-9a-f]{2}$")
JSON_NAME = re.compile(r"^[0-9a-f]{32}\.json$")
TMP_NAME = re.compile(r"^.+\.(?:([A-Za-z0-9]+)-)?(\d+)\.[0-9a-f]{8}$")   # NAME.[HOST-]PID.RANDOM
LOCK_NAME = re.compile(r"^[0-9a-z]+\.lock$")


class NotACache(ValueError):
    """A folder given as the cache holds things that are not an mcflow cache's."""


class Maintenance:
    """The store's maintenance (needs ``root``, ``files``, ``is_cache``, ``claim``, ``_flock``,
    ``_discard``, ``wrote`` and ``_made`` from the store).  Entries are named by their path
    relative to the root (``keys/ab/abcd....json``)."""

    def records(self) -> Iterator[tuple[str, dict]]:
        for sub in self.files.names("keys"):
            if not HEX2.match(sub):
                continue
            for name in self.files.names(f"keys/{sub}"):
                if not JSON_NAME.match(name):
                    continue
                try:
                    yield f"keys/{sub}/{name}", json.loads(self.files.read(f"keys/{sub}/{name}"))
                except (ValueError, OSError):
                    yield f"keys/{sub}/{name}", {}

    def _blobs(self) -> Iterator[str]:
        for sub in self.files.names("cas"):
            if HEX2.match(sub):
                yield from (f"cas/{sub}/{n}" for n in self.files.names(f"cas/{sub}") if HEX.match(n) and n[:2] == sub)

    def stats(self) -> dict:
        """Size in bytes and counts of records and blobs."""
        size = blobs = 0
        for p in self._blobs():
            with contextlib.suppress(FileNotFoundError):
                size += self.files.size(p)
                blobs += 1
        nrec = sum(1 for _ in self.records())
        return {"root": str(self.root), "bytes": size, "records": nrec, "blobs": blobs}

    def clean(self, *, older_than_days: float | None = None, max_bytes: int | None = None) -> dict:
        """Remove entries.  No option: everything.  Otherwise records last used more than
        ``older_than_days`` ago, then the least recently used until the blobs fit ``max_bytes``;
        blobs no longer referenced by any record are deleted.

        Waits for runs using the store to finish; deletes only names of the store's own
        patterns (anything else found inside is left, with a warning); refuses a folder that
        is not a cache (:class:`NotACache`).
        """
        if older_than_days is not None and not older_than_days > 0:
            raise ValueError(f"older than {older_than_days} days: give a positive number of days")
        if max_bytes is not None and max_bytes < 0:
            raise ValueError(f"max size {max_bytes}: give a size of 0 bytes or more")
        if self.files.kind() == "missing":
            return {"removed_bytes": 0, "removed_records": 0, "foreign": []}
        if not self.is_cache():
            raise NotACache(f"{self.root} is not an mcflow cache (no {MARKER}); nothing was removed")
        self.claim()
        with self._flock("store", fcntl.LOCK_EX, "waiting for the mcflow runs using this cache to finish ({path})"):
            return self._clean(older_than_days, max_bytes)

    def _clean(self, older_than_days: float | None, max_bytes: int | None) -> dict:
        before = self.stats()
        everything = older_than_days is None and max_bytes is None
        recs = sorted(((self.files.mtime(p), p, b) for p, b in self.records()), key=lambda x: x[0])
        now = time.time()
        keep = []
        for mtime, path, body in recs:
            if everything or older_than_days is not None and now - mtime > older_than_days * 86400:
                self._discard(path)
            else:
                keep.append((mtime, path, body))
        sizes = {p.rsplit("/", 1)[-1]: self.files.size(p) for p in self._blobs()}
        while True:
            live = referenced(b for _, _, b in keep)
            total = sum(n for d, n in sizes.items() if d in live)
            if max_bytes is None or total <= max_bytes or not keep:
                break
            self._discard(keep.pop(0)[1])
        for d in set(sizes) - live:
            self._discard(f"cas/{d[:2]}/{d}")
        self._prune_outputs()   # before the file-hash memo goes: it hashes the outputs
        if everything:
            for kind in ("runs", "files"):
                for n in self.files.names(kind):
                    if JSON_NAME.match(n):
                        self._discard(f"{kind}/{n}")
        for n in self.files.names("tmp"):   # no run is in flight: every temporary is stale
            if TMP_NAME.match(n):
                self._discard(f"tmp/{n}")
        for sub in ("cas", "keys"):
            for d in self.files.names(sub):
                if HEX2.match(d):
                    self.files.rmdir(f"{sub}/{d}")   # only when empty
        self._made.clear()
        after = self.stats()
        foreign = self._foreign()
        if foreign:
            warn(f"left {len(foreign)} file(s) in the cache that mcflow did not make, e.g. {foreign[0]}")
        return {"removed_bytes": before["bytes"] - after["bytes"],
                "removed_records": before["records"] - after["records"], "foreign": foreign}

    def _prune_outputs(self) -> None:
        # Entries about files that are gone or were changed since vouch for nothing.
        for n in self.files.names("outputs"):
            if not JSON_NAME.match(n):
                continue
            p = f"outputs/{n}"
            try:
                target = json.loads(self.files.read(p))["path"]
            except (OSError, ValueError, KeyError, TypeError):
                self._discard(p)
                continue
            if not self.wrote(target):
                self._discard(p)

    def _foreign(self) -> list[str]:
        """Paths (relative to the root) inside the store's folders that no pattern of it names."""
        out = []
        names = {"cas": (HEX2, HEX), "keys": (HEX2, JSON_NAME)}
        for sub in SUBDIRS:
            for n in self.files.names(sub):
                if sub in names:
                    ok = names[sub][0].match(n) and self.files.isdir(f"{sub}/{n}") and all(
                        names[sub][1].match(q) for q in self.files.names(f"{sub}/{n}"))
                else:
                    ok = (TMP_NAME if sub == "tmp" else LOCK_NAME if sub == "locks" else JSON_NAME).match(n)
                if not ok:
                    out.append(f"{sub}/{n}")
        return sorted(out)




def referenced(bodies) -> set[str]:
    live: set[str] = set()
    for b in bodies:
        if b.get("data"):
            live.add(b["data"])
        live.update(d for d, _ in b.get("refs", []))
    return live
