"""ROS layer of the workspace: recorder and source nodes."""
