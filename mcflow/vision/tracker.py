"""The feature tracker of paper Sec. 3.1: :func:`track_features`.

Per feature and frame: predict the LCAT with a Kalman filter (second-order motion), track the
feature's interest points from the previous frame with pyramidal Lucas-Kanade, RANSAC an LCAT
from the correspondences, search the feature's colour posterior over a window the filter's
uncertainty sets (:mod:`mcflow.vision.colormodel`) and, with ``flow`` on, when none of those
matches well, the dense flow over its outline (:mod:`mcflow.vision.flowfit`), pick the candidate
pose with the lowest cost (Eq. (2)'s ``-ln L`` plus the colour fit), refine it on Eq. (2) together
with the colour term (:mod:`mcflow.vision.lcat_fit`; a refinement that raises the cost is refused),
and fuse it into the filter with a measurement noise that grows as ``L_t = exp(-lambda E_t)``
falls (or as the flow's support does, for a pose the flow supports: then it is *measured*). Frames where
``L_t < threshold`` are occluded; their LCAT is finally interpolated between the nearest unoccluded
frames on both sides (held at the filter's coasting estimate past the last one), but for the
measured ones of long occlusions (:func:`.interpolate.kept_measured`).
A feature that leaves the image is *lost* rather than occluded, and one not seen for a few frames is
searched for further afield (:mod:`mcflow.vision.reacquire`).

Default lambda (scale-free, from the outline frame F alone): ``E_occ`` is the energy Eq. (2)
gives when the feature's points are replaced by its surroundings (the points displaced by one
feature diameter, in 8 directions, in frame F), ``E_self`` the energy of frame F against itself
half a pixel off. ``lambda = 2 ln 2 / (E_self + E_occ)`` puts ``L = 0.5`` halfway between a
matched and a fully replaced feature, i.e. at about half the feature hidden. Points that fall
outside the image count ``E_occ`` each and ``L_t`` is capped by the fraction inside, so a feature
mostly outside the frame is occluded too.
"""

from __future__ import annotations

import cv2
import numpy as np

from .appearance import LEARN_MIN, template_now, template_search
from .claims import claimed, takes_claimed, unchanged_frames
from .flowfit import flow_pose, near
from .kalman import LcatKalman
from .lk import lk_feature
from .interpolate import interpolate_pose, kept_measured, unbracketed_lost
from .lcat import apply, from_centered
from .lcat_fit import appearance_image, lcat_to_centered, ransac_lcat
from .parts import carried, parent_matrices
from .reacquire import COLOR_STRENGTH, LOST_INSIDE, crop_box, inside_fraction, map_points, pose_cost, redetect
from .tracked import coarse_sigma, init_feature
from .tracks import FeatureTrack

_CONFIDENT = 0.9         # L above which a start pose is trusted as it is
_SCALE_RATE = 0.03        # largest |d log s / dt| the motion model may carry
_SCALE_DAMP = 0.9         # per-frame decay of the carried scale rate
_BLOCK = 16               # frames read at a time for the backward pass
_SEARCH_AFTER = 3         # frames of low L after which the feature is searched for further afield
_CLEARLY = 0.25           # how much higher L a re-detection needs than the local estimate's
_SHORT_GAP = 8            # occluded runs up to this long are interpolated even where measured
_SUPPORTED = 0.5          # flow support (flowfit.py) above which a pose is measured whatever L says
OFF_COLOUR = 0.5          # colour fit (0 matched, 1 replaced) past which an occluded outline is off the feature


def _frame_getter(frames):
    return frames.get if hasattr(frames, "get") else frames.__getitem__


def _score_crop(f, rgb, box, cands, hinv_cur):
    """The unblurred appearance of the crop ``box`` of frame ``rgb``, its blurred (fine) version, the
    feature's colour posterior over it, its origin, and the costs and energies of each candidate pose
    there."""
    x0, y0, x1, y1 = box
    sub = rgb[y0:y1, x0:x1]
    raw = appearance_image(sub, 0.0)   # blurred twice below (fine, and coarse when needed)
    fine = cv2.GaussianBlur(raw, (0, 0), 1.0)
    post = f.color.posterior(sub)
    org = (x0, y0)
    scored = [pose_cost(f, q, fine, post, org, hinv_cur) for q in cands]
    return raw, fine, post, org, [c for c, _ in scored], [e for _, e in scored]


