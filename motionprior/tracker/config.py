"""Options of :func:`motionprior.track` (the Hydra group ``tracker/`` mirrors them)."""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..errors import MotionPriorError


@dataclass(frozen=True)
class TrackerConfig:
    """Attributes:
        template_size: ``(h, w)`` template pixels of every part (``w`` along the part).
        levels: image pyramid levels, fitted coarse to fine (at most: see ``min_body_px``).
        min_body_px: a level is used only where the body, as initialised, is at least this many
            pixels tall in it; coarser ones blur a small person's limbs together.
        iterations: LBFGS iterations per level.
        template_frames: frames averaged into every part's template (1: Ju et al.'s single
            previous frame).
        anchor_weight: weight of the first frame's appearance in every template, relative to
            one recent frame (0: none): keeps slow drift from rewriting the templates.
        noise: image noise level of the robust (Geman-McClure) residual, in [0, 1] grey levels.
        support_maps: weight every part's pixels by their visibility under the depth order.
        edge: softness of the part outlines in the support maps, pixels.
        motion_sigma: pixels: spread of the constant-velocity prediction of the points.
        motion_weight: weight of that prediction in the objective (0: none).
        feedback_weight: weight of the 3D prediction (the snippet prior conditioned on the
            recent frames) in the objective; only with a prior (0: none).
        feedback_sigma: pixels added in quadrature to the 3D prediction's own std.
        feedback_robust: the 3D prediction's penalty turns from quadratic to logarithmic
            beyond about this many sigmas (0: quadratic everywhere).
        feedback_every: frames between 3D forecasts; each predicts that many frames ahead.
        feedback_history: recent frames the 3D prediction is conditioned on, at the prior's frame
            rate (a video at another rate gives it as many frames as cover the same time).
        length_slack: a segment may grow to this times its initial length.
        confidence_residual: mean robust residual (per pixel and channel) at which a part's
            confidence falls to ``1/e``.
        shape_weight: weight keeping the shoulder and hip offsets near their initial values,
            per pixel squared.
        detection_weight: weight of a detector's points in the objective, when ``track`` is
            given ``detections`` (0: ignore them; :mod:`~motionprior.tracker.detections`).
        detection_sigma: spread of a detected point at confidence 1, as a share of the initial
            body height (it grows as ``1 / sqrt(confidence)``).
        detection_robust: the detections' penalty turns logarithmic beyond about this many
            sigmas (0: quadratic everywhere), so a wrong detection drags little.
        detection_min_confidence: detected points below this confidence are not used.
        detection_restart: where at least two confident detections are farther than this share
            of the body height from the fit, the frame is fitted again from the detected pose
            and the fit with the lower objective is kept (0: never).
        detection_undo_swaps: relabel the frames where the detector swapped left and right
            arms or legs (:mod:`~motionprior.reconstruct.swaps`) before they guide the fit.
        limb_search_steps: before each frame's fit, each arm (and with ``limb_search_legs``
            each leg) is tried at angle offsets of ``-steps .. steps`` times ``limb_search_deg``
            for its upper and its lower segment (:mod:`~motionprior.tracker.search`; 0: none).
        limb_search_deg: degrees between the searched angle offsets.
        limb_search_legs: search the legs too, not only the arms (on JHMDB the legs' coarse
            scores beat their start by a little at wrong angles, and both ankles were lost).
        limb_search_visibility: limbs whose upper or lower segment was less visible than this
            in the previous frame are not searched (their templates say little).
        limb_search_margin: a searched pose replaces the start only where its score is lower by
            this share of the start's image term.
        flow_weight: weight of the dense optical flow's prediction of the arms' points
            (:mod:`~motionprior.tracker.flow`; 0: none).
        flow_sigma: pixels: spread of that prediction.
        flow_robust: its penalty turns logarithmic beyond about this many sigmas (0: quadratic).
        flow_max_error: pixels whose forward-backward flow error exceeds this share of the body
            height are left out of the parts' motion fit.
        flow_legs: the flow predicts the legs' points too, not only the arms' (on a real walk
            the crossing legs' flow is each other's).
    """

    template_size: tuple[int, int] = (10, 20)
    levels: int = 3
    min_body_px: float = 60.0
    iterations: int = 12
    template_frames: int = 6
    anchor_weight: float = 1.0
    noise: float = 0.3
    support_maps: bool = True
    edge: float = 1.5
    motion_sigma: float = 12.0
    motion_weight: float = 1.0
    feedback_weight: float = 3.0
    feedback_sigma: float = 2.0
    feedback_robust: float = 3.0
    feedback_every: int = 1
    feedback_history: int = 10
    length_slack: float = 1.15
    confidence_residual: float = 0.1
    shape_weight: float = 0.02
    detection_weight: float = 10.0
    detection_sigma: float = 0.02
    detection_robust: float = 3.0
    detection_min_confidence: float = 0.5
    detection_restart: float = 0.1
    detection_undo_swaps: bool = True
    limb_search_steps: int = 2
    limb_search_deg: float = 25.0
    limb_search_legs: bool = False
    limb_search_visibility: float = 0.5
    limb_search_margin: float = 0.05
    flow_weight: float = 0.0
    flow_sigma: float = 8.0
    flow_robust: float = 3.0
    flow_max_error: float = 0.005
    flow_legs: bool = False

    def __post_init__(self) -> None:
        ts = tuple(self.template_size)
        object.__setattr__(self, "template_size", ts)
        checks = [
            (len(ts) == 2 and all(int(v) == v and v >= 2 for v in ts), "template_size must be two integers >= 2"),
            (self.levels >= 1, "levels must be >= 1"),
            (self.min_body_px >= 0, "min_body_px must be >= 0"),
            (self.iterations >= 1, "iterations must be >= 1"),
            (self.template_frames >= 1, "template_frames must be >= 1"),
            (self.anchor_weight >= 0, "anchor_weight must be >= 0"),
            (self.noise > 0, "noise must be > 0"),
            (self.edge > 0, "edge must be > 0"),
            (self.motion_sigma > 0 and self.feedback_sigma > 0, "motion_sigma and feedback_sigma must be > 0"),
            (self.motion_weight >= 0 and self.feedback_weight >= 0, "motion_weight and feedback_weight must be >= 0"),
            (self.feedback_every >= 1, "feedback_every must be >= 1"),
            (self.feedback_robust >= 0, "feedback_robust must be >= 0"),
            (self.feedback_history >= 2, "feedback_history must be >= 2"),
            (self.length_slack >= 1, "length_slack must be >= 1"),
            (self.confidence_residual > 0, "confidence_residual must be > 0"),
            (self.shape_weight >= 0, "shape_weight must be >= 0"),
            (self.detection_weight >= 0 and self.detection_sigma > 0 and self.detection_robust >= 0,
             "detection_weight and detection_robust must be >= 0 and detection_sigma > 0"),
            (0 <= self.detection_min_confidence <= 1, "detection_min_confidence must be in [0, 1]"),
            (self.detection_restart >= 0, "detection_restart must be >= 0"),
            (self.limb_search_steps >= 0 and self.limb_search_deg > 0, "limb_search_steps must be >= 0 and limb_search_deg > 0"),
            (0 <= self.limb_search_visibility <= 1, "limb_search_visibility must be in [0, 1]"),
            (self.limb_search_margin >= 0, "limb_search_margin must be >= 0"),
            (self.flow_weight >= 0 and self.flow_sigma > 0 and self.flow_robust >= 0 and self.flow_max_error > 0,
             "flow_weight and flow_robust must be >= 0, flow_sigma and flow_max_error > 0"),
        ]
        for ok, message in checks:
            if not ok:
                raise MotionPriorError(f"TrackerConfig: {message}; got {self}")

    @classmethod
    def from_options(cls, config: "TrackerConfig | None" = None, **options) -> "TrackerConfig":
        """``config`` (or the defaults) with keyword ``options`` overriding its fields."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - names)
        if unknown:
            raise MotionPriorError(f"unknown tracker options {unknown}; valid: {sorted(names)}")
        base = config or cls()
        return cls(**{**{n: getattr(base, n) for n in names}, **options})
