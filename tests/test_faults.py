"""Faults a user can meet, a new one or a hostile one: nothing they have is
lost, nothing outside a site is served, no picture is wrong in silence, and
every refusal is one line of the project's own (exit status 2), in time
linear in the input."""

import errno
import json
import math
import re
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import aerotrace
from aerotrace import contract
from aerotrace import gpu
from aerotrace.output import image, staged
from aerotrace.map import mapfile
from aerotrace import reference
from aerotrace.scene import build
from aerotrace.sources import dispatch
from aerotrace.web import site
from helpers import CAMERAS, MIXED, STYLED, difference, leftovers, http_status, load_png, one_line, run, serving, staging, started

SMALL_PATH = {"format": contract.PATH_FORMAT, "samples": [
    {"t": 0, "eye": [12, -15, 20], "heading": 90, "pitch": -40, "fov": 45},
    {"t": 1, "eye": [12, -12, 18], "heading": 90, "pitch": -40, "fov": 45}]}


@pytest.fixture
def mixed(tmp_path):
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(MIXED))
    return path


# ------------------------------------------------------------ outputs staged and replaced whole

@pytest.mark.parametrize("command", [("generate-aerodrome",), ("import-osm", "OSM")])
def test_a_map_written_over_on_a_full_disk_leaves_the_old_one(tmp_path, command):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(MIXED))
    before = good.read_bytes()
    args = list(command)
    if "OSM" in args:
        osm = tmp_path / "osm.json"
        osm.write_text(json.dumps({"elements": [{"type": "way", "id": 1, "tags": {"aeroway": "taxiway"},
                                                  "geometry": [{"lat": 48.0 + k * 1e-4, "lon": 11.0}
                                                               for k in range(400)]}]}))
        args[1] = osm
    res = run(*args, "--out", good, "--force", limit_bytes=2048)
    one_line(res, str(good), "cannot write")
    assert good.read_bytes() == before and leftovers(tmp_path) == []


def test_a_render_on_a_full_disk_leaves_the_old_picture(tmp_path, mixed):
    out = tmp_path / "keep.png"
    image.save_png(out, np.zeros((4, 4, 3), np.uint8))
    before = out.read_bytes()
    one_line(run("render", mixed, "--out", out, "--size", "320x180", "--force", limit_bytes=4096), str(out))
    assert out.read_bytes() == before and leftovers(tmp_path) == []


@pytest.mark.parametrize("case", ["folder", "missing", "long"])
def test_output_paths_fail_in_one_line_or_work(tmp_path, mixed, case):
    if case == "folder":
        (tmp_path / "x.png").mkdir()
        one_line(run("render", mixed, "--out", tmp_path / "x.png", "--size", "16x9", "--force"), "is a folder")
    elif case == "missing":
        one_line(run("render", mixed, "--out", tmp_path / "no" / "x.png", "--size", "16x9"), "no such folder")
    else:     # a legal name of 240 characters: the staged file's own name stays short
        out = tmp_path / ("n" * 236 + ".png")
        assert run("render", mixed, "--out", out, "--size", "16x9").returncode == 0 and out.exists()
    assert leftovers(tmp_path) == []


def test_staged_file_of_a_writer_that_fails_leaves_nothing(tmp_path):
    target = tmp_path / "a.json"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with staged.StagedFile(target) as part:
            open(part.part, "w").write("new, half")
            raise RuntimeError("mid-way")
    assert target.read_text() == "old" and leftovers(tmp_path) == []


def _export(out, *extra, **kw):
    return run("export-web", "--out", out, *extra, **kw)


