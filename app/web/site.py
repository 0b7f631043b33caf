"""The web viewer: a static site that flies over one scene in a browser
(WebGL2), from the same shaders and packed textures as the desktop.

``export_site`` writes the page (index.html and its modules, app/web/page), the
trace variants' shaders assembled from shaders/ (an entry file, its includes,
the scene's and the variant's #defines: the desktop's, compiled as they are)
with a GLSL ES 3.00 preamble in place of the first line, the page's
contract.js (the facts it shares with the desktop, from aerotrace.contract),
the packed textures as little-endian binary files, the far-field pyramid as
one lossless PNG per level, and manifest.json that says how they fit
together (docs/web.md).
``serve`` serves such a folder on 127.0.0.1: a browser does not let a
``file://`` page fetch its data.
"""

import concurrent.futures
import functools
import http
import http.server
import json
import os
import shutil
import sys
import threading
import time
from importlib import resources
from pathlib import Path

import numpy as np

from aerotrace import camera as camera_mod
from aerotrace import checks, contract, daylight, gpu
from aerotrace.gpu import footprint
from aerotrace.output import image, staged, terminal
from aerotrace.errors import UserError
from aerotrace.gpu import farfield, night, packing, programs
from aerotrace.scene import lights as light_model
from aerotrace.contract import BASE_PASS, COVER_PASS, FAR_FIELD_SAMPLERS, SINGLE_PASS, TEXTURES
from aerotrace.flight import controls as flight, display, flightpath, resolution, viewpoints

# The page: index.html and its ES modules (app/web/page), copied to the site's
# top beside the one written at export (contract.js).
PAGE = resources.files("aerotrace.web").joinpath("page")
CONTRACT_JS = "contract.js"
PAGE_FILES = tuple(sorted(f.name for f in PAGE.iterdir() if f.name.endswith((".html", ".js"))))
# The preamble of every exported shader: GLSL ES 3.00 has no default
# precision for float in fragment shaders, nor for integer samplers.
ES_PREAMBLE = "\n".join([
    "#version 300 es",
    "precision highp float;",
    "precision highp int;",
    "precision highp sampler2D;",
    "precision highp usampler2D;",
])
# The browser's texture limit is only known in the page; the far field is
# exported for textures up to this side (WebGL2 guarantees 2048, common
# hardware and SwiftShader give 8192 or more).
FAR_FIELD_SIDE = farfield.MAX_SIDE_TEXELS
MAX_TEXTURE = 1 << 16    # the largest texture side a URL may ask the page to keep to (max_texture=)
PNG_EFFORT = 1           # zlib's, for the pyramid's PNG files (mostly nothing: more effort saves little)


def es_source(name, defines=None):
    """A shader as the desktop assembles it, for GLSL ES 3.00."""
    return ES_PREAMBLE + "\n" + gpu.shader_source(name, defines).split("\n", 1)[1]


# What a frame's one pass can show (the default, the grid view) and the base pass.
FIRST_PASSES = {"single": (SINGLE_PASS, {}), "grid": (SINGLE_PASS, {"show_grid": True}), "base": (BASE_PASS, {})}


def variant_file(mode, role, far=False):
    """The site's shader of one trace variant: the pass of a role in a mode."""
    return f"{mode}-{role}{'-far' if far else ''}.frag"


def later_passes(corrected=False):
    """The passes after the base pass as the page draws them, every one (the
    renderer draws those a frame's blocks hold): (role, depth, the pass, the
    variant_defines that select it); corrected, also each one's variant for
    pixels corrected along the footprint's long side (the far field's)."""
    def role(frame_pass, selection):
        return ("cover" if frame_pass == COVER_PASS else "trace" + "-styled" * selection["styled"]
                + "-curved" * selection["curved"]) + "-corrected" * selection["corrected"]
    return [(role(frame_pass, selection), depth, frame_pass, selection)
            for fix in ((False, True) if corrected else (False,))
            for frame_pass, selection, depth in contract.later_passes(fix)]


