"""The numba sample kernel of DiscreteController agrees with its numpy path (any CPU, any BLAS)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from empact_control.config import ControllerConfig
from empact_control.design import k1_design, k2_design, k3_design
from empact_control.lti import DiscreteController, discretize


@pytest.mark.parametrize("design", [k1_design, k2_design, k3_design], ids=["K1", "K2", "K3"])
def test_kernel_equals_numpy_path_to_rounding(design: object) -> None:
    cfg = ControllerConfig()
    r = discretize(design(cfg), cfg.dt, cfg.prewarp_hz)  # type: ignore[operator]
    fast, slow = DiscreteController(r), DiscreteController(r)
    assert fast._fast  # orders 2 and 3 take the kernel
    slow._fast = False
    rng = np.random.default_rng(3)
    for k in range(3000):
        e = float(rng.normal(0.0, 0.05))
        kw: dict[str, Any] = {"gain": float(rng.uniform(0.5, 2.0)), "integrate": bool(k % 97 > 10),
              "u_min": -0.3, "u_max": 0.3, "offset": float(rng.normal(0.0, 0.05))}
        a, b = fast.step(e, **kw), slow.step(e, **kw)
        # bit-identical where numpy's BLAS fuses multiply-adds in the kernel's order (as on the machine
        # the kernel was written on); otherwise within rounding
        assert a == pytest.approx(b, rel=1e-9, abs=1e-12)
        assert fast.saturated == slow.saturated or abs(abs(a) - 0.3) < 1e-9
    np.testing.assert_allclose(fast.x, slow.x, rtol=1e-9, atol=1e-12)
    assert fast.x_i == pytest.approx(slow.x_i, rel=1e-9, abs=1e-12)
