"""ROS 2 layer of :mod:`empact_strategy`: the ``driver`` and ``strategy`` nodes of a drive cycle."""
