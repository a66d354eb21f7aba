"""ROS 2 adapters (rclpy): thin nodes over the pure core. Import rclpy only from here."""