def _step(feats, gray_prev, gray_cur, rgb, h_prev, h_cur, threshold, carry, claims, flow):
    """One frame for every feature; returns [(q, E, L, lost)] in ``feats`` order. ``carry[k]`` is
    None, or the (prev, now) matrices of feature k's parent (:mod:`.parts`); ``claims[k]`` the
    outlines other features hold there, which feature k may not take (:mod:`.claims`)."""
    hinv_prev, hinv_cur = np.linalg.inv(h_prev), np.linalg.inv(h_cur)
    return [_while_lost(f, rgb, h_cur, cl) if f.lost else
            _track_one(f, gray_prev, gray_cur, rgb, h_cur, hinv_prev, hinv_cur, threshold, c, cl, flow)
            for f, c, cl in zip(feats, carry, claims)]


def _taken(f, q, claims) -> bool:
    """Whether pose ``q`` of ``f`` would take pixels another feature holds."""
    return bool(claims) and takes_claimed(map_points(q, f.center, f.outline), claims)


def _while_lost(f, rgb, h_cur, claims=()):
    """A lost feature's frame (see :mod:`.reacquire`): re-acquired where the search round its
    last confident pose finds it confidently (its motion model restarting there, at rest), else held and flagged."""
    f.off = f.measured = False
    # Long gone, it is looked for every other frame (it is found within two frames of coming back).
    search = f.coasting <= _SEARCH_AFTER or f.coasting % 2 == 0
    found = redetect(f, rgb, h_cur, coarse_sigma(f.size)) if search else None
    if found is None or _taken(f, found[0], claims):
        f.coasting += 1
        f.since_good += 1
        return f.q_prev, f.model.e_occ, 0.0, True
    return _reacquired(f, *found)


def _reacquired(f, q, e, lik):
    """Restart a feature's motion model at a re-detected pose, at rest."""
    f.kf, f.q_prev, f.q_good, f.lost, f.coasting = LcatKalman(q), q, q, False, 0
    f.since_good, f.v_good = 0, np.zeros(2)
    return q, e, lik, False


