"""Faults a second hostile pass found: files of the user's lost or exposed,
a server held by slow clients, tracebacks on odd paths, data and signals,
hangs, and messages broken in two.  Each test fails where the fault is."""

import json
import multiprocessing
import os
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import aerotrace
from aerotrace import contract
from aerotrace import checks, stopping
from aerotrace.errors import UserError
from aerotrace.output import image, staged
from aerotrace.scene import build
from aerotrace.sources import xplane
from aerotrace.web import site
from aerotrace.flight import viewpoints
from aerotrace.flight.flightpath import FlightPath
from helpers import FIXTURES, MIXED, http_status, leftovers, one_line, run, serving, staging, started

NOBODY = 65534       # the unprivileged user's id


def _path(tmp_path, times, name="p.path.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"format": contract.PATH_FORMAT, "samples": [
        {"t": t, "eye": [12, -15 + k, 20], "heading": 90, "pitch": -40, "fov": 45} for k, t in enumerate(times)]}))
    return path


@pytest.fixture
def mixed(tmp_path):
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(MIXED))
    return path


@pytest.fixture
def readonly(tmp_path):
    """A folder no new file can be made in, by root too (immutable, where
    chattr can make it so; its mode alone, for a user other than root)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
    elif subprocess.run(["chattr", "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr cannot make a folder immutable here")
    yield folder
    if os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(folder)], check=True)
    folder.chmod(0o755)


# ------------------------------------------------------------ 1-3: nothing of the user's lost or exposed

def test_export_force_keeps_the_users_files_inside_the_sites_shaders_folder(tmp_path, mixed):
    out = tmp_path / "s"
    assert run("export-web", mixed, "--out", out).returncode == 0
    (out / "shaders" / "mine.txt").write_text("my notes")
    (out / "shaders" / "work").mkdir()
    one_line(run("export-web", mixed, "--out", out, "--force"), "not an exported site")
    assert (out / "shaders" / "mine.txt").read_text() == "my notes" and (out / "shaders" / "work").is_dir()
    (out / "shaders" / "mine.txt").unlink()
    (out / "shaders" / "work").rmdir()
    (out / "notes").mkdir()                       # a folder of the user's at the top
    one_line(run("export-web", mixed, "--out", out, "--force"), "not an exported site")
    (out / "notes").rmdir()
    assert run("export-web", mixed, "--out", out, "--force").returncode == 0     # an export alone: replaced


def test_a_staged_file_never_replaces_one_that_appeared_meanwhile(tmp_path):
    target = tmp_path / "late.json"
    with pytest.raises(UserError, match="appeared while it was being written"):
        with staged.StagedFile(target) as part:
            Path(part.part).write_text("new")
            target.write_text("the user's")
    assert target.read_text() == "the user's" and leftovers(tmp_path) == []
    staged.write_text(target, "replaced", replace=True)
    assert target.read_text() == "replaced"


def test_a_render_keeps_a_file_written_at_its_out_while_it_ran(tmp_path, mixed):
    out = tmp_path / "late.png"
    proc = started("render", mixed, "--out", out, "--size", "2000x2000", "--samples", "2")
    deadline = time.monotonic() + 120
    while not staging(tmp_path) and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGSTOP)             # held while the file appears: no race with its last step
    try:
        assert staging(tmp_path), "the render was not staged"
        out.write_bytes(b"the user's")
    finally:
        proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2 and "appeared while it was being written" in err and "Traceback" not in err, err
    assert out.read_bytes() == b"the user's" and leftovers(tmp_path) == []


def test_force_keeps_the_mode_and_owner_of_what_it_replaces(tmp_path, mixed):
    out = tmp_path / "private.png"
    image.save_png(out, np.zeros((4, 4, 3), np.uint8))
    out.chmod(0o440)
    assert run("render", mixed, "--out", out, "--size", "16x9", "--force").returncode == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o440 and image is not None and out.stat().st_size > 100
    if os.geteuid() == 0:
        os.chown(out, NOBODY, NOBODY)
        staged.write_bytes(out, b"x", replace=True)
        assert (out.stat().st_uid, out.stat().st_gid) == (NOBODY, NOBODY)


# ------------------------------------------------------------ 4-5: serve

@pytest.fixture
def served(tmp_path, monkeypatch):
    (tmp_path / "manifest.json").write_text("{}")
    monkeypatch.setattr(site, "REQUEST_TIMEOUT", 1.0)
    with serving(tmp_path) as url:
        yield url


def test_serve_cuts_off_clients_that_trickle_their_request(served):
    """Every slot held by a client that sends a header line every 0.2 s: a
    per-read timeout never fires, the whole request's limit (1 s here) does."""
    port = int(served.rsplit(":", 1)[1].strip("/"))
    slow = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(site.MAX_CLIENTS)]
    stop = threading.Event()

    def trickle():
        for s in slow:
            s.sendall(b"GET /manifest.json HTTP/1.1\r\n")
        while not stop.wait(0.2):
            for s in slow:
                try:
                    s.sendall(b"X-Slow: 1\r\n")
                except OSError:
                    pass
    thread = threading.Thread(target=trickle, daemon=True)
    thread.start()
    try:
        time.sleep(0.5)
        start = time.monotonic()
        assert http_status(served + "manifest.json") == 200
        # Held for the trickle's 30 s were it not cut off; cut off after 1 s.
        assert time.monotonic() - start < 20
    finally:
        stop.set()
        thread.join()
        for s in slow:
            s.close()


