"""Speed of the built-in synthetic data: the default motion set and a rendered video.

    python benchmarks/synth.py [--repeats 3]

Prints the best of ``--repeats`` wall-clock times for ``generate_dataset()`` (48 motions of 150
frames; budget 2 s) and for ``render_video`` of a 100-frame walk at 320x240 with noise, blur and
a lighting change, and the frames per second of the render.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from motionprior.synth import generate_dataset, generate_motion, render_video


def _best(fn, repeats: int):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    sec, ms = _best(generate_dataset, args.repeats)
    print(f"{'generate_dataset() (default)':<46}{len(ms):>4} motions x {ms[0].num_frames} frames  {sec:7.2f} s")
    walk = generate_motion("walk", rng=np.random.default_rng(0), num_frames=100)
    sec, v = _best(lambda: render_video(walk, theta=np.pi / 2, image_size=(240, 320), noise=3.0, blur=0.8,
                                        lighting=0.1), args.repeats)
    print(f"{'render_video, 320x240, noise + blur + light':<46}{v.frames.shape[0]:>4} frames            "
          f"{sec:7.2f} s  ({v.frames.shape[0] / sec:.0f} frames/s)")


if __name__ == "__main__":
    main()
