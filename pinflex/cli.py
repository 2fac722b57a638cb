"""The ``pinflex`` command line.

    pinflex model [URDF] [--modes M]     the arm's joints, masses, beam data and frequencies
    pinflex urdf PARAMS.toml [-o OUT]    write an arm's URDF from a parameter table

User errors print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .arm import FlexibleArm, bundled_model
from .description import ArmParameters, write_urdf
from .errors import PinflexError


def _describe(arm: FlexibleArm) -> str:
    model, beam = arm.model, arm.beam
    lines = [f"arm '{model.name}' from {arm.source}",
             f"  {arm.n_joints} revolute joints, flexible link '{arm.flexible_link}', "
             f"{arm.n_modes} modes: q = [theta_1..{arm.n_joints}, phi_1..{arm.n_modes}]",
             f"  gravity (base frame): {np.array2string(arm.gravity, precision=4)} m/s^2",
             "",
             f"  {'joint':10s} {'link':>10s} {'mass kg':>9s} {'com x m':>9s} {'Izz@com':>10s}"
             f" {'|tau| max':>10s} {'|dtheta| max':>12s}"]
    links = {}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY:
            links.setdefault(frame.parentJoint, frame.name)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        lines.append(
            f"  {model.names[j]:10s} {links[j]:>10s} {inertia.mass:9.5f} {inertia.lever[0]:9.5f} "
            f"{inertia.inertia[2, 2]:10.6f} {arm.effort_limit[j - 1]:10.4g} "
            f"{arm.velocity_limit[j - 1]:12.4g}")
    lines += ["  (rigid bodies as Pinocchio merged them: bar and hub, on the last one the payload "
              "at the undeformed tip; kg, m, kg m^2, N m, rad/s)", "",
              "  flexible link (clamped-free Euler-Bernoulli beam, tip mass):",
              f"    L = {beam.length:g} m, EI = {beam.flexural_rigidity:.6g} N m^2, "
              f"rho*A = {beam.mass_per_length:.6g} kg/m, beam mass = {beam.mass:.6g} kg",
              f"    payload m_p = {beam.tip_mass:g} kg (mu = {beam.mass_ratio:.4f}), "
              f"damping ratio = {beam.damping_ratio:g}",
              "",
              f"  {'mode':>6s} {'beta L':>10s} {'omega rad/s':>12s} {'f Hz':>9s} {'a_j kg':>9s} "
              f"{'b_j kg m':>9s} {'Mphi_jj kg':>11s}"]
    for j in range(arm.n_modes):
        omega = beam.natural_frequencies[j]
        lines.append(f"  {j + 1:6d} {beam.eigenvalues[j]:10.6f} {omega:12.4f} "
                     f"{omega / (2 * np.pi):9.4f} {beam.a[j]:9.5f} {beam.b[j]:9.5f} "
                     f"{beam.modal_mass[j, j]:11.5f}")
    theta0 = np.zeros(arm.n_joints)
    lines += ["", f"  stretched tip sigma(0) = {np.array2string(arm.rigid_tip(theta0), precision=4)}"
              f" m, total rigid mass {sum(i.mass for i in model.inertias[1:]):.5f} kg"]
    return "\n".join(lines)


def _cmd_model(args: argparse.Namespace) -> int:
    path = Path(args.urdf) if args.urdf else bundled_model("paper_arm")
    arm = FlexibleArm.from_urdf(path, n_modes=args.modes)
    print(_describe(arm))
    return 0


def _cmd_urdf(args: argparse.Namespace) -> int:
    params = ArmParameters.from_toml(args.params)
    out = Path(args.output) if args.output else Path(args.params).with_suffix(".urdf")
    write_urdf(params, out)
    print(f"wrote {out} ({len(params.links)} links, flexible '{params.link_names[-1]}')")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pinflex",
        description="Dynamics and optimal trajectories of flexible redundant planar arms.")
    parser.add_argument("--version", action="version",
                        version=f"pinflex {__import__('pinflex').__version__} (pinocchio "
                                f"{pin.__version__})")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    model = sub.add_parser("model", help="print an arm's joints, masses, beam data and frequencies",
                           description="Print an arm's joints, masses, beam data and natural "
                                       "frequencies (the bundled paper arm by default).")
    model.add_argument("urdf", nargs="?", help="URDF with a <pinflex> element (default: the "
                                               "bundled paper arm)")
    model.add_argument("--modes", type=int, default=None,
                       help="number of assumed modes (default: the file's)")
    model.set_defaults(run=_cmd_model)

    urdf = sub.add_parser("urdf", help="write an arm's URDF from a TOML parameter table",
                          description="Write an arm's URDF (with its <pinflex> element) from a "
                                      "TOML parameter table; see models/*.toml.")
    urdf.add_argument("params", help="parameter table (.toml)")
    urdf.add_argument("-o", "--output", help="URDF to write (default: beside the table)")
    urdf.set_defaults(run=_cmd_urdf)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except PinflexError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the exception holds
        print(f"pinflex {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
