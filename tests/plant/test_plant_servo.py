"""Servo power (eq. 2.3–2.4): winding loss, amplifier loss, no regeneration."""

from __future__ import annotations

import pytest

from empact_plant.params import load_params
from empact_plant.servo import saturate, servo_power, servo_power_kernel

P = load_params("rig-p2")


def test_power_hand_computed() -> None:
    s = P.servo_s  # k = 0.114 N·m/A, R = 0.659 Ω
    pw = servo_power(s, 0.4, 10.0)
    assert pw.mech == pytest.approx(4.0)
    assert pw.elec == pytest.approx((0.4 / 0.114) ** 2 * 0.659)
    assert pw.consumed == pytest.approx(4.0 + (0.4 / 0.114) ** 2 * 0.659 + 25.0)


def test_no_regeneration_credited() -> None:
    s = P.servo_p
    pw = servo_power(s, 2.0, -50.0)  # driven: mechanical power −100 W
    assert pw.mech == pytest.approx(-100.0)
    assert pw.consumed == pytest.approx(pw.elec + 25.0)
    assert servo_power_kernel(2.0, -50.0, s.k, s.R, s.amp_loss) == pytest.approx(pw.consumed)


def test_saturate() -> None:
    assert saturate(20.0, 13.2) == (13.2, True)
    assert saturate(-20.0, 13.2) == (-13.2, True)
    assert saturate(1.0, 13.2) == (1.0, False)
    with pytest.raises(ValueError, match="finite"):
        saturate(float("nan"), 1.0)
