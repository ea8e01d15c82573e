"""Where each piece of debris is: the carrier codes the capture sequencer writes and the debris
geometry (`diagrams.debris.DebrisPoses`) reads, one code per task.

    Carrier.AT_TASK       0      at its task point p_WT (world-aligned)
    Carrier.IN_GRIPPER    1      in the gripper: the debris frame is the gripper's tool frame
    hold_slot_code(k)     2 + k  stowed in hold slot k on the base, moving with the base

With pose captures every code stays AT_TASK.
"""

from __future__ import annotations

from enum import IntEnum


class Carrier(IntEnum):
    AT_TASK = 0
    IN_GRIPPER = 1
    HOLD_SLOT_0 = 2  # hold slot k is HOLD_SLOT_0 + k (`hold_slot_code`)


def hold_slot_code(slot: int) -> int:
    """The carrier code of hold slot `slot` (0, 1, ...)."""
    return Carrier.HOLD_SLOT_0 + int(slot)
