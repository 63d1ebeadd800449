"""Readers and writers for the motion file formats of our sources and our users.

``read_motion(path)`` recognises a file by its content and returns a ``Motion`` (skeleton
motion), a ``RobotMotion`` (AMP / motion_imitation), ``Keypoints2D`` (DeepLabCut) or
``VrTracks`` (VR CSV). Each reader converts to the DESIGN.md frame (Z up, metres, xyzw) once.
"""

from __future__ import annotations

from pathlib import Path

from hub.errors import SourceFormatError
from hub.formats.amp_json import RobotMotion, read_amp_json, write_amp_json
from hub.formats.asf_amc import read_asf_amc
from hub.formats.bvh import BVH_MEDIA_TYPES, bvh_text, read_bvh, read_bvh_bytes, write_bvh
from hub.formats.deepmimic import read_deepmimic
from hub.formats.dlc import Keypoints2D, read_dlc, read_dlc_csv, read_dlc_h5
from hub.formats.h36m import read_h36m_expmap
from hub.formats.keypoints2d import read_badja, read_stanford_extra, read_tleap_csv
from hub.formats.positions_csv import write_positions_csv
from hub.formats.vr_csv import VrTracks, read_vr_csv
from hub.io import read_text
from hub.motion import Motion

__all__ = [
    "detect_format",
    "read_motion",
    "read_bvh",
    "read_bvh_bytes",
    "BVH_MEDIA_TYPES",
    "write_bvh",
    "bvh_text",
    "read_asf_amc",
    "read_deepmimic",
    "read_h36m_expmap",
    "read_amp_json",
    "write_amp_json",
    "read_dlc",
    "read_dlc_csv",
    "read_dlc_h5",
    "read_badja",
    "read_stanford_extra",
    "read_tleap_csv",
    "read_vr_csv",
    "write_positions_csv",
    "RobotMotion",
    "Keypoints2D",
    "VrTracks",
]

FORMATS = ("bvh", "asf/amc", "deepmimic", "amp-json", "h36m-expmap", "dlc-csv", "dlc-h5", "vr-csv")


def detect_format(path: str | Path) -> str:
    """The format of ``path`` from its extension and first bytes (one of ``FORMATS``)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".h5", ".hdf5"):
        return "dlc-h5"
    if suffix == ".amc":
        return "asf/amc"
    head = read_text(path)[:4096].lstrip()
    if head.startswith("HIERARCHY"):
        return "bvh"
    if head.startswith("{"):
        if '"FrameDuration"' in head:
            return "amp-json"
        if '"Frames"' in head:
            return "deepmimic"
    first = head.splitlines()[0] if head else ""
    if first.startswith("scorer,"):
        return "dlc-csv"
    if "head_pos_x" in first:
        return "vr-csv"
    if first.count(",") == 98:
        return "h36m-expmap"
    raise SourceFormatError(f"unrecognised motion format; known formats: {', '.join(FORMATS)}", path=path, line=1)


def read_motion(path: str | Path, **options) -> Motion | RobotMotion | Keypoints2D | VrTracks:
    """Read any supported file. ``options`` go to the format's reader:

    - bvh: ``units``, ``up``, ``root_offset``;
    - asf/amc: ``asf`` (default: the only ``*.asf`` beside the AMC), ``fps`` (default 120);
    - deepmimic: ``character``;
    - amp-json: ``leg_order`` (required: the file does not say it).
    """
    path = Path(path)
    fmt = detect_format(path)
    options = {k: v for k, v in options.items() if v is not None}
    if fmt == "bvh":
        return read_bvh(path, **{k: options[k] for k in ("units", "up", "root_offset") if k in options})
    if fmt == "asf/amc":
        asf = options.get("asf")
        if asf is None:
            candidates = sorted(path.parent.glob("*.asf"))
            if len(candidates) != 1:
                raise SourceFormatError(
                    f"found {len(candidates)} .asf files beside the AMC; name the skeleton with asf=", path=path
                )
            asf = candidates[0]
        return read_asf_amc(asf, path, fps=options.get("fps", 120.0))
    if fmt == "deepmimic":
        return read_deepmimic(path, options.get("character"))
    if fmt == "amp-json":
        if "leg_order" not in options:
            raise SourceFormatError(
                "AMP / motion_imitation files do not state their leg order; pass leg_order='FR_FL_RR_RL' or 'FL_FR_RL_RR' "
                "(see SOURCES.md: motion_imitation and Alescontrela use FR_FL_RR_RL, zerenluo123 and HKU FL_FR_RL_RR)",
                path=path,
            )
        return read_amp_json(path, leg_order=options["leg_order"])
    if fmt == "h36m-expmap":
        return read_h36m_expmap(path)
    if fmt in ("dlc-csv", "dlc-h5"):
        return read_dlc(path)
    return read_vr_csv(path)
