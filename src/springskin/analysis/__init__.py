"""Analysis and figures: drawing the robot, its sensors and the recorded runs."""
