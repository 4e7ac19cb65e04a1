"""The style presets at a glance: their one-line descriptions, and a thumbnail of each rendered on
the demo scene (what ``styles/README.md`` shows; ``mcflow styles --thumbnails DIR`` remakes them)."""

from __future__ import annotations

from pathlib import Path

from .presets import preset_names
from .resources import data_dir

THUMB_SIZE = (320, 180)   # a crop of the demo's 640x360 frame around the ball and its recent path
THUMB_FRAMES = 60
THUMB_FRAME = 36   # the ball falling fast, a few frames before its second bounce


def describe(name: str) -> str:
    """The leading comment of preset ``name``'s YAML file as one line, without its ``NAME:`` prefix."""
    lines = []
    for line in (data_dir("styles") / f"{name}.yaml").read_text(encoding="utf-8").splitlines():
        text = line.lstrip("#").strip()
        if not line.startswith("#") or not text:
            break
        lines.append(text)
        if text.endswith("."):   # the first sentence is the description
            break
    text = " ".join(x for x in lines if x)
    return text.split(":", 1)[1].strip() if text.startswith(f"{name}:") else text


def thumbnails(out_dir: str | Path, *, store=None, names: list[str] | None = None, frame: int = THUMB_FRAME,
               quiet: bool = True) -> list[Path]:
    """Render frame ``frame`` of the demo graph with each preset; write a 320x180 crop around the
    ball and its last frames' path to ``OUT/NAME.png``.

    The analysis (camera, track, trails, sections) is computed once and shared through the cache;
    only ``select`` onward reruns per preset.
    """
    import numpy as np

    from .atomic import write_image
    from .engine.outputs import Place, check_outputs
    from .engine.run import Runner
    from .engine.store import Store
    from . import load_graph

    out = Path(out_dir)
    store = store if store is not None else Store()
    chosen = names or preset_names()
    # never over a picture of the user's: only new files, or thumbnails mcflow made before
    check_outputs([Place((out / f"{n}.png").absolute(), f"the thumbnail {n}.png", folder=False) for n in chosen],
                  [], cache=store.local_root, wrote=store.wrote)

    w, h = THUMB_SIZE
    sets = [f"source.frames={THUMB_FRAMES}"]
    written = []
    for name in chosen:
        graph = load_graph(data_dir("graphs") / "demo.yaml", [*sets, f"style={name}"])
        runner = Runner(graph, store, progress=not quiet)
        runner.run(["composite"])
        img = runner.value("composite").get(frame)
        tracks = runner.value("track")
        ft = next(iter(tracks.features.values()))
        mid = 0.5 * (ft.centroid_at(frame, tracks.homographies[frame])
                     + ft.centroid_at(max(frame - 8, 0), tracks.homographies[max(frame - 8, 0)]))
        x0 = int(np.clip(round(mid[0] - w / 2), 0, max(img.shape[1] - w, 0)))
        y0 = int(np.clip(round(mid[1] - h / 2), 0, max(img.shape[0] - h, 0)))
        img = np.ascontiguousarray(img[y0:y0 + h, x0:x0 + w])
        path = write_image(out / f"{name}.png", img)
        store.put_output(path, store.file_hash(path))
        written.append(path)
    return written
