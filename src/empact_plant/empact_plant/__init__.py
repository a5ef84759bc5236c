"""The simulated Empact CVT test rig and vehicle (thesis chapter 3, appendix B).

The core modules import numpy/scipy only; :mod:`empact_plant.nodes` holds the ROS node.
"""

from __future__ import annotations
