"""A held corpus of bad outlines and masks, each run through the real CLI (issue #8).

Every case runs ``mcflow run g.yaml`` in-process on a tiny synthetic clip (96x64, 4 frames) with
``track.outlines`` pointing at the bad file (or inline), and must end in exit code 2 with exactly
one ``mcflow: error:`` line on stderr (OpenCV and libpng included: ``capfd`` sees the real file
descriptors) naming what is wrong, no traceback, within 10 s. The inputs that are in fact usable
(a polygon partly outside the frame, a UTF-16 file, a palette PNG...) must track.
"""

from __future__ import annotations

import json
import os
import time
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
import pytest

from mcflow.cli import main
from mcflow.synth import make_scene
from mcflow.vision.polygons import polygon_mask
from tests.vision import pngs

W, H, T = 96, 64, 4
GRAPH = """mcflow: 1
nodes:
  source: {{op: synthetic, params: {{scene: crossing, frames: %d, width: %d, height: %d}}}}
  camera: {{op: camera, inputs: {{frames: source}}}}
  track:  {{op: track, inputs: {{frames: source, camera: camera}}, params: {params}}}
""" % (T, W, H)
BALL = [[12, 32], [27, 32], [27, 47], [12, 47]]  # around the synthetic ball in frame 0
BOX = [[68, 18], [85, 18], [85, 35], [68, 35]]
SECONDS = 10.0


def outlines(features, frame=0, **extra) -> bytes:
    return json.dumps({"frame": frame, "features": features, **extra}).encode()


def ball_with(point) -> bytes:
    """The ball's outline with its third point replaced by ``point`` (raw JSON text)."""
    return b'{"frame": 0, "features": {"ball": [[12, 32], [27, 32], %s, [12, 47]]}}' % point


def labels(*ids: int, dtype=np.uint8, size=(W, H)) -> np.ndarray:
    """A label image with id ``ids[k]`` painted on the k-th synthetic feature (ball, box)."""
    scene = make_scene("crossing", frames=T, width=W, height=H)
    out = np.zeros((size[1], size[0]), dtype)
    for v, poly in zip(ids, scene.outlines.values()):
        out[polygon_mask(poly, size)] = v
    return out


def png(a: np.ndarray, *flags) -> bytes:
    ok, buf = cv2.imencode(".png", a, list(flags))
    assert ok
    return buf.tobytes()


def big_sparse(path: Path) -> None:
    """50 MB: a valid JSON start, then zeros (sparse, so writing it is instant)."""
    with open(path, "wb") as f:
        f.write(outlines({"ball": BALL})[:-1])
        f.truncate(50 << 20)


@dataclass(frozen=True)
class Bad:
    id: str
    files: dict[str, bytes | Callable[[Path], None]]  # name -> content, or a function making it
    words: tuple[str, ...]          # all must appear in the error line
    params: str | None = None       # track's params, a YAML flow mapping; default {outlines: <the file>}


