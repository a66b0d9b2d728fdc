"""Traces of a growing path against the traces computed whole."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cspace_assist.apps.traces import GrowingTrace
from cspace_assist.core.arm import Arm, tip_from_config
from cspace_assist.core.torus import TWO_PI, wrapped_polyline


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_a_growing_trace_is_the_trace_of_the_whole_path(seed):
    """Paths that grow by one to a few samples at a time, crossing the square's edges, some
    samples exactly on an edge, going on across or back (where the whole trace breaks the
    line), then another path: the trace kept is at every length the trace computed whole."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(0, 0.8, (120, 2))
    touch = set(rng.choice(np.arange(1, 119), 8, replace=False).tolist())
    path = np.zeros((120, 2))
    for k in range(1, 120):
        path[k] = path[k - 1] + steps[k]
        if k in touch:  # to the next edge exactly, and back or on across at the next sample
            path[k, 0] = np.ceil(path[k - 1, 0] / TWO_PI) * TWO_PI
            steps[k + 1, 0] = rng.choice([-0.2, 0.2])
    arm = Arm(links=(1.0, 0.7, 0.5))
    arm_path = np.concatenate([path, path[:, :1]], axis=1)
    wrapped = GrowingTrace(wrapped_polyline, pointwise=False)
    tips = GrowingTrace(lambda th: tip_from_config(arm, th), pointwise=True)
    count = 1
    while count <= len(path):
        np.testing.assert_array_equal(wrapped.of(path[:count]), wrapped_polyline(path[:count]))
        np.testing.assert_array_equal(tips.of(arm_path[:count]),
                                      tip_from_config(arm, arm_path[:count]))
        count += int(rng.integers(1, 4))
    other = path[:40] + 0.5  # another path, shorter: drawn whole
    np.testing.assert_array_equal(wrapped.of(other), wrapped_polyline(other))
    np.testing.assert_array_equal(wrapped.of(path[:50], key="other joints"),
                                  wrapped_polyline(path[:50]))