def _roles(far_field):
    """Every variant the page may draw, chosen as Tracer.render does:
    (mode, far, role, the pass, its selection #defines, its depth or None):
    per mode, the first passes (FIRST_PASSES) without the far field and, in
    smooth mode where there is one, with it; then the later passes."""
    for mode in contract.MODES:
        for far in (False, True) if far_field and mode == contract.SMOOTH else (False,):
            for role, (frame_pass, selection) in FIRST_PASSES.items():
                yield mode, far, role, frame_pass, programs.variant_defines(mode, far_field=far, **selection), None
        for role, depth, frame_pass, selection in later_passes(far_field and mode == contract.SMOOTH):
            yield mode, False, role, frame_pass, programs.variant_defines(mode, **selection), depth


def frames(far_field):
    """Which variant (its file) the page draws for what: per mode, the first
    passes without the far field ("plain") and with it ("far"); the later
    passes and their depths ("later")."""
    out = {mode: {"later": []} for mode in contract.MODES}
    for mode, far, role, _, _, depth in _roles(far_field):
        if depth is None:
            out[mode].setdefault("far" if far else "plain", {})[role] = variant_file(mode, role, far)
        else:
            out[mode]["later"].append([variant_file(mode, role), depth])
    return out


def variants(far_field):
    """Every variant by its file: (the pass, its #defines, whether it reads the far field)."""
    return {variant_file(mode, role, far): (frame_pass, defines, far)
            for mode, far, role, frame_pass, defines, _ in _roles(far_field)}


# The lights' two variants (gpu/night.py: narrow and wide windows), vertex and fragment shader each.
LIGHT_SHADERS = [[f"lights-{wide}.vert", f"lights-{wide}.frag"] for wide in (0, 1)]
LIGHTS_FILE = "lights.bin"
# Every shader a site may hold: the variants (not the bake: the page reads the
# pyramid the export baked), the lights' and the page's vertex and present shaders.
SHADERS = (*variants(far_field=True), *(name for pair in LIGHT_SHADERS for name in pair), contract.FULLSCREEN_VERT,
           contract.PRESENT_FRAG)


def _write_far_field(renderer, folder):
    """The pyramid's levels as RGBA PNG files (colour premultiplied by
    coverage through the sRGB curve, coverage linear; rows bottom-up, as the
    GL texture's): the coarse pyramid's, and the fine levels below it over
    the whole map (the page's fine window spans the map); or None where the
    grid is too large for the pyramid."""
    got = renderer.far_field_levels(FAR_FIELD_SIDE)
    if got is None:
        return None
    layout, coarse, fine = got
    files = {tier: [f"far-{tier}-{k}.png" for k in range(len(levels))]
             for tier, levels in (("coarse", coarse), ("fine", fine))}
    # The files deflated side by side: zlib lets the other threads run.
    with concurrent.futures.ThreadPoolExecutor(max(1, min(4, os.cpu_count() or 1))) as pool:
        done = [pool.submit(image.save_png, folder / name, rgba, PNG_EFFORT)
                for tier, levels in (("fine", fine), ("coarse", coarse)) for name, rgba in zip(files[tier], levels)]
        for job in done:
            job.result()
    uniforms = {k: v for k, v in programs.far_field_uniforms(layout).items() if k not in FAR_FIELD_SAMPLERS}
    uniforms["far_window"] = [float(v) * layout.texel for v in layout.size]
    return {**files, "size": list(layout.size), "coarse_level": layout.coarse, "uniforms": uniforms}


def _textures(packed, folder):
    """The packed arrays as little-endian binary files, flat in item order:
    the page wraps their rows to its own texture limit (packing.wrap_rows)."""
    out = {}
    for name in TEXTURES:
        array = getattr(packed, name)
        components = 1 if array.ndim == 2 else array.shape[2]
        dtype = {np.dtype(np.uint32): "u32", np.dtype(np.float32): "f32"}[array.dtype]
        items = array.shape[0] * array.shape[1]
        (folder / f"{name}.bin").write_bytes(np.ascontiguousarray(array).astype(array.dtype.newbyteorder("<")).tobytes())
        out[name] = {"file": f"{name}.bin", "type": dtype, "components": components, "items": items,
                     "width": int(array.shape[1])}
    return out