BAD = [
    # ------------------------------------------------------------------ the JSON text itself
    Bad("syntax", {"o.json": b'{"frame": 0, "features": {"ball": [[1, 2] [3, 4]]}}'},
        ("o.json", "not valid JSON", "line 1 column")),
    Bad("not-utf8", {"o.json": b'{"frame": 0, "features": {"b\xff\xfeall": [[12, 32]]}}'}, ("o.json", "not UTF-8")),
    Bad("binary", {"o.json": bytes(range(256)) * 4}, ("o.json", "not valid JSON")),
    Bad("empty", {"o.json": b""}, ("o.json", "is empty")),
    Bad("blank", {"o.json": b" \n\t\n"}, ("o.json", "is empty")),
    Bad("list", {"o.json": b"[[12, 32], [27, 32], [27, 47]]"}, ("o.json", "must be an object", "not a list")),
    Bad("number", {"o.json": b"42"}, ("o.json", "must be an object", "not a number")),
    Bad("string", {"o.json": b'"ball"'}, ("must be an object", "not a string")),
    Bad("no-features", {"o.json": b'{"frame": 0}'}, ("o.json", '"features" is missing')),
    Bad("unknown-key", {"o.json": outlines({"ball": BALL}, colour=1)}, ("unknown key", "'colour'")),
    Bad("features-empty", {"o.json": outlines({})}, ('"features" must be a non-empty object',)),
    Bad("features-list", {"o.json": outlines([BALL])}, ('"features" must be a non-empty object',)),
    Bad("repeated-name", {"o.json": b'{"frame": 0, "features": {"ball": [[12, 32], [27, 32], [27, 47]], '
                                    b'"ball": [[70, 20], [85, 20], [85, 35]]}}'},
        ("'ball' twice", "keep only the last", "its own name")),
    Bad("repeated-frame", {"o.json": b'{"frame": 0, "frame": 2, "features": {"ball": [[12, 32], [27, 32], [27, 47]]}}'},
        ("'frame' twice", "each key once")),
    Bad("huge-file", {"o.json": big_sparse}, ("o.json", "50 MB", "too big")),
    Bad("deep-nesting", {"o.json": b"[" * 100_000 + b"]" * 100_000}, ("o.json", "nests brackets too deeply")),
    Bad("deep-point", {"o.json": ball_with(b"[" * 500 + b"1" + b"]" * 500)}, ("'ball'", "point 2", "[x, y]")),
    Bad("long-integer", {"o.json": ball_with(b"[1" + b"0" * 5000 + b", 40]")}, ("o.json", "number too long")),
    Bad("png-named-json", {"o.json": png(labels(1))}, ("o.json", "is a PNG image", ".png suffix")),
    # ------------------------------------------------------------------ the frame
    Bad("frame-string", {"o.json": outlines({"ball": BALL}, frame="0")}, ("frame", "'0'", "non-negative integer")),
    Bad("frame-float", {"o.json": outlines({"ball": BALL}, frame=1.5)}, ("frame", "1.5", "non-negative integer")),
    Bad("frame-negative", {"o.json": outlines({"ball": BALL}, frame=-1)}, ("frame", "-1", "non-negative integer")),
    Bad("frame-null", {"o.json": outlines({"ball": BALL}, frame=None)}, ("frame", "non-negative integer")),
    Bad("frame-bool", {"o.json": outlines({"ball": BALL}, frame=True)}, ("frame", "True")),
    Bad("frame-outside-clip", {"o.json": outlines({"ball": BALL}, frame=9)},
        ("o.json", "frame 9", "frames 0..3", '"frame"')),
    Bad("frame-huge", {"o.json": outlines({"ball": BALL}, frame=10 ** 30)}, ("frames 0..3",)),
    Bad("frame-conflict", {"o.json": outlines({"ball": BALL}, frame=0)}, ("drawn in frame 0 but frame 2",),
        "{outlines: o.json, frame: 2}"),
    # ------------------------------------------------------------------ the points
    Bad("two-points", {"o.json": outlines({"ball": BALL[:2]})}, ("'ball'", "2 distinct point", "at least 3")),
    Bad("one-point-repeated", {"o.json": outlines({"ball": [BALL[0]] * 5})}, ("'ball'", "1 distinct point")),
    Bad("no-points", {"o.json": outlines({"ball": []})}, ("'ball'", "0 distinct point")),
    Bad("not-pairs", {"o.json": outlines({"ball": [[12, 32, 1], [27, 32, 1], [27, 47, 1]]})},
        ("'ball'", "point 0", "[x, y]")),
    Bad("flat-list", {"o.json": outlines({"ball": [12, 32, 27, 32, 27, 47]})}, ("'ball'", "point 0 is 12")),
    Bad("outline-string", {"o.json": outlines({"ball": "around the ball"})}, ("'ball'", "is str", "[x, y] points")),
    Bad("outline-object", {"o.json": outlines({"ball": {"x": [12, 27, 27], "y": [32, 32, 47]}})},
        ("'ball'", "unknown key", '"outline"')),
    Bad("part-no-outline", {"o.json": outlines({"ball": {"parent": "bat"}})}, ("'ball'", 'no "outline"')),
    Bad("part-unknown-parent", {"o.json": outlines({"ball": {"outline": [[12, 32], [27, 32], [27, 47]],
                                                             "parent": "bat"}})},
        ("'ball'", "parent 'bat'", "not an outlined feature")),
    Bad("part-own-parent", {"o.json": outlines({"ball": {"outline": [[12, 32], [27, 32], [27, 47]],
                                                         "parent": "ball"}})}, ("'ball'", "itself")),
    Bad("part-parent-number", {"o.json": outlines({"ball": {"outline": [[12, 32], [27, 32], [27, 47]],
                                                            "parent": 3}})}, ("'ball'", '"parent" is 3')),
    Bad("coord-string", {"o.json": ball_with(b'[27, "47"]')}, ("'ball'", "point 2", "'47'", "finite numbers")),
    Bad("coord-null", {"o.json": ball_with(b"[27, null]")}, ("'ball'", "point 2", "None")),
    Bad("coord-bool", {"o.json": ball_with(b"[27, true]")}, ("'ball'", "point 2", "True")),
    Bad("coord-nan", {"o.json": ball_with(b"[27, NaN]")}, ("'ball'", "point 2", "nan", "finite")),
    Bad("coord-infinity", {"o.json": ball_with(b"[Infinity, 47]")}, ("'ball'", "point 2", "inf")),
    Bad("coord-minus-infinity", {"o.json": ball_with(b"[-Infinity, 47]")}, ("'ball'", "point 2", "-inf")),
    Bad("coord-overflows-float", {"o.json": ball_with(b"[1e400, 47]")}, ("'ball'", "point 2", "inf")),
    Bad("coord-huge-integer", {"o.json": ball_with(b"[1" + b"0" * 400 + b", 47]")}, ("'ball'", "point 2")),
    Bad("coord-absurd", {"o.json": ball_with(b"[1e300, 47]")}, ("'ball'", "point 2", "1e+300", "far outside")),
    Bad("too-many-points", {"o.json": outlines({"ball": [[12 + 15 * np.cos(a), 40 + 7 * np.sin(a)]
                                                         for a in np.linspace(0, 6.28, 5001)]})},
        ("'ball'", "5001 points", "over the 5000", "simplify")),
    # ------------------------------------------------------------------ the polygon
    Bad("self-crossing", {"o.json": outlines({"ball": [[12, 32], [27, 47], [27, 32], [12, 47]]})},
        ("'ball'", "crosses itself", "edge 0-1 meets edge 2-3")),
    Bad("touching-itself", {"o.json": outlines({"ball": [[12, 32], [30, 32], [30, 47], [21, 32], [12, 47]]})},
        ("'ball'", "crosses itself")),
    Bad("collinear", {"o.json": outlines({"ball": [[12, 32], [20, 40], [27, 47]]})}, ("'ball'", "zero area")),
    Bad("sliver", {"o.json": outlines({"ball": [[12, 32], [27, 32], [12, 32.01]]})}, ("'ball'", "zero area")),
    Bad("entirely-outside", {"o.json": outlines({"ball": [[100, 10], [130, 10], [130, 40]]})},
        ("'ball'", "covers no pixel", "96x64")),
    Bad("far-outside", {"o.json": outlines({"ball": [[120, 32], [400, 32], [400, 300]]})},
        ("'ball'", "point 1", "far outside the 96x64 frame")),
    Bad("drawn-at-4k", {"o.json": outlines({"ball": [[x * 40, y * 40] for x, y in BALL]})},
        ("'ball'", "far outside")),
    Bad("second-feature-bad", {"o.json": outlines({"ball": BALL, "box": BOX[:2]})}, ("'box'", "2 distinct point")),
    Bad("empty-name", {"o.json": outlines({"": BALL})}, ("feature name ''", "non-empty string")),
    Bad("too-many-features", {"o.json": outlines({f"f{k}": BALL for k in range(300)})}, ("300 features", "256")),
    Bad("long-name", {"o.json": outlines({"b" * 100_000: BALL[:2]})}, ("'bbbb", "...", "2 distinct point")),
    Bad("names-missing", {"o.json": outlines({"ball": BALL})}, ("['bat']", "no outline"),
        "{outlines: o.json, names: [bat]}"),
    Bad("names-repeat", {"o.json": outlines({"ball": BALL})}, ("repeat a name", "'ball'"),
        "{outlines: o.json, names: [ball, ball]}"),
    # ------------------------------------------------------------------ inline outlines
    Bad("inline-nan", {}, ("'ball'", "inline", "nan"),
        "{outlines: {frame: 0, features: {ball: [[12, 32], [27, .nan], [27, 47]]}}}"),
    Bad("inline-features-list", {}, ("inline", '"features"'), "{outlines: {frame: 0, features: [1, 2]}}"),
    Bad("inline-number-name", {}, ("inline", "feature name 7"),
        "{outlines: {frame: 0, features: {7: [[12, 32], [27, 32], [27, 47]]}}}"),
    Bad("inline-crossing", {}, ("'ball'", "inline", "crosses itself"),
        "{outlines: {frame: 0, features: {ball: [[12, 32], [27, 47], [27, 32], [12, 47]]}}}"),
    Bad("inline-frame-outside", {}, ("inline", "frame 4", "frames 0..3"),
        "{outlines: {frame: 4, features: {ball: [[12, 32], [27, 32], [27, 47]]}}}"),
    # ------------------------------------------------------------------ masks
    Bad("mask-all-zero", {"m.png": png(labels())}, ("m.png", "empty (all 0)")),
    Bad("mask-all-zero-named", {"m.png": png(labels())}, ("m.png", "empty (all 0)"),
        "{outlines: m.png, names: [ball]}"),
    Bad("mask-wrong-size", {"m.png": png(labels(1, size=(48, 32)))}, ("m.png", "48x32", "frames are 96x64")),
    Bad("mask-huge-header", {"m.png": pngs.SIGNATURE + pngs.header(100_000, 100_000, 8, 0)
                             + pngs.chunk(b"IDAT", b"") + pngs.chunk(b"IEND", b"")},
        ("m.png", "100000x100000", "frames are 96x64")),
    Bad("mask-rgb", {"m.png": png(np.dstack([labels(1) * 200, labels(1) * 0, labels(1) * 90]))},
        ("m.png", "colour image", "single-channel")),
    Bad("mask-16bit-ids-over-names", {"m.png": png(labels(1, 300, dtype=np.uint16))},
        ("m.png", "id 300", "names lists only 2"), "{outlines: m.png, names: [ball, box]}"),
    Bad("mask-16bit-scaled", {"m.png": png(labels(257, 514, dtype=np.uint16))},
        ("id 257", "scaled by 257", "8-bit"), "{outlines: m.png, names: [ball, box]}"),
    Bad("mask-more-ids-than-names", {"m.png": png(labels(1, 2))}, ("id 2", "names lists only 1"),
        "{outlines: m.png, names: [ball]}"),
    Bad("mask-fewer-ids-than-names", {"m.png": png(labels(1, 2))}, ("'net' (id 3)", "no pixels"),
        "{outlines: m.png, names: [ball, box, net]}"),
    Bad("mask-names-repeat", {"m.png": png(labels(1, 2))}, ("repeat a name", "'ball'"),
        "{outlines: m.png, names: [ball, ball]}"),
    Bad("mask-one-pixel", {"m.png": png(np.pad(np.ones((1, 1), np.uint8), ((9, H - 10), (9, W - 10))))},
        ("(id 1)", "zero area")),
    Bad("mask-too-many-ids", {"m.png": png(np.arange(W * H, dtype=np.uint16).reshape(H, W) % 400)},
        ("m.png", "399 different ids", "256")),
    Bad("mask-float-tiff", {"m.tif": cv2.imencode(".tiff", labels(1).astype(np.float32))[1].tobytes()},
        ("m.tif", "float32", "8- or 16-bit")),
    Bad("mask-frame-outside", {"m.png": png(labels(1))}, ("m.png", "frame 7", "frames 0..3"),
        "{outlines: m.png, frame: 7}"),
    Bad("mask-frame-negative", {"m.png": png(labels(1))}, ("frame", "-2"), "{outlines: m.png, frame: -2}"),
    Bad("mask-palette-repeats-colour", {"m.png": pngs.png(labels(1, 2), palette=[[0, 0, 0], [9, 9, 9], [9, 9, 9]])},
        ("m.png", "palette", "ambiguous")),
    # ------------------------------------------------------------------ damaged images
    Bad("png-junk", {"m.png": b"this is not a png at all"}, ("m.png", "not a PNG")),
    Bad("png-empty", {"m.png": b""}, ("m.png", "it is empty")),
    Bad("png-truncated", {"m.png": png(labels(1, 2))[:60]}, ("m.png", "damaged PNG", "cut short")),
    Bad("png-bad-checksum", {"m.png": pngs.png(labels(1, 2)).replace(b"IEND\xaeB`\x82", b"IEND\x00\x00\x00\x00")},
        ("m.png", "damaged PNG", "'IEND'", "checksum")),
    Bad("png-broken-zlib", {"m.png": pngs.png(labels(1), idat=b"\x78\x9c" + bytes(range(7, 200)))},
        ("m.png", "damaged PNG", "image data")),
    Bad("png-short-data", {"m.png": pngs.png(labels(1), idat=zlib.compress(b"\x00" * 500))},
        ("m.png", "damaged PNG", "image data")),
    Bad("png-bad-row-filter", {"m.png": pngs.png(labels(1), filter_byte=7)}, ("m.png", "damaged PNG", "image data")),
    Bad("png-bad-header", {"m.png": pngs.SIGNATURE + pngs.header(W, H, 3, 0) + pngs.chunk(b"IEND", b"")},
        ("m.png", "header is invalid")),
    Bad("png-palette-missing", {"m.png": pngs.SIGNATURE + pngs.header(W, H, 8, 3)
                                + pngs.chunk(b"IDAT", zlib.compress(pngs.scanlines(labels(1))))
                                + pngs.chunk(b"IEND", b"")}, ("m.png", "header is invalid")),
    Bad("tiff-junk", {"m.tif": b"II*\x00" + bytes(200)}, ("cannot read the mask image", "m.tif")),
    Bad("bmp-junk", {"m.bmp": b"BM" + bytes(100)}, ("cannot read the mask image", "m.bmp")),
    # ------------------------------------------------------------------ the path
    Bad("folder", {"o.json": Path.mkdir}, ("o.json", "is a folder")),
    Bad("missing", {}, ("nope.json", "not found"), "{outlines: nope.json}"),
    Bad("fifo", {"o.json": os.mkfifo}, ("o.json", "pipe")),
    Bad("suffix-txt", {"o.txt": outlines({"ball": BALL})}, ("o.txt", "suffix '.txt'", ".json")),
    Bad("suffix-none", {"outlines": outlines({"ball": BALL})}, ("outlines", "has no suffix", ".json")),
    Bad("suffix-yaml", {"o.yaml": b"frame: 0\nfeatures: {ball: [[12, 32], [27, 32], [27, 47]]}\n"},
        ("o.yaml", "suffix '.yaml'")),
    Bad("suffix-jpeg", {"m.jpg": cv2.imencode(".jpg", labels(1))[1].tobytes()},
        ("m.jpg", "JPG", "compression blurs", "save the mask as PNG")),
]


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    """One cache for the corpus: source and camera are computed once, then hits (track never stores)."""
    return tmp_path_factory.mktemp("cache")


