"""The H-filter (Eq. 3): which smooth sections get streak lines; weights from the style's `select`."""

from __future__ import annotations

from typing import Any

from ..op import Style, node


@node(style={"select": {}})
def select(sections, *, style: Style) -> Any:
    """Greedy choice maximising alpha v + beta L - gamma D - delta omega + zeta rho (style section `select`)."""
    from ..cues.hfilter import select_sections
    from ..cues.model import SectionSet

    if not isinstance(sections, SectionSet):
        raise ValueError("select needs the output of a `sections` node")
    w = style["select"]
    return select_sections(sections, **{k: w[k] for k in ("alpha", "beta", "gamma", "delta", "zeta", "w",
                                                          "lower_bound")})
