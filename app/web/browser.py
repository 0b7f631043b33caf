"""A headless Chromium for the web viewer's tests and benchmark: the
system's browser (Debian's chromium) driven by Playwright, WebGL2 on
SwiftShader where there is no GPU.
"""

import os
import shutil
import threading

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
