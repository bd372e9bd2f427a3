"""nav_msgs/Path serialised directly from arrays: the bytes ``rclpy.serialization.serialize_message``
would produce, without building one Python message object per pose.

A plan's paths are on the latency path of every request. Building a 33-pose Path as Python messages
costs ~0.5 ms and serialising it another 0.2 ms, per path; packing the same bytes with numpy costs
~0.05 ms. ``Publisher.publish`` takes the bytes as a serialised message (rclpy's ``publish_raw``), so
subscribers see an ordinary Path. The test suite checks the bytes against ``serialize_message`` of the
message-object adapters in :mod:`msg_adapters.path`, which stay the reference (and serve ``~/get_plan``).

Encoding: plain CDR (XCDR1) little-endian, as Fast DDS writes it for ROS 2 types: a 4-byte
encapsulation header, then the fields in order, each aligned to its size relative to the first byte
after that header; strings are a uint32 length (NUL included), the bytes and a NUL.
"""

from __future__ import annotations

import struct

import numpy as np

ENCAPSULATION_CDR_LE = b"\x00\x01\x00\x00"


def _cdr_string(text: str) -> bytes:
    raw = text.encode("utf-8") + b"\x00"
    return struct.pack("<I", len(raw)) + raw


def _pad(offset: int, align: int) -> int:
    return (-offset) % align


def _pose_dtype(first_offset: int, frame: bytes):
    """The layout of one geometry_msgs/PoseStamped starting at ``first_offset`` (a multiple of 4)."""
    n = len(frame) + 1                      # with its NUL
    o_str = 12
    o_pose = o_str + n
    o_pose += _pad(first_offset + o_pose, 8)
    names = ["sec", "nanosec", "frame_len", "frame", "x", "y", "z", "qx", "qy", "qz", "qw"]
    formats = ["<i4", "<u4", "<u4", f"S{n}"] + ["<f8"] * 7
    offsets = [0, 4, 8, o_str] + [o_pose + 8 * k for k in range(7)]
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": o_pose + 56})


def path_cdr(frame_id: str, stamp: tuple[int, int], sec, nanosec, position, orientation) -> bytes:
    """Serialised nav_msgs/Path: header (``frame_id``, ``stamp`` = (sec, nanosec)) and one PoseStamped per
    row of ``position`` (n, 3) and ``orientation`` (n, 4: x, y, z, w), stamped ``sec[i]``/``nanosec[i]``
    with the same ``frame_id``."""
    frame = frame_id.encode("utf-8")
    position = np.asarray(position, float).reshape(-1, 3)
    orientation = np.asarray(orientation, float).reshape(-1, 4)
    n = position.shape[0]
    head = struct.pack("<iI", int(stamp[0]), int(stamp[1])) + _cdr_string(frame_id)
    head += b"\x00" * _pad(len(head), 4) + struct.pack("<I", n)
    start = len(head)                       # 4-aligned; every PoseStamped after the first is 8-aligned
    chunks = [ENCAPSULATION_CDR_LE, head]
    sec, nanosec = np.asarray(sec), np.asarray(nanosec)
    for lo, hi in ((0, min(n, 1)), (min(n, 1), n)):   # the first record's padding may differ
        if hi <= lo:
            continue
        dt = _pose_dtype(start, frame)
        rec = np.zeros(hi - lo, dt)
        rec["sec"], rec["nanosec"] = sec[lo:hi], nanosec[lo:hi]
        rec["frame_len"], rec["frame"] = len(frame) + 1, frame
        for k, name in enumerate(("x", "y", "z")):
            rec[name] = position[lo:hi, k]
        for k, name in enumerate(("qx", "qy", "qz", "qw")):
            rec[name] = orientation[lo:hi, k]
        chunks.append(rec.tobytes())
        start += dt.itemsize * (hi - lo)
    return b"".join(chunks)