def manifest(sc, renderer, textures, far, made):
    """What the page needs besides the files: the scene's uniforms, the
    variants, the views, and the viewer's keys and constants: the desktop's
    own tables and constants, passed rather than copied (what the page needs
    before it reads the manifest is in its contract.js).  made: the
    variants the export wrote (``variants``)."""
    packed = renderer.packed
    uniforms = {k: v for k, v in programs.scene_uniforms(packed, sc.table).items()
                if not k.startswith("shift_") and k not in TEXTURES}
    views = viewpoints.viewpoints(sc)
    return {
        "format": contract.WEB_FORMAT, "name": sc.map.name, "segments": len(sc.table), "grid": list(sc.grid.shape),
        "origin": [float(v) for v in packed.origin], "textures": textures, "uniforms": uniforms,
        "far_field": far, "frames": frames(far is not None),
        "variants": {name: {"pass": frame_pass, "far": reads} for name, (frame_pass, _, reads) in made.items()},
        "camera": sc.default_camera().as_dict(), "views": {str(k): v.as_dict() for k, v in views.items()},
        "patterns": {"decimal": checks.DECIMAL, "whole": checks.WHOLE},
        "limits": {"coordinate": checks.MAX_COORDINATE, "fov": [camera_mod.MIN_FOV, camera_mod.MAX_FOV], "default_fov": camera_mod.DEFAULT_FOV,
                   "min_distance": camera_mod.MIN_DISTANCE,
                   "pitch": flight.MAX_PITCH, "heading": flightpath.MAX_HEADING, "time": flightpath.MAX_TIME,
                   "max_texture": [1, MAX_TEXTURE]},
        "keys": {"move": [list(row[:3]) for row in flight.MOVE_KEYS],
                 "actions": [[key, list(action)] for key, action, _ in flight.ACTION_KEYS if action],
                 "fast": list(flight.FAST_KEYS), "help": flight.help_lines()},
        "flight": {"mouse_degrees": flight.MOUSE_DEGREES, "fast": flight.FAST, "scroll_step": flight.SCROLL_STEP,
                   "min_height": flight.MIN_HEIGHT, "max_height": flight.MAX_HEIGHT, "max_pitch": flight.MAX_PITCH},
        "resolution": {"target_fps": resolution.TARGET_FPS, "min_scale": resolution.WEB_MIN_SCALE,
                       "step": resolution.STEP, "headroom": resolution.HEADROOM, "smoothing": resolution.SMOOTHING},
        "heat_max": display.HEAT_MAX, "osd": display.OSD,
        "conditions": {c.name: {"ambient": c.ambient, "sky": None if c.sky is None else list(c.sky), "white": c.white,
                                "lit": c.lit} for c in daylight.NAMES.values()},
        "visibility": [1.0, daylight.MAX_VISIBILITY], "koschmieder": daylight.KOSCHMIEDER,
    }


def _write_lights(sc, renderer, folder):
    """The scene's lights for the page (None where it has none): their
    attributes as the desktop packs them (gpu/night.py attributes, float32
    little-endian, one vertex a light) and the two variants' shaders."""
    if not len(sc.lights):
        return None
    data = night.attributes(sc.lights, renderer.packed.origin)
    (folder / LIGHTS_FILE).write_bytes(data.astype("<f4").tobytes())
    for wide, (vert, frag) in enumerate(LIGHT_SHADERS):
        (folder / "shaders" / vert).write_text(es_source(contract.LIGHTS_VERT, night.vertex_defines(wide)),
                                               encoding="utf-8")
        (folder / "shaders" / frag).write_text(es_source(contract.LIGHTS_FRAG, {"WIDE": wide}), encoding="utf-8")
    names, sizes = night.LAYOUT[1:], [int(part[0]) for part in night.LAYOUT[0].split()]
    return {"file": LIGHTS_FILE, "count": len(sc.lights), "attributes": [[n, k] for n, k in zip(names, sizes)],
            "programs": LIGHT_SHADERS, "exposure": light_model.EXPOSURE,
            "max_radius": light_model.radius(light_model.MAX_SIGMA)}