def test_serve_answers_a_path_with_a_nul(served):
    assert http_status(served + "manifest%00.json") == 404


# ------------------------------------------------------------ 6, 15: output paths told before any work

def test_an_output_name_too_long_is_one_line(tmp_path, mixed):
    long = tmp_path / ("n" * 252 + ".png")
    one_line(run("render", mixed, "--out", long, "--size", "16x9"), "File name too long")
    one_line(run("import-osm", FIXTURES / "small.overpass.json", "--out", tmp_path / ("n" * 252 + ".json")),
             "File name too long")
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("command", [["export-web", "--out", "LONG"], ["serve", "LONG"], ["figures", "--out", "LONG"],
                                     ["flyover", "PATH", "--out", "LONG"]])
def test_a_folder_name_too_long_is_one_line(tmp_path, command):
    paths = {"LONG": tmp_path / ("n" * 256), "PATH": _path(tmp_path, [0.0, 1.0])}
    one_line(run(*[paths.get(a, a) for a in command]), "File name too long")


def test_a_folder_the_user_may_not_enter_is_one_line(tmp_path, monkeypatch, capsys):
    """As an unprivileged user, --out inside a folder of mode 700 of
    another's: looking at the path fails (EACCES), which root never meets,
    so the lookup is made to fail as it would."""
    from aerotrace import cli
    private = tmp_path / "private"
    real_stat = Path.stat

    def stat_denied(self, *args, **kwargs):
        if private in (self, *self.parents) and self != private:
            raise PermissionError(13, "Permission denied", str(self))
        return real_stat(self, *args, **kwargs)
    monkeypatch.setattr(Path, "stat", stat_denied)
    for command in (["render"], ["flyover", _path(tmp_path, [0, 1])]):
        assert cli.main([*command, "--out", private / "x.png", "--size", "16x9"] if command == ["render"] else
                        [*command, "--out", tmp_path / "f", "--video", private / "x.mp4"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "cannot write: Permission denied" in err[0], err


def test_outputs_in_a_read_only_folder_are_told_before_any_work(readonly):
    res = run("bench", "--quick", "--json", readonly / "b.json")
    one_line(res, "cannot write")
    assert res.stdout == ""                       # nothing benchmarked first
    bad = readonly.parent / "none.apt.dat"
    bad.write_text("I\n1000 Version\n99\n")      # no airport: the import would fail on that, later
    one_line(run("import-xplane", bad, "--out", readonly / "k.json"), "cannot write")
    one_line(run("render", "--out", readonly / "x.png", "--size", "16x9"), "cannot write")


# ------------------------------------------------------------ 7, 11, 18: apt.dat read as X-Plane reads it

APT = "I\n1000 Version\n1 300 0 0 XTST {name}\n{rows}99\n"


def test_apt_dat_rows_with_digits_python_calls_digits_are_not_rows(tmp_path):
    path = tmp_path / "odd.apt.dat"
    path.write_bytes(APT.format(name="Test", rows="\xb200 1 2 3\n\xb9\n").encode("latin-1"))
    one_line(run("import-xplane", path, "--out", tmp_path / "o.json"), "has nothing to draw")
    rng = np.random.default_rng(7)
    junk = tmp_path / "junk.dat"
    junk.write_bytes(rng.integers(0, 256, 3_000_000, dtype=np.uint8).tobytes())
    one_line(run("import-xplane", junk, "--out", tmp_path / "j.json"))
    one_line(run("render", "/dev/zero", "--out", tmp_path / "z.png"), "not valid JSON")
    one_line(run("import-xplane", "/dev/zero", "--out", tmp_path / "z.json"), "longer than")


def test_apt_dat_lines_end_at_line_feeds_only(tmp_path):
    name = "Caf\x85 Bar\x0c"
    path = tmp_path / "ff.apt.dat"
    path.write_bytes(APT.format(name=name, rows="100 x\n").encode("latin-1"))
    with pytest.raises(UserError, match=r"line 4: row 100"):
        xplane.parse(xplane.read_lines(path), path)
    path.write_bytes(APT.format(name=name, rows="").encode("latin-1"))
    assert xplane.parse(xplane.read_lines(path), path).name == name


def test_apt_dat_is_read_as_utf8_where_it_is(tmp_path):
    path = tmp_path / "utf8.apt.dat"
    path.write_bytes(APT.format(name="Шереметьево", rows="").encode("utf-8"))
    assert xplane.parse(xplane.read_lines(path), path).name == "Шереметьево"
    path.write_bytes(APT.format(name="Orly ©", rows="").encode("latin-1"))
    assert xplane.parse(xplane.read_lines(path), path).name == "Orly ©"


def test_a_large_apt_dat_is_read_in_the_memory_of_a_line(tmp_path):
    path = tmp_path / "large.apt.dat"
    line = b"0 " + b"x" * 98 + b"\n"
    with open(path, "wb") as f:
        f.write(b"I\n1000 Version\n")
        for _ in range(150):
            f.write(line * 10_000)                # 150 MB outside any airport
        f.write(b"99\n")
    # The peak of this process's own memory (VmHWM: getrusage's would count the
    # forking parent's, which exec does not reset).
    probe = ("import sys; from aerotrace.sources import xplane\n"
             "try: xplane.parse(xplane.read_lines(sys.argv[1]), 'x')\n"
             "except Exception as e: print(e, file=sys.stderr)\n"
             "print(next(l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')))")
    res = subprocess.run([sys.executable, "-c", probe, str(path)], capture_output=True, text=True, timeout=300)
    assert "no airport" in res.stderr and int(res.stdout) < 200_000, (res.stdout, res.stderr)   # KiB


# ------------------------------------------------------------ 8-10, 14, 17: flight paths and flyovers

def test_a_path_runs_on_its_own_clock(tmp_path, mixed):
    for times in ([-1.0, 0.0], [100.0, 101.0]):
        path = FlightPath.load(_path(tmp_path, times))
        assert path.duration == 1.0
        assert path.at(0.0).position == pytest.approx((12, -15, 20)) and path.at(1.0).position[1] == pytest.approx(-14)
        out = tmp_path / f"fly{times[0]:g}"
        res = run("flyover", _path(tmp_path, times), mixed, "--out", out, "--size", "16x9", "--no-animation")
        assert res.returncode == 0 and "11 frames of 16x9, 1.0 s of flight" in res.stdout, res.stderr
        assert len(list(out.glob("frame-*.png"))) == 11


def test_a_path_looks_times_up_once_and_sees_what_is_recorded(tmp_path):
    path = FlightPath.load(_path(tmp_path, [0.0, 1.0]))
    path.at(0.5)
    times = path.times()
    path.at(0.7)
    assert path.times() is times
    f = path.at(1.0)
    path.record(3.0, f.__class__(position=(0.0, 0.0, 9.0), heading=0.0, pitch=0.0, fov=45.0))
    assert path.duration == 3.0 and path.at(3.0).position == (0.0, 0.0, 9.0)


SAMPLE_VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.integers(-10 ** 8, 10 ** 8),
                          st.sampled_from([True, "1", None, 10 ** 400]))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.fixed_dictionaries({"t": SAMPLE_VALUES, "eye": st.one_of(
    st.lists(SAMPLE_VALUES, min_size=2, max_size=4), st.lists(st.floats(0.1, 1e3), min_size=3, max_size=3)),
    "heading": SAMPLE_VALUES, "pitch": st.one_of(SAMPLE_VALUES, st.floats(-80, 80))},
    optional={"fov": st.one_of(SAMPLE_VALUES, st.floats(1, 170))}), min_size=1, max_size=4))
