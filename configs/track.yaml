# python train/track.py [video=PATH init=INIT.json] [prior_checkpoint=PRIOR.pt] [detections=DET.json] [tracker=default|single_frame]
# Without a video it renders a held-out synthetic walk and starts from its true first-frame points.
defaults:
  - tracker: default
  - logger: tensorboard
  - _self_

video: null                 # a video file or a folder of frames; null: a synthetic render
init: null                  # an init JSON ({"frame": 0, "points": {...}}); null only with video=null
prior_checkpoint: null      # a SnippetPrior checkpoint: turns on the 3D feedback
detections: null            # 2D detections for the tracker to favour (MediaPipe JSON or detections.json)
synthetic:
  kind: walk
  frames: 60
  yaw_deg: 60
  image_size: [240, 320]
  body_height_px: 180
  seed: 3
out: ${hydra:runtime.output_dir}
progress: true

hydra:
  run:
    dir: outputs/track/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
