"""`arm vehicle-loop`: the collective-bounce loop closed over ROS topics on simulated time.

A vehicle node (the hover rotorcraft with the loop's elements, :mod:`arm_coupling.discrete`)
takes the lever angle and publishes the cockpit's vertical acceleration; a pilot node (the arm of
one recorded instant of a run, the bounce study's lever form) takes it and publishes the lever
angle; both publish on ``/clock`` time (:mod:`arm_bringup.vehicle_loop`). The project's recorder
records the loop, and the bag, read back, is compared with the batch simulation sample by
sample: any difference fails the command (exit 1).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .argtypes import (
    checked,
    domain_id,
    finite_float,
    positive_float,
)
from .loop_options import add_loop_arguments, forward_path

#: The loop's sample time [s]: the pipeline's 1 kHz.
SAMPLE_TIME_S = 1e-3

rate_type = checked(float, lambda v: v > 0, "must be positive (inf: as fast as possible): {text}")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "vehicle-loop",
        help="close the collective-bounce loop over ROS topics: a vehicle node and a pilot node "
             "on /clock time, recorded, checked against the batch simulation",
        description="Close the collective-bounce loop of one recorded instant of a run over ROS "
                    "topics: a vehicle node publishes the cockpit's vertical acceleration "
                    "(geometry_msgs/AccelStamped on /vehicle/cockpit_acceleration) from the "
                    "lever angle, a pilot node publishes the lever angle (sensor_msgs/JointState "
                    "on /vehicle/lever_angle) and /clock. They step in lockstep at 1 kHz, so "
                    "the loop adds no sample of delay. The loop is recorded to BAG, and the "
                    "bag, read back, must equal the batch simulation sample by sample (exit 1 "
                    "if not). See docs/bounce.md.")
    p.add_argument("run", type=Path, metavar="RUN",
                   help="a run (bag directory of arm run / arm process)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="BAG",
                   help="bag directory to record (must not exist)")
    p.add_argument("--instant", type=finite_float, default=None, metavar="T",
                   help="the recorded instant [s] whose arm is the pilot (default: the bounce "
                        "study's reference instant, the median lever stiffness)")
    gearing = p.add_mutually_exclusive_group()
    gearing.add_argument("--gearing", type=positive_float, default=None, metavar="G",
                         help="collective gearing [rad of blade pitch per rad of lever] "
                              "(default: 0.5, the nominal one)")
    gearing.add_argument("--factor", type=positive_float, default=None, metavar="F",
                         help="the gearing as F times this loop's critical gearing (e.g. 1.1: "
                              "past the loss of stability)")
    p.add_argument("--seconds", type=positive_float, default=10.0, metavar="S",
                   help="simulated time [s] (default 10)")
    p.add_argument("-r", "--rate", type=rate_type, default=1.0,
                   help="samples against the wall clock (1 = real time, the default; inf: as "
                        "fast as the messages go); the numbers do not depend on it")
    p.add_argument("--gust", type=finite_float, default=0.01, metavar="M_PER_S",
                   help="initial heave velocity [m/s] (default 0.01)")
    p.add_argument("--domain-id", type=domain_id, default=None, metavar="N",
                   help="ROS domain (default: $ROS_DOMAIN_ID when set, else a free one, "
                        "printed at the start)")
    add_loop_arguments(p)
    p.set_defaults(func=cmd_vehicle_loop)


def cmd_vehicle_loop(args: argparse.Namespace) -> int:
    import numpy as np

    from arm_coupling.discrete import DiscreteLoop
    from arm_coupling.loop import BounceLoop
    from arm_coupling.rotorcraft import load_rotorcraft
    from arm_rostools.ros_env import DomainLease, in_domain, requested_domain

    from ..errors import ArmBringupError
    from ..studies.bounce.compute import NOMINAL_GEARING, instant_pilot
    from ..vehicle_loop import ACCELERATION_TOPIC, LEVER_TOPIC, read_loop_bag, run_topic_loop

    # everything that can be refused is checked before a node starts
    if args.output.exists():
        raise ArmBringupError(f"{args.output}: output already exists")
    rotorcraft = load_rotorcraft(args.rotorcraft)
    path = forward_path(args)
    t, pilot = instant_pilot(args.run, args.instant)
    if args.factor is not None:
        g_crit = BounceLoop(rotorcraft, pilot, args.inflow, path).critical_gearing()
        if g_crit is None:
            raise ArmBringupError(f"{args.run}: the loop at {t:g} s stays stable at every "
                                  "gearing searched: give --gearing")
        gearing = args.factor * g_crit
    else:
        gearing = NOMINAL_GEARING if args.gearing is None else args.gearing
    loop = DiscreteLoop(rotorcraft, pilot, gearing, SAMPLE_TIME_S, args.inflow, path)
    samples = int(round(args.seconds / SAMPLE_TIME_S))
    metadata = {"run": str(args.run), "instant_s": f"{t:.6g}", "rotorcraft": rotorcraft.name,
                "gearing": repr(gearing), "gust_mps": repr(args.gust),
                "loop_elements": f"{args.inflow} inflow; {path.elements}"}
    requested = requested_domain(args.domain_id)
    with DomainLease(requested, exact=requested is not None) as lease, \
            in_domain(lease.domain_id):
        domain = lease.domain_id
        pace = "as fast as possible" if math.isinf(args.rate) else f"rate {args.rate:g}"
        print(f"arm vehicle-loop: ROS_DOMAIN_ID={domain}: pilot ({args.run.name} at {t:g} s) "
              f"<-> vehicle ({rotorcraft.name}, {metadata['loop_elements']}) at G = "
              f"{gearing:.4g}, {samples} samples on /clock, {pace}; topics {LEVER_TOPIC}, "
              f"{ACCELERATION_TOPIC}", flush=True)
        try:
            live = run_topic_loop(loop, samples, args.gust, domain_id=domain, rate=args.rate,
                                  timeout_s=max(60.0, 3.0 * args.seconds / min(args.rate, 1e9)),
                                  bag=str(args.output), metadata=metadata)
        except TimeoutError as exc:
            print(f"arm vehicle-loop: {exc}", flush=True)
            return 1
    record = read_loop_bag(args.output)
    phi, acc = loop.batch(samples, args.gust)
    same = (record.lever_angle.size == samples and np.array_equal(record.lever_angle, phi)
            and np.array_equal(record.acceleration, acc))
    print(f"{args.seconds:g} s of simulated time in {live.wall_s:.2f} s of wall time "
          f"(real-time factor {args.seconds / live.wall_s:.2f}); recorded "
          f"{record.lever_angle.size} lever angles and {record.acceleration.size} "
          f"accelerations to {args.output}")
    if not same:
        print("FAILED: the bag differs from the batch simulation")
        return 1
    print("the bag equals the batch simulation sample by sample (arm_coupling.discrete)")
    return 0
