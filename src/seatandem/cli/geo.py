"""`seatandem geo`: WGS84 <-> ETRS-TM35FIN and the local NED frame (paper Section 2.1)."""

from __future__ import annotations

import argparse
import math

from ._common import add_json, emit, parse_latlon


def _num(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("geo", help="coordinate conversions: WGS84, ETRS-TM35FIN, local NED",
                       description="Coordinate conversions with pyproj (EPSG:4326 <-> EPSG:3067) and an "
                       "exact local NED frame about a mission origin. Latitudes/longitudes in degrees.")
    g = p.add_subparsers(dest="geo_command", metavar="CONVERSION")
    g.required = True

    a = g.add_parser("tm35fin", help="WGS84 LAT LON [deg] -> ETRS-TM35FIN northing, easting [m]")
    a.add_argument("lat", type=_num, metavar="LAT")
    a.add_argument("lon", type=_num, metavar="LON")
    add_json(a)
    a.set_defaults(func=_tm35fin)

    b = g.add_parser("wgs84", help="ETRS-TM35FIN NORTHING EASTING [m] -> WGS84 lat, lon [deg]")
    b.add_argument("northing", type=_num, metavar="NORTHING")
    b.add_argument("easting", type=_num, metavar="EASTING")
    add_json(b)
    b.set_defaults(func=_wgs84)

    c = g.add_parser("ned", help="WGS84 LAT LON -> local NED about --origin LAT,LON")
    c.add_argument("--origin", required=True, metavar="LAT,LON", help="mission origin [deg]")
    c.add_argument("--method", choices=("tmerc", "tangent"), default="tmerc",
                   help="local transverse Mercator (default; down = -height) or ECEF tangent plane")
    c.add_argument("lat", type=_num, metavar="LAT")
    c.add_argument("lon", type=_num, metavar="LON")
    add_json(c)
    c.set_defaults(func=_ned)


def _tm35fin(args: argparse.Namespace) -> int:
    from ..geodesy import meridian_convergence_deg, wgs84_to_tm35fin

    n, e = wgs84_to_tm35fin(args.lat, args.lon)
    gamma = meridian_convergence_deg(args.lat, args.lon)
    data = {"lat_deg": args.lat, "lon_deg": args.lon, "northing_m": float(n), "easting_m": float(e),
            "meridian_convergence_deg": gamma, "crs": "EPSG:3067"}
    emit(args, data, f"N {float(n):.5f}  E {float(e):.5f}  (ETRS-TM35FIN, EPSG:3067; "
         f"meridian convergence {gamma:.4f} deg)")
    return 0


def _wgs84(args: argparse.Namespace) -> int:
    from ..geodesy import tm35fin_to_wgs84

    la, lo = tm35fin_to_wgs84(args.northing, args.easting)
    data = {"northing_m": args.northing, "easting_m": args.easting, "lat_deg": float(la), "lon_deg": float(lo)}
    emit(args, data, f"lat {float(la):.9f}  lon {float(lo):.9f}  (WGS84, deg)")
    return 0


def _ned(args: argparse.Namespace) -> int:
    from ..geodesy import LocalNed

    lat0, lon0 = parse_latlon(args.origin, "--origin")
    frame = LocalNed(lat0, lon0, method=args.method)
    n, e, d = frame.to_ned(args.lat, args.lon)
    data = {"origin_lat_deg": lat0, "origin_lon_deg": lon0, "lat_deg": args.lat, "lon_deg": args.lon,
            "north_m": float(n), "east_m": float(e), "down_m": float(d), "method": args.method}
    emit(args, data, f"north {float(n):.4f} m  east {float(e):.4f} m  down {float(d):.4f} m  "
         f"(local NED, {args.method}, origin {lat0}, {lon0})")
    return 0
