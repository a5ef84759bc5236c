"""Tunables of the CVT component controller, one validated frozen dataclass (§4.3, §5.4.1, §6.1–6.3).

Every default states its provenance (``thesis`` / ``derived`` / ``assumed``) in its docstring. The same
flat keys are used in YAML files (``ControllerConfig.from_yaml``), in a scenario's ``controller:``
mapping and as ROS parameters of the three controller nodes.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from empact_control.errors import ConfigError
from empact_plant.params import yaml_problem

__all__ = ["NODE_PARAMETERS", "SCHEDULE_ROWS", "SLIP_TABLE_6_3", "STRATEGIES", "ControllerConfig"]

STRATEGIES = ("none", "off-tp20", "off-tp30", "integrator")
"""The four K3 switching strategies of §6.3: no switching; K3 off for T_p < 20 N·m; off for T_p < 30 N·m;
integrator switching (held when ẋ_p,ref < −2 mm/s or |T_ICE| < 20 N·m)."""

NODE_PARAMETERS = ("config", "controller_params", "references_rate_hz", "stale_after_s", "preset_T")
"""ROS parameters of the controller nodes that are not controller parameters (:mod:`empact_control.nodes`):
a node's ``--params-file`` may carry them, and ROS' own ``use_sim_time``, beside the controller's, and
:meth:`ControllerConfig.from_yaml` skips them there."""

SLIP_TABLE_6_3: dict[str, tuple[float, ...]] = {"r_g": (0.5, 1.0, 2.0), "nu": (0.018, 0.008, 0.008)}
"""The slip reference of the §6.3 / §6.4.1 simulations: 1.8 % at r_g 0.5, 0.8 % at 1 and 2, linear in between
(the rig scripts' default table, and the references the loop analysis runs at)."""

SCHEDULE_ROWS = ("schedule_low", "schedule_med", "schedule_med_curve", "schedule_od")
"""The g_K3 rows, in the order of ``schedule_ratios``."""


@dataclass(frozen=True)
class ControllerConfig:
    """Controller parameters (SI units).

    The run figures in these docstrings were measured on the plant of their date. The last plant change
    is the stiffness fit of 2026-12-17 (the worm at §4.1's bound, 25 N·m/rad, and the driveshaft on Table B.1's
    49 Hz mode as App. B.4 says; :func:`empact_plant.linear.calibrate_stiffnesses`): the gains and the g_K3
    rows were re-derived on it with ``empact control tune`` and the figures marked "2026-12-17" measured with
    them; the comparisons between variants of a parameter dated earlier were measured on the earlier plant
    (a 4.2 N·m/rad worm and a 21 Hz driveshaft). Those of k1_velocity_ff, k1_velocity_ff_up, the slip guard
    and safe_margin were re-run on the 2026-12-17 plant with K1's end-stop release and mass feedforward, and
    stand beside the earlier ones. K1's corners were then re-chosen so that one gain puts the ratio loop's
    crossover in 8–10 Hz at all three ratios (5 / 60 / 0.75 Hz instead of 3 / 48 / 1 Hz, see
    ``k1_lead_zero_hz``) and every gain and g_K3 row re-derived with ``empact control tune``; the variant
    comparisons in these docstrings are still those of the earlier corners, except where one says so. The
    ``disturbance`` and ``shift-rig`` figures here are on those scenarios' earlier slip reference, §6.3's fixed
    table, except where a docstring names the §7.2 reference (``safe_margin``'s, the slip guard's); both
    scenarios now have the §7.2 reference (``slip_ref: strategy``), and the README gives their figures on it.
    With that, ``safe_margin`` went from 50 to 30 N·m (its docstring gives what it changed); the run figures
    in the other docstrings are with 50 unless they say otherwise."""

    dt: float = 1e-3
    """Sample time T [s] (thesis §A.2: 1 kHz)."""
    prewarp_hz: float = 10.0
    """Tustin prewarp frequency [Hz] (assumed: the 10 Hz design bandwidth of §4.2 is matched exactly)."""

    # K1 ratio controller θ_mp → T_mp (§5.4.1, §6.1.1)
    k1_gain: float = 0.27832
    """K1 gain [N·m/rad] (derived: ``empact control tune`` on rig-p2, the geometric centre of the gains that put
    the highest 0 dB crossover within 8–10 Hz at LOW, MED and OD at once, 0.2751–0.2815 with the corners
    below (:func:`empact_control.loops.ratio_gain_window`), on the linearized rig with the viscous actuation
    friction, §4.2 / §6.1.1; ``empact control loops``: 9.04 / 8.16 / 9.92 Hz, PM 52 / 62 / 58°)."""
    k1_integrator_zero_hz: float = 0.75
    """Zero of the lag part whose pole is at the origin [Hz] (assumed: about a decade below the 8–10 Hz
    crossover, 4–5.5° phase loss there; §5.4.1 gives no number). Corners below are given as lead zero /
    lead pole / integrator zero: 5 / 60 / 0.75 Hz, before K1 was re-shaped for 8–10 Hz at all three ratios
    3 / 48 / 1 Hz (see ``k1_lead_zero_hz``)."""
    k1_lead_zero_hz: float = 5.0
    """Lead zero [Hz] (assumed: with the pole at 60 Hz, 54–58° of lead at 10–15 Hz, so the phase loss is
    minimal there, §5.4.1). With the earlier 3 / 48 / 1 Hz no single gain put all three ratios in 8–10 Hz:
    MED reaching 8 Hz needed a gain 0.4 % above the one that kept OD at 10 Hz (0.18256 against 0.18188
    N·m/rad; tuned to 9 Hz at MED, 0.19691, OD crossed at 10.6 Hz; 0.1822 gave 9.05 / 7.95 / 10.01 Hz).
    Chosen from a scan on the rig-p2 plant (lead zeros 3–5 Hz, poles 40–130 Hz, integrator zeros
    0.5–1 Hz, windows with a phase margin ≥ 50°; wider ranges with less margin): 5 / 60 / 0.75 Hz gives a
    2.3 % window with ≥ 52°. The scan stopped at a 5 Hz zero; a review found 6 Hz zeros with poles of
    80–130 Hz and integrator zeros of 0.5–0.75 Hz giving 3.5–3.7 % windows with 51–54° and ≈ 12 % more gain.
    6 / 100 / 0.5 Hz (window 0.3105–0.3216, tuned 0.31599, K2/K3/rows re-derived), measured against the
    shipped corners with ``k1_stop_push``: ``shift`` 0.86 rad and 2.3 % slip (0.72 rad, 1.8 %), ``shift-rig``
    0.83 rad (0.71), ``switching`` slip peaks 4.4 / 1.8 / 1.5 / 1.06 % (3.1 / 1.5 / 1.5 / 1.01), −100 N·m at
    r_g 1 6.2 % (5.9), FTP72 max / p99 2.24 / 0.94 rad (2.32 / 0.96), Audi 2.26 / 1.07 rad (2.30 / 0.94):
    worse on the rig scenarios and the Audi's p99, so not taken. Against 3 / 48 / 1 Hz at 0.19691, with the
    other gains and g_K3 rows re-derived by ``empact control tune`` (both before ``k1_stop_push``): ``shift``
    0.79 → 0.72 rad, ``shift-rig`` 0.74 → 0.71 rad, FTP72 max / p99 |e_θmp| 2.61 / 1.11 → 2.33 / 0.98 rad,
    Audi 2.51 / 1.04 → 2.30 / 0.93 rad (``empact batch``)."""
    k1_lead_pole_hz: float = 60.0
    """Lead pole [Hz] (assumed: 12× the lead zero, centre √(5·60) = 17 Hz. Below the 60 Hz pole the 30 Hz
    low-pass already rolls K1 off: |K1| peaks at 1.08 N·m/rad at 27 Hz, against 1.21 with the earlier
    3 / 48 Hz lead)."""
    k1_lowpass_hz: float = 30.0
    """2nd-order Butterworth low-pass [Hz] (thesis §5.4.1)."""

    k1_velocity_ff: float = 0.0067
    """Velocity feedforward on K1 [N·m·s/rad]: T_mp += this · ω_mp,ref with ω_mp,ref = r_p ẋ_p,ref (assumed
    extension, not in the thesis; derived: the Shafai damping reflected to the primary servo through the
    worm, b_s / (r_p² η_worm) = 2e6 N·s/m / ((2e4 1/m)² · 0.75) = 6.7e-3, eq. 3.26 with rig-p2's closing
    b_s and worm efficiency). In the ``shift`` run it lowered max |e_θmp| from 3.4 to 1.7 rad (2026-12-16,
    earlier plant); on the 2026-12-17 plant with the mass feedforward, both with ``k1_velocity_ff_up`` 0,
    2.74 → 1.21 rad (K1's earlier 3 / 48 Hz lead). Used for ẋ_p,ref ≤ 0 (down-shifts) and for up-shifts too
    when ``k1_velocity_ff_up`` is 0."""
    k1_velocity_ff_up: float = 0.012
    """Velocity feedforward for up-shifts (ẋ_p,ref > 0) [N·m·s/rad], 0 = ``k1_velocity_ff`` (assumed
    extension: closing the primary sheave drives the worm against the belt's clamping force, opening it is
    helped by it, so the torque per servo speed is not symmetric). Derived from the ``shift`` run on
    rig-p2: T_mp settles at ≈ 1.0–1.2 N·m at the start of the +4 mm/s up-shift (ω_mp,ref = 80 rad/s) but at
    −0.25 N·m in the −2 mm/s down-shift (−40 rad/s, which 0.0067 matches); of 0.012 / 0.015 / 0.018, 0.012
    gave the smallest max |e_θmp| there (1.61 → 0.80 rad, 2026-12-16, earlier plant; on the 2026-12-17
    plant 1.43 → 0.76 rad; with the mass feedforward ``k1_accel_ff`` 0.79 / 1.09 / 1.51 rad for 0.012 /
    0.015 / 0.018, and 1.21 rad with the symmetric 0.0067; with K1's 5 / 60 Hz lead 0.72 rad, and 1.09 with
    the symmetric 0.0067)."""
    k1_accel_ff: float = 1.75e-4
    """Mass feedforward on K1 [N·m·s²/rad = kg·m²]: T_mp += this · θ̈_mp,ref with θ̈_mp,ref = r_p ẍ_p,ref,
    ẍ_p,ref differenced from successive ẋ_p,ref (assumed extension, not in the thesis; 0 = off). Derived:
    the inertia the primary servo sees on the rig-p2 linear model, 1/(|P11| ω²) between 15 and 30 Hz (the
    mass line above the belt modes and below P11's 68 Hz dip) = 1.71–1.81e-4 kg·m² at LOW, MED and OD
    (tests/control/test_control_mass_ff.py), i.e. the rotor of Table A.1 (7.1e-5) plus the worm, ring and
    sheave inertias reflected through the worm. Measured on the 2026-12-17 plant, without → with: FTP72
    (``empact batch ftp72``) max |e_θmp| 3.08 → 2.64 rad, p99 1.14 → 1.11 (the largest errors are quick
    reversals of the ratio reference after a throttle lift-off, ±3.5 mm/s within 0.15 s); Audi 3.07 → 2.51 rad,
    p99 1.01 → 1.05; ``shift-rig`` 1.13 → 0.74 rad, servo peak 276 → 246 W; ``switching`` 1.22–1.24 →
    0.83–0.95 rad, slip peaks 3.1 / 1.5 / 1.45 / 0.92 → 3.9 / 1.6 / 1.44 / 1.04 % (none / off-tp20 /
    off-tp30 / integrator); ``shift`` 0.76 → 0.79 rad. 1e-4 / 3e-4 / 1e-3 on FTP72's first 200 s (a
    prototype differencing the same way): max 2.78 / 2.50 / 3.40 rad against 3.08 without. (The cycle figures
    above are with the end-stop release as first built; with its stop detection made exact: FTP72 2.61 rad,
    p99 1.11; Audi 2.51 rad, p99 1.04. With K1's 5 / 60 Hz lead, without → with: ``shift-rig`` 1.00 →
    0.71 rad; ``switching`` 1.21–1.23 → 0.79–0.85 rad, slip peaks 3.2 / 1.8 / 1.5 / 0.90 → 3.1 / 1.5 / 1.5 /
    1.01 %; ``shift`` 0.70 → 0.72 rad.)"""
    k1_stop_release: float = 1.0
    """End-stop release of K1 [rad], 0 = none (assumed extension, not in the thesis). While θ_mp,ref sits at
    a mechanical end stop (r_g,ref at geometry.r_g_min or r_g_max), K1's integrator winds up against it:
    under clamping the rigid reconstruction of θ_mp,ref lies ≈ 0.1 rad beyond where the servo can go
    (≈ −1.2 N·m into the LOW stop after a few seconds of standstill on the Audi cycle). Once θ_mp,ref is
    this far from the stop again (within 0.5 s of leaving it, ``controllers.STOP_RELEASE_WINDOW_S``), the
    integrator, if it pushes into the stop, fades to zero over ``fade_s``. Only the lead-lag K1 has the
    integrator state this acts on; with ``k1_model`` it is off. 1 rad ≈ 0.05 mm of sheave travel (§6.4.1):
    well above the ≈ 0.15 rad by which the reference generator rings at the stop, small against a shift.
    While the reference stays at the stop the push is kept, up to ``k1_stop_push`` × |T_p,est| (the whole
    push added ≈ 3.6 kN of clamping at the Audi's full-throttle launch from LOW, where K3 is at the secondary
    servo's limit; with K1's 5 / 60 Hz lead that launch does not need it, see ``k1_stop_push``). Measured with
    ``empact batch audi-a3`` (2026-12-17 plant, before the mass feedforward): max |e_θmp| 5.13 rad without
    the release, 3.00 / 3.07 / 3.03 / 3.17 rad at 0.5 / 1 / 1.5 / 2 rad; the slip bursts of the full-throttle
    up-shift at 6.8 s (K3 saturated) reach 23 % instead of 19 % (|ν| > 10 % for 0.032 % instead of 0.018 %
    of the cycle's driving time). FTP72 (``empact batch ftp72``): 3.24 → 3.08 rad, p99 1.22 → 1.14 rad,
    |ν| > 3 % for 0.034 → 0.029 % of the driving time. With ``k1_accel_ff``, the Audi's first up-shift from
    LOW: 2.39 rad with the release, 5.15 rad without it; with K1's 5 / 60 Hz lead 2.28 / 4.73 rad, and with
    ``k1_stop_push`` as well 1.94 / 4.73 rad."""
    k1_stop_push: float = 0.004
    """Limit on K1's push into a parked end stop [N·m of T_mp per N·m of |T_p,est|] (assumed extension, not in
    the thesis; 0 = no limit). While θ_mp,ref sits at a stop (within ``controllers.STOP_BAND_RAD`` of it,
    detected as for ``k1_stop_release``, which must be on), the integrator's torque into the stop is held to
    this × |T_p,est| of the references; K1's proportional part still pushes (≈ 0.03 N·m at the 0.1 rad
    shortfall). The clamping the push adds is wanted in proportion to the torque the belt carries (eq. 3.24),
    not at standstill, where it only costs copper loss. The integrator does not wind beyond the limit, and an
    excess above it (the limit falls when the torque does) decays with the time constant ``fade_s``, so the
    torque does not step. 0.004 allows the whole ≈ 1.2 N·m the integrator winds up to at |T_p,est| ≥ 300 N·m
    (the Audi's full-throttle launch through the open converter); after a standstill, where the limit is
    ≈ 0.004 × the idle torque, the push builds again at only ≈ 0.13 N·m/s (k_i × the 0.1 rad shortfall), so a
    launch starts with hardly any. Measured (``empact batch``, rig-p2-3rd, K1's 5 / 60 Hz lead), no limit (0)
    / 0.012 / 0.004 / 1e-6 (no push): FTP72 mean P_mp 38.2 / 35.9 / 32.9 / 32.2 W (thesis ≈ 28 W; 29 % of the
    cycle is spent at the LOW stop, where the whole push cost 20.7 W in the servo), max |e_θmp| 2.33 / 2.34 /
    2.32 / 2.35 rad; Audi max |e_θmp| 2.30 rad at all four, |ν| > 10 % for 0.020 / 0.029 / 0.019 / 0.025 % of
    the driving time (a spread of marginal bursts, not a trend). So on these cycles the push is not needed
    any more (on the earlier plant a LOW inside the stop, never pushing, let the Audi's launch slip to
    109 %); 0.004 keeps it where the torque is high, at 0.7 W of FTP72's P_mp. With 0.004 the Audi's first
    up-shift from LOW gives 1.94 rad (2.28 without the limit)."""

    # K2 secondary-servo velocity controller ω_ms → T_ms (§5.4.1)
    k2_gain: float = 0.020132
    """K2 gain [N·m/(rad/s)] (derived: ``empact control tune`` on rig-p2, 0 dB crossover at 20 Hz on the
    equivalent plant with K1 closed, §5.4.1)."""
    k2_lag_zero_hz: float = 5.0
    """Lag zero [Hz] (assumed: finite low-frequency boost, no integral action, §4.2)."""
    k2_lag_pole_hz: float = 1.25
    """Lag pole [Hz] (assumed: DC gain 4× the mid-band gain; finite, so θ_ms is not held stiff, §4.2)."""
    k2_lead_zero_hz: float = 40.0
    """Lead zero [Hz] (assumed: the equivalent plant is already at −90° around 20 Hz (rig-p2), so the lead
    only compensates the sampling delay and the 65 Hz chain resonance, 37° at 80 Hz)."""
    k2_lead_pole_hz: float = 160.0
    """Lead pole [Hz] (assumed: 4× the lead zero)."""

    k2_clamping_compliance: float = 6.0
    """dθ_ms/dT_ms of the clamping path [rad/(N·m)]: K2's reference adds this times the rate of K3's
    command, so that K2 damps the secondary servo without resisting the motion a commanded clamping
    change needs (assumed extension, not in the thesis; 0 = the thesis' K2). Derived: the static
    dθ_ms/dT_ms of the rig-p2 linear model at MED is 7.97 rad/(N·m); 6 (assumed: 75 % of it) gives the
    slip loop, which :mod:`empact_control.loops` analyses with this path, the largest K3 gain with
    ≥ 30° / 6 dB margins at MED (0, 2, 4, 6, 8 compared))."""

    # K3 slip controller |ν̂| → T_ms (§6.1.1)
    k3_gain: float = 203.54
    """K3 integral gain that the schedule g_K3 multiplies [N·m/s per unit slip] (derived: ``empact control
    tune`` on rig-p2: the largest gain with ≥ 30° phase and ≥ 6 dB gain margin at every crossing and first
    crossover ≤ 9.5 Hz on the equivalent plant with K1, K2 and the K3 → K2 clamping-rate path closed, at
    r_g = 1, ν = 0.8 %; the schedule rows are the same rule's ratio to it elsewhere)."""
    k3_zero_hz: float = 6.32
    """Complex zero pair [Hz] (thesis §6.1.1)."""
    k3_zero_zeta: float = 0.61
    """Relative damping of the zero pair [-] (thesis §6.1.1)."""
    k3_pole_hz: float = 175.0
    """Lead pole [Hz] (thesis §6.1.1)."""
    k3_lowpass_hz: float = 13.0
    """2nd-order low-pass [Hz] (thesis §6.1.1)."""
    k3_lowpass_zeta: float = 1.0
    """Low-pass relative damping [-] (thesis §6.1.1)."""

    # K3 slip guard (assumed extension, not in the thesis: the linear K3 above is untouched below the band)
    slip_guard_band: float = 0.004
    """Slip above ν_ref [-] beyond which the guard acts on |ν̂| − ν_ref − band (assumed: twice the ±0.2 %
    slip-estimate error of §4.1, so estimate noise never triggers it and the loop figures of
    :mod:`empact_control.loops`, which are small-signal, stay those of the linear K3)."""
    slip_guard_gain: float = 50.0
    """Unfiltered proportional clamping torque per unit slip above the band [N·m] (0 = off). With the belt at
    its traction limit a doubled load lets the slip grow about 1 % per 5 ms; the linear K3 answers through
    its 13 Hz low-pass and peaked at 5.1 % on the earlier plant (``empact batch disturbance``, −50 N·m at r_g 1 and 2;
    3.95 % at r_g 1 on the 2026-12-17 plant, 3.08 % with the guard; all on the scenario's earlier fixed
    §6.3 reference: on its §7.2 reference, 0.49 % at r_g 1, further from the traction peak, the guard takes
    the peak only from 2.22 to 2.19 %, tests/control/test_control_batch.py). Measured
    with ``slip_guard_integral`` 500 on ``disturbance`` r_g 1 / 2 (2026-12-16), 0 / 50 / 70: −50 N·m pulse
    peak 5.1 / 3.5 / 3.5 % and 5.1 / 2.9 / 2.9 %; 30 with 800: 3.6 / 2.9 % but the pulse back after 0.27 s at
    r_g 1. As the only guard term (no integral) it released the clamping as soon as the slip fell under
    the band and the slip burst again 0.1 s later. On the 2026-12-17 plant the integral does most of it: with
    integral 500, 0 / 50 / 70 give 3.15 / 3.08 / 3.07 % and 2.10 / 2.08 / 2.08 %, the r_g 1 pulse back after
    0.26 / 0.15 / 0.15 s; 30 with 800: 3.08 / 2.09 %, 0.21 s; the guard off (gain and integral 0): 3.95 /
    2.10 %, 0.23 s."""
    slip_guard_integral: float = 300.0
    """Rate at which the guard charges K3's integrator per unit slip above the band [N·m/s] (0 = off; only
    while the integrator runs), so the clamping the guard raised is kept after the burst and K3 unwinds it
    at its own pace. Measured (2026-12-16, gain 50, r_g 1 / 2): 150 / 300 / 400 / 500: −50 N·m step back
    within 0.5 % of ν_ref after 0.21 / 0.15 / 0.19 / 0.20 s and 0.16 / 0.16 / 0.12 / 0.12 s, pulse
    0.11 / 0.18 / 0.19 / 0.22 s and 0.04 / 0.13 / 0.14 / 0.20 s; 1000 and more over-clamp (step back 0.4–0.5 s).
    On the 2026-12-17 plant the choice within 150–500 hardly matters: step back 0.076 / 0.078 / 0.080 /
    0.083 s and 0.064 / 0.061 / 0.064 / 0.061 s, pulse 0.144 / 0.147 / 0.148 / 0.150 s and 0.139–0.140 s,
    −100 N·m peak at r_g 1 5.97 / 5.76 / 5.40 / 5.46 %; 1000 still over-clamps (step back 0.21 s at r_g 1)."""
    slip_guard_shift_rate: float = 0.5e-3
    """The guard charges the integrator only while |ẋ_p,ref| is at most this [m/s] (assumed: 0.5 mm/s, a
    ratio at rest). Measured on ``shift`` (2026-12-16): charging during the −2 mm/s down-shift kept the
    clamping at 28 kN after a burst at r_g 0.72 and the primary servo fell 1.84 rad behind (0.83 without);
    a cap at the conventional safety clamping instead kept ``shift`` at 0.83 rad but let the −50 N·m step at
    r_g 1 burst a second time (back after 0.21 s). On the 2026-12-17 plant ``shift`` has no such burst:
    charging always (1.0 m/s) gives the same max |e_θmp| (0.79 rad, K1's earlier 3 / 48 Hz lead) and slip
    peak (1.8 %)."""
    slip_guard_min_omega_p: float = 120.0
    """The guard acts only above this |ω_p| [rad/s] (measured: without the limit FTP72's time with
    |ν| > 10 % rose 0.026 → 0.073 %: at 40 rad/s the Hall-based ν̂ is coarse and the slip dynamics are
    5× faster (∝ 1/ω_p, App. B.2), so the unfiltered term chattered the servo between its limits through
    K2's clamping-rate path; 120 and 160 gave 0.014 and 0.024 % with gain 50, integral 500; with the
    shipped 300, the shift-rate limit and the floor-release fix 0.070 % (2026-12-16, earlier plant), against
    0.021 % without the guard
    (bursts at launches below 40 rad/s, where the guard is off), while the time above 3 % fell
    0.20 → 0.16 %). On the 2026-12-17 plant (FTP72, ω_p > 30 rad/s; > 10 % / > 3 % / largest |ν|): 0 →
    0.0089 / 0.043 % / 175 %, 120 → 0 / 0.030 % / 6.8 %, 160 → 0 / 0.033 % / 8.9 %; the guard off (gain
    and integral 0) 0.0040 / 0.23 % / 11.2 %. The guard's steps also reach K2 through its clamping-rate path
    (K2 reads K3's command): at the −50 N·m pulse at r_g 1 K2 goes to +T_max, then −T_max for ~8 ms. Feeding K2
    the linear K3 only (guard excluded; measured 2026-12-16) raised that pulse's peak 3.85 → 4.29 % (r_g 2:
    2.92 → 3.19 %) while ``shift``'s slip peak fell 4.9 → 2.3 %, so K2 keeps reading the whole command."""

    # Designs from the toolkit (thesis §6.1.2): replace the manual loop shapes
    k1_model: str = ""
    """File of a K1 exported by ``empact design hinf`` (``k1_hinf.yaml`` / ``.npz``; '' = the lead-lag K1
    above): its continuous (A_c, B_c, C_c, D_c) [N·m/rad on e = θ_mp,ref − θ_mp] is used instead, in the
    nodes, the batch runner and ``empact control loops`` alike. A relative path is taken from the
    working directory."""
    k3_model: str = ""
    """File of a K3 exported by ``empact design hinf`` (``k3_hinf.yaml``; '' = the K3 above). The toolkit
    designs on ν in % with e = r − y, so the K3 used is −100 × the exported one (K3 here acts on
    |ν̂| − ν_ref as a fraction); the gain schedule g_K3 still multiplies it (1.0 at r_g 1, ν_ref 0.8 %
    with the default rows), ``k3_gain`` does not."""

    k3_speed_scale_omega_p: float = 150.0
    """Below this |ω_p| [rad/s] K3's scheduled gain is scaled by |ω_p| / it (0 = off; an assumed extension of
    the §6.2 schedule). The slip dynamics are inversely proportional to ω_p (App. B.2: d ν/dt carries
    1/ω_p), so at a launch's 25–40 rad/s the loop designed at the rig's 150–200 rad/s had 4–8× its gain and
    the belt ran away down its traction tail and rang stick-slip with the clamping at its limit. Measured on
    FTP72 (ground truth over ω_p > 30 rad/s, 2026-12-17 plant with K1's end-stop release and mass
    feedforward, K1's earlier 3 / 48 Hz lead), off / 150: |ν| > 10 % for 0.025 / 0.000 % of the time, > 3 %
    for 0.064 / 0.033 %, largest |ν| 153 % (the launch at 332.3 s; seven bursts above 10 %) / 6.9 % (on the
    earlier plant, with c_tc 5.6: 123 % at 551.9 s / 20.5 %). With K1's 5 / 60 Hz lead and ``k1_stop_push``:
    > 10 % for 0.020 / 0.000 %, > 3 % for 0.053 / 0.030 %, largest 134 % (at 504.2 s; four bursts, the first
    at 396.6 s to 81 %) / 6.4 %. 150 leaves the rig experiments (150–200 rad/s) and the loop figures (at
    200 rad/s) as they were."""

    # Gain scheduling g_K3(ν_ref, r_g,ref) (§6.2, Figure 6.7a)
    schedule_ratios: tuple[float, ...] = (0.5, 1.0, 1.1, 2.0)
    """Ratios of the schedule rows ``schedule_low``, ``schedule_med``, ``schedule_med_curve``,
    ``schedule_od`` [-] (thesis §6.3–6.4: LOW, MED, OD at 0.5, 1, 2; a fourth row at 1.1, the ratio of the
    MED traction curve (Figure 3.6), where its peak lies closest to the 0.8 % slip reference: a MED row
    tuned at r_g = 1 alone left the slip loop unstable at r_g 1.1–1.2, ``empact control loops`` swept over
    the ratios)."""
    schedule_slip: tuple[float, ...] = (0.004, 0.006, 0.008, 0.012, 0.018)
    """Slip grid of the schedule [-] (assumed: spans the references 0.8–1.8 % of §6.3–6.4)."""
    schedule_low: tuple[float, ...] = (6.9236, 3.1199, 1.6924, 0.6732, 0.2913)
    """g_K3 at LOW over ``schedule_slip`` [-] (derived: ``empact control tune`` on rig-p2, the rule of ``k3_gain``
    at each point, 2026-12-17. ``empact control loops``: slip crossover 9.5 Hz at 1.8 %, PM 50°, GM 8.6 dB;
    ≥ 31.9° / 8.8 dB at every ratio from 0.7 to 2.2 at §6.3's references, those of the ``shift`` and
    ``switching`` scenarios, ``--ratios``)."""
    schedule_med: tuple[float, ...] = (4.2503, 1.7743, 1.0, 0.0275, 0.0275)
    """g_K3 at MED (r_g 1) over ``schedule_slip`` [-] (derived: ``empact control tune``, 2026-12-17; 1.0 at the
    nominal 0.8 % by construction. At 1.2 % (93 % of the r_g 1 traction peak of 1.29 %) the rule admits only
    0.0275 and nothing beyond the peak, so 1.8 % holds it)."""
    schedule_med_curve: tuple[float, ...] = (3.1304, 1.2806, 0.8767, 0.8767, 0.8767)
    """g_K3 at the MED traction curve's ratio r_g 1.1 over ``schedule_slip`` [-] (derived: ``empact control
    tune``, 2026-12-17; from 0.8 % on, at and beyond the 0.95 % traction peak there, the 0.8 % entry held:
    PM 32° at r_g 1.1, ν_ref 0.8 %)."""
    schedule_od: tuple[float, ...] = (7.0572, 3.7601, 2.7539, 2.7539, 2.7539)
    """g_K3 at OD over ``schedule_slip`` [-] (derived: ``empact control tune``, 2026-12-17: slip crossover
    9.5 Hz at 0.8 %, PM 49°, GM 10.1 dB; the 0.8 % entry held from there on. On the earlier plant (a 21 Hz
    driveshaft) the rule's gain at OD put |L| > 1 again at 17.6–23.5 Hz and 0.7 was kept, for a 4.8 Hz
    crossover)."""

    # Switching (§6.3, §7 intro)
    strategy: str = "integrator"
    """K3 switching strategy, one of :data:`STRATEGIES` (thesis §6.3; chapter 7 uses ``integrator``)."""
    x_p_dot_hold: float = -2e-3
    """K3 integrator held when ẋ_p,ref is below this [m/s] (thesis §7 intro: −2 mm/s)."""
    T_ice_hold: float = 20.0
    """K3 integrator held when |T_ICE| is below this [N·m] (thesis §7 intro: 20 N·m)."""
    omega_s_off: float = 10.0
    """K3 off below this secondary speed ω_s [rad/s] (thesis §7 intro: 10 rad/s ≈ 2 km/h); compared with
    max(|ω_s|, r_g,ref |ω_p|), so that a secondary stopped by gross slip does not switch K3 off
    (:mod:`empact_control.switching`)."""
    omega_s_hysteresis: float = 1.0
    """K3 back on above ω_s,off + this [rad/s] (assumed: avoids chattering at the threshold)."""
    integrator_reset: bool = False
    """Leak the K3 integrator to zero while held instead of freezing it (§4.2 asks that reset be possible)."""
    fade_s: float = 0.05
    """Bumpless transfer time [s]: K3's feedback part fades to zero over this when K3 switches off, a reset
    integrator leaks over it, and K1's push into an end stop fades out over it (``k1_stop_release``)
    (assumed: 50 ms, short against the 0.1 s slip events of §4.2)."""

    # Limits, feedforward, watchdog
    T_ms_min: float = 0.0
    """Lowest K3 output (clamping torque) [N·m] (thesis §6.3: the clamping forces saturate at 0 N)."""
    T_ms_ff_min: float = 0.1
    """Floor of the clamping feedforward [N·m] (thesis §7.2: minimal actuation torque T_ms = 0.1 N·m)."""
    ff_safety: float = 1.0
    """Factor on the feedforward clamping force [-] (1: the slip loop supplies the rest, §4.3)."""
    safe_factor: float = 1.3
    """Conventional clamping where slip is not controlled [-]: while K3 is off (low speed, ``off-tp``
    strategies) or its integrator is held for low |T_ICE|, the clamping is at least this factor times the
    force that carries |T_p| at the traction peak (thesis §1.3: the usual safety factor is 1.3–1.5).
    Without it the belt slipped grossly for 18 s at standstill with the TC open, and K3 chattered at
    1–15 kN on coast-downs (FTP72 on rig-p2-3rd, ν > 10 % for 4 % of the time with ω_p > 30 rad/s)."""
    safe_margin: float = 30.0
    """… or the force that carries |T_p| plus this absolute margin [N·m], whichever is larger. Assumed: thesis
    §1.3 says conventional hydraulic CVTs use an absolute margin "large enough to suppress torque
    disturbances up to 30 or 50 [Nm]" at low input torque; the thesis' own controller has no such floor
    (§6.3: with K3 off the clamping "saturate[s] at 0 [N]"), it is this project's (FTP72 needs it while K3's
    integrator is held: without it there 14 launches slip above 10 %). 30 rather than 50 is chosen for the
    ``disturbance`` row at r_g 0.5, where the rig's 17 N·m holds K3's integrator (|T_ICE| < 20 N·m) and the
    floor sets the clamping: T_ms 0.157 against 0.225 N·m with 50, the slip 0.37 % under its 0.82 %
    reference instead of 0.55 % under 0.87 %, so the −50 N·m pulse is back within the row's 0.5 % band after
    0.18 s instead of never. The harder floor of 50 rejects the load better there (pulse peak 1.08 against
    1.70 %, step 1.26 / 1.59 %, −100 N·m 3.2 / 6.0 %): 30 passes the row by the band, not by regulating
    to the reference. On the rest, 30 against 50 (all measured with ``empact batch``): FTP72 P_ms 28.5 / 29.3
    W, η_Empact 80.1 / 79.8 %, max / p99 |e_θmp| 2.34 / 0.95 against 2.32 / 0.96 rad, |ν| > 3 % for 0.033 /
    0.030 % of the driving time, never > 10 %, largest 6.7 / 6.4 %; Audi |ν| > 10 % for 0.023 / 0.019 % (the
    spread of a few marginal bursts, see ``k1_stop_push``; the first up-shift's 21.4 / 19.8 %, 140.2 s's 25.2 /
    20.4 %), largest 46.3 / 46.7 %, max |e_θmp| 2.36 / 2.30 rad; ``switching`` slip peaks 3.1 / 2.0 / 1.5 /
    1.05 against 3.1 / 1.5 / 1.5 / 1.01 % (integrator switching still the smallest); ``shift-rig`` 0.80 /
    0.72 rad, slip 1.03 / 0.74 %. Earlier (§6.3's fixed reference in ``disturbance``, where the floor
    clamped r_g 0.5 too): 50 against 30 took its −100 N·m pulse from 15.6 to 9.1 % (earlier plant) and from
    6.15 to 3.33 % (2026-12-17 plant), the reason 50 was the default then."""
    safe_rate: float = 2.0
    """Rate [N·m/s] at which that clamping floor follows its target, so entering or leaving a safe mode
    never steps the servo torque (assumed: 2 mN·m per sample, the bumpless bound of the K3 tests; 0.4 N·m
    ≈ 20 kN in 0.2 s)."""
    carry_factor: float = 1.0
    """Torque-carrying floor [-] (0 = none): while the slip alarm stands (|ν̂| has passed ``slip_error_factor`` ×
    the traction peak's slip ν_peak(r_g,ref) and is not yet back below ν_peak), the secondary clamping torque,
    K3's command and K2's with K3's previous one, is at least this times the clamping that carries |T_p,est| (the
    largest since the alarm) at the traction peak μ_max (eq. 3.24–3.25,
    :meth:`~empact_control.feedforward.ClampingFeedforward.carry`). Below that force no slip carries the estimated
    torque, so no combination of commands may take the clamping there once the belt has run off the stable side
    of μ(ν) (§3.2.3). Assumed: 1, the force itself; a range 1–1.3 (up to ``safe_factor``). Not as a floor at
    all times: with the belt on the stable side it carries the torque, and the commanded torque then lies well
    below the friction-free force at times (actuation friction holds the sheave; T_p,est may exceed T_p), and
    the thesis' own switching lets the clamping fall to 0 N (§6.3)."""
    slip_error_factor: float = 3.0
    """A slip error (``/diagnostics`` ERROR, with a recovery) is an estimated |ν̂| above this times the slip at
    the traction peak ν_peak(r_g,ref) for ``slip_error_time_s`` [-]. Assumed: at 3 ν_peak the traction curve
    of :mod:`empact_plant.traction` (shape 1.6) has fallen to 0.83 μ_max, far on its unstable side (the slip
    runs away there unless the clamping rises); a range 2–5 (at 2 μ is 0.93 μ_max, close to the peak)."""
    slip_error_time_s: float = 0.1
    """How long the slip must stay above ``slip_error_factor`` ν_peak for a slip error, and below ν_peak to
    clear it [s] (thesis §4.2: the slip events of road disturbances last less than 0.1 s, and short slip
    events are allowed; longer ones are not). While the error stands, K3's clamping floor is raised to the
    recovery clamping (:meth:`~empact_control.feedforward.ClampingFeedforward.recovery`) within ``fade_s``
    and K2 fills in for a K3 command below it; afterwards the floor decays at ``safe_rate`` (bumpless)."""
    watchdog_periods: int = 5
    """Safe state when no fresh measurement for this many periods [-] (assumed: 5 ms, half the 10 Hz loops'
    rise time)."""
    watchdog_recover: int = 10
    """Fresh samples in a row needed to leave the safe state [-] (assumed)."""
    T_ms_safe: float = 0.4
    """Clamping torque held in the safe state [N·m] (assumed: ≈ 20 kN, which transmits the rig's
    peak torque at μ ≈ 0.09 in every ratio, cf. §2 and eq. 3.24)."""

    @property
    def fade_samples(self) -> int:
        """``fade_s`` in controller samples (at least one): the length of every fade of K1 and K3."""
        return max(1, round(self.fade_s / self.dt))

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            bad = isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            if f.type in ("float", float) and bad:
                raise ConfigError(f.name, value, "must be a finite number")
        positive = ("dt", "k1_gain", "k1_integrator_zero_hz", "k1_lead_zero_hz", "k1_lead_pole_hz",
                    "k1_lowpass_hz", "k2_gain", "k2_lag_zero_hz", "k2_lag_pole_hz", "k2_lead_zero_hz",
                    "k2_lead_pole_hz", "k3_gain", "k3_zero_hz", "k3_zero_zeta", "k3_pole_hz", "k3_lowpass_hz",
                    "k3_lowpass_zeta", "fade_s", "ff_safety", "T_ms_safe", "safe_rate")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ConfigError(name, getattr(self, name), "must be > 0")
        nyquist = 0.5 / self.dt
        for name in ("prewarp_hz", "k1_lowpass_hz", "k1_lead_pole_hz", "k2_lead_pole_hz", "k3_pole_hz"):
            if getattr(self, name) >= nyquist:
                raise ConfigError(name, getattr(self, name), f"must be below the Nyquist frequency {nyquist} Hz")
        if self.strategy not in STRATEGIES:
            raise ConfigError("strategy", self.strategy, f"must be one of {list(STRATEGIES)}")
        if self.T_ice_hold < 0 or self.omega_s_off < 0 or self.omega_s_hysteresis < 0:
            raise ConfigError("T_ice_hold/omega_s_off/omega_s_hysteresis",
                              (self.T_ice_hold, self.omega_s_off, self.omega_s_hysteresis), "must be >= 0")
        if self.safe_factor < 1.0 or self.safe_margin < 0.0:
            raise ConfigError("safe_factor/safe_margin", (self.safe_factor, self.safe_margin), "must be >= 1 / >= 0")
        if self.carry_factor < 0.0:
            raise ConfigError("carry_factor", self.carry_factor, "must be >= 0 (0 = no floor)")
        if not self.slip_error_factor > 1.0:
            raise ConfigError("slip_error_factor", self.slip_error_factor, "must be > 1 (beyond the traction peak)")
        if not self.slip_error_time_s >= self.dt:
            raise ConfigError("slip_error_time_s", self.slip_error_time_s, f"must be at least one sample ({self.dt} s)")
        if self.k1_accel_ff < 0:
            raise ConfigError("k1_accel_ff", self.k1_accel_ff, "must be >= 0")
        if self.k1_stop_release < 0:
            raise ConfigError("k1_stop_release", self.k1_stop_release, "must be >= 0")
        if self.k1_stop_push < 0:
            raise ConfigError("k1_stop_push", self.k1_stop_push, "must be >= 0 (0 = no limit)")
        if self.k1_velocity_ff < 0 or self.k1_velocity_ff_up < 0:
            raise ConfigError("k1_velocity_ff/k1_velocity_ff_up", (self.k1_velocity_ff, self.k1_velocity_ff_up),
                              "must be >= 0")
        for name in ("slip_guard_band", "slip_guard_gain", "slip_guard_integral", "slip_guard_shift_rate",
                     "slip_guard_min_omega_p", "k3_speed_scale_omega_p"):
            if getattr(self, name) < 0.0:
                raise ConfigError(name, getattr(self, name), "must be >= 0")
        if self.T_ms_min < 0 or self.T_ms_ff_min < 0:
            raise ConfigError("T_ms_min/T_ms_ff_min", (self.T_ms_min, self.T_ms_ff_min), "must be >= 0")
        for name in ("watchdog_periods", "watchdog_recover"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(name, v, "must be an integer >= 1")
        if not isinstance(self.integrator_reset, bool):
            raise ConfigError("integrator_reset", self.integrator_reset, "must be true or false")
        n = len(self.schedule_slip)
        if n < 1 or any(b <= a for a, b in zip(self.schedule_slip, self.schedule_slip[1:], strict=False)):
            raise ConfigError("schedule_slip", self.schedule_slip, "must be a strictly increasing list")
        sr = self.schedule_ratios
        if len(sr) != len(SCHEDULE_ROWS) or not (sr[0] > 0 and all(a < b for a, b in itertools.pairwise(sr))):
            raise ConfigError("schedule_ratios", sr, f"must be {len(SCHEDULE_ROWS)} increasing ratios > 0, one per row "
                              f"{', '.join(SCHEDULE_ROWS)}")
        for name in SCHEDULE_ROWS:
            row = getattr(self, name)
            if len(row) != n or not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in row):
                raise ConfigError(name, row, f"must be {n} finite gains > 0 (one per schedule_slip entry)")

    # ----------------------------------------------------------------------------------------------

    @classmethod
    def keys(cls) -> list[str]:
        """The parameter names (YAML / ROS parameter keys)."""
        return [f.name for f in fields(cls)]

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, base: ControllerConfig | None = None) -> ControllerConfig:
        """A config from ``data`` (unknown keys rejected), over ``base`` (defaults if ``None``)."""
        base = base if base is not None else cls()
        if not data:
            return base
        if not isinstance(data, Mapping):
            raise ConfigError("controller", data, "must be a mapping of parameter names to values")
        known = cls.keys()
        changes: dict[str, Any] = {}
        for key, value in data.items():
            if key not in known:
                raise ConfigError(str(key), value, f"unknown controller parameter; known: {known}")
            kind = next(f.type for f in fields(cls) if f.name == key)
            if "tuple" in str(kind):
                if not isinstance(value, (list, tuple)):
                    raise ConfigError(key, value, "must be a list of numbers")
                try:
                    value = tuple(float(v) for v in value)
                except (TypeError, ValueError):
                    raise ConfigError(key, value, "must be a list of numbers") from None
            elif kind in ("float", float) and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            changes[key] = value
        return dataclasses.replace(base, **changes)

    @classmethod
    def from_yaml(cls, path: str | Path) -> ControllerConfig:
        """Load from a YAML file: a flat mapping, or a ROS params file ``{node: {ros__parameters: {...}}}``."""
        p = Path(path)
        if not p.is_file():
            raise ConfigError("config", str(path), "no such controller parameter file")
        try:
            data = yaml.safe_load(p.read_text(encoding="utf-8"))
        except yaml.YAMLError as exc:
            raise ConfigError("config", str(path), yaml_problem(exc)) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError("config", str(path), f"cannot be read as UTF-8 YAML text: {exc}") from None
        if data is None:
            return cls()
        if not isinstance(data, dict):
            raise ConfigError("config", str(path), "must be a YAML mapping")
        merged: dict[str, Any] = {}
        for key, value in data.items():
            if isinstance(value, dict) and "ros__parameters" in value:
                section = value["ros__parameters"] or {}
                if not isinstance(section, dict):
                    raise ConfigError(f"{key}.ros__parameters", section, "must be a mapping")
                for name, v in section.items():
                    if name in NODE_PARAMETERS or name in ("use_sim_time", "input_policy") or str(name).split(".")[0] \
                            == "diagnostics":  # the node's own (its timing thresholds), not the controller's
                        continue
                    if name in merged and merged[name] != v:
                        raise ConfigError(str(name), (merged[name], v),
                                          f"given twice with different values in {path} (one value per file)")
                    merged[name] = v
            else:
                merged[key] = value
        return cls.from_mapping(merged)

    def to_mapping(self) -> dict[str, Any]:
        """Flat mapping of every parameter (tuples as lists), suitable for YAML / ROS parameters."""
        out: dict[str, Any] = {}
        for key in self.keys():
            v = getattr(self, key)
            out[key] = list(v) if isinstance(v, tuple) else v
        return out