def write(workdir: Path, files: dict, params: str | None) -> None:
    """The case's files, and g.yaml with track's ``params`` (default: outlines = the first file)."""
    for name, content in files.items():
        if callable(content):
            content(workdir / name)
        else:
            (workdir / name).write_bytes(content)
    (workdir / "g.yaml").write_text(GRAPH.format(params=params or "{outlines: %s}" % next(iter(files))))


def run(argv, capfd) -> tuple[int, list[str], float]:
    """Run the CLI; (exit code, stderr lines, seconds), after checking nothing printed a traceback."""
    t0 = time.perf_counter()
    rc = main(argv)
    took = time.perf_counter() - t0
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err, err
    return rc, err.strip().splitlines(), took


@pytest.mark.parametrize("case", BAD, ids=[c.id for c in BAD])
def test_bad_outline_is_one_clear_error(case, workdir, capfd, cache):
    write(workdir, case.files, case.params)
    rc, lines, took = run(["run", "g.yaml", "--cache", str(cache)], capfd)
    assert rc == 2, lines
    assert len(lines) == 1 and lines[0].startswith("mcflow: error:"), lines
    missing = [w for w in case.words if w not in lines[0]]
    assert not missing, f"{missing} not in: {lines[0]}"
    assert took < SECONDS
    assert len(lines[0]) < 400, lines[0]


