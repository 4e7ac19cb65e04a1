"""``mcflow styles``: list the style presets (and render a thumbnail of each)."""

from __future__ import annotations

from .common import open_store


def styles(args) -> int:
    from .. import stylesheet
    from ..presets import preset_names

    names = preset_names()
    width = max(len(n) for n in names)
    for n in names:
        print(f"{n:<{width}}  {stylesheet.describe(n)}")
    if args.thumbnails:
        for path in stylesheet.thumbnails(args.thumbnails, store=open_store(args), quiet=False):
            print(f"wrote {path}")
    return 0
