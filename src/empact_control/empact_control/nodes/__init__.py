"""ROS layer of the controllers: one node per controller (K1, K2, K3), each a thin wrapper."""
