"""Message types that cross component boundaries (DESIGN.md, "Layers").

Every message carries ``stamp`` (seconds, simulation or UTC epoch time) and ``frame_id``.
SI units and radians inside; a field in another unit carries its suffix (``lat_deg``, ``pwm_us``).
Simulated sensors emit exactly these, the drivers decode device bytes into these, the GNC code
consumes them. Messages are plain dataclasses (slots); arrays inside are numpy arrays.

Frame ids used across the project:
- ``"ned"``: the mission's local NED frame (``geodesy.LocalNed``).
- ``"wgs84"``: geodetic latitude/longitude [deg].
- ``"<vehicle>/base_link"``: a vehicle's body frame FRD (x forward, y starboard, z down).
- ``"<vehicle>/sonar"``, ``"<vehicle>/lidar"``, ``"<vehicle>/usbl"``: sensor frames, documented
  with each message.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


def _empty() -> NDArray[np.float64]:
    return np.zeros(0)


# --------------------------------------------------------------------------- navigation sensors
@dataclass(slots=True)
class GnssFix:
    """A GNSS position (NMEA GGA/RMC; ROS sensor_msgs/NavSatFix).

    fix_quality follows GGA: 0 invalid, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float.
    """

    stamp: float
    frame_id: str
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    fix_quality: int = 1
    num_sats: int = 0
    hdop: float = float("nan")
    speed_mps: float = float("nan")  # speed over ground (RMC/VTG), NaN if not given
    course: float = float("nan")  # course over ground [rad, true], NaN if not given


@dataclass(slots=True)
class Heading:
    """A true heading [rad] from north, clockwise (NMEA HDT/THS, a GPS-compass; paper /usv_heading)."""

    stamp: float
    frame_id: str
    heading: float
    valid: bool = True


@dataclass(slots=True)
class Attitude:
    """Attitude (AHRS, PASHR, MAVLink ATTITUDE): zyx Euler angles [rad] and body rates [rad/s], FRD/NED."""

    stamp: float
    frame_id: str
    roll: float
    pitch: float
    yaw: float
    p: float = float("nan")
    q: float = float("nan")
    r: float = float("nan")


@dataclass(slots=True)
class Depth:
    """Depth below the surface [m], positive down (pressure sensor, MAVLink SCALED_PRESSURE)."""

    stamp: float
    frame_id: str
    depth_m: float


@dataclass(slots=True)
class UsblFix:
    """A USBL fix of a remote beacon, as the SeaTrac ACOFIX_T reports it.

    Frame ``<vehicle>/usbl``: the USBL head frame FRD (x along the head's forward reference
    mark, y starboard, z down). ``azimuth`` [rad] clockwise from the head's x axis;
    ``elevation`` [rad] from the head's horizontal plane, positive DOWNWARD (toward +z), so a
    beacon below the head has a positive elevation; drivers map the device's own sign here.
    ``position_xyz`` is the beacon's position in that frame [m] (x, y, z) when ``position_valid``.
    ``measurement_time`` is when the acoustic reply arrived (``stamp`` may be later: serial delay).
    Flags say which blocks are valid (range, usbl, position), as the ACOFIX_T flags byte.
    """

    stamp: float
    frame_id: str
    beacon_id: int
    range_m: float = float("nan")
    azimuth: float = float("nan")
    elevation: float = float("nan")
    position_xyz: NDArray[np.float64] = field(default_factory=lambda: np.full(3, np.nan))
    fit_error: float = float("nan")
    rssi_db: float = float("nan")
    range_valid: bool = False
    usbl_valid: bool = False
    position_valid: bool = False
    position_enhanced: bool = False
    measurement_time: float = float("nan")
    remote_depth_m: float = float("nan")  # the beacon's own depth sensor, if sent


# --------------------------------------------------------------------------- perception sensors
@dataclass(slots=True)
class SonarBeam:
    """One ping of a mechanical scanning sonar (Tritech Micron mtHeadData).

    Frame ``<vehicle>/sonar``: the head frame FRD. ``bearing`` [rad] clockwise from the head's
    forward axis. ``ranges_m`` gives each bin's centre range, ``intensities`` uint8 0-255 (the
    80 dB span mapped through ADLow/ADSpan).
    """

    stamp: float
    frame_id: str
    bearing: float
    ranges_m: NDArray[np.float64]
    intensities: NDArray[np.uint8]
    range_max_m: float = float("nan")


@dataclass(slots=True)
class LidarScan:
    """One LiDAR telegram: one layer of a SICK MRS1000 scan with up to three echoes.

    Frame ``<vehicle>/lidar``: sensor frame FLU as the device and ROS (x forward, y left, z up);
    ``azimuth`` [rad] counter-clockwise from x (ROS angle), ``elevation`` [rad] of the layer,
    positive up. ``ranges_m`` shape (n_echoes, n_points), NaN where an echo has no return;
    ``rssi`` the same shape (device units).
    """

    stamp: float
    frame_id: str
    layer: int
    elevation: float
    angle_min: float
    angle_increment: float
    ranges_m: NDArray[np.float64]
    rssi: NDArray[np.float64]
    range_min_m: float = 0.2
    range_max_m: float = 64.0

    @property
    def azimuths(self) -> NDArray[np.float64]:
        n = self.ranges_m.shape[-1]
        return self.angle_min + self.angle_increment * np.arange(n)


# --------------------------------------------------------------------------- perception output
@dataclass(slots=True)
class Target:
    """A detected target's origin (paper Eq 17, Algorithm 2) in NED [m], with its WGS84 position if known.

    ``extent_m`` is the half-size of the group of points (0 for one point); ``hits`` how many
    points formed it; ``confirmations`` how many sweeps confirmed it (1 for a single sweep).
    """

    stamp: float
    frame_id: str
    north: float
    east: float
    down: float = 0.0
    lat_deg: float = float("nan")
    lon_deg: float = float("nan")
    extent_m: float = 0.0
    hits: int = 1
    confirmations: int = 1
    target_id: int = 0


@dataclass(slots=True)
class Obstacle:
    """An obstacle seen by the LiDAR in NED: centre [m] and axis-aligned half extents [m]."""

    stamp: float
    frame_id: str
    north: float
    east: float
    half_north_m: float
    half_east_m: float
    obstacle_id: int = 0


@dataclass(slots=True)
class ObstacleList:
    stamp: float
    frame_id: str
    obstacles: list[Obstacle] = field(default_factory=list)


# --------------------------------------------------------------------------- navigation output
@dataclass(slots=True)
class Odometry:
    """A vehicle's estimated pose and velocity (paper /odometry; ROS nav_msgs/Odometry).

    Position in NED [m] (``frame_id`` ``"ned"``), Euler angles [rad], body velocities FRD
    [m/s, rad/s]. ``covariance`` is 6x6 over (north, east, down, roll, pitch, yaw); NaN if unknown.
    """

    stamp: float
    frame_id: str
    north: float
    east: float
    down: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    u: float = float("nan")
    v: float = float("nan")
    w: float = float("nan")
    r: float = float("nan")
    covariance: NDArray[np.float64] = field(default_factory=lambda: np.full((6, 6), np.nan))


# --------------------------------------------------------------------------- guidance and control
@dataclass(slots=True)
class Path:
    """Waypoints in NED [m], shape (n, 3) (north, east, down) (paper /path_coverage, USV path)."""

    stamp: float
    frame_id: str
    waypoints: NDArray[np.float64]


@dataclass(slots=True)
class HeadingCommand:
    """Desired heading [rad, true] and surge speed [m/s] from guidance to a controller."""

    stamp: float
    frame_id: str
    heading: float
    speed_mps: float = float("nan")
    depth_m: float = float("nan")


@dataclass(slots=True)
class JoystickCommand:
    """The USV's three-axis joystick outputs /Joy_u (surge, 0..1000) and /Joy_r (yaw, -1000..1000).

    Device units as on the display computers' CAN bus (paper Section 4.2, Table 2): the
    waterjet lookup tables map Joy_u 400..1000 to 690..1820 rpm and |Joy_r| 0..400 to nozzle
    0..9325; values past the table saturate. Positive Joy_r turns to starboard.
    """

    stamp: float
    frame_id: str
    joy_u: float
    joy_r: float


@dataclass(slots=True)
class RcCommand:
    """ArduSub RC channel PWM [us] (paper /rc_channel3, /rc_channel4, /rc_channel5).

    ch3 throttle (heave), ch4 yaw, ch5 forward, ch6 lateral; 1100..1900 us, 1500 neutral.
    """

    stamp: float
    frame_id: str
    ch3_pwm_us: int = 1500
    ch4_pwm_us: int = 1500
    ch5_pwm_us: int = 1500
    ch6_pwm_us: int = 1500


# --------------------------------------------------------------------------- mission
@dataclass(slots=True)
class MissionState:
    """A vehicle's mission state machine state (paper Fig 9)."""

    stamp: float
    frame_id: str
    vehicle: str
    state: str
    detail: str = ""


@dataclass(slots=True)
class TargetAck:
    """The USV's acknowledgement of a /target (beyond the paper): echoes the target id and stamp."""

    stamp: float
    frame_id: str
    target_id: int
    target_stamp: float


@dataclass(slots=True)
class Command:
    """A ground-station command to a vehicle: ``"abort"``, ``"hold"`` or ``"resume"``."""

    stamp: float
    frame_id: str
    vehicle: str
    command: str
