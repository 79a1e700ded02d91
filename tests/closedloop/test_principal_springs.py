"""spr3pin.closedloop.statics.principal_springs: a coupled n x n stiffness as uncoupled springs along its principal axes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from spr3pin.closedloop.statics import principal_springs
from spr3pin.errors import InputError


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(1, 4).flatmap(lambda n: arrays(float, (n, n), elements=st.floats(-1.0, 1.0))))
def test_principal_springs_of_n_by_n_blocks(A):
    K = A @ A.T * 1e7
    k, V = principal_springs(K)
    np.testing.assert_allclose(V @ np.diag(k) @ V.T, K, atol=1e-6 * max(1.0, np.abs(K).max()))
    np.testing.assert_allclose(V.T @ V, np.eye(len(k)), atol=1e-12)
    assert np.all(k >= 0)


def test_principal_springs_reject_non_square():
    with pytest.raises(InputError, match="symmetric square"):
        principal_springs(np.ones((2, 3)))
