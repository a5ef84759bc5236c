"""Running a scenario: the batch runner (no ROS), the ROS graph and the replay of a recorded bag; the batch
runner and the graph run the same lockstep order, message for message (SPEC §2)."""