def test_export_force_replaces_only_an_earlier_export(tmp_path, mixed):
    own = tmp_path / "mine"
    own.mkdir()
    (own / "index.html").write_text("my page")
    one_line(_export(own, mixed, "--force"), "not an exported site")
    assert (own / "index.html").read_text() == "my page"
    site_dir = tmp_path / "site"
    assert _export(site_dir, mixed).returncode == 0
    manifest = (site_dir / "manifest.json").read_bytes()
    # A fault mid-way (a texture past the size limit) leaves the old site whole.
    res = _export(site_dir, "--force", limit_bytes=300_000)    # the bundled map's tables are larger
    one_line(res, str(site_dir), "cannot write")
    assert (site_dir / "manifest.json").read_bytes() == manifest and leftovers(tmp_path) == []
    # A link in the site to a file outside: replaced with the site, the file untouched.
    outside = tmp_path / "outside.txt"
    outside.write_text("not the site's")
    (site_dir / "index.html").unlink()
    (site_dir / "index.html").symlink_to(outside)
    assert _export(site_dir, mixed, "--force").returncode == 0
    assert outside.read_text() == "not the site's" and not (site_dir / "index.html").is_symlink()
    # The site given as a link: the link is replaced, never what it points to.
    link = tmp_path / "link"
    link.symlink_to(own)
    one_line(_export(link, mixed), "is a link")
    assert _export(link, mixed, "--force").returncode == 0
    assert not link.is_symlink() and (link / "manifest.json").is_file() and (own / "index.html").read_text() == "my page"
    assert leftovers(tmp_path) == []


def test_flyover_on_a_full_disk_keeps_the_old_animation(tmp_path, mixed, monkeypatch):
    """The disk fills while the animation is written: the old one stays, whole."""
    from PIL import Image
    from aerotrace import cli
    path = tmp_path / "p.path.json"
    path.write_text(json.dumps(SMALL_PATH))
    out = tmp_path / "fly"
    args = ["flyover", str(path), str(mixed), "--out", str(out), "--size", "64x36", "--fps", "4"]
    assert cli.main(args) == 0
    animation = next(out.glob("flyover.*"))
    before = animation.read_bytes()

    def full(self, fp, *a, **kw):
        with open(fp, "wb") as f:
            f.write(b"half an animation")
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(Image.Image, "save", full)
    assert cli.main(args + ["--force", "--size", "96x54"]) == 2
    assert animation.read_bytes() == before and leftovers(out) == []
    assert load_png(out / "frame-00000.png").shape == (54, 96, 3)       # the frames, each whole


# ------------------------------------------------------------ signals

@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_render_with_nothing_half_written(tmp_path, mixed, signum, status):
    out = tmp_path / "big.png"
    proc = started("render", mixed, "--out", out, "--size", "4000x4000", "--samples", "4")
    deadline = time.monotonic() + 120
    while not staging(tmp_path) and time.monotonic() < deadline:    # the PNG is staged: rendering
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signum)
    sent = time.monotonic()
    _, err = proc.communicate(timeout=60)
    waited = time.monotonic() - sent
    assert proc.returncode == status and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert waited < 5, f"{waited:.1f} s to stop"
    assert not out.exists() and leftovers(tmp_path) == []