def _earlier_export(folder):
    """Whether a folder holds an export and nothing else: its manifest says
    so, every file in it is one an export writes, and so is every file in
    its shaders/ folder (the only folder an export makes: anything more,
    at any depth, is the user's)."""
    try:
        doc = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(doc, dict) or doc.get("format") != contract.WEB_FORMAT:
        return False
    textures = doc.get("textures") if isinstance(doc.get("textures"), dict) else {}
    far = doc.get("far_field") if isinstance(doc.get("far_field"), dict) else {}
    names = {"manifest.json", CONTRACT_JS, LIGHTS_FILE, *PAGE_FILES,
             *(t.get("file") for t in textures.values() if isinstance(t, dict)),
             *(name for files in far.values() if isinstance(files, list) for name in files if isinstance(name, str))}
    shaders = folder / "shaders"
    if not shaders.is_dir() or shaders.is_symlink():
        return False
    return (_only_files((p for p in folder.iterdir() if p.name != "shaders"), names)
            and _only_files(shaders.iterdir(), set(SHADERS)))


def _only_files(entries, names):
    """Whether every entry is a file or a link (a folder never) of one of these names."""
    return all(p.name in names and (p.is_symlink() or not p.is_dir()) for p in entries)


def check_folder(out, force):
    """The export's folder: new, empty, or (with force) an earlier export or
    a link (the link is replaced, never what it points to)."""
    out = Path(out)
    if out.is_symlink():
        if not force:
            raise UserError(f"{out} is a link; pass --force to replace the link with the site")
    elif out.exists() and not out.is_dir():
        raise UserError(f"{out} exists and is not a folder")
    elif out.is_dir() and any(out.iterdir()):
        if not force:
            raise UserError(f"{out} is not empty; pass --force to overwrite the site in it")
        if not _earlier_export(out):
            raise UserError(f"{out} holds files that are not an exported site; --force replaces only an "
                            f"earlier export (choose another folder)")
    if not out.parent.is_dir():
        raise UserError(f"{out.parent}: no such folder")
    return out


def export_site(sc, ctx, out):
    """Write the site for scene sc to the folder out (check_folder first):
    built beside it and swapped in whole (staged.StagedFolder).  ctx: a GL
    context, for the far field's bake.  Returns the manifest."""
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    try:
        with staged.StagedFolder(out) as folder:
            doc = _write_site(sc, renderer, folder.part)
    finally:
        renderer.release()
    return doc


def _write_site(sc, renderer, folder):
    (folder / "shaders").mkdir()
    for name in PAGE_FILES:
        shutil.copyfile(PAGE.joinpath(name), folder / name)
    (folder / CONTRACT_JS).write_text(contract.page_module(), encoding="utf-8")
    far = _write_far_field(renderer, folder)
    scene_defines = {**packing.shader_defines(), **footprint.shader_defines(),
                     **programs.scene_defines(sc.table, renderer.packed)}
    made = variants(far is not None)
    for name, (frame_pass, selection, _) in made.items():
        (folder / "shaders" / name).write_text(es_source(frame_pass, {**scene_defines, **selection}), encoding="utf-8")
    for name in (contract.FULLSCREEN_VERT, contract.PRESENT_FRAG):
        (folder / "shaders" / name).write_text(es_source(name), encoding="utf-8")
    doc = manifest(sc, renderer, _textures(renderer.packed, folder), far, made)
    doc["lights"] = _write_lights(sc, renderer, folder)
    (folder / "manifest.json").write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return doc


IDLE_TIMEOUT = 10.0      # seconds a client may keep a read or write waiting
REQUEST_TIMEOUT = 5.0    # seconds a client has for its whole request (its line and headers)
MAX_CLIENTS = 32         # connections served at once; more wait to be accepted


