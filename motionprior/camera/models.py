"""The camera models a reconstruction takes (:class:`OrthographicCamera`, :class:`PinholeCamera`)
and the camera it returns (:class:`FittedCamera`).

Angles are radians: ``pitch`` about the camera's x axis, positive looking down; ``roll`` about
its optical axis. Lengths are metres, image quantities pixels; ``image_size`` is ``(W, H)``.

Example:
    >>> import motionprior as mp
    >>> cam = mp.PinholeCamera(image_size=(1920, 1080))          # focal and tilt estimated
    >>> cam.center, round(cam.focal_guess)
    ((960.0, 540.0), 2203)
    >>> mp.PinholeCamera(image_size=(1920, 1080), focal=-5.0)
    Traceback (most recent call last):
    ...
    motionprior.errors.MotionPriorError: PinholeCamera: focal must be a finite number of pixels > 0; got -5.0
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import torch

from ..errors import MotionPriorError
from .orthographic import world_to_camera
from .pinhole import default_focal, focal_from_fov

#: The largest known tilt a camera takes (radians): +-90 degrees.
MAX_TILT = math.pi / 2


def _real(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise MotionPriorError(f"{what}; got {value!r}")
    return float(value)


def _tilt(value, name: str, owner: str) -> float | None:
    if value is None:
        return None
    v = _real(value, f"{owner}: {name} must be a finite angle in radians")
    if abs(v) > MAX_TILT:
        raise MotionPriorError(f"{owner}: a known {name} must be within +-90 deg (+-{MAX_TILT:.4f} rad); "
                               f"got {v!r} rad ({math.degrees(v):.1f} deg)")
    return v


@dataclass(frozen=True)
class OrthographicCamera:
    """The paper's camera: an orthographic render per snippet (yaw, scale in pixels per metre,
    image offset), with a known tilt. Depth comes out relative (the sequence's mean pelvis
    depth at 0) and sizes in the prior's metres.

    Attributes:
        pitch, roll: known tilt, radians; ``None`` takes the :class:`~motionprior.ReconstructConfig`'s.
    """

    pitch: float | None = None
    roll: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "pitch", _tilt(self.pitch, "pitch", "OrthographicCamera"))
        object.__setattr__(self, "roll", _tilt(self.roll, "roll", "OrthographicCamera"))


@dataclass(frozen=True)
class PinholeCamera:
    """A static pinhole camera: intrinsics in pixels, a tilt fixed over the sequence.

    Attributes:
        image_size: ``(W, H)`` pixels.
        focal: focal length, pixels; ``None`` estimates one per sequence (from the perspective
            of the motion, with a prior around the usual fields of view centred on
            :attr:`focal_guess`).
        center: principal point ``(c_u, c_v)``, pixels; ``None`` is the image centre.
        pitch, roll: a known tilt, radians (pitch positive looking down); ``None`` estimates it.
    """

    image_size: tuple[int, int]
    focal: float | None = None
    center: tuple[float, float] | None = None
    pitch: float | None = None
    roll: float | None = None

    def __post_init__(self) -> None:
        size = self.image_size
        if (not isinstance(size, (tuple, list)) or len(size) != 2
                or any(isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v))
                       or float(v) <= 0 for v in size)):
            raise MotionPriorError(f"PinholeCamera: image_size must be (W, H), two positive numbers of pixels; "
                                   f"got {size!r}")
        object.__setattr__(self, "image_size", (int(round(float(size[0]))), int(round(float(size[1])))))
        if min(self.image_size) < 1:
            raise MotionPriorError(f"PinholeCamera: image_size must be at least 1 x 1 pixels; got {size!r}")
        if self.focal is not None:
            f = _real(self.focal, "PinholeCamera: focal must be a finite number of pixels > 0")
            if f <= 0:
                raise MotionPriorError(f"PinholeCamera: focal must be a finite number of pixels > 0; got {self.focal!r}")
            object.__setattr__(self, "focal", f)
        if self.center is None:
            object.__setattr__(self, "center", (self.image_size[0] / 2.0, self.image_size[1] / 2.0))
        else:
            c = self.center
            if not isinstance(c, (tuple, list)) or len(c) != 2:
                raise MotionPriorError(f"PinholeCamera: center must be (c_u, c_v) pixels; got {c!r}")
            object.__setattr__(self, "center", tuple(_real(v, "PinholeCamera: center must be two finite pixel "
                                                            "coordinates") for v in c))
        object.__setattr__(self, "pitch", _tilt(self.pitch, "pitch", "PinholeCamera"))
        object.__setattr__(self, "roll", _tilt(self.roll, "roll", "PinholeCamera"))

    @classmethod
    def from_fov(cls, image_size, fov_deg: float, axis: str = "horizontal", **fields) -> "PinholeCamera":
        """A camera of a known field of view (degrees) across ``axis`` (``horizontal``,
        ``vertical`` or ``diagonal``).

        Example:
            >>> round(PinholeCamera.from_fov((1920, 1080), 90.0).focal)
            960
        """
        fov = _real(fov_deg, "PinholeCamera.from_fov: fov_deg must be a finite angle in degrees")
        if not 0.0 < fov < 180.0:
            raise MotionPriorError(f"PinholeCamera.from_fov: fov_deg must be in (0, 180) degrees; got {fov_deg!r}")
        if axis not in ("horizontal", "vertical", "diagonal"):
            raise MotionPriorError(f"PinholeCamera.from_fov: axis must be horizontal, vertical or diagonal; got {axis!r}")
        size = cls(image_size).image_size  # validated
        return cls(size, focal=focal_from_fov(fov, size, axis), **fields)

    @property
    def focal_guess(self) -> float:
        """The focal length assumed where the motion says nothing: ``sqrt(W^2 + H^2)``
        (:func:`~motionprior.camera.pinhole.default_focal`), pixels."""
        return default_focal(self.image_size)


@dataclass(frozen=True)
class FittedCamera:
    """The camera a reconstruction used, with what it estimated.

    World frame: Y up, the ground at ``y = 0``, the camera at ``(0, height, 0)`` looking along
    ``-Z`` with its yaw (heading as the camera looked). ``X_cam = rotation @ X_world + translation``.

    Attributes:
        model: ``"pinhole"`` or ``"orthographic"``.
        pitch, roll: radians (pitch positive looking down).
        focal: pixels (``inf`` for an orthographic camera).
        center: principal point, pixels (``None`` for orthographic).
        image_size: ``(W, H)`` pixels, or ``None``.
        height: the lens above the ground, metres (``nan`` for orthographic, whose depth is
            relative).
        estimated: the names of the quantities estimated from the motion (of ``"focal"``,
            ``"pitch"``, ``"roll"``); the others were given.
        focal_guess: the focal length the sequence would have had with nothing to go on
            (:attr:`PinholeCamera.focal_guess`), pixels, for the record.
    """

    model: str
    pitch: float
    roll: float
    focal: float = math.inf
    center: tuple[float, float] | None = None
    image_size: tuple[int, int] | None = None
    height: float = math.nan
    estimated: tuple[str, ...] = ()
    focal_guess: float = math.nan

    @property
    def rotation(self) -> torch.Tensor:
        """``(3, 3)`` float64: world vectors -> camera vectors."""
        return world_to_camera(torch.zeros((), dtype=torch.float64), self.pitch, self.roll)

    @property
    def position(self) -> torch.Tensor:
        """``(3,)`` float64: the camera centre in the world, metres (``(0, height, 0)``; 0 height
        for an orthographic camera)."""
        h = 0.0 if not math.isfinite(self.height) else self.height
        return torch.tensor([0.0, h, 0.0], dtype=torch.float64)

    @property
    def translation(self) -> torch.Tensor:
        """``(3,)`` float64: ``-rotation @ position``."""
        return -self.rotation @ self.position

    @property
    def up(self) -> torch.Tensor:
        """``(3,)`` float64: the world's up direction in camera coordinates."""
        return self.rotation[:, 1]

    def to_world(self, points) -> torch.Tensor:
        """Camera-frame points ``(..., 3)`` metres -> world ``(..., 3)`` float64 metres."""
        x = torch.as_tensor(points).to(torch.float64)
        return x @ self.rotation + self.position       # rows: R^T x + c

    def to_camera(self, points) -> torch.Tensor:
        """World points ``(..., 3)`` metres -> camera frame ``(..., 3)`` float64 metres."""
        x = torch.as_tensor(points).to(torch.float64)
        return (x - self.position) @ self.rotation.T

    def as_dict(self) -> dict:
        """Plain numbers (for JSON): angles in radians and degrees, lengths in metres."""
        return {"model": self.model, "focal_px": self.focal if math.isfinite(self.focal) else None,
                "center_px": None if self.center is None else list(self.center),
                "image_size": None if self.image_size is None else list(self.image_size),
                "pitch_rad": self.pitch, "roll_rad": self.roll,
                "pitch_deg": math.degrees(self.pitch), "roll_deg": math.degrees(self.roll),
                "height_m": self.height if math.isfinite(self.height) else None,
                "estimated": list(self.estimated),
                "focal_guess_px": self.focal_guess if math.isfinite(self.focal_guess) else None}
