"""Compile the kernels (or load them from numba's cache) before any test times anything."""

from planners import warm_up


def pytest_sessionstart(session):
    warm_up()
