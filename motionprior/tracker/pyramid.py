"""The image pyramid the tracker fits coarse to fine: kornia's ``build_pyramid``, computed faster.

kornia blurs every level with a 5x5 Gaussian (``[1, 4, 6, 4, 1] / 16`` in each direction,
reflected at the border) as one 2D convolution, then halves it by bilinear interpolation. On
the CPU that convolution took 130 ms of a 1280x720 frame, a quarter of the frame's tracking
time. The kernel is separable, and OpenCV applies it as two 1D passes in a few milliseconds;
the levels equal kornia's to float rounding (the tests compare them).
"""

from __future__ import annotations

import cv2
import numpy as np
import torch
import torch.nn.functional as F

_KERNEL = np.array([1.0, 4.0, 6.0, 4.0, 1.0], dtype=np.float32) / 16.0


def image_pyramid(frame: np.ndarray, levels: int) -> list[torch.Tensor]:
    """The pyramid of one video frame.

    Args:
        frame: ``(H, W, 3)`` uint8 RGB.
        levels: number of levels (>= 1).

    Returns:
        per level ``l``, a ``(3, H_l, W_l)`` float32 image in [0, 1] with ``H_0 = H`` and
        ``H_{l+1} = floor(H_l / 2)`` (the same for ``W``), as kornia's
        ``build_pyramid(image, levels)`` of the frame.

    Example:
        >>> import numpy as np
        >>> frame = np.zeros((240, 320, 3), np.uint8)
        >>> [tuple(p.shape) for p in image_pyramid(frame, 3)]
        [(3, 240, 320), (3, 120, 160), (3, 60, 80)]
    """
    planes = np.ascontiguousarray(frame.transpose(2, 0, 1)).astype(np.float32) / np.float32(255.0)
    out = [torch.from_numpy(planes)]
    for _ in range(levels - 1):
        prev = out[-1]
        blur = np.stack([cv2.sepFilter2D(c, -1, _KERNEL, _KERNEL, borderType=cv2.BORDER_REFLECT_101)
                         for c in prev.numpy()])
        size = (prev.shape[1] // 2, prev.shape[2] // 2)
        out.append(F.interpolate(torch.from_numpy(blur)[None], size=size, mode="bilinear", align_corners=False)[0])
    return out
