"""Progress bars (tqdm on stderr) with frames per second; silent when disabled."""

from __future__ import annotations


class _Null:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class ProgressFactory:
    """Makes one bar per long node; ``enabled=False`` makes silent ones."""

    def __init__(self, enabled: bool = True):
        self.enabled = enabled

    def bar(self, name: str, total: int, unit: str = "frame"):
        if not self.enabled or total <= 1:
            return _Null()
        from tqdm import tqdm

        return tqdm(total=total, desc=name, unit=unit, leave=False, dynamic_ncols=True)

    def bind(self, name: str):
        """The callable injected into ops: ``progress(total, unit='frame')``."""
        return lambda total, unit="frame": self.bar(name, total, unit)
