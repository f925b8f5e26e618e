"""Perception: targets and obstacles from sensor messages (paper Section 3.1). Pure GNC code.

- `detection`: Algorithm 1 (`beam_peak`, `sweep_peaks`), Eqs 15-18 (`scan_to_ned`,
  `sonar_points_flu`), Algorithm 2 (`localize_targets`, `group_points`).
- `confirmation`: k-of-n sweep-to-sweep confirmation (`TargetConfirmer`).
- `sonar`: `SonarDetector`, SonarBeam stream -> targets per sweep.
- `lidar`: LidarScan telegrams -> 2-D points, targets, `messages.ObstacleList` (`LidarDetector`).
- `config`: `DetectionConfig` (the paper's values as defaults).

Nothing here imports sensors, vehicles, sim, drivers or stack.
"""
