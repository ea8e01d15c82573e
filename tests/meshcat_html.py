"""Reads the animation back out of a Meshcat standalone HTML recording (for the tests).

Meshcat's `StaticHtml()` embeds every command as a base64 data URI of msgpack; the recording is the
`set_animation` command: per scene path a clip of `.position` / `.quaternion` tracks, one key per
frame at the recording's frames per second.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path

import msgpack
import numpy as np

DATA_URI = re.compile(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)")


def recorded_tracks(path: str | Path) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """{scene path: {track name: (times [s], values (N, 3 or 4))}} of the recording in `path`."""
    text = Path(path).read_text(encoding="utf-8")
    for match in DATA_URI.finditer(text):
        command = msgpack.unpackb(base64.b64decode(match.group(1)), strict_map_key=False)
        if isinstance(command, dict) and command.get("type") == "set_animation":
            tracks = {}
            for animation in command["animations"]:
                clip = animation["clip"]
                tracks[animation["path"]] = {
                    track["name"]: (
                        np.array([key["time"] for key in track["keys"]], float) / clip["fps"],
                        np.array([key["value"] for key in track["keys"]], float),
                    )
                    for track in clip["tracks"]
                }
            return tracks
    raise ValueError(f"{path}: no recorded animation")
