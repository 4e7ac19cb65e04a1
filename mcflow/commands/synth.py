"""``mcflow synth SCENE``: a synthetic clip with its outlines and ground truth."""

from __future__ import annotations

import json

from .common import UserError, open_store, place, write_owned


def synth(args) -> int:
    from fractions import Fraction

    from ..export import to_jsonable
    from ..io import VideoInfo, write_video
    from ..synth import make_scene

    from ..engine.outputs import check_outputs

    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
    except ValueError:
        raise UserError(f"--size {args.size!r}: expected WIDTHxHEIGHT, e.g. 640x360") from None
    if not (32 <= w <= 4096 and 32 <= h <= 4096):
        raise UserError(f"--size {args.size}: width and height must be 32..4096")
    if not (0 <= args.lighting <= 1 and 0 <= args.noise <= 64):
        raise UserError("--lighting must be 0..1 and --noise 0..64")
    store = open_store(args)
    outs = [place(args.output, "-o", folder=None), place(args.outlines, "--outlines")]
    outs += [place(args.truth, "--truth")] if args.truth else []
    check_outputs(outs, [], cache=store.local_root, wrote=store.wrote)
    try:
        scene = make_scene(args.scene, width=w, height=h, frames=args.frames, seed=args.seed, camera=args.camera,
                           lighting=args.lighting, noise=args.noise, post=args.post)
    except ValueError as e:
        raise UserError(str(e)) from None
    fps = Fraction(scene.fps).limit_denominator(1001)
    info = VideoInfo(width=w, height=h, frames=len(scene), fps=fps, time_base=1 / fps)
    try:
        n = write_video(args.output, (scene.frame(t) for t in range(len(scene))), info)
    except (ValueError, OSError) as e:
        raise UserError(str(e)) from None
    store.put_output(args.output, store.file_hash(args.output))
    def entry(name, outline):
        pts = json.dumps(np_round(outline))
        parent = scene.parents.get(name)
        return pts if parent is None else f'{{"outline": {pts}, "parent": {json.dumps(parent)}}}'
    feats = ",\n".join(f'    {json.dumps(k)}: {entry(k, v)}' for k, v in scene.outlines.items())
    write_owned(store, args.outlines, f'{{"frame": 0, "features": {{\n{feats}\n}}}}\n')
    if args.truth:
        write_owned(store, args.truth, json.dumps(to_jsonable(scene.truth), indent=1) + "\n")
    print(f"wrote {args.output} ({n} frames, {w}x{h}), {args.outlines}" + (f", {args.truth}" if args.truth else ""))
    return 0


def np_round(points, digits: int = 2) -> list:
    """An (N, 2) array as a list of [x, y] rounded to ``digits`` decimals."""
    return [[round(float(x), digits), round(float(y), digits)] for x, y in points]