# ---------------------------------------------------------------------- inputs that are usable
CIRCLE = [[19.5 + 7.5 * np.cos(a), 39.5 + 7.5 * np.sin(a)] for a in np.linspace(0, 2 * np.pi, 5000, endpoint=False)]
GREY = labels(1, 2)
BALL_X, BOX_X = (11.7, 26.9), (68.4, 85.3)  # the synthetic features' extent in x at frame 0


@dataclass(frozen=True)
class Usable:
    id: str
    files: dict[str, bytes]
    features: dict[str, tuple[float, float]]  # name -> the x range its frame-0 centroid must lie in
    params: str | None = None
    warning: str | None = None                # a warning the run must give


GOOD = [
    # A JSON outline without "frame" is taken as frame 0, as documented, with a warning.
    Usable("no-frame", {"o.json": json.dumps({"features": {"ball": BALL}}).encode()}, {"ball": BALL_X},
           warning='no "frame" given, so frame 0 is assumed'),
    Usable("frame-from-param", {"o.json": json.dumps({"features": {"ball": BALL}}).encode()}, {"ball": BALL_X},
           "{outlines: o.json, frame: 0}"),
    # A feature partly out of view: kept as drawn, tracked from its part inside the frame.
    Usable("partly-outside", {"o.json": outlines({"ball": [[-20, 30], [29, 30], [29, 49], [-20, 49]]})},
           {"ball": (0, 29)}),
    Usable("closing-point", {"o.json": outlines({"ball": BALL + [BALL[0]]})}, {"ball": BALL_X}),
    Usable("utf8-bom", {"o.json": b"\xef\xbb\xbf" + outlines({"ball": BALL})}, {"ball": BALL_X}),
    Usable("utf16", {"o.json": outlines({"ball": BALL}).decode().encode("utf-16")}, {"ball": BALL_X}),
    Usable("utf16-le-no-bom", {"o.json": outlines({"ball": BALL}).decode().encode("utf-16-le")}, {"ball": BALL_X}),
    Usable("dense-5000-points", {"o.json": outlines({"ball": CIRCLE})}, {"ball": BALL_X}),
    Usable("names-select", {"o.json": outlines({"ball": BALL, "box": BOX})}, {"box": BOX_X},
           "{outlines: o.json, names: [box]}"),
    Usable("mask-8bit", {"m.png": png(GREY)}, {"ball": BALL_X, "box": BOX_X}, "{outlines: m.png, names: [ball, box]}"),
    Usable("mask-16bit-ids-over-255", {"m.png": png(labels(1, 300, dtype=np.uint16))},
           {"feature1": BALL_X, "feature300": BOX_X}),
    Usable("mask-1bit", {"m.png": png(labels(1), cv2.IMWRITE_PNG_BILEVEL, 1)}, {"ball": BALL_X},
           "{outlines: m.png, names: [ball]}"),
    # DAVIS-style annotations: palette indices are the ids, whatever the palette's colours.
    Usable("mask-palette", {"m.png": pngs.png(GREY, palette=[[0, 0, 0], [128, 0, 0], [0, 128, 0]])},
           {"ball": BALL_X, "box": BOX_X}, "{outlines: m.png, names: [ball, box]}"),
    Usable("mask-grey-as-rgba", {"m.png": png(np.dstack([GREY, GREY, GREY, np.full_like(GREY, 255)]))},
           {"feature1": BALL_X, "feature2": BOX_X}),
    # Ancillary chunks libpng would warn about on stderr (a bogus ICC profile) are not its business.
    Usable("mask-bogus-icc", {"m.png": pngs.png(GREY, extra=pngs.chunk(b"iCCP", b"x\x00\x00" + zlib.compress(b"no")))},
           {"feature1": BALL_X, "feature2": BOX_X}),
    Usable("mask-tiff-16bit", {"m.tif": cv2.imencode(".tiff", labels(1, 2, dtype=np.uint16))[1].tobytes()},
           {"ball": BALL_X, "box": BOX_X}, "{outlines: m.tif, names: [ball, box]}"),
]


