"""What the tests share: folders, small test maps and cameras, image
comparison, the command line in a child process."""

import contextlib
import resource
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from PIL import Image

from aerotrace import contract
from aerotrace.output import image, staged
from aerotrace.camera import Camera

TESTS = Path(__file__).parent
OUT = TESTS / "out"          # actual and diff images of failed golden comparisons
GOLDEN = TESTS / "golden"
FIXTURES = TESTS / "fixtures"   # small files of each input format, and the golden tests' demo map
SHARED_DATA = TESTS.parent.parent / "shared" / "data"
EDGE = 1e-4          # metres: paper-mode pixels this close to an edge may go either way

MIXED = {"format": contract.MAP_FORMAT, "background": "#303030", "sky": "#9cc3e6", "polylines": [
    {"points": [[0, 0], [10, 2], [20, 0], [30, 5]], "width": 0.5, "color": "#f2c200", "cap": "square"},
    {"points": [[-2, -2], [10, -2], [10, 10], [-2, 10]], "closed": True, "width": 0.3, "color": "#ffffff",
     "corner_angle": 0},
    {"points": [[4, 0], [6, 3.4641], [2, 3.4641]], "closed": True, "width": 0.2, "color": "#ff0000",
     "corner_angle": 180},
    {"points": [[0, 12], [8, 14], [16, 12]], "width": 0.6, "color": "#00ff0080", "cap": "butt"},
    {"points": [[22, 8], [24, 9]], "normals": [[0.5, 0.8660254037844386], [-0.5, 0.8660254037844386]],
     "width": 0.1, "color": "#ff00ff"},
]}

STYLED = {"format": contract.MAP_FORMAT, "background": "#2a2a2a", "polylines": [
    {"points": [[0, 0], [6, 1], [11, 4], [14, 9], [15, 15]], "width": 0.4, "dash": [1.5, 1.0], "dash_phase": 0.4,
     "cap": "butt", "color": "#ffffff"},
    {"points": [[-4, 2], [-2, 8], [3, 12], [9, 13]], "width": 0.25, "double": 0.3, "color": "#f2c200"},
    {"points": [[-3, -3], [8, -3], [14, 2]], "width": 0.5, "border": {"width": 0.2, "color": "#000000"},
     "color": "#f2c200", "cap": "square"},
    {"points": [[18, -2], [19, 6], [17, 14]], "width": 0.2, "double": 0.4, "dash": [2, 1, 0.5, 1],
     "border": {"width": 0.1, "color": "#101010"}, "color": "#ffffff"},
    {"points": [[-5, 5], [20, 5]], "width": 1.2, "color": "#4060ff", "order": -1},
]}

# Pavements under lines: a smoothed apron with a hole, a straight runway
# (nonzero), grass ground with its variation.
FILLED = {"format": contract.MAP_FORMAT, "background": "#5d7a3c", "ground": "grass", "areas": [
    {"rings": [[[-4, -4], [8, -5], [16, -2], [18, 8], [10, 14], [-2, 12]], [[2, 2], [6, 2], [6, 6], [2, 6]]],
     "surface": "concrete", "corner_angle": 70},
    {"rings": [[[-6, 3], [24, 3], [24, 7], [-6, 7]]], "surface": "asphalt", "fill_rule": "nonzero",
     "corner_angle": 0, "order": 1},
], "polylines": [
    {"points": [[-6, 5], [24, 5]], "width": 0.3, "dash": [2, 1.5], "color": "#ffffff"},
    {"points": [[0, -3], [6, 0], [12, -1]], "width": 0.15, "color": "#f2c200"},
]}
MAPS = {"mixed": MIXED, "styled": STYLED, "filled": FILLED}

CAMERAS = {
    "overhead": Camera(eye=(12, 5, 30), look_at=(12, 5, 0), up=(0, 1, 0)),
    "oblique": Camera(eye=(12, -15, 20), look_at=(12, 4, 0)),
    "low": Camera(eye=(5, -3, 1.5), look_at=(8, 6, 0), fov=60),
    "grazing": Camera(eye=(-5, 4, 0.7), look_at=(10, 5, 0), fov=75),
}


def difference(a, b):
    """Per-pixel largest channel difference of two uint8 images, in [0, 255]."""
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=-1)


def diff_picture(a, b, gain=8):
    """Grey copy of a with the differences to b in red, amplified by gain."""
    grey = a.astype(np.float32).mean(axis=-1, keepdims=True) * 0.4
    out = np.repeat(grey, 3, axis=-1)
    out[..., 0] = np.clip(out[..., 0] + difference(a, b) * gain, 0, 255)
    return out.astype(np.uint8)


LEVEL = 3              # 8-bit levels a pixel may differ by without counting
MAX_FRACTION = 0.001   # share of pixels allowed to differ by more
MAX_MEAN = 0.25        # mean absolute difference, 8-bit levels


def load_png(path):
    """A PNG file as an (h, w, 3) uint8 array."""
    with Image.open(path) as img:
        return np.asarray(img.convert("RGB"))


def check_golden(name, pixels, regen, golden=GOLDEN, out=OUT):
    """pixels against golden/NAME.png within the tolerances above; regen
    rewrites it; a failure leaves the actual image and a diff picture in out."""
    path = golden / f"{name}.png"
    if regen or not path.exists():
        golden.mkdir(exist_ok=True)
        image.save_png(path, pixels, replace=True)
        if not regen:
            pytest.fail(f"{path} did not exist and was written; check it and commit it")
        return
    want = load_png(path)
    assert want.shape == pixels.shape, f"{name}: size {pixels.shape} against golden {want.shape}"
    diff = difference(pixels, want)
    fraction = float((diff > LEVEL).mean())
    mean = float(diff.mean())
    if fraction > MAX_FRACTION or mean > MAX_MEAN:
        out.mkdir(exist_ok=True)
        image.save_png(out / f"{name}.actual.png", pixels, replace=True)
        image.save_png(out / f"{name}.diff.png", diff_picture(pixels, want), replace=True)
        pytest.fail(f"{name}: {fraction:.2%} of pixels differ by more than {LEVEL} levels, mean {mean:.3f}; "
                    f"see {out / name}.actual.png and .diff.png")


def run(*args, limit_bytes=None, timeout=300, **popen):
    """The command line in a child; limit_bytes caps the size of any file it
    writes (RLIMIT_FSIZE: a write past it fails as on a full disk)."""
    def limit():
        if limit_bytes is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    return subprocess.run([sys.executable, "-m", "aerotrace", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, preexec_fn=limit, **popen)


def one_line(res, *words, status=2):
    assert res.returncode == status, (res.returncode, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert all(w in lines[0] for w in words), lines[0]
    return lines[0]


def leftovers(folder):
    return [p.name for p in folder.iterdir() if p.name.startswith(staged.PREFIX)]


def staging(folder, suffix=".png"):
    """The staged parts of files with a suffix being written in a folder
    (not the output check's probe, which comes and goes before the work)."""
    return [name for name in leftovers(folder) if name.endswith(".part" + suffix)]


def started(*args):
    return subprocess.Popen([sys.executable, "-m", "aerotrace", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@contextlib.contextmanager
def serving(folder):
    """aerotrace's server of a site folder on a free port, in a thread: its URL."""
    from aerotrace.web import site
    httpd = site.server(folder, 0)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()


def http_status(url):
    try:
        with urllib.request.urlopen(url, timeout=60) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code
