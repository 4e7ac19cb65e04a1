"""``mcflow clean`` and ``mcflow cache``: remove cache entries, show the cache's size."""

from __future__ import annotations

from .common import open_store


def clean(args) -> int:
    store = open_store(args)
    res = store.clean(older_than_days=args.older_than, max_bytes=args.max_size)
    print(f"{store.root}: removed {res['removed_records']} entries, {res['removed_bytes'] / 1e6:.1f} MB")
    return 0


def cache(args) -> int:
    st = open_store(args).stats()
    print(f"{st['root']}: {st['records']} entries, {st['blobs']} blobs, {st['bytes'] / 1e6:.1f} MB")
    return 0
