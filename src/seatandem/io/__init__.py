"""Logs in and out: CSV logs, MCAP (ROS 2 CDR) logs, atomic output."""
