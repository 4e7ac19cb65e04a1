"""The one OpenGL context of the process: the ONLY place one is created.

``get_context()`` makes it lazily and caches it. The backend comes from the
environment variable ``MCFLOW_GL_BACKEND``:

``egl``
    A standalone EGL context through glcontext (Mesa llvmpipe where there is no
    GPU, or the vendor driver where there is one).
``osmesa``
    Mesa's off-screen renderer. glcontext has no OSMesa backend, so a
    core-profile context is made here with ctypes and moderngl attaches to it
    through a loader object.
unset (or ``auto``)
    EGL first, OSMesa if EGL cannot be had.

All drawing goes into framebuffer objects the renderers own, so neither backend
needs a real default framebuffer. A context is current on the thread that made
it: render from that thread.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading
import weakref

import moderngl

ENV_VAR = "MCFLOW_GL_BACKEND"
BACKENDS = ("egl", "osmesa")
GL_REQUIRE = 330

_EGL_PACKAGES = "libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri"
_OSMESA_PACKAGES = "libosmesa6"

_lock = threading.Lock()
_ctx: moderngl.Context | None = None
_backend: str | None = None
# The OSMesa handle, its colour buffer and the loader must outlive the context.
_keepalive: list[object] = []


class GLUnavailable(RuntimeError):
    """No OpenGL context can be made (a system library or driver is missing)."""


class GLError(RuntimeError):
    """OpenGL reported an error (``glGetError`` was not ``GL_NO_ERROR``)."""


def requested_backend() -> str:
    """Return the backend asked for by ``MCFLOW_GL_BACKEND``: 'egl', 'osmesa' or 'auto'."""
    value = os.environ.get(ENV_VAR, "").strip().lower()
    if value in ("", "auto"):
        return "auto"
    if value not in BACKENDS:
        raise GLUnavailable(
            f"{ENV_VAR}={value!r} is not a known OpenGL backend; use one of {', '.join(BACKENDS)} "
            "or leave it unset to try EGL, then OSMesa"
        )
    return value


def get_context() -> moderngl.Context:
    """Return the process's OpenGL (3.3+ core) context, creating it on first use.

    Raises
    ------
    GLUnavailable
        If the requested backend (or, in auto mode, every backend) cannot be
        started; the message names the Debian packages to install.
    """
    global _ctx, _backend
    if _ctx is not None:
        return _ctx
    with _lock:
        if _ctx is not None:
            return _ctx
        wanted = requested_backend()
        order = BACKENDS if wanted == "auto" else (wanted,)
        failures = []
        for name in order:
            try:
                ctx = _CREATORS[name]()
            except GLUnavailable as exc:
                failures.append(str(exc))
                continue
            # A fresh context must not start with a stale error from creation.
            ctx.clear_errors()
            _ctx, _backend = ctx, name
            return ctx
        if len(failures) == 1:
            raise GLUnavailable(failures[0])
        raise GLUnavailable("no OpenGL backend could be started:\n  " + "\n  ".join(failures))


def backend() -> str:
    """Return the name of the backend in use ('egl' or 'osmesa'), creating the context if needed."""
    get_context()
    assert _backend is not None
    return _backend


def describe() -> dict[str, str]:
    """Return backend, renderer and version strings of the context (for logs and benchmarks)."""
    ctx = get_context()
    return {
        "backend": backend(),
        "renderer": ctx.info["GL_RENDERER"],
        "version": ctx.info["GL_VERSION"],
        "vendor": ctx.info["GL_VENDOR"],
    }


_ERROR_HINTS = {
    "GL_INVALID_ENUM": "an enum argument is out of range",
    "GL_INVALID_VALUE": "a numeric argument is out of range (a size or count?)",
    "GL_INVALID_OPERATION": "the call is not allowed in the current state (bound objects, formats)",
    "GL_INVALID_FRAMEBUFFER_OPERATION": "the framebuffer is incomplete",
    "GL_OUT_OF_MEMORY": "the driver ran out of memory: release GL objects you no longer need",
}


def check_gl_error(where: str, ctx: moderngl.Context | None = None) -> None:
    """Raise `GLError` naming ``where`` if the context has a pending GL error."""
    ctx = ctx if ctx is not None else get_context()
    err = ctx.error
    if err != "GL_NO_ERROR":
        hint = _ERROR_HINTS.get(err, "")
        raise GLError(f"OpenGL error {err} after {where}" + (f": {hint}" if hint else ""))


_window_fbos: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def unbind_framebuffer(ctx: moderngl.Context | None = None) -> None:
    """Bind GL framebuffer 0, so that a framebuffer can be released without being left bound.

    moderngl remembers the bound framebuffer and re-binds it after creating
    another one; if that remembered one was released, the re-bind of a deleted
    name is a GL_INVALID_OPERATION. Renderers call this before releasing theirs.
    """
    ctx = ctx if ctx is not None else get_context()
    window = _window_fbos.get(ctx)
    if window is None:
        window = _window_fbos[ctx] = ctx.detect_framebuffer(0)
    window.use()


def _create_egl() -> moderngl.Context:
    missing = [name for name in ("EGL", "GL") if ctypes.util.find_library(name) is None]
    if missing:
        libs = ", ".join(f"lib{m}.so" for m in missing)
        raise GLUnavailable(
            f"EGL backend: {libs} not found; install the Debian packages {_EGL_PACKAGES}"
        )
    try:
        from .egl_devices import device_index

        index = device_index()   # MCFLOW_EGL_DEVICE: one GPU of several
        kwargs = {} if index is None else {"device_index": index}
        ctx = moderngl.create_context(standalone=True, backend="egl", require=GL_REQUIRE, **kwargs)
    except Exception as exc:  # glcontext raises bare Exception for every failure
        raise GLUnavailable(
            f"EGL backend: could not create an OpenGL {GL_REQUIRE // 100}.{GL_REQUIRE // 10 % 10} "
            f"context ({exc}); install the Debian packages {_EGL_PACKAGES} "
            "(Mesa's EGL driver and llvmpipe) or a GPU driver"
        ) from exc
    return ctx


# OSMesa constants, from GL/osmesa.h.
_OSMESA_FORMAT = 0x22
_OSMESA_RGBA = 0x1908
_OSMESA_DEPTH_BITS = 0x30
_OSMESA_STENCIL_BITS = 0x31
_OSMESA_ACCUM_BITS = 0x32
_OSMESA_PROFILE = 0x33
_OSMESA_CORE_PROFILE = 0x34
_OSMESA_CONTEXT_MAJOR_VERSION = 0x36
_OSMESA_CONTEXT_MINOR_VERSION = 0x37
_GL_UNSIGNED_BYTE = 0x1401
# The OSMesa colour buffer is never drawn to (renderers use their own FBOs).
_OSMESA_BUFFER_SIZE = 4


def _load_osmesa() -> ctypes.CDLL:
    names = [ctypes.util.find_library("OSMesa"), "libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"]
    errors = []
    for name in names:
        if not name:
            continue
        try:
            return ctypes.CDLL(name)
        except OSError as exc:
            errors.append(str(exc))
    detail = f" ({errors[-1]})" if errors else ""
    raise GLUnavailable(
        f"OSMesa backend: libOSMesa.so not found{detail}; install the Debian package {_OSMESA_PACKAGES}"
    )


class _OSMesaLoader:
    """What moderngl.init_context needs: GL entry points by name, plus no-op lifecycle hooks."""

    def __init__(self, lib: ctypes.CDLL, handle: int, buffer: ctypes.Array) -> None:
        self._lib = lib
        self._handle = handle
        self._buffer = buffer

    def load_opengl_function(self, name: str) -> int:
        return self._lib.OSMesaGetProcAddress(name.encode("ascii")) or 0

    load = load_opengl_function

    def _make_current(self) -> None:
        ok = self._lib.OSMesaMakeCurrent(
            self._handle, self._buffer, _GL_UNSIGNED_BYTE, _OSMESA_BUFFER_SIZE, _OSMESA_BUFFER_SIZE
        )
        if not ok:
            raise GLError("OSMesaMakeCurrent failed")

    def __enter__(self) -> _OSMesaLoader:
        self._make_current()
        return self

    def __exit__(self, *exc: object) -> None:
        # The single context stays current: nothing to restore.
        return None

    enter = __enter__
    exit = __exit__

    def release(self) -> None:
        if self._handle:
            self._lib.OSMesaDestroyContext(self._handle)
            self._handle = 0


def _create_osmesa() -> moderngl.Context:
    lib = _load_osmesa()
    if not hasattr(lib, "OSMesaCreateContextAttribs"):
        raise GLUnavailable(
            "OSMesa backend: this libOSMesa has no OSMesaCreateContextAttribs (too old for a core "
            f"profile); install a current Debian package {_OSMESA_PACKAGES}"
        )
    lib.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
    lib.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
    lib.OSMesaMakeCurrent.restype = ctypes.c_ubyte
    lib.OSMesaMakeCurrent.argtypes = [
        ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int,
    ]
    lib.OSMesaGetProcAddress.restype = ctypes.c_void_p
    lib.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
    lib.OSMesaDestroyContext.restype = None
    lib.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]

    attrs = [
        _OSMESA_FORMAT, _OSMESA_RGBA,
        _OSMESA_DEPTH_BITS, 0, _OSMESA_STENCIL_BITS, 0, _OSMESA_ACCUM_BITS, 0,
        _OSMESA_PROFILE, _OSMESA_CORE_PROFILE,
        _OSMESA_CONTEXT_MAJOR_VERSION, GL_REQUIRE // 100,
        _OSMESA_CONTEXT_MINOR_VERSION, GL_REQUIRE // 10 % 10,
        0,
    ]
    handle = lib.OSMesaCreateContextAttribs((ctypes.c_int * len(attrs))(*attrs), None)
    if not handle:
        raise GLUnavailable(
            "OSMesa backend: OSMesaCreateContextAttribs could not make a 3.3 core-profile context; "
            f"install a current Debian package {_OSMESA_PACKAGES} (Mesa with llvmpipe)"
        )
    buffer = (ctypes.c_ubyte * (4 * _OSMESA_BUFFER_SIZE * _OSMESA_BUFFER_SIZE))()
    loader = _OSMesaLoader(lib, handle, buffer)
    try:
        loader._make_current()
        moderngl.init_context(loader=loader)
        ctx = moderngl.get_context()
    except Exception as exc:
        loader.release()
        raise GLUnavailable(f"OSMesa backend: moderngl could not attach to the context ({exc})") from exc
    if ctx.version_code < GL_REQUIRE:
        raise GLUnavailable(
            f"OSMesa backend: got OpenGL {ctx.info['GL_VERSION']}, need {GL_REQUIRE // 100}.3 core"
        )
    _keepalive.extend([lib, buffer, loader])
    return ctx


_CREATORS = {"egl": _create_egl, "osmesa": _create_osmesa}
