"""The preset gallery (docs/gallery.md): one still per style preset on three real clips, so a user
picks a style by looking.

Each clip of ``../shared/data`` named below is tracked once from its GT mask at the first fully
visible frame; then the whole graph (streaks, ghosting, echoes, squash and stretch, drag: the cell
compositor over the background plate) runs once per preset in ``styles/``, reusing the analysis.
The still of a clip is the frame where the ``streaks`` preset draws the most cue pixels (the
feature in fast motion), the same frame for every preset. Stills are written as small JPEGs to
``docs/gallery/`` and the page to ``docs/gallery.md``; both are committed.

    python bench/gallery.py [--clips a,b,c] [--presets a,b] [--width 320] [--cache DIR]
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trackbench as tb  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
CLIPS = ("pingpong_bounce", "davis_tennis", "pendulum_swing")
NODES = """\
  collisions: {op: collisions, inputs: {track: track}}
  background: {op: background, inputs: {frames: source, track: track}}
  render:     {op: render, inputs: {frames: source, select: select, track: track, depth: depth,
                                    collisions: collisions}}
  composite:  {op: composite, inputs: {frames: source, layer: render, background: background, track: track,
                                       depth: depth, collisions: collisions}, params: {mode: cells}}
"""

def clip_graph(clip: Path, preset: str, tmp: Path):
    from mcflow import spec
    from mcflow.nodes import all_ops

    text, _ = tb.clip_graph_text(clip, NODES)
    return spec.parse_graph(text, file="gallery.yaml", path=tmp / "gallery.yaml", ops=all_ops(),
                            overrides=[f"style={preset}"])


def stills(clip: Path, presets: list[str], width: int, store_root: Path, tmp: Path) -> tuple[int, dict]:
    """(the frame chosen, {preset: (H, W, 3) RGB still at ``width`` px wide})."""
    from mcflow.engine.run import Runner
    from mcflow.engine.store import Store

    store = Store(store_root / clip.name)
    runner = Runner(clip_graph(clip, "streaks", tmp), store)
    runner.run(["render"])
    layer = runner.value("render")
    counts = [int((layer.get(t)[..., 3] > 0).sum()) for t in range(len(layer))]
    t = int(np.argmax(counts))
    out = {}
    for name in presets:
        runner = Runner(clip_graph(clip, name, tmp), store)
        runner.run(["composite"])
        img = np.asarray(runner.value("composite").get(t))
        h = round(img.shape[0] * width / img.shape[1])
        out[name] = cv2.resize(img, (width, h), interpolation=cv2.INTER_AREA)
        print(f"{clip.name} {name}: frame {t}", file=sys.stderr)
    return t, out


def main() -> int:
    from mcflow.presets import preset_names

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clips", default=",".join(CLIPS))
    ap.add_argument("--presets", default=None, help="comma-separated presets (default: every one in styles/)")
    ap.add_argument("--width", type=int, default=320, help="px: the width of each still")
    ap.add_argument("--cache", default=None, help="keep each clip's store under this folder (reruns reuse it)")
    args = ap.parse_args()
    clips, presets = args.clips.split(","), args.presets.split(",") if args.presets else preset_names()
    folder = REPO / "docs" / "gallery"
    folder.mkdir(parents=True, exist_ok=True)
    chosen = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.cache) if args.cache else Path(tmp) / "cache"
        for c in clips:
            t, imgs = stills(DATA / c, presets, args.width, root, Path(tmp))
            chosen[c] = t
            for name, img in imgs.items():
                ok, buf = cv2.imencode(".jpg", cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                                       [cv2.IMWRITE_JPEG_QUALITY, 82, cv2.IMWRITE_JPEG_OPTIMIZE, 1])
                assert ok
                (folder / f"{c}-{name}.jpg").write_bytes(buf.tobytes())
    lines = ["# Style gallery", "",
             "One still per style preset (`styles/`) on three real clips of `../shared/data`, each tracked "
             "from its first-frame mask; the same frame of a clip for every preset (where the `streaks` preset "
             "draws the most: the feature in fast motion). Made by `python bench/gallery.py`; pick a style by "
             "looking, then `--set style=NAME`.", "",
             "| preset | " + " | ".join(f"`{c}` (frame {chosen[c]})" for c in clips) + " |",
             "|---|" + "---|" * len(clips)]
    for name in presets:
        head = []
        for line in (REPO / "styles" / f"{name}.yaml").read_text(encoding="utf-8").splitlines():
            if not line.startswith("#"):
                break
            head.append(line.lstrip("# ").strip())
        about = " ".join(head).split(":", 1)[-1].strip()   # the preset's own description: its first sentence
        first = re.split(r"\.\s+(?=[A-Z])", about, maxsplit=1)[0].rstrip(".") + "."   # not at "Fig. 4"
        cells = " | ".join(f"![{name} on {c}](gallery/{c}-{name}.jpg)" for c in clips)
        lines.append(f"| **{name}**<br>{first} | {cells} |")
    (REPO / "docs" / "gallery.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print(f"wrote docs/gallery.md and {len(clips) * len(presets)} stills in docs/gallery/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
