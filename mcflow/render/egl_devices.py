"""Which EGL device a process renders on (``MCFLOW_EGL_DEVICE``), for machines with several GPUs.

``MCFLOW_EGL_DEVICE=N`` makes this process's context on EGL device ``N`` (glcontext's
``device_index``).  In a cluster worker (``MCFLOW_WORKER_INDEX=i``, set by the Dask executor's
worker plugin) devices are handed out round-robin: ``MCFLOW_EGL_DEVICE=0,2,3`` lists the ones to
use; unset, worker ``i`` takes the ``i mod n``-th of the machine's ``n`` GPU devices (software
renderers left out while there is a GPU), and nothing is chosen where there is one device or
none.  Pure ctypes: no GL is made here.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

ENV = "MCFLOW_EGL_DEVICE"
WORKER_ENV = "MCFLOW_WORKER_INDEX"
_EGL_EXTENSIONS = 0x3055


def device_index(devices: list[int] | None = None) -> int | None:
    """The EGL device this process renders on, or None (glcontext's default, device 0).

    ``devices``: the machine's GPU devices (default: asked of EGL, only in a cluster worker)."""
    value = os.environ.get(ENV, "").strip()
    listed = [v.strip() for v in value.split(",") if v.strip()]
    if not all(v.isdigit() for v in listed):
        raise ValueError(f"{ENV}={value!r}: give a device number (0, 1, ...) or a list of them (0,2,3)")
    worker = os.environ.get(WORKER_ENV, "").strip()
    if not worker.isdigit():
        return int(listed[0]) if listed else None
    pool = [int(v) for v in listed] or (hardware_devices() if devices is None else devices)
    if not listed and len(pool) < 2:
        return None
    return pool[int(worker) % len(pool)]


def hardware_devices() -> list[int]:
    """Indices of this machine's EGL devices that are not software renderers (all of them where each
    is one); empty where EGL cannot list devices."""
    name = ctypes.util.find_library("EGL")
    if name is None:
        return []
    try:
        lib = ctypes.CDLL(name)
        lib.eglGetProcAddress.restype = ctypes.c_void_p
        lib.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        query = lib.eglGetProcAddress(b"eglQueryDevicesEXT")
        describe = lib.eglGetProcAddress(b"eglQueryDeviceStringEXT")
        if not query:
            return []
        devices_fn = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p),
                                      ctypes.POINTER(ctypes.c_int))(query)
        n = ctypes.c_int(0)
        if not devices_fn(0, None, ctypes.byref(n)) or n.value <= 0:
            return []
        devices = (ctypes.c_void_p * n.value)()
        if not devices_fn(n.value, devices, ctypes.byref(n)):
            return []
        software = set()
        if describe:
            string_fn = ctypes.CFUNCTYPE(ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int)(describe)
            for i in range(n.value):
                ext = string_fn(devices[i], _EGL_EXTENSIONS) or b""
                if b"EGL_MESA_device_software" in ext:
                    software.add(i)
        hardware = [i for i in range(n.value) if i not in software]
        return hardware or list(range(n.value))
    except (OSError, AttributeError, ValueError):
        return []
