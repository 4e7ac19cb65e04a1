"""The ops: one thin module per op over the pure packages (``@node`` from :mod:`mcflow.op`)."""

from __future__ import annotations


def all_ops() -> dict:
    """Import every module of this package (each registers its ops) and return the registry."""
    import importlib
    import pkgutil

    from ..op import REGISTRY

    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    return REGISTRY
