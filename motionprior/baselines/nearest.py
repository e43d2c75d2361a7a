"""Nearest-neighbour snippet baseline: explain each 11-frame 2D window by the best training snippet.

For every window of ``L`` frames of the 2D input (``stride`` frames apart, the last window
flush with the end), :class:`NearestSnippetLifter` searches all training snippets (canonical
frame, see :mod:`motionprior.snippets`) and a grid of camera yaws ``theta`` for the snippet whose
orthographic render (:func:`motionprior.camera.world_to_camera`) matches the window best after
the best image scale and translation, found in closed form by least squares over the visible
points (missing points are simply left out of the fit). The yaw of the best few candidates is
then refined on a finer grid. The cost of one (snippet, window, yaw) triple is a few
multiply-adds on precomputed moments, so the whole search is a handful of matrix products.

Output: the matched snippet rotated into the camera frame, its x, y placed so that the window's
visible centroid lands at ``centroid / s`` (``s`` the median fitted scale over windows, pixels per
metre), its depth shifted by an offset per window; the offsets are found jointly by least
squares on the frames that overlapping windows share (conjugate gradients on the chain-like
normal equations). Frames covered by several windows average them; the mean pelvis depth is 0.
The output is in the metres of the matched training snippets (no global scale estimate needed).

Example:
    >>> import math, torch
    >>> from motionprior.synth import generate_dataset
    >>> from motionprior.snippets import make_snippets
    >>> from motionprior.camera import project
    >>> m = generate_dataset(1, 1, num_frames=30, seed=0)[0]
    >>> nn_lifter = NearestSnippetLifter(make_snippets(m))
    >>> uv = project(torch.as_tensor(m.joints), torch.tensor(0.5), torch.tensor(100.0), torch.zeros(2))
    >>> nn_lifter.lift(uv, stride=2).shape
    torch.Size([30, 20, 3])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..camera import world_to_camera
from ..errors import MotionPriorError
from ..motion import Motion
from ..skeleton import JOINT_INDEX, NUM_JOINTS
from ..snippets import snippets_from_motions
from .flat import check_points2d, interpolate_time

__all__ = ["NearestSnippetLifter", "SnippetMatch"]

_PELVIS = JOINT_INDEX["pelvis"]
# index pairs (k, l) of the 6 distinct second moments X_k X_l, and where each lands in a 3x3
_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_MIN_POINTS = 3


@dataclass(frozen=True)
class SnippetMatch:
    """Best snippet per 2D window (``W`` windows).

    Attributes:
        index: ``(W,)`` row of the (subsampled) training snippets.
        theta: ``(W,)`` yaw, radians.
        scale: ``(W,)`` fitted image scale, pixels per metre.
        centroid: ``(W, 2)`` mean of the window's visible 2D points, pixels.
        rms: ``(W,)`` root-mean-square 2D residual of the fit over the visible points, pixels.
    """

    index: torch.Tensor
    theta: torch.Tensor
    scale: torch.Tensor
    centroid: torch.Tensor
    rms: torch.Tensor


class NearestSnippetLifter:
    """Nearest-neighbour lifting over training snippets and camera yaw.

    Args:
        train_snippets: ``(N, L * J * 3)`` canonical snippet vectors (metres, Y up; see
            :func:`motionprior.make_snippets`) or ``(N, L, J, 3)``.
        length: frames per snippet ``L``.
        max_snippets: keep at most this many snippets, evenly spaced (consecutive snippets of a
            motion are nearly equal, so even spacing loses little).
        num_thetas: yaw grid over 360 degrees for the first search.
        refine_top: candidates per window whose yaw is refined on a grid ``refine_steps`` times
            finer between the neighbouring coarse values.
        pitch: known camera pitch (radians) used for the render; 0 for a level camera.

    Example:
        >>> import torch
        >>> lifter = NearestSnippetLifter(torch.zeros(5, 660), max_snippets=3)
        >>> lifter.num_snippets
        3
    """

    def __init__(self, train_snippets, length: int = 11, *, max_snippets: int = 10000,
                 num_thetas: int = 36, refine_top: int = 8, refine_steps: int = 9, pitch: float = 0.0):
        x = torch.as_tensor(train_snippets).detach().to(torch.float64).cpu()
        if not (isinstance(length, int) and length >= 1):
            raise MotionPriorError(f"length must be a positive int; got {length!r}")
        if x.dim() == 2 and x.shape[1] == length * NUM_JOINTS * 3:
            x = x.reshape(len(x), length, NUM_JOINTS, 3)
        if x.dim() != 4 or x.shape[1:] != (length, NUM_JOINTS, 3) or len(x) == 0:
            raise MotionPriorError(
                f"train_snippets must be (N, {length * NUM_JOINTS * 3}) or (N, {length}, {NUM_JOINTS}, 3) "
                f"with N >= 1; got {tuple(x.shape)}")
        if not torch.isfinite(x).all():
            raise MotionPriorError("train_snippets hold NaN or inf")
        if max_snippets < 1 or num_thetas < 1 or refine_top < 1 or refine_steps < 1:
            raise MotionPriorError("max_snippets, num_thetas, refine_top and refine_steps must be >= 1")
        if len(x) > max_snippets:
            x = x[torch.linspace(0, len(x) - 1, max_snippets, dtype=torch.float64).round().long()]
        self.length = length
        self.snippets = x  # (N, L, J, 3)
        self.num_thetas, self.refine_top, self.refine_steps = int(num_thetas), int(refine_top), int(refine_steps)
        self.pitch = float(pitch)
        # moments of snippets centred on their mean point: the fit is translation invariant, and
        # centring keeps the float32 coarse search free of cancellation
        pts = x.reshape(len(x), -1, 3)  # (N, P, 3), P = L * J
        pts = pts - pts.mean(1, keepdim=True)
        self._first = pts.permute(0, 2, 1).contiguous()  # (N, 3, P)
        self._second = torch.stack([pts[..., k] * pts[..., l] for k, l in _PAIRS], 1)  # (N, 6, P)
        # float32 copies, flattened for the coarse search's matrix products
        self._first32 = self._first.to(torch.float32).reshape(len(x) * 3, -1)
        self._second32 = self._second.to(torch.float32).reshape(len(x) * 6, -1)

    @classmethod
    def from_motions(cls, motions: list[Motion], length: int = 11, stride: int = 1, *,
                     mirror: bool = False, **options) -> "NearestSnippetLifter":
        """Build from training motions: their canonical snippets (``stride`` apart)."""
        return cls(snippets_from_motions(list(motions), length, stride, mirror=mirror), length, **options)

    @property
    def num_snippets(self) -> int:
        return int(self.snippets.shape[0])

    # -- search ---------------------------------------------------------------------------------

    def _rotations(self, theta: torch.Tensor) -> torch.Tensor:
        return world_to_camera(theta.to(torch.float64), pitch=self.pitch)

    @staticmethod
    def _score_grid(mom: dict, R: torch.Tensor, dtype=torch.float32) -> torch.Tensor:
        """Fit quality ``a^2 / b`` (share of the window's centred 2D energy that the best scaled,
        translated render explains; 1 is a perfect fit) for every snippet, window and rotation
        ``R (K, 3, 3)``: ``(N, W, K)``, computed in ``dtype`` and in place to save memory traffic.

        ``mom`` holds moments over the visible points (see :meth:`_moments`): ``du, dv (N, W, 3)``
        data-snippet products, ``m1 (N, W, 3)`` and ``m2 (N, W, 3, 3)`` snippet moments and
        ``count (W,)``. ``a`` is the inner product of the centred render and the centred window,
        ``b`` the centred render's energy; the best scale is ``a / b``.
        """
        r0, r1 = R[..., 0, :].to(dtype), R[..., 1, :].to(dtype)
        Q = (r0[:, :, None] * r0[:, None, :] + r1[:, :, None] * r1[:, None, :]).flatten(-2)
        g = {k: mom[k].to(dtype) for k in ("du", "dv", "m1", "m2")}
        a = g["du"] @ r0.T
        a += g["dv"] @ r1.T
        p0 = g["m1"] @ r0.T
        p1 = g["m1"] @ r1.T
        q = g["m2"].flatten(-2) @ Q.T
        p0.square_().add_(p1.square_()).div_(mom["count"].to(dtype)[None, :, None])
        q.sub_(p0).clamp_min_(1e-12)
        return a.clamp_min_(0.0).square_().div_(q)

    @staticmethod
    def _score_at(mom: dict, R: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Float64 fit quality and best scale (in units of the window norm) of gathered
        candidates: ``mom`` entries ``(*S, 3)`` / ``(*S, 3, 3)`` / ``count (*S,)``, rotations
        ``R (*S, K, 3, 3)``; two ``(*S, K)`` tensors."""
        r0, r1 = R[..., 0, :], R[..., 1, :]
        Q = r0[..., :, None] * r0[..., None, :] + r1[..., :, None] * r1[..., None, :]
        g = lambda key: mom[key][..., None, :]  # (*S, 1, 3)
        a = (g("du") * r0).sum(-1) + (g("dv") * r1).sum(-1)
        p0, p1 = (g("m1") * r0).sum(-1), (g("m1") * r1).sum(-1)
        q = (mom["m2"].flatten(-2)[..., None, :] * Q.flatten(-2)).sum(-1)
        b = (q - (p0 * p0 + p1 * p1) / mom["count"][..., None]).clamp_min(1e-12)
        return torch.where(a > 0, a * a / b, torch.zeros_like(a)), a / b

    def _moments(self, un: torch.Tensor, vn: torch.Tensor, mask: torch.Tensor) -> dict:
        """Float32 moments of every snippet against windows ``(W, P)`` of normalised centred u, v
        and the visibility mask, as matrix products: entries ``(N, W, 3)``, ``(N, W, 3, 3)``."""
        N = self.num_snippets
        first, second = self._first32, self._second32
        dtype = torch.float32
        un, vn, mask = un.to(dtype), vn.to(dtype), mask.to(dtype)
        split = lambda x, c: x.reshape(N, c, -1).permute(0, 2, 1)
        m2 = split(second @ mask.T, 6)[..., [0, 1, 2, 1, 3, 4, 2, 4, 5]].reshape(N, -1, 3, 3)
        return {"du": split(first @ un.T, 3), "dv": split(first @ vn.T, 3),
                "m1": split(first @ mask.T, 3), "m2": m2, "count": mask.sum(1)}

    def _moments_at(self, n: torch.Tensor, un: torch.Tensor, vn: torch.Tensor,
                    mask: torch.Tensor) -> dict:
        """Float64 moments of snippets ``n (W, K)`` against their windows ``(W, P)``."""
        first, second = self._first[n], self._second[n]  # (W, K, 3, P), (W, K, 6, P)
        prod = lambda x, y: torch.einsum("wkcp,wp->wkc", x, y)
        m2 = prod(second, mask)[..., [0, 1, 2, 1, 3, 4, 2, 4, 5]].reshape(*n.shape, 3, 3)
        return {"du": prod(first, un), "dv": prod(first, vn), "m1": prod(first, mask), "m2": m2,
                "count": mask.sum(1)[:, None].expand(n.shape)}

    def match(self, windows: torch.Tensor, max_elements: int = 1 << 22) -> SnippetMatch:
        """Best (snippet, yaw, scale, translation) for each 2D window.

        A coarse search over all snippets and ``num_thetas`` yaws (float32), then, for the best
        ``refine_top`` candidates of each window, a float64 search over a finer yaw grid.

        Args:
            windows: ``(W, L, J, 2)`` pixels (NaN = missing), each with at least 3 visible
                points that are not all at one place.
            max_elements: bound on ``N x windows x yaws`` evaluated at once (memory).
        """
        W = windows.shape[0]
        seen = ~torch.isnan(windows[..., 0]).reshape(W, -1)  # (W, P)
        mask = seen.to(torch.float64)
        uv = torch.nan_to_num(windows.reshape(W, -1, 2).to(torch.float64), nan=0.0)
        count = mask.sum(1)
        centroid = (uv * mask[..., None]).sum(1) / count.clamp_min(1.0)[:, None]
        centred = (uv - centroid[:, None]) * mask[..., None]
        norm = centred.pow(2).sum((1, 2)).sqrt()
        if (count < _MIN_POINTS).any() or (norm <= 0).any():
            raise MotionPriorError(f"every window needs at least {_MIN_POINTS} distinct visible points")
        centred = centred / norm[:, None, None]
        step = 2 * math.pi / self.num_thetas
        grid = torch.arange(self.num_thetas, dtype=torch.float64) * step
        R_grid = self._rotations(grid)
        fine = (torch.linspace(-step / 2, step / 2, self.refine_steps + 2, dtype=torch.float64)[1:-1]
                if self.refine_steps > 1 else torch.zeros(1, dtype=torch.float64))
        N, K = self.num_snippets, min(self.refine_top, self.num_snippets * self.num_thetas)
        chunk = max(1, max_elements // (N * self.num_thetas))
        out = {k: [] for k in ("index", "theta", "scale", "score")}
        for w0 in range(0, W, chunk):
            sl = slice(w0, min(W, w0 + chunk))
            un, vn, m = centred[sl, :, 0], centred[sl, :, 1], mask[sl]
            score = self._score_grid(self._moments(un, vn, m), R_grid)  # (N, w, thetas)
            wc = score.shape[1]
            top = score.permute(1, 0, 2).reshape(wc, -1).topk(K, dim=1).indices  # (w, K)
            n_top, t_top = top // self.num_thetas, top % self.num_thetas
            thetas = grid[t_top][..., None] + fine  # (w, K, R)
            mom = self._moments_at(n_top, un, vn, m)
            s2, sc = self._score_at(mom, self._rotations(thetas))  # (w, K, R)
            best = s2.reshape(wc, -1).argmax(1)
            kb, rb = best // thetas.shape[-1], best % thetas.shape[-1]
            ar = torch.arange(wc)
            out["index"].append(n_top[ar, kb])
            out["theta"].append(torch.remainder(thetas[ar, kb, rb], 2 * math.pi))
            out["scale"].append(sc[ar, kb, rb] * norm[sl])
            out["score"].append(s2[ar, kb, rb])
        cat = {k: torch.cat(v) for k, v in out.items()}
        rms = ((1.0 - cat["score"]).clamp_min(0.0) * norm.pow(2) / count).sqrt()
        return SnippetMatch(cat["index"], cat["theta"], cat["scale"], centroid, rms)

    # -- lifting --------------------------------------------------------------------------------

    def lift(self, points2d, stride: int = 1, *, max_elements: int = 1 << 22,
             return_match: bool = False):
        """Lift a 2D sequence to 3D by nearest training snippets.

        Args:
            points2d: ``(T, J, 2)`` pixels, u right, v down; NaN marks a missing point. ``T`` may
                be shorter than ``L`` (the window is padded with missing frames).
            stride: frames between window starts (1: every window; overlapping windows average).
            max_elements: memory bound of one search step (see :meth:`match`).
            return_match: also return the per-window :class:`SnippetMatch` and window starts.

        Returns:
            ``(T, J, 3)`` float32, camera frame (x right, y down, z away), metres of the matched
            snippets; mean pelvis depth 0. With ``return_match``, ``(joints, match, starts)``.

        Raises:
            MotionPriorError: wrong shape, every point missing, or no window with 3 visible points.

        Example:
            >>> import torch
            >>> lifter = NearestSnippetLifter(torch.randn(4, 660, generator=torch.Generator().manual_seed(0)))
            >>> uv = 100 * torch.randn(15, 20, 2, generator=torch.Generator().manual_seed(1))
            >>> lifter.lift(uv, stride=4).shape
            torch.Size([15, 20, 3])
        """
        p = check_points2d(points2d)
        if not (isinstance(stride, int) and stride >= 1):
            raise MotionPriorError(f"stride must be a positive int; got {stride!r}")
        T, L = p.shape[0], self.length
        if T < L:
            p = torch.cat([p, torch.full((L - T, NUM_JOINTS, 2), float("nan"), dtype=p.dtype)])
        Tp = p.shape[0]
        starts = list(range(0, Tp - L + 1, stride))
        if starts[-1] != Tp - L:
            starts.append(Tp - L)
        starts = torch.tensor(starts)
        windows = p.unfold(0, L, 1).permute(0, 3, 1, 2)[starts]  # (W, L, J, 2)
        seen = ~torch.isnan(windows[..., 0]).reshape(len(starts), -1)
        flat = windows.reshape(len(starts), -1, 2)
        spread = torch.nansum((flat - flat.nanmean(1, keepdim=True)).abs(), dim=(1, 2))
        ok = (seen.sum(1) >= _MIN_POINTS) & (spread > 0)  # windows that can be fitted
        if not ok.any():
            raise MotionPriorError(f"no {L}-frame window of points2d has {_MIN_POINTS} distinct visible points")
        starts_ok = starts[ok]
        match = self.match(windows[ok], max_elements=max_elements)
        masks = seen[ok].reshape(-1, L, NUM_JOINTS)
        joints = self._assemble(match, starts_ok, masks, Tp)[:T]
        if return_match:
            return joints, match, starts_ok
        return joints

    def _assemble(self, match: SnippetMatch, starts: torch.Tensor, masks: torch.Tensor,
                  T: int) -> torch.Tensor:
        """Place the matched snippets in the camera frame and average them over ``T`` frames
        (``masks (W, L, J)``: the visible points of each window)."""
        L = self.length
        R = self._rotations(match.theta)  # (W, 3, 3)
        cam = torch.einsum("wij,wlkj->wlki", R, self.snippets[match.index])  # (W, L, J, 3)
        s_global = match.scale.median().clamp_min(1e-9)
        # x, y: the snippet's mean over the window's visible points lands on centroid / s
        w = masks.to(cam.dtype)[..., None]
        cam_xy_mean = (cam[..., :2] * w).sum((1, 2)) / w.sum((1, 2)).clamp_min(1.0)
        shift_xy = match.centroid / s_global - cam_xy_mean  # (W, 2)
        depth = _align_depths(cam[..., 2].mean(-1), cam[:, :, _PELVIS, 2].mean(-1), starts, L)
        shift = torch.cat([shift_xy, depth[:, None]], -1)  # (W, 3)
        placed = cam + shift[:, None, None, :]
        total = torch.zeros(T, NUM_JOINTS, 3, dtype=torch.float64)
        count = torch.zeros(T, dtype=torch.float64)
        frames = (starts[:, None] + torch.arange(L)).reshape(-1)
        total.index_add_(0, frames, placed.reshape(-1, NUM_JOINTS, 3))
        count.index_add_(0, frames, torch.ones(len(frames), dtype=torch.float64))
        covered = count > 0
        out = total / count.clamp_min(1.0)[:, None, None]
        out = interpolate_time(out, covered)
        out[..., 2] -= out[:, _PELVIS, 2].mean()
        return out.to(torch.float32)


def _align_depths(zmean: torch.Tensor, zpelvis: torch.Tensor, starts: torch.Tensor, L: int,
                  max_iter: int | None = None) -> torch.Tensor:
    """Depth offsets ``(W,)`` of windows by least squares on their overlaps.

    Minimises ``sum over overlapping pairs (i, j) of o_ij * (d_i - d_j + delta_ij)^2``, with
    ``delta_ij`` the mean depth difference of windows i and j over their ``o_ij`` shared frames
    (``zmean (W, L)`` is each window's per-frame mean depth over joints). Each group of chained
    overlapping windows is then shifted so that its mean pelvis depth (``zpelvis (W,)``) is 0.
    """
    W = zmean.shape[0]
    d = torch.zeros(W, dtype=torch.float64)
    if W == 1:
        return -zpelvis
    cs = torch.cat([torch.zeros(W, 1, dtype=torch.float64), zmean.cumsum(1)], 1)  # (W, L + 1)
    I, J, O, D = [], [], [], []
    for k in range(1, min(W, L)):
        i = torch.arange(W - k)
        j = i + k
        gap = starts[j] - starts[i]
        keep = gap < L
        if not keep.any():
            break
        i, j, gap = i[keep], j[keep], gap[keep]
        o = L - gap
        delta = ((cs[i, L] - cs[i, gap]) - cs[j, o]) / o
        I.append(i), J.append(j), O.append(o.to(torch.float64)), D.append(delta)
    # chain start: consecutive windows (the k = 1 pairs), a new group where they do not overlap
    gap1 = starts[1:] - starts[:-1]
    group = torch.cat([torch.zeros(1, dtype=torch.long), (gap1 >= L).long().cumsum(0)])
    if I:
        I, J, O, D = torch.cat(I), torch.cat(J), torch.cat(O), torch.cat(D)
        first = I + 1 == J
        step = torch.zeros(W, dtype=torch.float64)
        step[J[first]] = D[first]  # d_{i+1} = d_i + delta_{i,i+1}
        d = step.cumsum(0)
        d = _conjugate_gradient(I, J, O, D, d, max_iter or max(50, 4 * W))
    for g in group.unique():
        sel = group == g
        d[sel] -= (zpelvis[sel] + d[sel]).mean()
    return d


def _conjugate_gradient(I, J, O, D, d0, max_iter: int, tol: float = 1e-12) -> torch.Tensor:
    """Solve the (semi-definite, consistent) normal equations of :func:`_align_depths`."""
    W = d0.shape[0]

    def laplacian(x):
        r = O * (x[I] - x[J])
        return torch.zeros(W, dtype=x.dtype).index_add_(0, I, r).index_add_(0, J, -r)

    b = torch.zeros(W, dtype=torch.float64).index_add_(0, I, -O * D).index_add_(0, J, O * D)
    diag = torch.zeros(W, dtype=torch.float64).index_add_(0, I, O).index_add_(0, J, O).clamp_min(1e-12)
    x = d0.clone()
    r = b - laplacian(x)
    z = r / diag
    p = z.clone()
    rz = torch.dot(r, z)
    ref = torch.dot(b, b / diag).clamp_min(1e-300)
    for _ in range(max_iter):
        if rz <= tol * ref:
            break
        Ap = laplacian(p)
        pAp = torch.dot(p, Ap)
        if pAp <= 0:
            break
        alpha = rz / pAp
        x = x + alpha * p
        r = r - alpha * Ap
        z = r / diag
        rz_new = torch.dot(r, z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x