class _Handler(http.server.SimpleHTTPRequestHandler):
    """Regular files of the site, found by their resolved path inside it:
    a link that leads out of the site, a folder, a device, a path with a
    NUL are not found.  A client that has not sent its whole request within
    REQUEST_TIMEOUT is cut off, however it trickles, so that slow clients
    cannot hold every slot for long."""

    timeout = IDLE_TIMEOUT
    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map, ".js": "text/javascript",
                      ".bin": "application/octet-stream", ".frag": "text/plain", ".vert": "text/plain"}

    def setup(self):
        super().setup()
        self.rfile = _Deadline(self.rfile, self.connection, REQUEST_TIMEOUT)

    def parse_request(self):
        try:
            return super().parse_request()       # reads the headers
        finally:
            self.connection.settimeout(self.timeout)     # the request is in: the reply's own limit

    def send_head(self):
        root = Path(self.directory).resolve()
        local = Path(self.translate_path(self.path))
        if self.path.split("?", 1)[0].endswith("/"):
            local = local / "index.html"
        try:
            real = local.resolve(strict=True)
            served = real.is_relative_to(root) and real.is_file()
            f = open(real, "rb") if served else None
        except (OSError, RuntimeError, ValueError):      # ValueError: a NUL in the path
            served = False
        if not served:
            self.send_error(http.HTTPStatus.NOT_FOUND, "not a file of this site")
            return None
        try:
            stat = os.fstat(f.fileno())
            self.send_response(http.HTTPStatus.OK)
            self.send_header("Content-Type", self.guess_type(str(real)))
            self.send_header("Content-Length", str(stat.st_size))
            self.send_header("Last-Modified", self.date_time_string(stat.st_mtime))
            self.end_headers()
            return f
        except BaseException:
            f.close()
            raise

    def log_request(self, code="-", size="-"):     # a quiet server: failed requests only
        if str(getattr(code, "value", code)).startswith(("4", "5")):
            super().log_request(code, size)

    def log_message(self, format, *args):
        sys.stderr.write(terminal.printable(f"{self.address_string()} - {format % args}") + "\n")


class _Deadline:
    """A client's request stream whose every line is given only the time
    left until its deadline (a socket's timeout is per read)."""

    def __init__(self, stream, connection, seconds):
        self._stream, self._connection = stream, connection
        self._deadline = time.monotonic() + seconds

    def readline(self, limit=-1):
        left = self._deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("the request took too long")
        self._connection.settimeout(left)
        return self._stream.readline(limit)

    def __getattr__(self, name):
        return getattr(self._stream, name)


class _Server(http.server.ThreadingHTTPServer):
    """A thread a client, at most MAX_CLIENTS at once: a slot is taken
    before the client's thread starts and given back by that thread alone
    (a signal may stop the server while a thread starts: the thread still
    runs and still gives its slot back)."""

    daemon_threads = True

    def __init__(self, *args, **kwargs):
        self._slots = threading.BoundedSemaphore(MAX_CLIENTS)
        super().__init__(*args, **kwargs)

    def process_request(self, request, client_address):
        self._slots.acquire()
        try:
            threading.Thread(target=self.process_request_thread, args=(request, client_address), daemon=True).start()
        except RuntimeError:                # no thread was started: its slot is free
            self._slots.release()
            raise

    def process_request_thread(self, request, client_address):
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def handle_error(self, request, client_address):
        """A client that went away is no news; anything else one line, not a traceback."""
        kind, exc = sys.exc_info()[:2]
        if not isinstance(exc, (ConnectionError, TimeoutError)):
            sys.stderr.write(terminal.printable(f"{client_address[0]}: {kind.__name__}: {exc}") + "\n")


def server(folder, port=8000, host="127.0.0.1"):
    """An HTTP server of an exported site (not yet serving)."""
    folder = Path(folder)
    if not (folder / "manifest.json").is_file():
        raise UserError(f"{folder}: not an exported site (no manifest.json; make one with aerotrace export-web)")
    try:
        return _Server((host, port), functools.partial(_Handler, directory=str(folder)))
    except OSError as exc:
        raise UserError(f"cannot serve on {host}:{port}: {exc.strerror or exc}") from None