@pytest.mark.parametrize("case", GOOD, ids=[c.id for c in GOOD])
def test_usable_outline_tracks(case, workdir, capfd, cache):
    write(workdir, case.files, case.params)
    rc, lines, took = run(["export", "g.yaml", "track", "-o", "t.json", "--cache", str(cache)], capfd)
    assert rc == 0, lines
    warnings = [ln for ln in lines if ln.startswith("mcflow: warning:")]
    assert all(ln.startswith("g.yaml: ") for ln in lines if ln not in warnings), lines  # just the summary
    assert len(warnings) == (case.warning is not None), lines
    assert case.warning is None or case.warning in warnings[0]
    assert took < SECONDS
    feats = json.loads((workdir / "t.json").read_text())["features"]
    assert list(feats) == list(case.features)
    for name, (x0, x1) in case.features.items():
        frames = feats[name]["frames"]
        assert [f["t"] for f in frames] == list(range(T))
        assert all(np.isfinite([f["cx"], f["cy"]]).all() for f in frames)
        assert x0 <= frames[0]["cx"] <= x1, (name, frames[0]["cx"])


def test_a_bad_outline_loses_nothing(workdir, capfd):
    """A run that fails on its outlines keeps what was computed before it; fixing them reruns
    only track, and going back to the first outlines is a cache hit."""
    good, bad = outlines({"ball": BALL}), outlines({"ball": BALL[:2]})
    write(workdir, {"o.json": good}, "{outlines: o.json}")
    assert run(["run", "g.yaml", "--report", "r1.json"], capfd)[0] == 0
    (workdir / "o.json").write_bytes(bad)
    rc, lines, _ = run(["run", "g.yaml", "--report", "r2.json"], capfd)
    assert rc == 2 and len(lines) == 1 and "'ball'" in lines[0]
    (workdir / "o.json").write_bytes(good)
    assert run(["run", "g.yaml", "--report", "r3.json"], capfd)[0] == 0
    nodes = json.loads((workdir / "r3.json").read_text())["nodes"]
    assert {k: v["status"] for k, v in nodes.items()} == {"source": "cached", "camera": "cached", "track": "cached"}
