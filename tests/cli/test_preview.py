"""`mcflow run --preview` and the writer's quality params (issue 14, item 3): a quick look written
beside the final file, with only the writer recomputed, and the final file left as it was."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import av
import numpy as np
import pytest

from mcflow.cli import main


@pytest.fixture()
def clip(workdir):
    from mcflow.io import VideoInfo, write_video

    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 255, (48, 64, 3), dtype=np.uint8) for _ in range(6)]
    info = VideoInfo(width=64, height=48, frames=6, fps=Fraction(24), time_base=Fraction(1, 24))
    write_video(workdir / "clip.mp4", frames, info)
    return workdir / "clip.mp4"


def _graph(workdir: Path, out: str = "out.mp4") -> Path:
    g = workdir / "g.yaml"
    g.write_text("mcflow: 1\nnodes:\n  source: {op: read_video, params: {path: clip.mp4}}\n"
                 f"  write:  {{op: write_video, inputs: {{frames: source}}, params: {{path: {out}}}}}\n")
    return g


def _size(path: Path) -> tuple[int, int, int]:
    with av.open(str(path)) as c:
        s = c.streams.video[0]
        return s.width, s.height, sum(1 for _ in c.decode(s))


def test_a_preview_is_written_beside_the_final_file_at_half_size_and_only_the_writer_reruns(clip, workdir):
    g = _graph(workdir)
    assert main(["run", str(g), "-q"]) == 0
    final = (workdir / "out.mp4").read_bytes()
    assert main(["run", str(g), "-q", "--preview", "--report", "r.json"]) == 0
    assert _size(workdir / "out.preview.mp4") == (32, 24, 6)
    assert (workdir / "out.mp4").read_bytes() == final
    nodes = json.loads((workdir / "r.json").read_text())["nodes"]
    assert nodes["source"]["status"] == "cached" and nodes["write"]["status"] == "computed"


def test_a_full_size_preview_keeps_the_size(clip, workdir):
    assert main(["run", str(_graph(workdir)), "-q", "--preview=full"]) == 0
    assert _size(workdir / "out.preview.mp4") == (64, 48, 6)
    assert not (workdir / "out.mp4").exists()


def test_a_png_folder_writer_previews_into_a_folder_beside_it(clip, workdir):
    assert main(["run", str(_graph(workdir, "pngs")), "-q", "--preview"]) == 0
    pngs = sorted((workdir / "pngs-preview").glob("*.png"))
    assert len(pngs) == 6 and not (workdir / "pngs").exists()
    import cv2

    assert cv2.imread(str(pngs[0])).shape == (24, 32, 3)


@pytest.mark.parametrize("scale, size", [(0.3, (20, 14)), (1.0, (64, 48))])
def test_the_writer_scales_to_even_sizes_with_any_preset(clip, workdir, scale, size):
    g = _graph(workdir)
    assert main(["run", str(g), "-q", "--set", f"write.scale={scale}", "--set", "write.preset=ultrafast"]) == 0
    assert _size(workdir / "out.mp4")[:2] == size


def test_an_unknown_preset_is_one_clear_error(clip, workdir, capsys):
    assert main(["run", str(_graph(workdir)), "-q", "--set", "write.preset=warp"]) == 2
    err = capsys.readouterr().err
    assert "preset" in err and "veryfast" in err
