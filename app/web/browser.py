"""A headless Chromium for the web viewer's tests and benchmark: the
system's browser (Debian's chromium) driven by Playwright, WebGL2 on
SwiftShader where there is no GPU, and the page's canvas read back.
"""

import base64
import os
import shutil
import threading

import numpy as np

from aerotrace.web import site

# WebGL through SwiftShader (ANGLE's Vulkan software device), and none of the
# browser's own network traffic (updates, sync, field trials): the page and
# its data come from 127.0.0.1 only.
FLAGS = ("--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--disable-quic",
         "--no-first-run", "--disable-default-apps", "--metrics-recording-only")
READY = "window.aerotrace && (window.aerotrace.error || window.aerotrace.ready)"
AT_REST = "window.aerotrace.error || (window.aerotrace.rest && window.aerotrace.traced > 0)"


def executable():
    """The system Chromium (AEROTRACE_CHROMIUM overrides), or None."""
    return os.environ.get("AEROTRACE_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def missing():
    """Why the browser cannot run here, or None."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install playwright)"
    if executable() is None:
        return "no chromium on PATH (apt-get install chromium)"
    return None


def launch(playwright):
    return playwright.chromium.launch(executable_path=executable(), headless=True, args=list(FLAGS))


class Served:
    """An exported site served on 127.0.0.1 by a background thread."""

    def __init__(self, folder):
        self.httpd = site.server(folder, 0)
        self.url = "http://127.0.0.1:%d/" % self.httpd.server_address[1]
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def query(camera=None, **options):
    """The page's URL query for a camera and options (mode=, osd=, ...)."""
    parts = []
    if camera is not None:
        for key in ("eye", "look_at", "up"):
            parts.append(f"{key}=" + ",".join(repr(float(v)) for v in getattr(camera, key)))
        parts.append(f"fov={float(camera.fov)!r}")
    parts += [f"{k}={v}" for k, v in options.items()]
    return "?" + "&".join(parts)


def open_view(page, url, timeout_ms=180_000):
    """Load the page and wait for its picture at rest; the page's error
    message (or None)."""
    page.goto(url)
    page.wait_for_function(READY, timeout=timeout_ms)
    page.wait_for_function(AT_REST, timeout=timeout_ms)
    return page.evaluate("window.aerotrace.error")


def canvas_pixels(page):
    """The canvas as presented: (h, w, 3) uint8, top row first."""
    got = page.evaluate("window.aerotrace.pixels()")
    rgba = np.frombuffer(base64.b64decode(got["rgba"]), np.uint8).reshape(got["height"], got["width"], 4)
    return np.ascontiguousarray(rgba[::-1, :, :3])
