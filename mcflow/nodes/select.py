"""The H-filter (Eq. 3): which smooth sections get streak lines; weights from the style's `select`."""

from __future__ import annotations

from ..op import Style, node
from .kinds import Sections, Selection


@node(style={"select": {}})
def select(sections: Sections, *, style: Style) -> Selection:
    """Greedy choice maximising alpha v + beta L - gamma D - delta omega + zeta rho (style section `select`)."""
    from ..cues.hfilter import select_sections
    from ..cues.options import SelectStyle
    return select_sections(sections, **SelectStyle.from_section(style["select"]).weights())
