"""MCFLOW_EGL_DEVICE: one device for a process, round-robin over GPUs for cluster workers."""

from __future__ import annotations

import pytest

from mcflow.render.egl_devices import ENV, WORKER_ENV, device_index, hardware_devices


@pytest.fixture(autouse=True)
def clean_env(monkeypatch):
    monkeypatch.delenv(ENV, raising=False)
    monkeypatch.delenv(WORKER_ENV, raising=False)
    return monkeypatch


def test_unset_leaves_the_default_device():
    assert device_index(devices=[0, 1]) is None


def test_a_number_picks_that_device(clean_env):
    clean_env.setenv(ENV, "3")
    assert device_index(devices=[0]) == 3


@pytest.mark.parametrize("worker, want", [(0, 0), (1, 1), (2, 2), (3, 0), (7, 1)])
def test_workers_take_the_machines_gpus_round_robin(clean_env, worker, want):
    clean_env.setenv(WORKER_ENV, str(worker))
    assert device_index(devices=[0, 1, 2]) == want


@pytest.mark.parametrize("worker, want", [(0, 2), (1, 5), (2, 2)])
def test_workers_take_the_listed_devices_round_robin(clean_env, worker, want):
    clean_env.setenv(WORKER_ENV, str(worker))
    clean_env.setenv(ENV, "2, 5")
    assert device_index(devices=[0, 1, 2, 3, 4, 5]) == want


def test_one_device_is_not_chosen_for_a_worker(clean_env):
    clean_env.setenv(WORKER_ENV, "4")
    assert device_index(devices=[0]) is None
    assert device_index(devices=[]) is None


def test_a_bad_value_is_a_clear_error(clean_env):
    clean_env.setenv(ENV, "gpu0")
    with pytest.raises(ValueError, match="MCFLOW_EGL_DEVICE='gpu0'"):
        device_index()


def test_hardware_devices_never_raises():
    devices = hardware_devices()
    assert all(isinstance(i, int) and i >= 0 for i in devices)
