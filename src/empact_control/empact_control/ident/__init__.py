"""Identification and control-design toolkit of thesis chapter 5 and §6.1 (ROS-free core).

Submodules: :mod:`.pretreat` (pulse-data pre-treatment, §5.1), :mod:`.realization` (impulse / step
reconstruction and Kung / Van Helmont approximate realization, eq. 5.3–5.20), :mod:`.example` (the §5.2
example), :mod:`.closedloop` (S and PS from stacked pulse responses, eq. 5.21–5.22, and the §5.3
procedure), :mod:`.interaction` (RGA, Rijnsdorp interaction, Nyquist test, eq. 5.23–5.26),
:mod:`.design` (loop shaping and H∞ S/KS design with the weights of eq. 6.3–6.5).
"""

from __future__ import annotations

from empact_control.ident.errors import DataError, DesignError, IdentError, OrderError

__all__ = ["DataError", "DesignError", "IdentError", "OrderError"]
