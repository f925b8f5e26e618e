"""Simulated devices (world, Micron sonar, MRS1000 LiDAR, ...): they emit exactly the `messages` the drivers emit."""
