"""Control laws for the rotary drive: pure classes over one compiled kernel (no ROS)."""
