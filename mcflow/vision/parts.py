"""Articulated subjects outlined as parts (issue 13, item 5): a feature may name a ``parent``.

A subject such as a tennis player is outlined as several features (body, racket, ...), each
tracked as the paper tracks any feature (Sec. 3.1). A part names the feature it is attached to::

    {"frame": 0, "features": {"body": [[x, y], ...],
                              "racket": {"outline": [[x, y], ...], "parent": "body"}}}

What the link changes:

- the parent is tracked first, and its frame-to-frame motion *carries* the part: the pose the
  part would have if it had moved rigidly with its parent is one more candidate each frame, and
  it is what the part coasts on while it cannot be seen (rather than its own second-order model);
- where the part is occluded, its pose is interpolated *relative to its parent*, so a hidden arm
  turns with the body rather than cutting straight across (its own motion relative to the parent
  is still interpolated linearly);
- the export names each part's parent, and the overlay joins their centroids.

Everything else (cues, cells, deformation, collisions, depth order) treats a part as a feature of
its own: its cues are drawn from its own motion, and it may occlude its parent or be occluded by it.
"""

from __future__ import annotations

import numpy as np

from .lcat import from_centered, lcat_matrix, lcat_params, to_centered
from .outline_files import OutlineError

PART_SHAPE = '{"outline": [[x, y], ...], "parent": "NAME"}'


class PartError(OutlineError):
    """A ``parent`` link that cannot be used; the message names the feature and the fix."""


def _nm(name) -> str:
    r = repr(name)
    return r if len(r) <= 40 else r[:36] + "..." + r[-1]


def split_part(name: str, raw, where: str = ""):
    """``(outline, parent)`` of one entry of ``"features"``: a bare list of points (no parent), or
    an object :data:`PART_SHAPE` (``parent`` optional)."""
    if not isinstance(raw, dict):
        return raw, None
    unknown = [k for k in raw if k not in ("outline", "parent")]
    if unknown:
        raise PartError(f"feature {_nm(name)}{where}: unknown key(s) {unknown!r:.60}; expected {PART_SHAPE}")
    if "outline" not in raw:
        raise PartError(f"feature {_nm(name)}{where} has no \"outline\"; expected {PART_SHAPE}")
    parent = raw.get("parent")
    if parent is not None and (not isinstance(parent, str) or not parent):
        raise PartError(f"feature {_nm(name)}{where}: \"parent\" is {parent!r:.40}; give the name of another "
                        f"feature (or leave \"parent\" out)")
    return raw["outline"], parent


def check_parents(parents: dict, names, where: str = "") -> dict[str, str]:
    """``parents`` ({part: parent}) checked against the feature ``names``: every parent is another
    outlined feature, and no chain of parents comes back to where it started."""
    names = list(names)
    out = {}
    for part, parent in parents.items():
        if part not in names:
            raise PartError(f"parents{where}: {_nm(part)} is not an outlined feature (they are {names!r:.60})")
        if parent == part:
            raise PartError(f"feature {_nm(part)}{where} names itself as its parent; name the feature it is "
                            f"attached to")
        if parent not in names:
            raise PartError(f"feature {_nm(part)}{where}: parent {_nm(parent)} is not an outlined feature (they "
                            f"are {names!r:.60}); outline it too, or fix the name")
        out[part] = parent
    for start in out:
        seen, at = [start], out[start]
        while at in out:
            if at in seen:
                loop = " -> ".join(seen[seen.index(at):] + [at])
                raise PartError(f"parents{where} go round in a loop ({loop}); a part's chain of parents must end "
                                f"at a feature with no parent")
            seen.append(at)
            at = out[at]
    return out


def tracking_order(names, parents: dict[str, str]) -> list[str]:
    """``names`` reordered so that every parent comes before its parts (else as given)."""
    names, done = list(names), []

    def visit(n):
        if n in done:
            return
        if n in parents:
            visit(parents[n])
        done.append(n)

    for n in names:
        visit(n)
    return done


def parent_matrices(lcat: np.ndarray, lost: np.ndarray | None = None) -> np.ndarray:
    """(T, 3, 3) frame-F -> frame-t matrices of a parent's track; with ``lost``, NaN where the parent
    was lost (no motion can be read from it there, for :func:`carried`)."""
    mats = np.stack([lcat_matrix(*p) for p in np.asarray(lcat, np.float64)])
    if lost is not None:
        mats[np.asarray(lost, bool)] = np.nan
    return mats


def carried(q_prev, center, m_prev: np.ndarray, m_now: np.ndarray) -> np.ndarray | None:
    """Centred pose (log s, theta, cx, cy) of a part that was at ``q_prev`` when its parent's matrix
    was ``m_prev``, had it moved rigidly with the parent to ``m_now``; None where either is unknown."""
    if not (np.all(np.isfinite(m_prev)) and np.all(np.isfinite(m_now))):
        return None
    step = m_now @ np.linalg.inv(m_prev)
    m = step @ lcat_matrix(*from_centered(q_prev, center))
    q = to_centered(lcat_params(m), center)
    q[1] = q_prev[1] + (q[1] - q_prev[1] + np.pi) % (2 * np.pi) - np.pi
    return q


def relative(q: np.ndarray, center, mats: np.ndarray) -> np.ndarray:
    """(T, 4) centred poses ``q`` of a part, written in its parent's frame: the part's pose at t
    undone by the parent's motion since F (``mats``: :func:`parent_matrices` without ``lost``; the
    rotation unwrapped over time)."""
    out = np.empty_like(np.asarray(q, np.float64))
    for t, (qt, m) in enumerate(zip(q, mats)):
        out[t] = to_centered(lcat_params(np.linalg.inv(m) @ lcat_matrix(*from_centered(qt, center))), center)
    out[:, 1] = np.unwrap(out[:, 1])
    return out


def absolute(q_rel: np.ndarray, center, mats: np.ndarray, like: np.ndarray) -> np.ndarray:
    """Inverse of :func:`relative`; the rotation is unwrapped to stay next to ``like``'s."""
    out = np.empty_like(np.asarray(q_rel, np.float64))
    for t, (qt, m) in enumerate(zip(q_rel, mats)):
        out[t] = to_centered(lcat_params(m @ lcat_matrix(*from_centered(qt, center))), center)
        out[t, 1] = like[t, 1] + (out[t, 1] - like[t, 1] + np.pi) % (2 * np.pi) - np.pi
    return out
