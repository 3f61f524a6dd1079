"""The README's picture of the teleoperation GUI:

    xvfb-run -a -s "-screen 0 1024x768x24" python docs/teleop_screenshot.py

Runs baselines/teleop_leader.py's GUI (task overlay, following camera) with a scripted device for
a few seconds on a reach task, grabs the window from the (virtual) display and writes
docs/teleop_overlay.png.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from PIL import ImageGrab

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "teleop_overlay.png"), help="the picture (PNG)")
    out = Path(ap.parse_args(argv).out)
    with tempfile.TemporaryDirectory() as tmp:
        moves = Path(tmp) / "moves.json"
        moves.write_text(json.dumps([[20.0, [1.0, 0.1, 0, 0, 0, 0]]]))
        cmd = [sys.executable, str(ROOT / "baselines" / "teleop_leader.py"), "--task", "reach", "--seed", "4",
               "--script", str(moves), "--speed", "1", "--out", str(Path(tmp) / "run"), "--no-plots"]
        proc = subprocess.Popen(cmd, cwd=ROOT)
        shot = {}

        def grab():
            time.sleep(16.0)  # the window open, the slab on its way
            shot["image"] = ImageGrab.grab()

        t = threading.Thread(target=grab)
        t.start()
        t.join()
        proc.wait(timeout=120)
    image = shot["image"].convert("RGB")
    image.thumbnail((640, 480))
    image.quantize(colors=128).save(out, optimize=True)
    print(f"wrote {out} ({out.stat().st_size // 1024} KB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
