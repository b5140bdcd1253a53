"""The Euler-vs-quaternion study of the seed paper: runs, results, report. No rclpy."""