def test_an_interrupted_flyover_keeps_its_finished_frames(tmp_path, mixed):
    path = tmp_path / "p.path.json"
    path.write_text(json.dumps({**SMALL_PATH, "samples": [{**s, "t": 60 * k} for k, s in
                                                            enumerate(SMALL_PATH["samples"])]}))
    out = tmp_path / "fly"
    proc = started("flyover", path, mixed, "--out", out, "--size", "64x36", "--fps", "10")
    deadline = time.monotonic() + 120
    while len(list(out.glob("frame-*.png"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err
    kept = sorted(out.glob("frame-*.png"))
    assert re.search(rf"{len(kept)} of 601 frames finished and kept", err), err
    assert all(load_png(p).shape == (36, 64, 3) for p in kept) and leftovers(out) == []


def test_a_closed_pipe_ends_quietly(tmp_path, mixed):
    """The reader of stdout goes away before the summary line (``| head``)."""
    proc = subprocess.Popen([sys.executable, "-m", "aerotrace", "render", str(mixed), "--out", str(tmp_path / "a.png"),
                             "--size", "16x9"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()
    err = proc.stderr.read()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipe" not in err and err == "", err
    assert proc.returncode == 128 + signal.SIGPIPE and (tmp_path / "a.png").exists()


# ------------------------------------------------------------ serve

@pytest.fixture(scope="module")
def served_site(tmp_path_factory, ctx):
    folder = tmp_path_factory.mktemp("served")
    source = folder / "mixed.json"
    source.write_text(json.dumps(MIXED))
    site.export_site(build.load(str(source)), ctx, folder / "site")
    (folder / "secret.txt").write_text("outside the site")
    (folder / "site" / "out.txt").symlink_to(folder / "secret.txt")
    (folder / "site" / "passwd").symlink_to("/etc/passwd")
    (folder / "site" / "again.json").symlink_to(folder / "site" / "manifest.json")
    with serving(folder / "site") as url:
        yield url


def test_serve_serves_only_regular_files_inside_the_site(served_site):
    assert http_status(served_site) == 200 and http_status(served_site + "manifest.json") == 200
    assert http_status(served_site + "again.json") == 200        # a link that stays inside
    for name in ("out.txt", "passwd", "shaders/", "shaders", "..%2fsecret.txt", "%2e%2e/secret.txt",
                 "missing.bin"):
        assert http_status(served_site + name) == 404, name


def test_serve_drops_idle_clients_and_bounds_its_threads(served_site, monkeypatch, capfd):
    monkeypatch.setattr(site._Handler, "timeout", 1.0)
    before = threading.active_count()
    port = int(served_site.rsplit(":", 1)[1].strip("/"))
    idle = []
    for _ in range(100):
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        s.sendall(b"GET /manifest.json HTTP/1.1\r\nHost: x\r\n")       # half a request
        idle.append(s)
    time.sleep(0.5)
    assert threading.active_count() - before <= site.MAX_CLIENTS
    idle[0].settimeout(30)
    assert idle[0].recv(100) == b""                                  # dropped after the timeout
    deadline = time.monotonic() + 60
    while threading.active_count() - before > 0 and time.monotonic() < deadline:
        time.sleep(0.1)
    assert http_status(served_site + "manifest.json") == 200            # still serving
    for s in idle:
        s.close()
    time.sleep(0.5)
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception occurred" not in err, err


def test_a_stop_while_a_client_thread_starts_ends_the_server(tmp_path, monkeypatch):
    """A signal raised in the server's thread while a client's thread starts
    (as SIGTERM did, once, under load) propagates, and that thread gives
    its slot back exactly once (it gave it back twice, and the second
    release's error hid the signal: the server went on serving)."""
    (tmp_path / "manifest.json").write_text("{}")
    httpd = site.server(tmp_path, 0)
    original, failures, started = threading.Thread.start, [], []
    hook, threading.excepthook = threading.excepthook, failures.append

    def start_then_stop(thread):
        original(thread)
        started.append(thread)
        raise KeyboardInterrupt
    try:
        client = socket.create_connection(httpd.server_address[:2], timeout=30)
        client.sendall(b"GET /manifest.json HTTP/1.0\r\n\r\n")
        monkeypatch.setattr(threading.Thread, "start", start_then_stop)
        with pytest.raises(KeyboardInterrupt):
            httpd._handle_request_noblock()
        monkeypatch.undo()
        client.close()
        started[0].join(timeout=30)
        assert not started[0].is_alive() and httpd._slots._value == site.MAX_CLIENTS
        assert not [f for f in failures if not issubclass(f.exc_type, OSError)], failures
    finally:
        threading.excepthook = hook
        client.close()
        httpd.server_close()


def test_names_from_inputs_reach_the_terminal_escaped(tmp_path):
    evil = "\x1b]0;owned\x07\x1b[2J"
    path = tmp_path / "evil.json"
    path.write_text(json.dumps({**MIXED, "name": evil}))
    res = run("export-web", path, "--out", tmp_path / "site")
    assert res.returncode == 0, res.stderr
    assert "\x1b" not in res.stdout and "\x07" not in res.stdout and "\\x1b]0;owned" in res.stdout


# ------------------------------------------------------------ the Renderer

def test_a_renderer_draws_the_same_from_any_thread_and_refuses_after_close(mixed):
    sc = aerotrace.load(mixed)
    cam = CAMERAS["oblique"]
    with aerotrace.Renderer(sc) as r:
        want = r.render(cam, size=(96, 54))
        got = {}

        def draw(k):
            got[k] = r.render(cam, size=(96, 54))
        threads = [threading.Thread(target=draw, args=(k,)) for k in range(4)]     # at once
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert all(np.array_equal(got[k], want) for k in range(4))
        assert np.array_equal(r.render(cam, size=(96, 54)), want)
    with pytest.raises(aerotrace.Error, match="closed"):
        r.render(cam, size=(8, 8))
    r.close()      # again: nothing


def test_closed_renderers_free_their_memory(mixed):
    code = f"""
import re, aerotrace
def rss():
    return int(re.search(r'VmRSS:\\s+(\\d+)', open('/proc/self/status').read())[1]) / 1024
sc = aerotrace.load({str(mixed)!r})
cam = aerotrace.Camera(eye=(12, -15, 20), look_at=(12, 4, 0))
for k in range(55):
    if k == 5:
        start = rss()
    with aerotrace.Renderer(sc) as r:
        r.render(cam, size=(64, 36))
print(rss() - start)
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert float(res.stdout.split()[-1]) < 20, f"50 renderers grew the process by {res.stdout.strip()} MB"


# ------------------------------------------------------------ every argument checked

def test_an_up_vector_of_any_length_draws_as_the_unit_one(mixed_scene):
    cam = aerotrace.Camera(eye=(12, -15, 20), look_at=(12, 4, 0))
    long = aerotrace.Camera(eye=cam.eye, look_at=cam.look_at, up=(0, 0, 1e300))
    assert np.array_equal(aerotrace.render(mixed_scene, cam, size=(64, 36)),
                          aerotrace.render(mixed_scene, long, size=(64, 36)))


BAD_CALLS = [
    lambda sc: aerotrace.render(sc, size=(64.9, 36.9)),
    lambda sc: aerotrace.render(sc, size="64"),
    lambda sc: aerotrace.render(sc, size=(10 ** 401, 9)),
    lambda sc: aerotrace.render(sc, aerotrace.Camera(eye=(0, 0, 5), look_at=(1, 0, 0), fov="45"), size=(8, 8)),
    lambda sc: aerotrace.render(sc, aerotrace.Camera(eye=(0, 0, 5), look_at=(1, 0, 0), fov=None), size=(8, 8)),
    lambda sc: aerotrace.render(sc, aerotrace.Camera(eye=(0, 5), look_at=(1, 0, 0)), size=(8, 8)),
    lambda sc: aerotrace.render(sc, aerotrace.Camera(eye=None, look_at=(1, 0, 0)), size=(8, 8)),
    lambda sc: aerotrace.render(sc, aerotrace.Camera(eye=(10 ** 401, 0, 5), look_at=(1, 0, 0)), size=(8, 8)),
    lambda sc: aerotrace.render(sc, {"eye": (0, 0, 5), "look_at": (1, 0, 0)}, size=(8, 8)),
    lambda sc: aerotrace.render(sc, samples=2.0, size=(8, 8)),
    lambda sc: aerotrace.render(sc, mode=["smooth"], size=(8, 8)),
    lambda sc: aerotrace.load(sc.map.source, cell_size=math.inf),
    lambda sc: aerotrace.load(sc.map.source, cell_size="3"),
    lambda sc: aerotrace.load(sc.map.source, cell_size=1e6),
    lambda sc: aerotrace.load(sc.map.source, corner_angle=None),
    lambda sc: aerotrace.load(sc.map.source, airport="EDDM"),
]


@pytest.fixture(scope="module")
def mixed_scene(tmp_path_factory):
    path = tmp_path_factory.mktemp("api") / "mixed.json"
    path.write_text(json.dumps(MIXED))
    return aerotrace.load(path)


@pytest.mark.parametrize("call", BAD_CALLS)
def test_api_arguments_are_checked(mixed_scene, call):
    with pytest.raises(aerotrace.Error):
        call(mixed_scene)


@settings(max_examples=60, deadline=None)
@given(eye=st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True), st.floats(allow_nan=True)),
       up=st.tuples(st.floats(allow_nan=True), st.floats(allow_nan=True), st.floats(allow_nan=True)),
       fov=st.one_of(st.floats(allow_nan=True), st.integers(min_value=-10 ** 500, max_value=10 ** 500)))
def test_any_camera_is_valid_or_the_one_error(eye, up, fov):
    """Camera.validate on any numbers: a camera whose basis is finite and
    orthonormal, or aerotrace.Error, never another exception."""
    try:
        cam = aerotrace.Camera(eye=eye, look_at=(0.0, 0.0, 0.0), up=up, fov=fov).validate()
    except aerotrace.Error:
        return
    basis = np.array(cam.basis())
    assert np.all(np.isfinite(basis)) and np.allclose(basis @ basis.T, np.eye(3), atol=1e-6)


@pytest.mark.parametrize("args, words", [
    (["flyover", "PATH", "--out", "F", "--fps", "1e999"], "must be finite"),
    (["flyover", "PATH", "--out", "F", "--fps", "1e6"], "must be 0 to 1000"),
    (["flyover", "LONG", "--out", "F", "--fps", "1000"], "1,000,001 frames; pass --force"),
    (["flyover", "PITCH", "--out", "F"], "pitch must be -89 to 89"),
    (["flyover", "HEADING", "--out", "F"], "heading must be"),
    (["generate-aerodrome", "--seed", "-1", "--out", "X.json"], "the seed must be a whole number from 0"),
    (["generate-aerodrome", "--spacing", "1e999", "--out", "X.json"], "the spacing must be finite"),
    (["render", "MAP", "--cell-size", "1e308", "--out", "X.png"], "the cell size must be 0.01 to 1000 m"),
    (["render", "MAP", "--airport", "EDDM", "--out", "X.png"], "--airport picks an airport"),
    (["render", "MAP", "--size", "1" + "0" * 400 + "x9", "--out", "X.png"], "the image width"),
    (["render", "HUGE", "--out", "X.png"], "not finite"),
    (["render", "MAP", "--camera", "HUGECAM", "--out", "X.png"], '"camera.fov" must be a finite number'),
    (["import-xplane", "SHORT", "--out", "X.json"], "too few fields"),
    (["import-xplane", "SHORT", "--tolerance", "1e-6", "--out", "X.json"], "the tolerance must be 0.0001"),
])
def test_command_line_faults_are_one_line(tmp_path, mixed, args, words):
    paths = {"MAP": mixed, "F": tmp_path / "f", "X.json": tmp_path / "x.json", "X.png": tmp_path / "x.png"}
    sample = SMALL_PATH["samples"][0]
    docs = {"PATH": SMALL_PATH,
            "LONG": {**SMALL_PATH, "samples": [{**sample, "t": 0}, {**sample, "t": 1000}]},
            "PITCH": {**SMALL_PATH, "samples": [{**sample, "pitch": 90}]},
            "HEADING": {**SMALL_PATH, "samples": [{**sample, "heading": 1e308}]}}
    for key, doc in docs.items():
        paths[key] = tmp_path / f"{key}.path.json"
        paths[key].write_text(json.dumps(doc))
    paths["HUGE"] = tmp_path / "huge.json"
    paths["HUGE"].write_text(json.dumps(MIXED).replace("[30, 5]", "[3" + "0" * 400 + ", 5]"))
    paths["HUGECAM"] = tmp_path / "cam.json"
    paths["HUGECAM"].write_text('{"format": "aerotrace-camera/1", "eye": [12, -15, 20], "look_at": [12, 4, 0], '
                                '"fov": 4' + "5" * 400 + "}")
    paths["SHORT"] = tmp_path / "short.apt.dat"
    paths["SHORT"].write_text("I\n1000 Version\n\n1 100 0 0 XXXX Test\n100 45\n99\n", encoding="latin-1")
    one_line(run(*[paths.get(a, a) for a in args]), words)


def test_a_map_camera_the_page_would_refuse_is_refused(tmp_path):
    path = tmp_path / "cam0.json"
    path.write_text(json.dumps({**MIXED, "camera": {"eye": [0, 0, 10], "look_at": [1, 0, 0], "fov": 0}}))
    one_line(run("export-web", path, "--out", tmp_path / "site"), "field of view must be 0.1 to 179")


def test_a_far_dash_phase_draws_as_its_place_in_the_pattern(ctx):
    """dash_phase is reduced to one period in float64: 1e6 + 0.4 draws
    exactly as 0.4 (float32 alone would misplace every dash)."""
    base = STYLED["polylines"][0]
    period = sum(base["dash"])
    pics = []
    for phase in (0.4, 0.4 + period * 400_000):
        doc = {**STYLED, "polylines": [{**base, "dash_phase": phase}]}
        sc = build.from_map(mapfile.from_dict(doc))
        r = gpu.Tracer(ctx, sc.table, sc.grid)
        pics.append(r.render(CAMERAS["overhead"].validate(), (160, 160), far_field=False).srgb8())
        r.release()
    assert difference(*pics).max() <= 1


def test_an_infinite_osm_width_is_not_written(tmp_path):
    osm = tmp_path / "osm.json"
    osm.write_text(json.dumps({"elements": [{"type": "way", "id": 1, "tags": {"aeroway": "runway", "width": "inf"},
                                              "geometry": [{"lat": 48.0, "lon": 11.0}, {"lat": 48.0, "lon": 11.03}]}]}))
    out = tmp_path / "o.json"
    assert run("import-osm", osm, "--out", out).returncode == 0
    json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in the map"))


def test_malformed_input_is_refused_in_linear_time(tmp_path):
    """An unterminated string of escaped quotes (quadratic before): 400 KB refused at once."""
    path = tmp_path / "bad.json"
    path.write_text('{"format": "aerotrace-map/1", "name": "' + '\\"' * 200_000)
    start = time.perf_counter()
    with pytest.raises(aerotrace.Error, match="not valid JSON"):
        mapfile.load(path)
    assert time.perf_counter() - start < 5


# ------------------------------------------------------------ every real airport renders

def test_features_the_loader_refuses_are_dropped_by_the_importer(tmp_path):
    apt = tmp_path / "tiny.apt.dat"
    apt.write_text("I\n1000 Version\n\n1 100 0 0 TINY Tiny field\n"
                   "120 a closed line of two nodes\n111 48.0000 11.0000 1\n113 48.0001 11.0000 1\n"
                   "120 a good line\n111 48.0000 11.0010 1\n115 48.0010 11.0010 1\n99\n", encoding="latin-1")
    out = tmp_path / "tiny.json"
    res = run("import-xplane", apt, "--out", out)
    assert res.returncode == 0, res.stderr
    assert "1 degenerate features dropped" in res.stdout
    assert run("render", out, "--out", tmp_path / "t.png", "--size", "32x18").returncode == 0


def test_an_imported_item_whose_own_normals_fail_gets_derived_ones():
    """A line whose normal lies along its segment and a ring with a cusp (an
    importer's data normals can be so): both kept, their normals derived and
    counted; a line with a repeated vertex is dropped; a clean document is
    taken whole, as it is."""
    square = [[0, 0], [10, 0], [10, 10], [0, 10]]
    bad_ring = {"points": square, "normals": [[0, 1], [1, 0], [0, 1], [0, 1]]}     # a cusp at vertex 1
    doc = {"format": contract.MAP_FORMAT, "areas": [{"rings": [bad_ring], "color": "#404040"}],
           "polylines": [{"points": [[0, 0], [5, 0], [10, 0]], "normals": [[0, 1], [1, 0], [0, 1]], "width": 0.2},
                         {"points": [[0, 1], [0, 1], [3, 1]], "width": 0.2},
                         {"points": [[0, 2], [4, 2]], "normals": [[0, 1], [0, 1]], "width": 0.2}]}
    with pytest.raises(aerotrace.Error):
        dispatch._checked(doc, "m.json")             # the document as given: refused
    checked = dispatch.loadable(doc, "m.json")
    assert (checked.repaired, checked.dropped) == (2, 1)
    assert checked.doc["areas"][0]["rings"] == [square]
    assert [pl.get("normals") for pl in checked.doc["polylines"]] == [None, [[0, 1], [0, 1]]]
    assert len(checked.map.polylines) == 2 and len(checked.map.areas) == 1
    clean = {**doc, "areas": [], "polylines": doc["polylines"][2:]}
    again = dispatch.loadable(clean, "m.json")
    assert again.doc is clean and (again.repaired, again.dropped) == (0, 0)


@pytest.mark.parametrize("what", ["star", "areas"])
def test_a_cell_listing_hundreds_of_entries_renders_as_the_reference(ctx, what):
    """A star of 200 lines through one point, 300 overlapping areas: continued
    lists, traced as the numpy reference traces them."""
    if what == "star":
        doc = {"format": contract.MAP_FORMAT, "polylines": [
            {"points": [[-20 * math.cos(a), -20 * math.sin(a)], [20 * math.cos(a), 20 * math.sin(a)]],
             "width": 0.05, "color": "#ffffff"} for a in np.linspace(0, math.pi, 200, endpoint=False)]}
    else:
        doc = {"format": contract.MAP_FORMAT, "areas": [
            {"rings": [[[-5 + 0.01 * k, -5], [5, -5], [5, 5], [-5, 5]]], "color": f"#{k % 256:02x}8040",
             "corner_angle": 0} for k in range(300)]}
    sc = build.from_map(mapfile.from_dict(doc))
    assert sc.grid.count.max() > contract.LONG_LIST
    cam = aerotrace.Camera(eye=(0, -3, 4), look_at=(0, 0, 0)).validate()
    r = gpu.Tracer(ctx, sc.table, sc.grid)
    got = r.render(cam, (160, 90), far_field=False).srgb8()
    r.release()
    want = reference.render(sc.table, sc.grid, cam, (160, 90)).srgb8()
    diff = difference(got, want)
    assert diff.max() <= 3 and diff.mean() < 0.05


BUSIEST = ("KATL", "KDFW", "KBNA", "EGLL", "LFPG", "RJTT")


@pytest.mark.parametrize("icao", BUSIEST)
def test_busy_airports_of_the_world_import_and_render(tmp_path, icao):
    pytest.importorskip("bluesky", reason="the world's airports need the optional bluesky-navdata package")
    out = tmp_path / f"{icao}.json"
    res = run("import-xplane", "--icao", icao, "--out", out)
    if res.returncode == 2 and "no painted lines" in res.stderr:
        pytest.skip(f"{icao} has no painted lines in this data")
    assert res.returncode == 0, res.stderr
    res = run("render", out, "--out", tmp_path / f"{icao}.png", "--size", "64x36", "--no-far-field")
    assert res.returncode == 0, res.stderr