def test_a_path_checked_at_once_is_checked_as_one_sample_at_a_time(samples):
    from aerotrace.flight import flightpath
    rows = flightpath._checked_at_once(samples)
    try:
        last, one_by_one = -np.inf, []
        for i, s in enumerate(samples):
            one_by_one.append(flightpath._sample(s, f"sample {i}", last))
            last = one_by_one[-1][0]
    except UserError:
        assert rows is None
        return
    if rows is not None:       # (a big integer takes the slow way, with the same result)
        assert [(t, (x, y, z), h, p, f) for t, x, y, z, h, p, f in rows] == one_by_one


def test_flyover_sizes_and_rates_each_output_takes(tmp_path, mixed):
    path = _path(tmp_path, [0.0, 0.1])
    wide = tmp_path / "wide"
    res = run("flyover", path, mixed, "--out", wide, "--size", "16390x4")
    assert res.returncode == 0 and (wide / "flyover.png").exists() and not (wide / "flyover.webp").exists(), res.stderr
    res = run("flyover", path, mixed, "--out", tmp_path / "v", "--size", "16385x16", "--video", tmp_path / "v.mp4")
    one_line(res, "cannot encode 16385x16")
    assert not list((tmp_path / "v").glob("frame-*.png")) and not (tmp_path / "v.mp4").exists()
    slow = tmp_path / "slow"
    res = run("flyover", path, mixed, "--out", slow, "--size", "16x10", "--fps", "0.00005", "--video", slow / "s.mp4")
    assert res.returncode == 0 and (slow / "s.mp4").stat().st_size > 0 and (slow / "flyover.png").exists(), res.stderr


