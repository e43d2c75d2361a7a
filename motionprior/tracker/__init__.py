"""2D tracking of the body in video: the "cardboard people" patch model (paper section 2)."""

from .body import BodyConstants, body_points, part_polygons
from .config import TrackerConfig
from .init import (
    TEMPLATE_POSE, InitPose, complete_pose, draw_init, init_from_array, init_from_keypoints,
    read_init, write_init,
)
from .result import Track
from .track import track

__all__ = [
    "BodyConstants", "TEMPLATE_POSE", "InitPose", "Track", "TrackerConfig", "body_points",
    "complete_pose", "draw_init", "init_from_array", "init_from_keypoints", "part_polygons",
    "read_init", "track", "write_init",
]
