"""Keyframed animation in: BVH (bvh_reader.py) and glTF/GLB (gltf_reader.py) read into clip keys
(keys.py), mapped onto a session's bones (mapping.py), played through a time map (timemap.py).

The session document keeps each clip's description (the agreed Clip shape: id, name, format,
fps, frames, duration_s, joints, bone_map, time_map); its keys are a blob beside the session.
"""

from __future__ import annotations

import math

from accmocap.clips.keys import ClipKeys
from accmocap.errors import UserError

MAX_CLIP_BYTES = 64 * 1024 * 1024


def detect_format(data: bytes, filename: str = "") -> str:
    """bvh or gltf, from the bytes (not the name, which may lie)."""
    head = data[:64].lstrip()
    if data[:4] == b"glTF" or head[:1] == b"{":
        return "gltf"
    if head[:9].upper() == b"HIERARCHY":
        return "bvh"
    raise UserError(
        f"{filename or 'the file'} is neither BVH nor glTF: export the animation as .bvh or .glb"
    )


def _round_fps(fps: float) -> float:
    """59.9999988 (a Frame Time of 0.016666667) is 60."""
    r = round(fps)
    return float(r) if r > 0 and abs(fps - r) < 1e-3 * max(1.0, r) / 10 else fps


def read_clip(data: bytes, filename: str = "", up: str = "auto") -> tuple[str, ClipKeys]:
    from accmocap.clips.bvh_reader import read_bvh
    from accmocap.clips.gltf_reader import read_gltf

    if len(data) > MAX_CLIP_BYTES:
        raise UserError(f"{filename or 'the file'} is over {MAX_CLIP_BYTES >> 20} MB")
    fmt = detect_format(data, filename)
    name = filename or "the file"
    try:
        if fmt == "bvh":
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError:
                text = data.decode("latin-1")
            keys = read_bvh(text, name, up)
        else:
            keys = read_gltf(data, name)
    except UserError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, AttributeError):
        # a structure the format does not allow (a string where a list belongs, ...)
        raise UserError(f"{name} is damaged: its {fmt} structure cannot be read") from None
    keys.fps = _round_fps(keys.fps)
    if not math.isfinite(keys.fps):
        raise UserError(f"{name}: its frame rate is not a number")
    return fmt, keys


def clip_description(clip_id: str, name: str, fmt: str, keys: ClipKeys, bones: list[str]) -> dict:
    """The document's Clip entry for new keys, mapped to `bones` by name."""
    from accmocap.clips.mapping import default_bone_map

    return {
        "id": clip_id,
        "name": name,
        "format": fmt,
        "fps": keys.fps,
        "frames": keys.frames,
        "duration_s": keys.duration_s,
        "joints": list(keys.joints),
        "bone_map": default_bone_map(keys.joints, bones),
        "time_map": None,
    }