def _track_one(f, gray_prev, gray_cur, rgb, h_cur, hinv_prev, hinv_cur, threshold, carry=None, claims=(),
               flow=False):
    """One frame of one followed feature: (q, E, L, lost); ``f.off`` says whether an occluded pose
    sits off the feature's colours."""
    f.off = f.measured = False
    # Real features change scale by a few percent a frame at most. Scale has no inertia worth predicting
    # (a receding ball's rate changes little); a rate carried on lets a partly hidden feature shrink away.
    f.kf.x[0, 1] = _SCALE_DAMP * np.clip(f.kf.x[0, 1], -_SCALE_RATE, _SCALE_RATE)
    f.kf.x[0, 2] = 0.0
    q_carried = None if carry is None else carried(f.q_prev, f.center, *carry)
    if q_carried is not None and f.coasting:
        # A part not seen moves with its parent, not on with its own last motion.
        f.kf.x[:, 0], f.kf.x[:, 1:] = q_carried, 0.0
        q_carried = None
    qp = f.kf.predict()
    if _taken(f, qp, claims):   # predicted behind a feature seen there: hidden, nothing to measure
        return _unseen(f, qp)
    p0 = apply(hinv_prev, map_points(f.q_prev, f.center, f.lk_ref))
    p_guess = apply(hinv_cur, map_points(qp, f.center, f.lk_ref))
    p0 = p0.astype(np.float32).reshape(-1, 1, 2)
    p_guess = p_guess.astype(np.float32).reshape(-1, 1, 2)
    # Two LK runs: from the Kalman prediction, and from zero image motion. The prediction is
    # what carries a fast feature; zero motion is what survives a collision the second-order
    # model did not foresee. RANSAC then decides.
    cands, corrs, starts = [qp], [(None, None)], [p_guess, p0]
    if q_carried is not None:   # a part: where its parent's motion would have taken it
        cands.append(q_carried)
        corrs.append((None, None))
        starts.append(apply(hinv_cur, map_points(q_carried, f.center, f.lk_ref)).astype(np.float32).reshape(-1, 1, 2))
    for good, p1 in lk_feature(gray_prev, gray_cur, p0, starts, f.win):
        dst = apply(h_cur, p1[good])
        m_r, inl = ransac_lcat(f.lk_ref[good], dst, threshold=2.0)
        if m_r is not None and inl.sum() >= 3 and abs(np.linalg.det(m_r[:2, :2])) > 1e-6:
            q_r = lcat_to_centered(m_r, f.center)
            if not np.all(np.isfinite(q_r)) or abs(q_r[0] - qp[0]) > 0.5:
                continue   # a degenerate or implausible fit (collinear, blurred points)
            q_r[1] = qp[1] + (q_r[1] - qp[1] + np.pi) % (2 * np.pi) - np.pi
            cands.append(q_r)
            corrs.append((f.lk_ref[good][inl], dst[inl]))
    # The colour search: wherever the feature's colours sit inside its outline and not in the
    # ring around it, within a window the motion model's uncertainty sets.
    radius = (0.5 + 0.25 * min(f.coasting, 8)) * f.size + \
        float(np.linalg.norm(f.kf.velocity[2:])) + 3.0 * float(np.max(f.kf.innovation_std()[2:]))
    found = f.color.search(qp, rgb, hinv_cur, radius)
    if found is not None:
        q_c = qp.copy()
        q_c[2:4] = apply(h_cur, found[0][None])[0]
        cands.append(q_c)
        corrs.append((None, None))
    # One crop of frame t around every candidate pose, with room for the LM to move.
    pts = np.vstack([apply(hinv_cur, map_points(q, f.center, f.color.pts)) for q in cands])
    pad = 0.25 * f.size + 3.0 * float(np.max(f.kf.innovation_std()[2:])) + 6.0
    x0, y0, x1, y1 = crop_box(rgb, pts, pad)
    if x1 - x0 < 2 or y1 - y0 < 2:   # entirely outside the image: lost
        f.q_prev, f.lost = f.kf.value, True
        f.coasting += 1
        return f.q_prev, f.model.e_occ, 0.0, True
    raw, fine, post, org, cs, es = _score_crop(f, rgb, (x0, y0, x1, y1), cands, hinv_cur)
    best = int(np.argmin(cs))
    if np.exp(-f.lam * es[best]) < _CONFIDENT:   # no candidate matches well: search for it
        q_s = template_search(f.template, f.center, qp, rgb, h_cur, radius)
        if q_s is not None:
            pts = apply(hinv_cur, map_points(q_s, f.center, f.color.pts))
            x0, y0, x1, y1 = crop_box(rgb, np.vstack([pts, [[x0, y0], [x1 - 1, y1 - 1]]]), pad)
            raw, fine, post, org, cs, es = _score_crop(f, rgb, (x0, y0, x1, y1), cands, hinv_cur)
            best = int(np.argmin(cs))
            c_s, e_s = pose_cost(f, q_s, fine, post, org, hinv_cur)
            # Only a clear re-acquisition may override the prediction and correspondences.
            if np.exp(-f.lam * e_s) >= threshold and c_s < 0.5 * cs[best]:
                cands.append(q_s)
                corrs.append((None, None))
                cs.append(c_s)
                es.append(e_s)
                best = len(cands) - 1
    fl = None
    if flow and np.exp(-f.lam * es[best]) < _CONFIDENT:   # not matched well: where did the flow take it?
        found = flow_pose(f, gray_prev, gray_cur, rgb, hinv_prev, h_cur, f.q_prev)
        if found is not None and abs(found[0][0] - qp[0]) <= 0.5:
            fl = found
            pts = apply(hinv_cur, map_points(fl[0], f.center, f.color.pts))
            box = crop_box(rgb, np.vstack([pts, [[x0, y0], [x1 - 1, y1 - 1]]]), pad)
            if box != (x0, y0, x1, y1):
                x0, y0, x1, y1 = box
                raw, fine, post, org, cs, es = _score_crop(f, rgb, box, cands, hinv_cur)
            c_f, e_f = pose_cost(f, fl[0], fine, post, org, hinv_cur)
            cands, corrs, cs, es = cands + [fl[0]], corrs + [(None, None)], cs + [c_f], es + [e_f]
            best = int(np.argmin(cs))
    start, corr = cands[best], corrs[best]
    if len(cands) == 1:   # no correspondences: converge on a blurred image first
        coarse = cv2.GaussianBlur(raw, (0, 0), coarse_sigma(f.size))
        start = f.coarse.model.refine(start, coarse, org, hinv_cur)
    # A partly hidden feature keeps the predicted scale and rotation (see FeatureModel.refine), unless
    # the flow moves at least half of it: then the refinement may follow what the flow says.
    free = (True,) * 4
    supported = fl is not None and fl[1] >= _SUPPORTED
    if np.exp(-f.lam * es[best]) < _CONFIDENT and not supported:
        free = (False, False, True, True)
        start = np.concatenate([qp[:2], start[2:]])
    extra = f.color.residuals(post, org, hinv_cur, COLOR_STRENGTH * len(f.model.points))
    q_lm = f.model.refine(start, fine, org, hinv_cur, *corr, free=free, extra=extra)
    # The refinement must not make the fit worse than where it started.
    if pose_cost(f, q_lm, fine, post, org, hinv_cur)[0] > pose_cost(f, start, fine, post, org, hinv_cur)[0]:
        q_lm = start
    if _taken(f, q_lm, claims):   # on pixels another feature holds: not seen here (it is behind)
        return _unseen(f, qp)
    e_lm, inside = f.model.energy(q_lm, fine, org, hinv_cur)
    lik = min(np.exp(-f.lam * e_lm), inside)
    # Seen moving with the flow: measured, however different it now looks (or however much is hidden).
    agree = supported and near(f, q_lm, fl[0])
    q = f.kf.update(q_lm, max(lik, fl[1]) if agree else lik)
    e, inside = f.model.energy(q, fine, org, hinv_cur)
    lik = float(min(np.exp(-f.lam * e), inside))
    f.measured = agree and lik < threshold
    f.off = lik < threshold and f.color.normalized(q, post, org, hinv_cur) > OFF_COLOUR
    f.coasting = f.coasting + 1 if lik < threshold and not f.measured else 0
    if f.coasting:   # a constant-velocity guess is safer than a parabola, and slows down
        f.kf.x[:, 2] *= 0.7
        # Scale is held: unobserved, its rate only inflates the feature (a blurred ball's
        # stretch read as growth), and a huge outline matches anything.
        f.kf.x[0, 1:] = 0.0
        if f.coasting > 3:
            f.kf.x[:, 1] *= 0.85
    f.q_prev = q
    f.since_good += 1
    if lik >= _CONFIDENT:
        f.q_good, f.since_good, f.v_good = q, 0, np.array(f.kf.velocity[2:4], np.float64)
    if lik > LEARN_MIN:
        f.fine.learn(q, fine, org, hinv_cur, lik)
        f.coarse.learn(q, cv2.GaussianBlur(raw, (0, 0), coarse_sigma(f.size)), org, hinv_cur, lik)
        if lik >= _CONFIDENT:
            f.template = template_now(f.template_f, f.center, q, fine, org, h_cur) or f.template
    if inside_fraction(f, q, hinv_cur, rgb.shape) < LOST_INSIDE:
        f.lost = True   # mostly outside the image: nothing here can confirm where it is
    elif f.coasting >= _SEARCH_AFTER:   # not seen for a while: perhaps elsewhere
        found = redetect(f, rgb, h_cur, coarse_sigma(f.size))
        if found is not None and found[2] > lik + _CLEARLY and not _taken(f, found[0], claims):
            return _reacquired(f, *found)
    return q, e, lik, f.lost


