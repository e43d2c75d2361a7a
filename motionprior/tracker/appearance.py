"""Part appearance: warping the image into every part's frame, and multi-frame templates.

Shapes: ``C`` colour channels, ``(h, w)`` template pixels (``w`` along the part, ``h`` across),
``Q = 14`` parts.
"""

from __future__ import annotations

import functools

import torch
import torch.nn.functional as F
from kornia.geometry.transform import invert_affine_transform, warp_affine
from kornia.geometry import create_meshgrid


def level_affines(affines: torch.Tensor, level: int) -> torch.Tensor:
    """Template-to-image maps ``(Q, 2, 3)`` in full-resolution pixels, moved to pyramid
    ``level`` (each level halves the image; pixel centres at integers)."""
    if level == 0:
        return affines
    return affines * 0.5 ** level + _level_shift(level, affines.dtype, affines.device)


@functools.lru_cache(maxsize=32)
def _level_shift(level: int, dtype, device) -> torch.Tensor:
    """``(2, 3)``: the translation of :func:`level_affines`, ``(x + 0.5) / 2^l - 0.5``."""
    shift = torch.zeros(2, 3, dtype=dtype, device=device)
    shift[:, 2] = 0.5 * 0.5 ** level - 0.5
    return shift


def sample_parts(image: torch.Tensor, affines: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Warp an image into every part's template frame with kornia.

    Args:
        image: ``(C, H, W)`` float image of one pyramid level.
        affines: ``(Q, 2, 3)`` template pixel -> image pixel maps at that level.
        size: template ``(h, w)``.

    Returns:
        ``(Q, C, h, w)`` appearance; zero where a part leaves the image.

    Example:
        >>> import torch
        >>> img = torch.arange(20.0).reshape(1, 4, 5)
        >>> A = torch.tensor([[[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]])       # shift by (1, 1)
        >>> sample_parts(img, A, (2, 2))[0, 0].round(decimals=4)   # bilinear: exact up to rounding
        tensor([[ 6.,  7.],
                [11., 12.]])
    """
    Q = affines.shape[0]
    C, H, W = image.shape
    # the template-to-image map gives the sampling grid directly (kornia's warp_affine, which
    # takes the inverse map and inverts it again, gives the same; see the tests): composed
    # with the grid's normalised coordinates on both sides, it is affine_grid's theta (a few
    # ops per call instead of an einsum's dozen, on the fit's hot path)
    theta = affines @ _from_normalised(size, affines.dtype, affines.device) * _to_normalised(
        H, W, affines.dtype, affines.device) - _MINUS_ONE.to(affines)
    grid = F.affine_grid(theta, [Q, C, *size], align_corners=True)
    src = image[None].expand(Q, *image.shape)
    return F.grid_sample(src, grid, mode="bilinear", padding_mode="zeros", align_corners=True)


#: Subtracted from the image-normalised map's translation (pixel 0 is -1).
_MINUS_ONE = torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])


@functools.lru_cache(maxsize=32)
def _from_normalised(size: tuple[int, int], dtype, device) -> torch.Tensor:
    """``(3, 3)``: template coordinates normalised to [-1, 1] (align_corners) -> template pixels."""
    a, b = 0.5 * (size[1] - 1), 0.5 * (size[0] - 1)
    return torch.tensor([[a, 0.0, a], [0.0, b, b], [0.0, 0.0, 1.0]], dtype=dtype, device=device)


@functools.lru_cache(maxsize=32)
def _to_normalised(H: int, W: int, dtype, device) -> torch.Tensor:
    """``(2, 1)``: image pixels -> coordinates normalised to [-1, 1] (align_corners), as scales."""
    return torch.tensor([[2.0 / max(W - 1, 1)], [2.0 / max(H - 1, 1)]], dtype=dtype, device=device)


def sample_parts_kornia(image: torch.Tensor, affines: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """:func:`sample_parts` through kornia's ``warp_affine`` (the reference the tests compare with)."""
    Q = affines.shape[0]
    M = invert_affine_transform(affines)  # kornia maps image -> template
    src = image[None].expand(Q, *image.shape)
    return warp_affine(src, M, size, mode="bilinear", padding_mode="zeros", align_corners=True)


def inside_image(affines: torch.Tensor, size: tuple[int, int], image_hw: tuple[int, int]) -> torch.Tensor:
    """``(Q, h, w)`` 1 where a template pixel falls inside the image, else 0."""
    g = template_grid(size, affines.dtype)
    xy = torch.einsum("qij,hwj->qhwi", affines, g)
    H, W = image_hw
    return ((xy[..., 0] >= 0) & (xy[..., 0] <= W - 1) & (xy[..., 1] >= 0) & (xy[..., 1] <= H - 1)).to(affines.dtype)


def template_grid(size: tuple[int, int], dtype=torch.float32, device=None) -> torch.Tensor:
    """Homogeneous template pixel coordinates ``(h, w, 3)``: ``(column, row, 1)``.

    Built once per size, dtype and device (every warp of every frame needs it); read-only.
    """
    return _grid(int(size[0]), int(size[1]), dtype, None if device is None else torch.device(device))


@functools.lru_cache(maxsize=32)
def _grid(h: int, w: int, dtype, device) -> torch.Tensor:
    pix = create_meshgrid(h, w, normalized_coordinates=False, device=device, dtype=dtype)[0]
    return torch.cat([pix, torch.ones_like(pix[..., :1])], -1)


class TemplateBank:
    """Each part's appearance template: the visibility-weighted average of its warped
    appearance over the last ``frames`` frames (one per pyramid level).

    With ``frames = 1`` it is the single-frame template of Ju, Black & Yacoob. A frame adds to
    a template pixel in proportion to how visible the part was there, so frames where the part
    was covered (or poorly fitted, via ``quality``) hardly count.

    Example:
        >>> import torch
        >>> bank = TemplateBank(frames=3)
        >>> bank.add([torch.ones(14, 3, 4, 8)], [torch.ones(14, 4, 8)])
        >>> bank.add([torch.zeros(14, 3, 4, 8)], [torch.ones(14, 4, 8)])
        >>> float(bank.template(0)[0].mean()), float(bank.weight(0).max())
        (0.5, 1.0)
    """

    def __init__(self, frames: int = 5, anchor_weight: float = 0.0):
        if frames < 1 or anchor_weight < 0:
            raise ValueError(f"TemplateBank needs frames >= 1 and anchor_weight >= 0; got {frames}, {anchor_weight}")
        self.frames = int(frames)
        self.anchor_weight = float(anchor_weight)
        self._anchor: tuple[list[torch.Tensor], list[torch.Tensor]] | None = None
        self._history: list[tuple[list[torch.Tensor], list[torch.Tensor]]] = []

    def add(self, appearance: list[torch.Tensor], visibility: list[torch.Tensor],
            quality: torch.Tensor | None = None) -> None:
        """Add one frame: per level, ``appearance (Q, C, h, w)`` and ``visibility (Q, h, w)``
        in [0, 1]; ``quality (Q,)`` in [0, 1] scales a whole part's weight."""
        if quality is not None:
            visibility = [v * quality[:, None, None] for v in visibility]
        entry = ([a.detach() for a in appearance], [v.detach() for v in visibility])
        if self._anchor is None and self.anchor_weight > 0:
            self._anchor = entry
        self._history.append(entry)
        if len(self._history) > self.frames:
            self._history.pop(0)

    def _entries(self):
        yield from ((a, v, 1.0) for a, v in self._history)
        if self._anchor is not None and self._anchor is not self._history[0]:
            yield self._anchor[0], self._anchor[1], self.anchor_weight

    def template(self, level: int) -> torch.Tensor:
        """``(Q, C, h, w)`` weighted mean appearance at ``level``."""
        num = sum(k * a[level] * v[level][:, None] for a, v, k in self._entries())
        den = sum(k * v[level] for _, v, k in self._entries())[:, None]
        return num / den.clamp_min(1e-6)

    def weight(self, level: int) -> torch.Tensor:
        """``(Q, h, w)`` how well each template pixel is known, in [0, 1]: the visibilities that
        went into it, saturating once a pixel was seen well in half the recent frames."""
        den = sum(v[level] for _, v in self._history)
        return (den / max(1.0, 0.5 * len(self._history))).clamp(max=1.0)
