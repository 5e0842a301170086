"""Pin the images of tests/test_pinned_images.py for this CPU, or measure how far this CPU is from the pins.

    python tools/pin_images.py --check            # the test's comparison, with every figure printed
    python tools/pin_images.py                    # add (or replace) this CPU's set in pinned_images.npz
    python tools/pin_images.py --pixels           # ... and make this CPU's pixels the pixel pin
    python tools/pin_images.py --force ...        # write although the images differ (a change meant)

A pin is written only where the current images pass the test's comparison with the pins already there
(this CPU's set where it has one, else the pixel pin within the test's OTHER_CPU tolerances): a pin is
taken only from a commit whose images are known to be right, and this is how the tool knows. `--force`
is for a change of the images that is meant (say so in the commit). Exit status 1 when the images differ
and nothing was written.

Calibration of the test's OTHER_CPU: numba compiling for another target through NUMBA_CPU_NAME on the
same machine, against the pixel pin of the AMD EPYC development VM (`znver3`):

    NUMBA_CPU_NAME=generic SHADELAB_CACHE_DIR=<a fresh folder> python tools/pin_images.py --check

(a fresh cache folder: the kernels compile again for that target). For `generic` (x86-64 without FMA, SSE2
vectors): coverage and depth identical in all 96 images, no pixel more than 1 level off.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests"))

import test_pinned_images as pins  # noqa: E402

from shadelab.paths import meshes_dir  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare only; print every case's figures")
    ap.add_argument("--pixels", action="store_true", help="also make this CPU's pixels the pixel pin")
    ap.add_argument("--force", action="store_true", help="write even where the images differ from the pins")
    a = ap.parse_args(argv)
    meshes = meshes_dir()
    if not meshes.is_dir():
        print(f"pin_images: shared meshes not found at {meshes} (set SHADELAB_MESHES)", file=sys.stderr)
        return 2
    cpu = pins._cpu()
    pinned, pixels = pins._load(), pins._load_pixels()
    now = pins.current(meshes)
    if a.check and pixels:
        worst: dict = {}
        for case in sorted(now):
            if case in pixels:
                d = pins.pixel_differences(now[case], pixels[case])
                print(f"{case:45s} " + " ".join(f"{k}={v:.5g}" for k, v in d.items()))
                for k, v in d.items():
                    worst[k] = max(worst.get(k, 0), v)
        print(f"worst over every case ({cpu} against the pixel pin of {pixels['cpu']}): "
              + " ".join(f"{k}={v:.5g}" for k, v in worst.items()))
    bad = pins.differences(now, pinned, pixels, cpu)
    how = "this CPU's set" if cpu in pinned else (f"the pixel pin of {pixels['cpu']}" if pixels else
                                                   f"the block means of {', '.join(pinned) or 'no CPU'}")
    print(f"{cpu}: {len(bad)} differences against {how}" + "".join(f"\n  {b}" for b in bad))
    if a.check:
        return 1 if bad else 0
    if bad and not a.force and (pinned or pixels):
        print("pin_images: nothing written (the images differ from the pins; --force if the change is meant)",
              file=sys.stderr)
        return 1
    pinned[cpu] = now
    pins._save(pinned)
    print(f"wrote {cpu}'s set into {pins.DATA}")
    if a.pixels or not pixels:
        pins._save_pixels(cpu, now)
        print(f"wrote {cpu}'s pixels into {pins.PIXELS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
