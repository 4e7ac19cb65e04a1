"""Keeping a store tidy: its records and blobs listed, its size, and ``clean`` (whole or by age and
size), deleting only what the store can tell it made. Mixed into :class:`mcflow.engine.store.Store`.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import re
import time
from pathlib import Path
from typing import Iterator

from ..log import warn

MARKER = "mcflow-cache.json"
SUBDIRS = ("cas", "keys", "files", "runs", "outputs", "locks", "tmp")
HEX = re.compile(r"^[0-9a-f]{32}$")
HEX2 = re.compile(r"^[0-9a-f]{2}$")
JSON_NAME = re.compile(r"^[0-9a-f]{32}\.json$")
TMP_NAME = re.compile(r"^.+\.(\d+)\.[0-9a-f]{8}$")
LOCK_NAME = re.compile(r"^[0-9a-z]+\.lock$")


class NotACache(ValueError):
    """A folder given as the cache holds things that are not an mcflow cache's."""


class Maintenance:
    """The store's maintenance (needs ``root``, ``is_cache``, ``claim``, ``_flock``, ``_discard``,
    ``blob_path``, ``wrote`` and ``_made`` from the store)."""

    def records(self) -> Iterator[tuple[Path, dict]]:
        for sub in listdir(self.root / "keys"):
            if not HEX2.match(sub.name):
                continue
            for path in listdir(sub):
                if not JSON_NAME.match(path.name):
                    continue
                try:
                    yield path, json.loads(path.read_bytes())
                except (ValueError, OSError):
                    yield path, {}

    def _blobs(self) -> Iterator[Path]:
        for sub in listdir(self.root / "cas"):
            if HEX2.match(sub.name):
                yield from (p for p in listdir(sub) if HEX.match(p.name) and p.name[:2] == sub.name)

    def stats(self) -> dict:
        """Size in bytes and counts of records and blobs."""
        size = blobs = 0
        for p in self._blobs():
            with contextlib.suppress(FileNotFoundError):
                size += p.stat().st_size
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
        if not self.root.exists():
            return {"removed_bytes": 0, "removed_records": 0, "foreign": []}
        if not self.is_cache():
            raise NotACache(f"{self.root} is not an mcflow cache (no {MARKER}); nothing was removed")
        self.claim()
        with self._flock("store", fcntl.LOCK_EX, "waiting for the mcflow runs using this cache to finish ({path})"):
            return self._clean(older_than_days, max_bytes)

    def _clean(self, older_than_days: float | None, max_bytes: int | None) -> dict:
        before = self.stats()
        everything = older_than_days is None and max_bytes is None
        recs = sorted(((p.stat().st_mtime, p, b) for p, b in self.records()), key=lambda x: x[0])
        now = time.time()
        keep = []
        for mtime, path, body in recs:
            if everything or older_than_days is not None and now - mtime > older_than_days * 86400:
                self._discard(path)
            else:
                keep.append((mtime, path, body))
        sizes = {p.name: p.stat().st_size for p in self._blobs()}
        while True:
            live = referenced(b for _, _, b in keep)
            total = sum(n for d, n in sizes.items() if d in live)
            if max_bytes is None or total <= max_bytes or not keep:
                break
            self._discard(keep.pop(0)[1])
        for d in set(sizes) - live:
            self._discard(self.blob_path(d))
        self._prune_outputs()   # before the file-hash memo goes: it hashes the outputs
        if everything:
            for kind in ("runs", "files"):
                for p in listdir(self.root / kind):
                    if JSON_NAME.match(p.name):
                        self._discard(p)
        for p in listdir(self.root / "tmp"):   # no run is in flight: every temporary is stale
            if TMP_NAME.match(p.name):
                self._discard(p)
        for sub in ("cas", "keys"):
            for d in listdir(self.root / sub):
                if HEX2.match(d.name):
                    with contextlib.suppress(OSError):
                        d.rmdir()   # only when empty
        self._made.clear()
        after = self.stats()
        foreign = self._foreign()
        if foreign:
            warn(f"left {len(foreign)} file(s) in the cache that mcflow did not make, e.g. {foreign[0]}")
        return {"removed_bytes": before["bytes"] - after["bytes"],
                "removed_records": before["records"] - after["records"], "foreign": foreign}

    def _prune_outputs(self) -> None:
        # Entries about files that are gone or were changed since vouch for nothing.
        for p in listdir(self.root / "outputs"):
            if not JSON_NAME.match(p.name):
                continue
            try:
                target = json.loads(p.read_bytes())["path"]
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
            for p in listdir(self.root / sub):
                if sub in names:
                    ok = names[sub][0].match(p.name) and p.is_dir() and all(
                        names[sub][1].match(q.name) for q in listdir(p))
                else:
                    ok = (TMP_NAME if sub == "tmp" else LOCK_NAME if sub == "locks" else JSON_NAME).match(p.name)
                if not ok:
                    out.append(str(p.relative_to(self.root)))
        return sorted(out)




def listdir(path: Path) -> list[Path]:
    try:
        return sorted(path.iterdir())
    except (FileNotFoundError, NotADirectoryError):
        return []


def referenced(bodies) -> set[str]:
    live: set[str] = set()
    for b in bodies:
        if b.get("data"):
            live.add(b["data"])
        live.update(d for d, _ in b.get("refs", []))
    return live