def test_a_flyover_fault_ends_the_progress_line_and_says_what_is_kept(tmp_path, mixed):
    out = tmp_path / "fly"
    proc = started("flyover", _path(tmp_path, [0.0, 6.0]), mixed, "--out", out, "--size", "320x180")
    deadline = time.monotonic() + 120
    while not (out / "frame-00001.png").exists() and time.monotonic() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGSTOP)
    try:
        assert not (out / "frame-00050.png").exists()
        (out / "frame-00050.png").write_bytes(b"the user's")        # a fault at frame 50
    finally:
        proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=300)
    lines = err.strip().splitlines()
    assert proc.returncode == 2 and "Traceback" not in err, err
    assert lines[-1].startswith("aerotrace: ") and "appeared while it was being written" in lines[-1], lines
    assert lines[-2].endswith("50 of 61 frames finished and kept (frame-00000.png to frame-00049.png); no video "
                              "or animation written"), lines
    assert lines[-3].endswith("50/61 frames, " + lines[-3].rsplit(", ", 1)[1]), lines
    assert (out / "frame-00050.png").read_bytes() == b"the user's"
    res = run("flyover", _path(tmp_path, [0.0, 1.0]), mixed, "--out", tmp_path / "f2", "--size", "320x180",
              limit_bytes=200)
    assert "none of 11 frames finished; no video or animation written" in res.stderr, res.stderr
    assert "\r[" not in res.stderr


# ------------------------------------------------------------ 12: signals

def test_the_command_sets_its_signal_handlers_before_its_imports(tmp_path):
    """The console script's entry sets both handlers before numpy (the first
    of the slow imports) loads: a signal from then on is the command's."""
    probe = f"""
import importlib.metadata, signal, sys
seen = []
class Watch:
    def find_spec(self, name, path=None, target=None):
        if name == "numpy" and not seen:
            seen.append([signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)])
sys.meta_path.insert(0, Watch())
entry = next(e for e in importlib.metadata.entry_points(group="console_scripts") if e.name == "aerotrace")
main = entry.load()
assert "numpy" not in sys.modules, "the entry imports numpy itself"
sys.argv = ["aerotrace", "render", "--out", {str(tmp_path / 'x.txt')!r}]
status = main()
from aerotrace import stopping
print(status, all(h is stopping._on_signal for h in seen[0]))
"""
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert res.stdout.split() == ["2", "True"], (res.stdout, res.stderr)


def _catches_sigterm(pid):
    """Whether the process has its own SIGTERM handler yet (SigCgt in /proc)."""
    with open(f"/proc/{pid}/status") as f:
        caught = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt"))
    return bool(caught & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("delay", [0.0, 0.15, 0.3, 0.5, 0.8, 1.2])
def test_a_signal_at_any_moment_after_start_is_the_commands(tmp_path, mixed, delay):
    """From the moment the handlers are set (SIGTERM caught: Python's own
    start leaves it alone), a SIGINT during the imports, the scene, the
    shaders' compiling (which a signal crashed, SIGSEGV) or the trace ends
    the command with its one line and 130 (one that came during an import
    killed it by SIGINT after the line was printed)."""
    proc = started("render", mixed, "--out", tmp_path / "x.png", "--size", "2000x2000", "--samples", "2")
    deadline = time.monotonic() + 60
    while not _catches_sigterm(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.001)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err and err.strip().splitlines() == [
        "aerotrace: interrupted; no output was left half-written"], (proc.returncode, err)
    assert leftovers(tmp_path) == [] and not (tmp_path / "x.png").exists()


def test_a_signal_whose_exception_was_lost_still_stops_the_output(tmp_path):
    """Python loses the exception of a signal handled inside a finaliser;
    the staged output still refuses to finish."""
    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):                 # the handler runs here, and its exception is lost
                pass
    previous = stopping.install()
    hook, sys.unraisablehook = sys.unraisablehook, lambda unraisable: None
    try:
        target = tmp_path / "after-stop.json"
        with pytest.raises(KeyboardInterrupt):
            with staged.StagedFile(target) as part:
                Path(part.part).write_text("x")
                Finalised()
        assert not target.exists() and leftovers(tmp_path) == []
    finally:
        sys.unraisablehook = hook
        stopping.restore(previous)
        stopping._asked.clear()


