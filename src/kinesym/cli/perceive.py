"""``kinesym perceive``: locate a coloured object in an RGB image + depth map.

Real RGB-D frames: a 16-bit depth PNG (``--depth-scale``, 0.001 for millimetres), intrinsics
from a ROS CameraInfo YAML/JSON (``--camera-info``; lens distortion is removed first), the
camera's pose in the world (``--T-world-camera``, a rigid 4×4 in JSON or CSV: the output is
then in the world frame) and a known model (``--model`` .ply/.pcd) whose 6-D pose is found by
correspondence grouping (:func:`kinesym.perception.recognize`).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from kinesym.cli._common import console, emit_json
from kinesym.errors import FrameError, InvalidParameterError
from kinesym.perception.camera import intrinsics
from kinesym.perception.camera_info import load_camera_info, load_transform, undistort_frame
from kinesym.perception.locate import locate
from kinesym.perception.segment import PRESETS
from kinesym.types import RGBDFrame
from kinesym.validate.images import check_image_file


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "perceive",
        help="find a coloured object in an RGB-D frame: 3D centroid and grasp points",
        description="Segment the object by colour, lift its pixel centroid to 3D and plan a two-finger grasp "
        "on its contour (camera optical frame: x right, y down, z forward, metres; the world frame with "
        "--T-world-camera). With --model, also the object's 6-D pose by correspondence grouping.",
    )
    parser.add_argument("rgb", type=Path, help="colour image (PNG/JPEG)")
    parser.add_argument("depth", type=Path, help="depth: .npy (float metres or integer units) or 16-bit .png")
    calib = parser.add_mutually_exclusive_group(required=True)
    calib.add_argument("--intrinsics", metavar="FX,FY,CX,CY", help="pinhole intrinsics in pixels")
    calib.add_argument("--camera-info", type=Path, metavar="FILE",
                       help="ROS CameraInfo YAML/JSON (K/D/width/height, or camera_matrix: {data: [...]})")
    parser.add_argument("--T-world-camera", type=Path, default=None, metavar="FILE",
                        help="camera optical frame → world, a rigid 4x4 in JSON or CSV (output in the world frame)")
    parser.add_argument("--model", type=Path, default=None, metavar="MODEL.ply|.pcd",
                        help="known object model (metres, its own frame): report its 6-D pose by correspondence grouping")
    parser.add_argument("--voxel-size", type=float, default=0.005, metavar="M",
                        help="recognition voxel in metres (with --model; default 0.005)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the recognition's random steps (default 0)")
    parser.add_argument("--color", default="green", choices=sorted(PRESETS), help="colour preset (default green)")
    parser.add_argument("--depth-scale", type=float, default=None, metavar="M",
                        help="metres per depth unit (default: 0.001 for integer depth, e.g. a 16-bit PNG in mm; "
                             "1 for float depth)")
    parser.add_argument("--max-width", type=float, default=None, metavar="M", help="gripper opening in metres")
    parser.add_argument("--no-grasp", action="store_true", help="skip grasp planning")
    parser.add_argument("--json", action="store_true", help="print the observation as one JSON line on stdout")
    parser.add_argument("--plot", type=Path, default=None, metavar="PNG", help="write the overlay figure here")
    parser.set_defaults(handler=_run)


def _parse_intrinsics(text: str) -> np.ndarray:
    try:
        fx, fy, cx, cy = (float(x) for x in text.split(","))
    except ValueError:
        raise InvalidParameterError(f"--intrinsics must be four comma-separated numbers FX,FY,CX,CY, got {text!r}") from None
    return intrinsics(fx, fy, cx, cy)


def _imread(path: Path, flags: int, what: str) -> np.ndarray:
    """Decode an image file (no OpenCV warning on stderr for a missing or empty file)."""
    from kinesym.quiet import quiet_fd
    from kinesym.safe_open import MAX_IMAGE_BYTES, check_regular, read_bytes

    check_regular(path, limit=MAX_IMAGE_BYTES, what=what, error=FrameError)  # not a FIFO, /dev/zero, ...
    check_image_file(path, FrameError)  # from the header, before decoding
    data = np.frombuffer(read_bytes(path, limit=MAX_IMAGE_BYTES, what=what, error=FrameError), dtype=np.uint8)
    with quiet_fd("stderr"):  # OpenCV's decoders print their own complaints (huge PAM/HDR): we say it in one line
        try:
            img = cv2.imdecode(data, flags) if data.size else None
        except cv2.error as exc:  # e.g. more pixels than OpenCV's CV_IO_MAX_IMAGE_PIXELS
            reason = str(exc).strip().splitlines()[-1][:120] if str(exc).strip() else "cv2.error"
            raise FrameError(f"cannot decode the {what} {str(path)!r}: {reason}") from None
    if img is None:
        raise FrameError(f"cannot read the {what} {str(path)!r} (empty or not an image)")
    return img


def _read_npy(path: Path) -> np.ndarray:
    """A depth ``.npy`` (bounded read; the header's shape must match the data and the pixel limit)."""
    import io

    from kinesym.safe_open import MAX_IMAGE_BYTES, read_bytes
    from kinesym.validate import LIMITS

    buf = io.BytesIO(read_bytes(path, limit=MAX_IMAGE_BYTES, what="depth array", error=FrameError))
    try:
        version = np.lib.format.read_magic(buf)
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read_header(buf)
        n = int(np.prod(shape, dtype=object))
        if dtype.hasobject or n > 4 * LIMITS.max_pixels or n * dtype.itemsize != len(buf.getvalue()) - buf.tell():
            raise ValueError(f"header shape {shape} of {dtype} does not fit the file")
        buf.seek(0)
        return np.load(buf, allow_pickle=False)
    except (OSError, ValueError, EOFError, TypeError) as exc:  # EOFError: empty file
        raise FrameError(f"cannot read the depth array {str(path)!r}: {exc or 'empty file'}") from None


def _read_rgb(path: Path) -> np.ndarray:
    return cv2.cvtColor(_imread(path, cv2.IMREAD_COLOR, "colour image"), cv2.COLOR_BGR2RGB)


def _read_depth(path: Path, scale: float | None) -> np.ndarray:
    if path.suffix.lower() == ".npy":
        raw = _read_npy(path)
    else:
        raw = _imread(path, cv2.IMREAD_UNCHANGED, "depth image")
        if raw.dtype == np.uint8 and scale is None:
            raise FrameError(f"depth {str(path)!r} is an 8-bit image, which cannot hold millimetres; give a "
                             "16-bit PNG (mm), a float .npy (m), or --depth-scale in metres per unit")
    if raw.ndim == 3 and raw.shape[2] == 1:
        raw = raw[:, :, 0]  # (H, W, 1): one channel all the same
    if raw.ndim == 3:
        raise FrameError(f"depth {str(path)!r} must be single-channel, got shape {raw.shape}")
    if not (np.issubdtype(raw.dtype, np.integer) or np.issubdtype(raw.dtype, np.floating)):
        raise FrameError(f"depth {str(path)!r} has unsupported dtype {raw.dtype}")
    if scale is None:
        scale = 0.001 if np.issubdtype(raw.dtype, np.integer) else 1.0
    if not scale > 0:
        raise InvalidParameterError(f"--depth-scale must be positive, got {scale}")
    return (raw.astype(np.float64) * scale).astype(np.float32)


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float (e.g. the NaN grasp points of ``--no-grasp``) as None."""
    if isinstance(value, np.ndarray | list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, float | np.floating):
        return float(value) if np.isfinite(value) else None
    return value


def observation_payload(obs: Any) -> dict[str, Any]:
    """JSON-ready summary of an :class:`~kinesym.types.ObjectObservation` (non-finite numbers → null)."""
    extra = {k: v for k, v in obs.extra.items() if k != "mask"}
    return _finite({
        "color": obs.color,
        "frame": obs.frame,
        "centroid_m": obs.centroid,
        "grasp_points_m": obs.grasp_points,
        "state9": obs.state9(),
        "pose": obs.pose,
        "grasp": None if obs.grasp is None else obs.grasp.to_dict(),
        "n_contour_px": int(len(obs.contour_px)),
        **extra,
    })


def pose_6d(T: np.ndarray, frame: str) -> dict[str, Any]:
    """A 4×4 pose as position, quaternion (x, y, z, w) and extrinsic xyz Euler angles (rad)."""
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_matrix(T[:3, :3])
    return {"frame": frame, "position_m": T[:3, 3].tolist(), "quaternion_xyzw": rot.as_quat().tolist(),
            "euler_xyz_rad": rot.as_euler("xyz").tolist(), "matrix": T.tolist()}


def _frame(args: argparse.Namespace) -> RGBDFrame:
    """The RGB-D frame the arguments describe (undistorted, with intrinsics and extrinsics)."""
    rgb, depth = _read_rgb(args.rgb), _read_depth(args.depth, args.depth_scale)
    if rgb.shape[:2] != depth.shape:
        raise FrameError(f"the colour image is {rgb.shape[1]}x{rgb.shape[0]}, the depth {depth.shape[1]}x{depth.shape[0]}"
                         " (they must be registered, same size)")
    if args.camera_info is not None:
        info = load_camera_info(args.camera_info)
        rgb, depth = undistort_frame(rgb, depth, info)
        K = info.K
    else:
        K = _parse_intrinsics(args.intrinsics)
    T = np.eye(4) if args.T_world_camera is None else load_transform(args.T_world_camera)
    return RGBDFrame(rgb=rgb, depth=depth, K=K, T_world_camera=T)


def _run(args: argparse.Namespace) -> int:
    frame = _frame(args)
    model = None
    if args.model is not None:
        from kinesym.perception import ObjectModel
        from kinesym.perception.model_file import read_model_points

        if not args.voxel_size > 0:
            raise InvalidParameterError(f"--voxel-size must be positive, got {args.voxel_size}")
        model = ObjectModel.from_points(read_model_points(args.model, seed=args.seed), voxel_size=args.voxel_size)
    obs = locate(frame, args.color, plan=not args.no_grasp, max_width_m=args.max_width, model=model,
                 voxel_size=args.voxel_size, seed=args.seed)
    shown = obs if args.T_world_camera is None else obs.to_world()
    if args.plot is not None:
        from kinesym.plots.perception import plot_observation

        if args.plot.is_dir():
            raise InvalidParameterError(f"--plot {str(args.plot)!r} is a directory; give a file name such as overlay.png")
        try:
            plot_observation(frame, obs, args.plot)
        except (OSError, ValueError) as exc:  # unwritable place, unknown image format
            raise InvalidParameterError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None
    x, y, z = shown.centroid
    msg = f"{obs.color}: {obs.extra['area_px']} px, centroid ({x:.3f}, {y:.3f}, {z:.3f}) m ({shown.frame} frame)"
    if obs.grasp is not None:
        w = float(np.linalg.norm(obs.grasp_points[0] - obs.grasp_points[1]))
        msg += f", grasp width {w * 100:.1f} cm, force closure {'yes' if obs.grasp.force_closure else 'no'}"
    if shown.pose is not None:
        msg += f", model pose at ({', '.join(f'{c:.3f}' for c in shown.pose[:3, 3])}) m, fitness {obs.extra['fitness']:.2f}"
    console.print(msg)
    if args.json:
        payload = observation_payload(shown)
        payload["T_world_camera"] = frame.T_world_camera.tolist()
        payload["pose_6d"] = None if shown.pose is None else pose_6d(shown.pose, shown.frame)
        if args.model is not None:
            payload["model"] = str(args.model)
        emit_json(payload)
    return 0
