"""The bounce loop's options, shared by ``arm study bounce`` and ``arm vehicle-loop``: the
rotorcraft and the loop's elements (the inflow, a servo-actuator, a transport delay)."""

from __future__ import annotations

import argparse

from .argtypes import non_negative_float, positive_pair


def add_loop_arguments(parser: argparse.ArgumentParser) -> None:
    """``--rotorcraft``, ``--inflow``, ``--actuator``, ``--delay``."""
    parser.add_argument("--rotorcraft", default="bo105", metavar="NAME|FILE",
                        help="bo105 (default) or lynx (Padfield 2007, App. 4B), or a YAML file "
                             "of the same parameters (docs/bounce.md)")
    parser.add_argument("--inflow", choices=("quasi-steady", "dynamic"),
                        default="quasi-steady",
                        help="the rotor's inflow: quasi-steady momentum (default) or one-state "
                             "dynamic inflow (Pitt-Peters, apparent mass (8/3) rho R^3)")
    parser.add_argument("--actuator", type=positive_pair, default=None, metavar="HZ,ZETA",
                        help="a second-order servo-actuator on the collective (bandwidth [Hz], "
                             "damping ratio); default none")
    parser.add_argument("--delay", type=non_negative_float, default=0.0, metavar="S",
                        help="a transport delay on the collective command [s], exact in the "
                             "frequency domain, a 6th-order Padé form for the roots; default 0")


def forward_path(args: argparse.Namespace):
    """The :class:`arm_coupling.elements.ForwardPath` of ``--delay`` and ``--actuator``."""
    from arm_coupling.elements import Actuator, ForwardPath

    return ForwardPath(args.delay, None if args.actuator is None else Actuator(*args.actuator))
