"""``/airframe/acceleration``: geometry_msgs/AccelStamped, the airframe's vertical acceleration.

The message for one input sample (the same stamp as its ``/inceptor/collective`` message):

- ``header.stamp`` = the sample time, ``header.frame_id`` = ``"cockpit"`` (REP 103: z up);
- ``accel.linear`` = ``(0, 0, a_z)``: the cockpit's acceleration [m/s²], up positive, the
  airframe's vertical displacement of the log filtered and differentiated twice as the import
  documents (:func:`arm_bringup.logs.preprocess`); ``accel.angular`` = 0 (no pitch or roll in
  the log).

The dynamics and impedance stages read it as the base acceleration: the arm's inertial field is
g − a (:meth:`arm_model.ArmModel.inertial_field`).
"""

from __future__ import annotations

import math

from geometry_msgs.msg import AccelStamped
from rclpy.serialization import deserialize_message

from arm_rostools.cdr import serialize

from ..errors import MessageContractError
from ..stamps import ns_from_stamp, stamp_from_ns
from ..topics import AIRFRAME_ACCELERATION, WORLD_FRAME, contract

TOPIC = AIRFRAME_ACCELERATION
MSG_TYPE = contract(TOPIC).type_name


def encode(stamp_ns: int, vertical: float) -> bytes:
    """The canonical CDR of the message at ``stamp_ns`` [ns] with a_z = ``vertical`` [m/s²]."""
    if int(stamp_ns) < 0:
        raise MessageContractError(f"{TOPIC}: negative stamp {stamp_ns} ns")
    msg = AccelStamped()
    msg.header.stamp = stamp_from_ns(int(stamp_ns))
    msg.header.frame_id = WORLD_FRAME
    msg.accel.linear.z = float(vertical)
    return serialize(msg)


def decode(data: bytes) -> tuple[int, float]:
    """``(stamp_ns, a_z [m/s²])`` of a message; MessageContractError for another frame, a
    horizontal or angular part (the stages take the vertical axis only) or a value that is
    not finite."""
    msg = deserialize_message(data, AccelStamped)
    if msg.header.frame_id != WORLD_FRAME:
        raise MessageContractError(f"{TOPIC}: frame '{msg.header.frame_id}', expected "
                                   f"'{WORLD_FRAME}'")
    lin, ang = msg.accel.linear, msg.accel.angular
    if lin.x or lin.y or ang.x or ang.y or ang.z:
        raise MessageContractError(f"{TOPIC}: only the vertical acceleration is read; got "
                                   f"linear ({lin.x}, {lin.y}, {lin.z}), angular ({ang.x}, "
                                   f"{ang.y}, {ang.z})")
    stamp = ns_from_stamp(msg.header.stamp)
    if not math.isfinite(lin.z):
        raise MessageContractError(f"{TOPIC}: a_z is not finite at {stamp * 1e-9:.6f} s")
    return stamp, float(lin.z)
