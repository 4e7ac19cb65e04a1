"""Pyramidal Lucas-Kanade for the tracker's interest points (paper Sec. 3.1: the correspondences
RANSAC fits the LCAT to), with a forward-backward check, on crops round the points."""

from __future__ import annotations

import cv2
import numpy as np

_LK = dict(winSize=(21, 21), maxLevel=3,
           criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.03))
_FB_TOL = 1.5             # forward-backward LK disagreement (px) above which a point is dropped


def _lk(gray_prev, gray_cur, p0, p_init, win):
    """Pyramidal LK of ``p0`` (N, 1, 2) from ``p_init``, with a forward-backward check.
    Returns ((N,) bool good, (N, 2) positions in frame t)."""
    if len(p0) == 0:
        return np.zeros(0, bool), np.zeros((0, 2))
    kw = dict(_LK, winSize=(win, win))
    p1, st, _ = cv2.calcOpticalFlowPyrLK(gray_prev, gray_cur, p0, p_init.copy(),
                                         flags=cv2.OPTFLOW_USE_INITIAL_FLOW, **kw)
    pb, stb, _ = cv2.calcOpticalFlowPyrLK(gray_cur, gray_prev, p1, p0.copy(),
                                          flags=cv2.OPTFLOW_USE_INITIAL_FLOW, **kw)
    fb = np.linalg.norm((pb - p0).reshape(-1, 2), axis=1)
    return (st.ravel() == 1) & (stb.ravel() == 1) & (fb < _FB_TOL), p1.reshape(-1, 2)


def lk_feature(gray_prev, gray_cur, p0, inits, win):
    """:func:`_lk` of one feature's points from each of ``inits``, on crops of both frames around
    the points (LK cost then scales with the feature, not the frame)."""
    h, w = gray_prev.shape
    allp = np.vstack([p0.reshape(-1, 2)] + [p.reshape(-1, 2) for p in inits])
    pad = 2 * win + 8 * (1 << _LK["maxLevel"])
    x0 = int(np.clip(np.floor(allp[:, 0].min()) - pad, 0, w - 1))
    y0 = int(np.clip(np.floor(allp[:, 1].min()) - pad, 0, h - 1))
    x1 = int(np.clip(np.ceil(allp[:, 0].max()) + pad, x0 + 1, w))
    y1 = int(np.clip(np.ceil(allp[:, 1].max()) + pad, y0 + 1, h))
    off = np.array([x0, y0], np.float32)
    gp, gc = gray_prev[y0:y1, x0:x1], gray_cur[y0:y1, x0:x1]
    out = []
    for p in inits:
        good, p1 = _lk(gp, gc, p0 - off, p - off, win)
        out.append((good, p1 + off))
    return out
