"""The depth order of a clip's features (paper Sec. 3.2): what the ``depth`` node hands on.

Light on purpose (no networkx): every per-frame op that composites by depth decodes it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DepthOrder:
    """Depth codes of the features (0 = nearest), from the occlusion graph.

    Attributes
    ----------
    codes : dict[str, int]
        Feature name -> depth code; a feature never seen occluding or occluded is 0.
    edges : tuple of (occluder, occluded, count)
        The acyclic occlusion graph the codes come from, sorted.
    removed : tuple of (occluder, occluded, count)
        The edges dropped to break cycles (the least evidence first).
    """

    codes: dict[str, int]
    edges: tuple[tuple[str, str, int], ...] = ()
    removed: tuple[tuple[str, str, int], ...] = ()

    def code(self, feature: str) -> int:
        return int(self.codes.get(feature, 0))

    def to_json(self) -> dict:
        """The export schema of ``mcflow export GRAPH depth``."""
        return {"depth": {k: int(v) for k, v in self.codes.items()},
                "edges": [list(e) for e in self.edges], "removed": [list(e) for e in self.removed]}