# ------------------------------------------------------------ 13: fork

def _render_in_child(queue):
    try:
        aerotrace.Renderer(aerotrace.load()).render(size=(16, 9))
        queue.put("rendered")
    except UserError as exc:
        queue.put(str(exc))


def test_gl_in_a_child_forked_after_gl_is_refused_in_words(ctx):
    fork = multiprocessing.get_context("fork")
    queue = fork.Queue()
    child = fork.Process(target=_render_in_child, args=(queue,))
    child.start()
    child.join(120)
    alive = child.is_alive()
    if alive:
        child.kill()
    assert not alive, "the child hangs"
    assert "forked from one that has used it" in queue.get(timeout=10)


# ------------------------------------------------------------ 16: messages on one line

def test_newlines_in_names_and_paths_stay_on_one_line(tmp_path):
    one_line(run("render", tmp_path / "two\nlines.json", "--out", tmp_path / "x.png"), "two\\x0alines.json")
    evil = tmp_path / "evil.json"
    evil.write_text(json.dumps({**MIXED, "name": "first\nsecond\r"}))
    res = run("generate-aerodrome", "--out", tmp_path / "a\nb.json")
    assert res.returncode == 0 and len(res.stdout.strip().splitlines()) == 1 and "a\\x0ab.json" in res.stdout


# ------------------------------------------------------------ 19: one number rule for the command line and the page

@pytest.mark.parametrize("text, value", [("5", 5.0), ("-1.5e3", -1500.0), (".5", 0.5), ("+7.", 7.0)])
def test_numbers_as_text_are_decimal(text, value):
    assert checks.decimal(text) == value


@pytest.mark.parametrize("text", ["", " 5", "0x10", "inf", "nan", "1_000", "1e", "--5", "5,"])
def test_numbers_as_text_refused(text):
    with pytest.raises(ValueError):
        checks.decimal(text)


def test_the_command_line_takes_numbers_by_that_rule(tmp_path, mixed):
    one_line(run("render", mixed, "--out", tmp_path / "x.png", "--fov", "0x10"), "expected a number")
    one_line(run("render", mixed, "--out", tmp_path / "x.png", "--size", "1_000x10"), "WIDTHxHEIGHT")
    one_line(run("render", mixed, "--out", tmp_path / "x.png", "--eye", ",,5"), "X,Y,Z numbers")


def test_json_takes_no_nan(tmp_path):
    path = tmp_path / "nan.path.json"
    path.write_text('{"format": "aerotrace-path/1", "samples": [{"t": NaN, "eye": [0, 0, 1], "heading": 0, '
                    '"pitch": 0}]}')
    with pytest.raises(UserError, match="not valid JSON: NaN is not a JSON number"):
        FlightPath.load(path)


# ------------------------------------------------------------ 20-21: views and scenes that stay valid

@pytest.mark.parametrize("corners", [((-2e7, -2e7), (2e7, 2e7)), ((-50, -2e7), (50, -2e7 + 30)),
                                     ((-2e7, 2e7 - 30), (-2e7 + 60, 2e7))])
def test_a_map_at_the_coordinate_limit_has_valid_views(tmp_path, corners):
    (x0, y0), (x1, y1) = corners
    doc = {"format": contract.MAP_FORMAT, "polylines": [
        {"points": [[x0, y0], [x1, y1]], "width": 1.0, "color": "#ffffff"}]}
    path = tmp_path / "edge.json"
    path.write_text(json.dumps(doc))
    sc = build.load(path)
    for cam in [sc.default_camera(), *viewpoints.viewpoints(sc).values()]:
        cam.validate()
    assert run("render", path, "--out", tmp_path / "edge.png", "--size", "32x18").returncode == 0


def test_a_loaded_scenes_arrays_cannot_be_changed(mixed):
    sc = build.load(mixed)
    for array in (sc.table.p1, sc.table.color, sc.grid.index, sc.map.polylines[0].points):
        with pytest.raises(ValueError, match="read-only"):
            array[...] = np.nan if array.dtype.kind == "f" else 0
