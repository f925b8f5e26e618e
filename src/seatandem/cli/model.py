"""`seatandem model usv`: the USV model card (paper Section 2.2, Tables 1-4)."""

from __future__ import annotations

import argparse

from ._common import add_json, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("model", help="print a vehicle model card (parameters and derived figures)",
                       description="Model cards: parameters and the figures derived from them.")
    m = p.add_subparsers(dest="model_command", metavar="VEHICLE")
    m.required = True
    u = m.add_parser("usv", help="the paper's USV: 3-DOF hull + twin AJ245 waterjets",
                     description="Parameters (Tables 3-4 in the consistent sign reading), I_z from "
                     "Eqs 3-5, steady surge for each Table 2 joystick setting, steady yaw rate at full "
                     "joystick and full nozzle, 63 % / 95 % step-response times for surge and yaw.")
    add_json(u)
    u.set_defaults(func=_usv)


def _usv(args: argparse.Namespace) -> int:
    from ..vehicles.usv_card import model_card

    card = model_card()
    if args.json:
        emit(args, card)
        return 0
    p = card["parameters"]
    lines = [
        "USV model card: " + card["model"],
        "",
        "parameters (Fossen sign convention; Table 4 read consistently, see PAPER_NOTES.md)",
    ]
    lines += [f"  {k:24s} {v:12.6g}" for k, v in p.items()]
    lines += [
        "",
        f"  I_z (Eqs 3-5)            {card['I_z']:12.3f} kg m^2  (rear {card['I_z_rear']:.2f}, front {card['I_z_front']:.2f})",
        "",
        "steady surge speed per Table 2 joystick setting (nozzle neutral)",
    ]
    lines += [f"  Joy_u {j:>5s}  ->  u = {u:6.3f} m/s" for j, u in card["u_ss_by_joy_u_mps"].items()]
    lines += [
        "",
        f"full joystick:               u = {card['u_ss_full_mps']:.3f} m/s ({card['u_ss_full_kt']:.2f} kt)",
        f"full joystick + full nozzle: u = {card['u_ss_full_nozzle_mps']:.3f} m/s, "
        f"r = {card['r_ss_full_nozzle_radps']:.4f} rad/s ({card['r_ss_full_nozzle_degps']:.1f} deg/s), "
        f"turn radius {card['turn_radius_full_nozzle_m']:.1f} m",
        f"surge step Joy_u 400 -> 1000: 63 % at {card['surge_t63_s']:.2f} s, 95 % at {card['surge_t95_s']:.2f} s",
        f"yaw step Joy_r 0 -> 400 at full joystick: 63 % at {card['yaw_t63_s']:.2f} s, 95 % at {card['yaw_t95_s']:.2f} s",
    ]
    print("\n".join(lines))
    return 0
