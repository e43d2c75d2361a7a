"""Options of :func:`motionprior.reconstruct` (the Hydra group ``reconstruct/`` mirrors them)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

from ..errors import MotionPriorError


#: The fields that :meth:`ReconstructConfig.fast` changes (``configs/reconstruct/fast.yaml``).
FAST = MappingProxyType({"num_yaw_starts": 6, "keep_hypotheses": 3, "top_components": 3, "exact_screen_dim": 0})


@dataclass(frozen=True)
class ReconstructConfig:
    """How 2D points are lifted.

    Attributes:
        sigma: inlier noise of a 2D point, pixels (std per coordinate).
        outlier_rate: prior probability that a point is an outlier (the second noise process).
        outlier_sigma: std of the broad outlier density, in units of the 2D body size.
        robust: use the outlier process; ``False`` treats every point as an inlier.
        outlier_screen: with ``robust``, points farther than this many body sizes from the
            running median of their own track start the EM with weight 0
            (:mod:`~motionprior.reconstruct.outliers`); 0 turns the screen off.
        stride: frames between the starts of consecutive snippets (< the snippet length blends).
            On held-out CMU, 5 is as accurate as 2 (within 1 mm, but variant e +2.7 mm) and
            2.8x faster; a window's 11 frames still overlap its neighbours' by 6.
        num_yaw_starts: starting yaws of the multi-start search (evenly spaced over 360 deg).
        em_iters: EM iterations (closed-form posterior, camera update, inlier weights).
        keep_hypotheses: camera hypotheses per snippet kept for the sequence-level choice.
            On held-out CMU, 5 gives the errors of 6 to 0.1 mm on clean, gappy and outlier 2D
            (variant e 0.4 mm better, its flips 1.9 -> 2.4 %) and is 1.2x faster; 4 raises e's
            flips to 4.4 %.
        screen_components: components kept per hypothesis after the first, all-component E-step.
        screen_rank: leading directions per component in that first E-step (the rest join its
            leftover variance); it only ranks components, so a few suffice.
        top_components: components given the exact final E-step, per hypothesis.
        exact_dim: leading directions of the prior's global covariance in which the final
            E-step uses each component's dense covariance.
        exact_iters: camera and weight updates after exact E-steps, before the final one.
        exact_screen_dim: when > 0, the final E-step first ranks the ``top_components`` of every
            window (of every window whose points are all observed, without
            ``exact_screen_missing``) by an exact E-step in this many leading directions (from
            the leading blocks of the same image terms), and solves only the best
            ``exact_components`` in full ``exact_dim``. 90
            with 2 components gives the eight held-out motions' a / b / d 42.1 / 47.7 / 44.9 mm
            against 42.0 / 47.5 / 44.8 with all 8 solved in full (flips 0.2 / 0.6 / 2.0 against
            0.3 / 0.7 / 2.4 %), about 1.1x faster on clean 2D; 60 directions with 3 components
            cost 0.9 mm on a, 45 with 2 up to 1.5 mm.
        exact_screen_missing: with ``exact_screen_dim``, rank the windows with missing points
            too; ``False`` solves all their components in full. Held-out CMU (20 % missing /
            all corruptions together, P-MPJPE and flips), ranked against solved in full: 8
            motions c 47.5 / 0.9 % against 47.3 / 1.1 %, e 50.1 / 1.7 % against 51.2 / 2.4 %;
            15 motions c 54.1 / 1.9 % against 54.0 / 2.3 %, e 54.7 / 1.3 % against 55.2 /
            1.8 %, and at other cameras (seed 1) c 56.4 / 2.3 % against 55.8 / 2.5 %, e 59.3 /
            2.7 % against 57.3 / 1.8 %; cross-rig c 56.1 / 0.8 % against 56.0 / 0.3 %, e
            67.6 / 0.2 % against 67.2 / 0.5 %. About 1.15x faster with 20 % missing points on
            the benchmark's walk, 1.3-1.7x on the evaluation's cases.
        exact_components: components per hypothesis given the full solve after that screen.
        exact_hypothesis_gap: nats; with ``exact_screen_dim``, a hypothesis whose best ranking
            score is more than this behind the best of its window keeps the ranking's solution
            instead of the full one, and is solved in full only if stitching keeps it (0: every
            hypothesis is solved in full). At 50 (about 60 % of the hypotheses kept back), on
            15 held-out CMU motions a-e 49.2 / 49.5 / 54.2 / 50.6 / 55.3 -> 48.7 / 49.5 / 54.2 /
            50.9 / 55.3 mm, on 8 cross-rig ones 63.1 / 69.2 / 67.2 / 65.1 / 77.1 -> 63.4 / 68.3 /
            67.2 / 63.2 / 77.1 mm; clean 2D about 1.15x faster.
        exact_prune_gap: nats; with ``exact_iters``, a hypothesis whose eq. (2) objective after
            the camera update (its snippet, at its new camera) is more than this behind the best of
            its window skips the final E-step: it keeps the camera update's solution, its score
            shifted by what the final step changed at that best, and is solved in full only if
            stitching keeps it (0: every hypothesis gets the final E-step). Eq. (2) itself, not
            the EM's score, which moves with the inlier weights the update changes. At 300,
            about a third of the hypotheses skip it: held-out CMU (8 and 15 motions) the same to
            0.1 mm and 0.1 % flips on every variant but 15-motion a (47.5 against 47.4 mm) and d
            (49.9 against 50.1); cross-rig a-d within 0.2 mm, e 68.0 against 67.5 mm (flips 1.6
            against 1.0 %); the benchmark walk about 1.15x faster. 200: the walk with missing
            points 0.8 mm worse; 500: about 1.08x.
        iter_screen_dim: when > 0, the ``exact_iters`` E-steps (they only update the camera and
            the inlier weights) rank the ``top_components`` in this many leading directions and
            solve only the best in full; the final E-step is not affected.
        iter_dim: when > 0 (and below ``exact_dim``), the ``exact_iters`` E-steps work in this many
            leading directions instead of ``exact_dim`` (their image terms and their one solve
            per hypothesis); the final E-step is not affected. 90 against 150 (0), P-MPJPE /
            flips: held-out CMU, 8 motions, a-e 41.5 / 47.2 / 47.1 / 44.6 / 49.6 mm against
            41.8 / 47.7 / 47.5 / 44.9 / 50.1, flips 0.7 / 0.6 / 0.9 / 2.4 / 1.7 % against 0.2 /
            0.6 / 0.9 / 1.9 / 1.7; 15 motions 47.4 / 49.0 / 53.7 / 50.1 / 53.9 against 48.7 /
            49.5 / 54.1 / 50.9 / 54.7 mm (d's flips 3.9 against 3.7 %); cross-rig 57.0 / 56.2 /
            55.9 / 54.1 / 67.5 against 57.1 / 56.4 / 56.1 / 53.5 / 67.6 mm, flips 0.7 / 0.3 /
            0.2 / 2.2 / 1.0 against 0.7 / 0.4 / 0.8 / 2.7 / 0.2 %. About 1.1x faster.
        refine_steps: autograd (Adam) steps on the full objective, batched over snippets.
        refine_lr: step size of that refinement.
        closed_form: use the closed-form E/M step; ``False`` is autograd-only MAP (ablation).
        align_depth: align each snippet's depth offset to its neighbours before blending.
        smooth_s: seconds: Gaussian smoothing of the stitched joints over time (0 = none). It
            trades a little accuracy for less jitter (held-out CMU, 0.033 s: acceleration error
            -15 %, P-MPJPE +0.5 mm).
        depth_smooth_s: seconds: Gaussian smoothing of the depth (camera z) alone (0 = none);
            the image fixes x and y, and a snippet's depth choice jitters between windows
            (held-out CMU, 0.1 s: frames with a flip 6.5 -> 4.7 % on 2 px noise + gaps +
            outliers, P-MPJPE +2 mm on clean 2D; cross-rig: acceleration error -15 %).
        restore_detail: add back the image residual of the lift, in a slow and a fast band,
            each with its Wiener gain from the input's measured noise level
            (:mod:`~motionprior.reconstruct.image_detail`): clean 2D keeps its fine motion,
            noisy 2D keeps the prior's smoothness.
        detail_band_s: seconds: std of the Gaussian that separates the two bands.
        fix_bone_lengths: hold every bone at its median length over the sequence
            (:mod:`~motionprior.reconstruct.bones`); the uncertain end of a bone gives way.
        flip_weight: weight of the overlap disagreement (per m^2) in the hypothesis choice.
        ground_contact: detect foot contacts and remove the slip along the line of sight.
        fix_sliding: with ``ground_contact``, also remove the sliding of planted feet in the
            ground plane by a smooth translation (it moves the body in the image by a little).
        contact_smooth: seconds: time scale of the smoothness of the depth-slip correction.
        slide_smooth: seconds: time scale of the smoothness of the sliding correction.
        contact_speed_smooth: seconds: Gaussian smoothing of the foot trajectories before the
            contact detector's speed test. A lift jitters more than motion capture; smoothing it
            finds more of the true contacts (held-out CMU, 2 px noise + gaps + outliers: recall
            0.60 -> 0.71 at precision 0.98 with 0.066) without marking moving feet. 0.1 against
            0.066 (2026-12-22), foot skating as a share of the lift's without ground contact:
            across rigs (daz held out) a-e 0.16 / 0.08 / 0.30 / 0.12 / 0.45x against 0.16 /
            0.07 / 0.34 / 0.14 / 0.51x, with the iclone rig held out 0.08 / 0.12 / 0.16 / 0.04 /
            0.27x against 0.09 / 0.08 / 0.19 / 0.03 / 0.35x, held-out CMU 0.04 / 0.03 / 0.06 /
            0.03 / 0.07x against 0.01 / 0.01 / 0.03 / 0.01 / 0.05x; P-MPJPE within 0.1 mm.
        contact_hysteresis: the contact detector's looser thresholds are this factor times its
            strict ones (0.2 m/s, 3 cm); a contact run holding one strict frame extends through
            the looser ones. A lift's planted feet jitter more than mocap's: across rigs with
            noise, gaps and outliers, 2 instead of mocap's 1.5 finds 72 % of the true contact
            frames instead of 57 % (precision 0.96 and 0.98) and skating falls from 0.56x to
            0.44x of the lift without contact.
        lock_feet: with ``ground_contact``, pin each planted foot to its contact run's mean
            ground-plane position, re-solving the knee (:mod:`~motionprior.reconstruct.footlock`):
            it removes the feet's own jitter, which a rigid correction cannot.
        lock_blend: frames over which the foot locking fades in and out around a contact.
        adapt_proportions: match the 2D source's bone proportions to the prior's before the lift
            and give them back to the 3D after it (:mod:`~motionprior.reconstruct.proportions`),
            for detectors, trackers and rigs that place joints differently from the mocap.
        proportion_quantile: quantile of a bone's 2D length over the sequence taken as its full
            length.
        proportion_tolerance: relative mismatch of a bone's proportion left alone (only the
            excess is corrected).
        max_bone_factor: the proportion factors are clipped to ``[1 / max, max]``.
        pitch, roll: known camera tilt, radians.
        workers: threads that solve the windows' snippets in parallel, in contiguous parts (the
            same result as one thread, to float rounding); 0: ``torch.get_num_threads()`` on the
            CPU (one thread elsewhere). On the 2-core benchmark machine, 2 threads make a whole
            lift 1.1-1.2x faster.
    """

    sigma: float = 2.0
    outlier_rate: float = 0.05
    outlier_sigma: float = 1.0
    robust: bool = True
    outlier_screen: float = 0.1
    stride: int = 5
    num_yaw_starts: int = 8
    em_iters: int = 3
    keep_hypotheses: int = 5
    screen_components: int = 8
    screen_rank: int = 12
    top_components: int = 8
    exact_dim: int = 150
    exact_iters: int = 1
    exact_screen_dim: int = 90
    exact_screen_missing: bool = True
    exact_components: int = 2
    exact_hypothesis_gap: float = 50.0
    exact_prune_gap: float = 300.0
    iter_screen_dim: int = 30
    iter_dim: int = 90
    refine_steps: int = 0
    refine_lr: float = 0.01
    closed_form: bool = True
    align_depth: bool = True
    fix_bone_lengths: bool = True
    smooth_s: float = 0.0
    depth_smooth_s: float = 0.1
    restore_detail: bool = True
    detail_band_s: float = 0.133
    flip_weight: float = 100.0
    ground_contact: bool = True
    fix_sliding: bool = True
    contact_smooth: float = 0.05
    slide_smooth: float = 0.05
    contact_speed_smooth: float = 0.1
    contact_hysteresis: float = 2.0
    lock_feet: bool = True
    lock_blend: int = 3
    adapt_proportions: bool = True
    proportion_quantile: float = 0.95
    proportion_tolerance: float = 0.03
    max_bone_factor: float = 1.6
    pitch: float = 0.0
    roll: float = 0.0
    workers: int = 0

    @classmethod
    def fast(cls, **overrides) -> "ReconstructConfig":
        """The default settings with fewer hypotheses and components (:data:`FAST`).

        About twice as fast as the default, for a few mm more error (held-out CMU, see the
        README's evaluation table); ``overrides`` are further fields.

        Example:
            >>> ReconstructConfig.fast(sigma=3.0).top_components
            3
        """
        return cls(**{**FAST, **overrides})

    def __post_init__(self) -> None:
        checks = [
            (self.sigma > 0, f"sigma must be > 0 pixels; got {self.sigma!r}"),
            (0.0 <= self.outlier_rate < 1.0, f"outlier_rate must be in [0, 1); got {self.outlier_rate!r}"),
            (self.outlier_sigma > 0, f"outlier_sigma must be > 0; got {self.outlier_sigma!r}"),
            (self.outlier_screen >= 0, f"outlier_screen must be >= 0 body sizes (0 = off); got {self.outlier_screen!r}"),
            (isinstance(self.stride, int) and self.stride >= 1, f"stride must be an int >= 1; got {self.stride!r}"),
            (self.num_yaw_starts >= 1, f"num_yaw_starts must be >= 1; got {self.num_yaw_starts!r}"),
            (self.em_iters >= 1, f"em_iters must be >= 1; got {self.em_iters!r}"),
            (self.keep_hypotheses >= 1, f"keep_hypotheses must be >= 1; got {self.keep_hypotheses!r}"),
            (self.screen_components >= 1, f"screen_components must be >= 1; got {self.screen_components!r}"),
            (self.screen_rank >= 1, f"screen_rank must be >= 1; got {self.screen_rank!r}"),
            (self.top_components >= 1, f"top_components must be >= 1; got {self.top_components!r}"),
            (self.exact_iters >= 0, f"exact_iters must be >= 0; got {self.exact_iters!r}"),
            (self.exact_dim >= 1, f"exact_dim must be >= 1; got {self.exact_dim!r}"),
            (self.exact_screen_dim >= 0, f"exact_screen_dim must be >= 0 (0 = off); got {self.exact_screen_dim!r}"),
            (self.exact_prune_gap >= 0, f"exact_prune_gap must be >= 0 (0 = off); got {self.exact_prune_gap!r}"),
            (self.exact_hypothesis_gap >= 0, f"exact_hypothesis_gap must be >= 0 (0 = off); got {self.exact_hypothesis_gap!r}"),
            (self.exact_components >= 1, f"exact_components must be >= 1; got {self.exact_components!r}"),
            (self.iter_dim >= 0, f"iter_dim must be >= 0 (0 = exact_dim); got {self.iter_dim!r}"),
            (self.iter_screen_dim >= 0, f"iter_screen_dim must be >= 0 (0 = off); got {self.iter_screen_dim!r}"),
            (self.contact_smooth > 0 and self.slide_smooth >= 0,
             f"contact_smooth must be > 0 and slide_smooth >= 0 seconds; got {self.contact_smooth!r}, "
             f"{self.slide_smooth!r}"),
            (self.detail_band_s > 0, f"detail_band_s must be > 0 seconds; got {self.detail_band_s!r}"),
            (self.depth_smooth_s >= 0, f"depth_smooth_s must be >= 0 seconds (0 = off); got {self.depth_smooth_s!r}"),
            (self.smooth_s >= 0, f"smooth_s must be >= 0 seconds (0 = off); got {self.smooth_s!r}"),
            (self.contact_speed_smooth >= 0, f"contact_speed_smooth must be >= 0 seconds; got {self.contact_speed_smooth!r}"),
            (self.contact_hysteresis >= 1, f"contact_hysteresis must be >= 1; got {self.contact_hysteresis!r}"),
            (isinstance(self.lock_blend, int) and not isinstance(self.lock_blend, bool) and self.lock_blend >= 0,
             f"lock_blend must be an int >= 0 frames; got {self.lock_blend!r}"),
            (0.5 <= self.proportion_quantile <= 1.0,
             f"proportion_quantile must be in [0.5, 1]; got {self.proportion_quantile!r}"),
            (self.proportion_tolerance >= 0, f"proportion_tolerance must be >= 0; got {self.proportion_tolerance!r}"),
            (self.max_bone_factor >= 1.0, f"max_bone_factor must be >= 1; got {self.max_bone_factor!r}"),
            (isinstance(self.workers, int) and not isinstance(self.workers, bool) and self.workers >= 0,
             f"workers must be an int >= 0 (0 = one per torch thread); got {self.workers!r}"),
            (self.refine_steps >= 0, f"refine_steps must be >= 0; got {self.refine_steps!r}"),
            (self.closed_form or self.refine_steps > 0,
             "closed_form=False (autograd-only MAP) needs refine_steps > 0"),
            (abs(self.pitch) < math.pi / 2 and abs(self.roll) < math.pi,
             f"pitch must be within +-90 deg and roll within +-180 deg; got {self.pitch!r}, {self.roll!r}"),
        ]
        for ok, message in checks:
            if not ok:
                raise MotionPriorError(message)
