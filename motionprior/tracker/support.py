"""Support maps (Bergen et al.; Bregler & Malik): which pixels of a part are visible.

The parts have a depth order. A template pixel of part ``p`` is visible with the probability
that no nearer part covers its image position; a part's cover is a soft rectangle (a sigmoid
edge ``edge`` pixels wide), so the maps are differentiable in the body parameters.

Shapes: ``Q = 14`` parts, ``(h, w)`` template pixels.
"""

from __future__ import annotations

import torch

from .appearance import template_grid


def coverage(affines: torch.Tensor, size: tuple[int, int], points: torch.Tensor, edge: float = 1.5) -> torch.Tensor:
    """How much each part covers image points.

    Args:
        affines: ``(Q, 2, 3)`` template pixel -> image pixel maps.
        size: template ``(h, w)``: part ``q`` covers template columns ``0 .. w - 1`` and rows
            ``0 .. h - 1``.
        points: ``(..., 2)`` image pixels.
        edge: softness of the part's outline, pixels.

    Returns:
        ``(Q, ...)`` coverage in [0, 1].
    """
    A, t = affines[..., :2], affines[..., 2]
    Ainv = torch.linalg.inv(A)                                            # (Q, 2, 2)
    flat = points.reshape(-1, 2)
    local = torch.einsum("qij,qnj->qni", Ainv, flat[None] - t[:, None])    # template (col, row)
    # template units -> pixels, so the sigmoid edge has a width in pixels
    col_px = A[..., 0].norm(dim=-1)[:, None]                              # pixels per column
    row_px = A[..., 1].norm(dim=-1)[:, None]
    w1, h1 = size[1] - 1.0, size[0] - 1.0
    c, r = local[..., 0] * col_px, local[..., 1] * row_px                  # pixels from the origin
    k = 4.0 / edge  # the sigmoid climbs from 0.12 to 0.88 over ``edge`` pixels
    inside = (torch.sigmoid(k * c) * torch.sigmoid(k * (w1 * col_px - c))
              * torch.sigmoid(k * r) * torch.sigmoid(k * (h1 * row_px - r)))
    return inside.reshape(affines.shape[0], *points.shape[:-1])


def part_coverage(affines: torch.Tensor, size: tuple[int, int], edge: float = 1.5) -> torch.Tensor:
    """``(Q_cover, Q, h, w)``: how much each part covers every template pixel of every part.

    Independent of the depth order, so several orders can share it (:func:`occlusion`).
    """
    g = template_grid(size, affines.dtype)
    xy = torch.einsum("qij,hwj->qhwi", affines, g)                         # (Q, h, w, 2)
    return coverage(affines, size, xy, edge)


def occlusion(cov: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
    """``(Q, h, w)`` visibility from :func:`part_coverage` and a depth order ``(Q,)``
    (smaller is nearer): the probability that no nearer part covers the pixel."""
    nearer = (depth[:, None] < depth[None, :]).to(cov.dtype)               # [q, p]: q in front of p
    return uncovered(cov * nearer[..., None, None])


def uncovered(cov: torch.Tensor) -> torch.Tensor:
    """``(...)``: the probability that none of the covers ``cov (Q_cover, ...)`` covers a point."""
    return torch.log1p(-cov.clamp(max=1 - 1e-6)).sum(0).exp()


def support_maps(affines: torch.Tensor, size: tuple[int, int], depth: torch.Tensor,
                 edge: float = 1.5) -> torch.Tensor:
    """Visibility of every template pixel of every part, ``(Q, h, w)`` in [0, 1].

    Args:
        affines: ``(Q, 2, 3)`` template pixel -> image pixel maps (template size ``size``).
        size: template ``(h, w)``.
        depth: ``(Q,)`` distance of every part from the camera (any units; smaller is nearer).
        edge: softness of the outlines, pixels.

    Example:
        >>> import torch
        >>> A = torch.tensor([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]] * 2)   # two identical parts
        >>> vis = support_maps(A, (5, 5), torch.tensor([1.0, 2.0]))
        >>> float(vis[0, 2, 2]), float(vis[1, 2, 2]) < 0.05             # the far one is hidden
        (1.0, True)
    """
    return occlusion(part_coverage(affines, size, edge), depth)