def _unseen(f, qp):
    """A frame with no measurement: the filter's prediction, occluded, nothing learnt."""
    f.kf.x[:, 2] *= 0.7
    f.kf.x[0, 1:] = 0.0
    f.q_prev = qp
    f.coasting += 1
    f.since_good += 1
    return qp, f.model.e_occ, 0.0, False


def _gray(rgb):
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


def track_features(frames, homographies: np.ndarray, outlines: dict, frame: int = 0, *,
                   points: str = "harris", lam: float | None = None, threshold: float = 0.5,
                   progress=None, carriers: dict | None = None, avoid: dict | None = None,
                   record: dict | None = None, resume: dict | None = None, flow: bool = False) -> dict:
    """Track outlined features through a clip (paper Sec. 3.1).

    Parameters
    ----------
    frames : frame source, ``len(frames)`` and ``frames.get(t)`` -> (H, W, 3) uint8 RGB (or
        ``frames[t]``); read sequentially, the backward part in blocks of a few frames.
    homographies : (T, 3, 3) float64, frame-t image pixels -> compensated (reference) pixels.
    outlines : {name: (N, 2) polygon} in IMAGE pixels of frame ``frame``.
    frame : the outline frame F; tracking runs forward from F to the end and backward to 0.
    points : ``"harris"`` (Harris corners inside the feature) or ``"color"`` (points from the
        colour distribution, for distinctively coloured features or markers).
    lam : lambda of ``L_t = exp(-lambda E_t)``; None derives it per feature from frame F (see the
        module docstring).
    threshold : ``L_t`` below which a frame is occluded (unless the feature is lost there).
    progress : optional ``progress(total) -> bar`` with ``bar.update(n)`` and ``bar.close()``.
    carriers : ``{name: FeatureTrack}``, the finished track of the parent of each feature outlined
        as a part (:mod:`.parts`): the part is carried by its parent's motion, and interpolated
        relative to it where occluded.
    avoid : ``{name: FeatureTrack}`` of other features whose pixels these may not take where those
        are seen (:mod:`.claims`): a pose there is refused, and the feature coasts as if hidden.
    record : filled with ``{name: {t: (state, q, E, L, lost, off, measured)}}``, every frame's outcome, and
        the state after it every ``_BLOCK`` frames from F (else None: memory stays a small share of
        the clip's), for a later ``resume``.
    resume : the ``record`` of an earlier run of these features without ``avoid``: in each direction
        of time, up to the last state kept at least 2 frames before the first frame whose recorded
        pose ``avoid`` refuses, that run's outcome is taken as it was, and tracking goes on from
        its state there.
    flow : also measure a feature that matches poorly by the dense flow over its outline
        (:mod:`.flowfit`): it follows vehicles that turn and grow, and long partial occlusions, but
        may ride an occluder whose colours resemble the feature's (off by default).

    Returns
    -------
    {name: FeatureTrack} with LCATs in compensated coordinates, ``confidence`` ``L_t`` and
    ``error`` ``E_t`` at the filtered estimate, ``lost`` where the feature had left the image
    and was not yet re-acquired (:mod:`.reacquire`; the pose there is the last one it had) or an
    occlusion nothing closes had drifted off its colours (:func:`.interpolate.unbracketed_lost`),
    ``occluded = L_t < threshold`` elsewhere (never at F).
    """
    if points not in ("harris", "color"):
        raise ValueError(f"points must be 'harris' or 'color', got {points!r}")
    n_frames = len(frames)
    hom = np.asarray(homographies, np.float64)
    if hom.shape != (n_frames, 3, 3):
        raise ValueError(f"homographies must be ({n_frames}, 3, 3), got {hom.shape}")
    if not 0 <= frame < n_frames:
        raise IndexError(f"outline frame {frame} out of range for {n_frames} frames")
    get = _frame_getter(frames)
    bar = progress(n_frames) if progress is not None else None
    rgb_f = get(frame)
    gray_f = cv2.cvtColor(rgb_f, cv2.COLOR_RGB2GRAY)
    hs_f = appearance_image(rgb_f, 1.0)
    names = list(outlines)
    inits = {}
    for name in names:
        inits[name] = init_feature(name, np.asarray(outlines[name], np.float64), rgb_f, gray_f, hs_f,
                                    hom[frame], points, lam)
    q = {n: np.zeros((n_frames, 4)) for n in names}
    e = {n: np.zeros(n_frames) for n in names}
    lik = {n: np.ones(n_frames) for n in names}
    lost = {n: np.zeros(n_frames, bool) for n in names}
    off = {n: np.zeros(n_frames, bool) for n in names}
    measured = {n: np.zeros(n_frames, bool) for n in names}
    for n in names:
        q[n][frame] = inits[n][0].q_prev
    if bar is not None:
        bar.update(1)
    carriers = carriers or {}
    moved = {n: parent_matrices(carriers[n].lcat, carriers[n].lost) for n in names if n in carriers}

    def run(order, frames_from):
        feats = [inits[n][0].fresh() for n in names]
        gray_prev, t_prev = _gray(rgb_f), frame
        k = unchanged_frames(order, {n: inits[n][0] for n in names}, resume, avoid or {}) if resume else 0
        for t in order[:k]:   # what the earlier run found, up to where avoid would have changed it
            for n in names:
                _, q[n][t], e[n][t], lik[n][t], lost[n][t], off[n][t], measured[n][t] = resume[n][t]
                if record is not None:
                    record.setdefault(n, {})[t] = resume[n][t]
        if k:
            t_prev, order = order[k - 1], order[k:]
            if order:   # go on from the state kept there
                gray_prev = _gray(get(t_prev))
                for n, f in zip(names, feats):
                    f.restore(resume[n][t_prev][0])
            if bar is not None:
                bar.update(k)
        for t, rgb in zip(order, frames_from(order[0]) if order else ()):
            gray = _gray(rgb)
            carry = [(moved[n][t_prev], moved[n][t]) if n in moved else None for n in names]
            held = claimed(avoid, t) if avoid else []
            claims = [held] * len(names)
            for n, (qt, et, lt, gone) in zip(names, _step(feats, gray_prev, gray, rgb, hom[t_prev], hom[t],
                                                          threshold, carry, claims, flow)):
                q[n][t], e[n][t], lik[n][t], lost[n][t] = qt, et, lt, gone
            for n, f in zip(names, feats):
                off[n][t], measured[n][t] = f.off, f.measured
                if record is not None:
                    kept = f.state() if (t - frame) % _BLOCK == 0 else None
                    record.setdefault(n, {})[t] = (kept, q[n][t].copy(), e[n][t], lik[n][t], lost[n][t], f.off,
                                                   f.measured)
            gray_prev, t_prev = gray, t
            if bar is not None:
                bar.update(1)

    run(list(range(frame + 1, n_frames)), lambda t0: (get(t) for t in range(t0, n_frames)))
    run(list(range(frame - 1, -1, -1)), lambda t0: _backward_frames(get, t0 + 1))
    if bar is not None:
        bar.close()

    tracks = {}
    for n in names:
        f0, contour = inits[n]
        occ = (lik[n] < threshold) & ~lost[n]
        occ[frame] = False
        meas = kept_measured(occ, measured[n] & ~off[n], _SHORT_GAP)   # occluded, measured on its colours: kept
        occ, lost[n] = unbracketed_lost(occ & ~meas, lost[n], frame, _SEARCH_AFTER, off[n])
        qi = interpolate_pose(q[n], occ, lost[n], f0.center, carriers[n].lcat if n in carriers else None)
        occ |= meas & ~lost[n]
        tracks[n] = FeatureTrack(name=n, frame=frame, contour_ref=contour.astype(np.float32),
                                 lcat=from_centered(qi, f0.center), confidence=lik[n].copy(),
                                 error=e[n].copy(), occluded=occ, lost=lost[n].copy())
    return tracks


def _backward_frames(get, frame):
    """Frames frame-1 .. 0, read forward in blocks and yielded in reverse."""
    end = frame
    while end > 0:
        start = max(0, end - _BLOCK)
        block = [get(t) for t in range(start, end)]
        yield from reversed(block)
        end = start
