"""Both GL backends, each in its own process, must draw the reference scene identically.

One process can hold only one backend, so every backend renders the scene of
``backend_worker.py`` in a subprocess; the pictures are compared with the
in-process ones (within one 8-bit level) and with the golden PNG.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from mcflow.render import context

from .backend_worker import GOLDEN, render_scene
from .gl_policy import gl_missing

WORKER = Path(__file__).with_name("backend_worker.py")
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def scene_here(gl_context):
    return render_scene()


def spawn_worker(backend: str | None, out: Path, **extra_env: str) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop(context.ENV_VAR, None)
    if backend is not None:
        env[context.ENV_VAR] = backend
    env.update(extra_env)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run(
        [sys.executable, str(WORKER), str(out)], env=env, cwd=REPO, capture_output=True, text=True, timeout=120
    )


def run_worker(backend: str | None, out: Path, **extra_env: str) -> dict:
    proc = spawn_worker(backend, out, **extra_env)
    if proc.returncode == 3:
        gl_missing(f"{backend}: {proc.stderr.strip()}")
    assert proc.returncode == 0, f"worker for {backend} failed:\n{proc.stderr}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.gl
@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_each_backend_draws_the_reference_scene(backend, scene_here, tmp_path):
    out = tmp_path / f"{backend}.npz"
    info = run_worker(backend, out)
    assert info["backend"] == backend
    assert "4." in info["version"] or "3.3" in info["version"]
    theirs = np.load(out)
    for name, mine in scene_here.items():
        assert mine[..., 3].max() > 200, name
        diff = np.abs(theirs[name].astype(np.int32) - mine).max()
        assert diff <= 1, f"{backend} differs from the in-process backend on {name!r} by {diff} levels"


@pytest.mark.gl
def test_auto_backend_prefers_egl(tmp_path):
    egl_ok = spawn_worker("egl", tmp_path / "egl.npz").returncode == 0
    info = run_worker(None, tmp_path / "auto.npz")
    assert info["backend"] == ("egl" if egl_ok else "osmesa")


# glcontext reads the EGL library path from GLCONTEXT_LINUX_LIBEGL: a bogus one breaks EGL only.
BROKEN_EGL = {"GLCONTEXT_LINUX_LIBEGL": "libmcflow-no-such-egl.so.1"}


@pytest.mark.gl
def test_auto_backend_falls_back_to_osmesa_without_egl(tmp_path):
    info = run_worker(None, tmp_path / "fallback.npz", **BROKEN_EGL)
    assert info["backend"] == "osmesa"


def test_forced_backend_that_fails_says_what_to_install(tmp_path):
    proc = spawn_worker("egl", tmp_path / "none.npz", **BROKEN_EGL)
    assert proc.returncode == 3
    assert "EGL backend" in proc.stderr and "libegl1" in proc.stderr and "libgl1-mesa-dri" in proc.stderr
    assert not (tmp_path / "none.npz").exists()


@pytest.mark.gl
def test_scene_matches_golden(scene_here, tmp_path):
    golden_bgra = cv2.imread(str(GOLDEN), cv2.IMREAD_UNCHANGED)
    assert golden_bgra is not None, f"missing {GOLDEN}; run backend_worker.py --update-golden"
    golden = cv2.cvtColor(golden_bgra, cv2.COLOR_BGRA2RGBA)
    got = scene_here["plain"]
    diff = np.abs(got.astype(np.int16) - golden).max(axis=2).astype(np.uint8)
    if diff.max() > 1:
        diff_path = tmp_path / "disc_scene_diff.png"
        cv2.imwrite(str(diff_path), np.clip(diff.astype(np.int32) * 32, 0, 255).astype(np.uint8))
        cv2.imwrite(str(tmp_path / "disc_scene_got.png"), cv2.cvtColor(got, cv2.COLOR_RGBA2BGRA))
        pytest.fail(f"scene differs from golden by up to {diff.max()} levels; diff image: {diff_path}")


def test_backend_name_in_use(ctx):
    assert context.backend() in context.BACKENDS
    assert context.get_context() is ctx
    info = context.describe()
    assert info["backend"] == context.backend() and info["renderer"]


def test_unknown_backend_name_is_refused(monkeypatch):
    monkeypatch.setenv(context.ENV_VAR, "vulkan")
    with pytest.raises(context.GLUnavailable, match="egl, osmesa"):
        context.requested_backend()
    monkeypatch.setenv(context.ENV_VAR, " OSMesa ")
    assert context.requested_backend() == "osmesa"
    monkeypatch.setenv(context.ENV_VAR, "")
    assert context.requested_backend() == "auto"


def test_missing_libraries_name_the_debian_packages(monkeypatch):
    monkeypatch.setattr(context.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(context.GLUnavailable, match="libegl1") as egl:
        context._create_egl()
    assert "libEGL.so" in str(egl.value) and "libgl1-mesa-dri" in str(egl.value)

    def no_lib(name):
        raise OSError(f"{name}: cannot open shared object file")

    monkeypatch.setattr(context.ctypes, "CDLL", no_lib)
    with pytest.raises(context.GLUnavailable, match="libosmesa6"):
        context._load_osmesa()


def test_gl_errors_are_reported_with_a_hint(ctx):
    # Releasing a still-bound framebuffer makes moderngl re-bind a deleted name when the next one
    # is created: a real GL_INVALID_OPERATION (the renderers avoid it with unbind_framebuffer).
    stale = ctx.simple_framebuffer((4, 4))
    stale.use()
    stale.release()
    fresh = ctx.simple_framebuffer((4, 4))
    with pytest.raises(context.GLError, match=r"GL_INVALID_OPERATION after making a framebuffer: .*state"):
        context.check_gl_error("making a framebuffer", ctx)
    context.check_gl_error("nothing more", ctx)  # reading the error cleared it
    context.unbind_framebuffer(ctx)
    fresh.release()
