"""The Python API: the README's example as it stands, and the API against the renderer."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import aerotrace
from aerotrace import data
from helpers import CAMERAS, MIXED, TESTS

README = TESTS.parent / "README.md"


def test_the_readme_example_runs(tmp_path):
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## Python API"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines() == ["(360, 640, 3) uint8", "3 (180, 320, 3)", "missing.json: no such file"]


def test_api_images_are_the_renderers(tmp_path):
    path = tmp_path / "mixed.json"
    path.write_text(json.dumps(MIXED))
    scene = aerotrace.load(path, cell_size=3.0)
    cam = CAMERAS["oblique"]
    from aerotrace import gpu
    from aerotrace.gpu import context
    want = gpu.Tracer(context.create("egl"), scene.table, scene.grid).render(cam, (96, 64), mode="paper", far_field=False).srgb8()
    got = aerotrace.render(scene, cam, size=(96, 64), mode="paper")
    assert got.dtype == np.uint8 and got.shape == (64, 96, 3) and np.array_equal(got, want)
    other = aerotrace.render(scene, cam, size=(96, 64), mode="paper", backend="osmesa")
    assert np.abs(other.astype(int) - want).max() <= 1


def test_the_default_camera_is_the_maps_view():
    scene = aerotrace.load(data.path("fig1.json"))
    with aerotrace.Renderer(scene) as r:
        a = r.render(size=(64, 48))
        b = r.render(scene.default_camera(64 / 48), size=(64, 48))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("call, words", [
    (lambda: aerotrace.render(size=(0, 10)), "the image width must be a whole number from 1 to 65536"),
    (lambda: aerotrace.render(size=(10, 10), samples=17), "samples must be a whole number from 1 to 16"),
    (lambda: aerotrace.render(size=(10, 10), mode="sketch"), "mode must be one of smooth, paper"),
    (lambda: aerotrace.load(corner_angle=200), "the corner angle must be 0 to 180"),
    (lambda: aerotrace.render(camera=aerotrace.Camera(eye=(0, 0, -1), look_at=(0, 1, 0)), size=(8, 8)),
     "the eye must be above the plane"),
    (lambda: aerotrace.Renderer(aerotrace.load(), backend="vulkan"), "unknown backend"),
])
def test_api_faults_raise_the_one_error(call, words):
    with pytest.raises(aerotrace.Error, match=words):
        call()
