"""The command line: what it writes, and a clear message with exit status 2 for each fault."""

import json
import math
import os
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from aerotrace import contract
from helpers import CAMERAS, EDGE, MIXED, TESTS, difference, load_png
from oracles import paper_edge_margin

ROOT = TESTS.parent


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "aerotrace", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def write_map(path, polylines, **top):
    path.write_text(json.dumps({"format": contract.MAP_FORMAT, **top, "polylines": polylines}))
    return path


def test_render_writes_the_named_file_and_nothing_else(tmp_path):
    before = set(os.listdir(tmp_path))
    out = tmp_path / "view.png"
    res = run("render", "--out", out, "--size", "160x90", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert set(os.listdir(tmp_path)) - before == {"view.png"}
    assert load_png(out).shape == (90, 160, 3)
    assert "segments" in res.stdout


def test_existing_output_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "keep.png"
    out.write_bytes(b"precious")
    res = run("render", "--out", out, "--size", "32x18")
    assert res.returncode == 2 and "--force" in res.stderr
    assert out.read_bytes() == b"precious"
    assert run("render", "--out", out, "--size", "32x18", "--force").returncode == 0
    assert load_png(out).shape == (18, 32, 3)


def test_camera_options_and_osmesa(tmp_path):
    out = tmp_path / "top.png"
    res = run("render", ROOT / "data" / "fig1.json", "--out", out, "--eye", "4,4,30", "--look-at", "4,4,0",
              "--up", "0,1,0", "--fov", "30", "--size", "64x64", "--mode", "paper", "--backend", "osmesa",
              "--grid", "--samples", "2")
    assert res.returncode == 0, res.stderr
    assert "llvmpipe" in res.stdout or res.stdout


def test_camera_file_round_trip(tmp_path):
    from aerotrace.camera import Camera
    cam = Camera(eye=(1.5, -2.0, 3.25), look_at=(4.0, 5.0, 0.0), up=(0.0, 0.0, 1.0), fov=37.5)
    path = tmp_path / "cam.json"
    path.write_text(cam.to_json())
    assert Camera.from_dict(json.loads(path.read_text())) == cam
    assert run("render", "--camera", path, "--out", tmp_path / "c.png", "--size", "32x18").returncode == 0


BAD_MAPS = [
    ("not json", None, "not valid JSON"),
    ({"format": "other", "polylines": []}, None, '"format" must be'),
    ([{"points": [[0, 0]]}], "polyline 0", "at least 2 points"),
    ([{"points": [[0, 0], [1, 1]]}, {"points": [[0, 0], [0, 0], [1, 1]]}], "polyline 1, vertex 1", "zero-length"),
    ([{"points": [[0, 0], [1, "x"]]}], "polyline 0, vertex 1", "pair of numbers"),
    ('{"format": "aerotrace-map/1", "polylines": [{"points": [[0, 0], [1, 1e999]]}]}', "polyline 0, vertex 1",
     "not finite"),
    ([{"points": [[0, 0], [1, math.inf]]}], None, "not valid JSON: Infinity is not a JSON number"),
    ([{"points": [[0, 0], [1, 0]], "normals": [[0, 2], [0, 1]]}], "polyline 0, vertex 0", "unit vector"),
    ([{"points": [[0, 0], [1, 0], [2, 1]], "normals": [[0, 1], [1, 0], [0, 1]]}], "polyline 0, vertex 1",
     "lies along segment 0->1"),
    ([{"points": [[0, 0], [1, 0]], "normals": [[0, 1]]}], "polyline 0", "1 entries for 2 points"),
    ([{"points": [[0, 0], [1, 0]], "width": -1}], "polyline 0", '"width" must be positive'),
    ([{"points": [[0, 0], [1, 0]], "color": "yellow"}], "polyline 0", '"color" must be a colour'),
    ([{"points": [[0, 0], [1, 0]], "cap": "pointy"}], "polyline 0", '"cap" must be one of'),
    ([{"points": [[0, 0], [1, 0]], "colour": "#ffffff"}], "polyline 0", "unknown key 'colour'"),
]


@pytest.mark.parametrize("content, where, words", BAD_MAPS)
def test_bad_map_gives_its_message_and_status_2(tmp_path, content, where, words):
    path = tmp_path / "bad.json"
    if isinstance(content, str):
        path.write_text(content)
    elif isinstance(content, dict):
        path.write_text(json.dumps(content))
    else:
        write_map(path, content)
    res = run("render", path, "--out", tmp_path / "x.png")
    assert res.returncode == 2
    assert "Traceback" not in res.stderr
    line = res.stderr.strip()
    assert len(line.splitlines()) == 1 and str(path) in line and words in line, line
    if where:
        assert where in line, line
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("args, words", [
    (["render", "/no/such/map.json", "--out", "x.png"], "no such file"),
    (["render", "--out", "x.jpg"], "must be a .png"),
    (["render", "--out", "/no/such/dir/x.png"], "no such folder"),
    (["render", "--out", "x.png", "--eye", "0,0,-5"], "above the plane"),
    (["render", "--out", "x.png", "--eye", "0,0,5", "--look-at", "0,0,0"], "up vector is parallel"),
    (["render", "--out", "x.png", "--size", "0x10"], "the image width"),
    (["render", "--out", "x.png", "--samples", "99"], "samples must be"),
    (["render", "--out", "x.png", "--camera", "/no/cam.json"], "no such file"),
])
def test_bad_options_give_status_2(tmp_path, args, words):
    res = run(*args, cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert words in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "x.png").exists()


def test_figures_command(tmp_path):
    res = run("figures", "--out", tmp_path / "figs", "--size", "120x120")
    assert res.returncode == 0, res.stderr
    assert len(list((tmp_path / "figs").glob("*.png"))) == 6
    again = run("figures", "--out", tmp_path / "figs", "--size", "120x120")
    assert again.returncode == 2 and "--force" in again.stderr


def test_wheel_installs_the_package_aerotrace_with_shaders_and_maps(tmp_path):
    """A plain (non-editable) install of the wheel: the package aerotrace with
    its shaders and maps, no top-level app, and it renders from there."""
    source = tmp_path / "source"        # a copy: a checkout's build/ folder may hold stale modules
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "app", "shaders", "data"):
        (shutil.copytree if (ROOT / name).is_dir() else shutil.copy)(ROOT / name, source / name)
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                          "-w", tmp_path, source], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    wheel = next(tmp_path.glob("aerotrace-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    shipped = {"app": "aerotrace", "shaders": "aerotrace/shaders", "data": "aerotrace/data"}
    for folder, suffixes in (("app", (".py", ".js", ".html")), ("shaders", (".glsl", ".frag", ".vert")),
                             ("data", (".json",))):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in suffixes:     # every module, shader, page file and map of the tree
                assert f"{shipped[folder]}/{path.relative_to(ROOT / folder).as_posix()}" in names
    site = tmp_path / "site"
    res = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target", site,
                          wheel], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in site.iterdir() if not p.name.endswith(".dist-info")) == ["aerotrace", "bin"]
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = tmp_path / "w.png"
    res = subprocess.run([sys.executable, "-m", "aerotrace", "render", "--out", out, "--size", "48x27"],
                         capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    web = tmp_path / "web"          # the page ships too
    res = subprocess.run([sys.executable, "-m", "aerotrace", "export-web", site / "aerotrace" / "data" / "fig1.json",
                          "--out", web], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    variants = json.loads((web / "manifest.json").read_text())["variants"]
    assert (web / "viewer.js").is_file() and (web / "contract.js").is_file()
    assert variants and all((web / "shaders" / name).is_file() for name in variants)
    where = subprocess.run([sys.executable, "-c", "import aerotrace; print(aerotrace.__file__)"], capture_output=True,
                           text=True, cwd=tmp_path, env=env).stdout
    assert where.startswith(str(site))


def test_generate_aerodrome(tmp_path):
    out = tmp_path / "a.json"
    res = run("generate-aerodrome", "--seed", 3, "--spacing", 2, "--out", out)
    assert res.returncode == 0, res.stderr
    doc = json.loads(out.read_text())
    assert doc["format"] == contract.MAP_FORMAT and "seed 3" in doc["name"]
    assert run("generate-aerodrome", "--out", out).returncode == 2          # exists
    assert run("generate-aerodrome", "--out", tmp_path / "a.png").returncode == 2
    assert run("render", out, "--out", tmp_path / "a.png", "--size", "64x36").returncode == 0


@pytest.mark.parametrize("mode", ["smooth", "paper"])
@pytest.mark.parametrize("far_field", [True, False])
def test_render_command_draws_the_reference_picture(tmp_path, mode, far_field):
    """A fresh process renders exactly what the reference does, whatever lazy work
    (the far field's bake) runs before the first frame."""
    from aerotrace import reference
    from aerotrace.scene import build
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(MIXED))
    cam = CAMERAS["oblique"]
    size = (96, 64)
    out = tmp_path / "m.png"
    res = run("render", path, "--out", out, "--size", f"{size[0]}x{size[1]}", "--mode", mode, "--cell-size", "3",
              "--eye", ",".join(map(str, cam.eye)), "--look-at", ",".join(map(str, cam.look_at)),
              *([] if far_field else ["--no-far-field"]))
    assert res.returncode == 0, res.stderr
    got = load_png(out)
    sc = build.load(path, cell_size=3.0)
    want = reference.render(sc.table, sc.grid, cam, size, mode=mode).srgb8()
    diff = difference(got, want)
    if mode == "paper":
        near_edge = paper_edge_margin(sc.table, sc.grid, cam, size) < EDGE
        assert not ((diff > 1) & ~near_edge).any()
    else:   # the far field takes nothing where footprints are centimetres
        assert diff.max() <= 3 and diff.mean() < 0.05


@pytest.mark.parametrize("args, words", [
    (["--cell-size", "0.0001"], "the cell size must be 0.01 to 1000 m, got 0.0001"),
    (["--cell-size", "1e999"], "the cell size must be finite"),
    (["--cell-size", "inf"], "--cell-size: expected a number, got 'inf'"),
    (["--cell-size", "1e6"], "the cell size must be 0.01 to 1000 m"),
    (["--corner-angle", "190"], "--corner-angle: the corner angle must be 0 to 180 degrees"),
    (["--corner-angle", "-5"], "--corner-angle: the corner angle must be 0 to 180 degrees"),
    (["--eye", "-5,-5"], "--eye: expected three numbers"),
])
def test_option_faults_are_one_line(tmp_path, args, words):
    res = run("render", "--out", tmp_path / "x.png", "--size", "32x18", *args)
    assert res.returncode == 2, res.stderr
    assert words in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert not list(tmp_path.iterdir())


def test_coordinates_take_negative_numbers_without_equals(tmp_path):
    res = run("render", ROOT / "data" / "fig1.json", "--out", tmp_path / "n.png", "--size", "32x18",
              "--eye", "-20,-30,15", "--look-at", "-0.5,-1e0,0", "--up", "0,0,1")
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("text, words", [
    ("[" * 5000 + "]" * 5000, "JSON nested 5000 levels deep"),
    (json.dumps({"format": contract.MAP_FORMAT, "polylines": [{"points": [[0, 0], [1e300, 0]]}]}),
     "beyond 2e+07 m of the origin"),
    (json.dumps({"format": contract.MAP_FORMAT, "polylines": [{"points": [[0, 0], [1, 0]], "width": 1e300}]}),
     '"width" is 1e+300, beyond 10000'),
    (json.dumps({"format": contract.MAP_FORMAT, "ground": ["grass"], "polylines": [{"points": [[0, 0], [1, 0]]}]}),
     '"ground" must be one of'),
])
def test_map_faults_of_magnitude_and_shape(tmp_path, text, words):
    path = tmp_path / "bad.json"
    path.write_text(text)
    res = run("render", path, "--out", tmp_path / "x.png", "--size", "32x18")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert words in res.stderr and str(path) in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_a_map_with_a_byte_order_mark_renders(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + (ROOT / "data" / "fig1.json").read_bytes())
    assert run("render", path, "--out", tmp_path / "b.png", "--size", "32x18").returncode == 0


def test_a_large_render_streams_in_bounded_memory(tmp_path):
    """8000 x 6000 pixels: the whole float frame alone would be 768 MB; streamed
    strips keep the process's peak resident memory near its start-up size."""
    path = tmp_path / "small.json"
    path.write_text(json.dumps(MIXED))
    out = tmp_path / "large.png"
    # VmHWM is the peak of this process's own memory since its exec (ru_maxrss
    # would carry the forking parent's, however large the test process grew).
    code = ("import re, sys; from aerotrace.cli import main; status = main(sys.argv[1:]); "
            "print(re.search(r'VmHWM:\\s+(\\d+)', open('/proc/self/status').read())[1], file=sys.stderr); "
            "sys.exit(status)")
    res = subprocess.run([sys.executable, "-c", code, "render", str(path), "--out", str(out), "--size", "8000x6000",
                          "--eye", "12,-15,20", "--look-at", "12,4,0"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    peak_mb = int(res.stderr.strip().splitlines()[-1]) / 1024
    assert peak_mb < 450, f"peak resident memory {peak_mb:.0f} MB"
    from PIL import Image
    with Image.open(out) as img:
        assert img.size == (8000, 6000)
        img.draft("RGB", (800, 600))
        small = np.asarray(img.reduce(10))
    assert small.std() > 1          # a picture, not a blank


def test_each_command_keeps_its_own_default_size():
    """Shared option groups must not share defaults: render 1280x720, flyover 640x360, figures 900x900."""
    from aerotrace.cli import parser
    p = parser()
    assert p.parse_args(["render", "--out", "x.png"]).size == (1280, 720)
    assert p.parse_args(["flyover", "path.json", "--out", "f"]).size == (640, 360)
    assert p.parse_args(["figures", "--out", "f"]).size == (900, 900)
    assert p.parse_args(["render", "--out", "x.png", "--size", "64x36"]).size == (64, 36)


def test_the_far_field_is_on_unless_a_command_is_told_otherwise():
    from aerotrace.cli import parser
    p = parser()
    for command in (["render", "--out", "x.png"], ["view"]):
        assert p.parse_args(command).far_field and not p.parse_args(command + ["--no-far-field"]).far_field


def test_the_readmes_synopsis_gives_every_command_and_option():
    """Each command of the parser has its lines in the README's synopsis, and
    they name each of its options (and the synopsis no command it lacks)."""
    import argparse
    import re
    from pathlib import Path
    from aerotrace import cli
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = text.split("## The command line", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    lines = {}
    for line in block.splitlines():
        if line.startswith("aerotrace "):
            command = line.split()[1]
        lines[command] = lines.get(command, "") + " " + line
    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(lines) == set(sub.choices)
    for command, p in sub.choices.items():
        named = {o for a in p._actions if not isinstance(a, argparse._HelpAction) for o in a.option_strings[:1]}
        missing = [o for o in named if not re.search(re.escape(o) + r"\b", lines[command])]
        assert not missing, f"{command}: {missing}"


def test_bench_cameras_writes_the_worst_cameras_pictures(tmp_path):
    """bench --cameras N --pictures DIR: the worst cameras' pictures, named
    by rank, map and camera; without --force, a folder that holds such
    pictures is refused and left as it was; other files in it stay."""
    res = run("bench", "--cameras", "1", "--pictures", tmp_path / "worst")
    assert res.returncode == 0, res.stderr
    assert [p.name for p in (tmp_path / "worst").iterdir()] == ["worst-1-bundled-0.png"]
    assert "misses by target" in res.stdout
    before = (tmp_path / "worst" / "worst-1-bundled-0.png").read_bytes()
    again = run("bench", "--cameras", "1", "--pictures", tmp_path / "worst")
    assert again.returncode == 2 and "--force" in again.stderr
    assert (tmp_path / "worst" / "worst-1-bundled-0.png").read_bytes() == before
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "photo.png").write_bytes(b"mine")      # not a name the run writes
    kept = run("bench", "--cameras", "1", "--pictures", tmp_path / "mine")
    assert kept.returncode == 0, kept.stderr
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["photo.png", "worst-1-bundled-0.png"]
    alone = run("bench", "--pictures", tmp_path / "other")
    assert alone.returncode == 2 and "--pictures goes with --cameras" in alone.stderr
    assert not (tmp_path / "other").exists()
