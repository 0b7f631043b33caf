"""The world sweep (aerotrace bench --world): its sample, its measures and
its summary; and a small sweep where bluesky-navdata is installed."""

import itertools
import zipfile

import numpy as np
import pytest
from PIL import Image

from aerotrace import cache
from aerotrace.bench import world
from aerotrace.sources import world as world_data


def test_painted_share_counts_pixels_far_from_sky_and_ground(tmp_path):
    doc = {"sky": "#9cc3e6", "background": "#5d7a3c"}
    pixels = np.zeros((10, 10, 3), np.uint8)
    pixels[:4] = (0x9c, 0xc3, 0xe6)              # sky
    pixels[4:] = (0x5d + 10, 0x7a - 10, 0x3c)    # ground, a little off (its texture)
    pixels[8:, :5] = (240, 240, 235)             # paint: 10 pixels
    pixels[9, 5:] = (80, 80, 80)                 # asphalt: 5 pixels
    Image.fromarray(pixels).save(tmp_path / "p.png")
    assert world.painted_share(tmp_path / "p.png", doc) == pytest.approx(0.15)


def test_the_summary_takes_medians_p90s_and_reasons():
    rows = [{"status": 0, "first_s": s, "cached_s": s / 2, "first_mb": 100.0 + s, "cached_mb": 90.0, "painted": 0.1}
            for s in range(1, 11)] + [{"status": 2, "reason": "has nothing to draw"}] * 2
    s = world.summary(rows)
    assert (s["airports"], s["opened"], s["refused"]) == (12, 10, 2) and s["reasons"] == {"has nothing to draw": 2}
    assert s["first_s"] == {"median": 5.5, "p90": pytest.approx(9.1), "max": 10.0}
    assert world._reason("aerotrace: bluesky-navdata:XNOL: airport XNOL (No lines) has nothing to draw: no runways") \
        == "airport has nothing to draw: no runways"


@pytest.fixture
def index():
    pytest.importorskip("bluesky", reason="the world's airports need the optional bluesky-navdata package")
    return world_data.airports()


def test_the_sample_is_seeded_and_ends_with_the_largest(index):
    a, b = world.sample(20, 3), world.sample(20, 3)
    assert a == b and a != world.sample(20, 4) and len(a) == 20 + world.LARGEST and len(set(a)) == len(a)
    sizes = [index[c][1] - index[c][0] for c in a[20:]]
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] >= np.percentile(
        [e - s for s, e in index.values()], 99.9)
    assert len(index) > 30_000 and "LFPG" in index and "EDDM" in index


def test_a_small_sweep_opens_each_airport_twice(index, monkeypatch):
    monkeypatch.setattr(world, "LARGEST", 0)
    monkeypatch.setattr(world, "sample", lambda n, seed: ["EKKA", "EBSW"][:n])
    said = []
    report = world.run(2, out=said.append)
    rows = report["rows"]
    assert [r["icao"] for r in rows] == ["EKKA", "EBSW"] and all(r["status"] == 0 for r in rows), rows
    assert all(r["cached_s"] > 0 and 50 < r["first_mb"] < 1000 and 0 < r["painted"] < 1 for r in rows), rows
    assert len(said) == 2 and report["summary"]["opened"] == 2


def test_an_airport_is_read_from_the_pieces_the_index_keeps(tmp_path, monkeypatch):
    """The index keeps the uncompressed file in pieces, each compressed on its
    own: an airport read from them is the zip's own text, across a piece's
    end too, and where a piece is missing the zip is read instead."""
    text = "I\n1000 Version\n\n" + "".join(
        f"1 10 0 0 X{i:03d} Field {i}\n" + "".join(f"100 30 1 0 0.25 0 2 0 {i}{j} 48.0 11.0 0 0 2 0 0 0 "
                                                   f"{j} 48.01 11.0 0 0 2 0 0 0\n" for j in range(i % 7)) + "\n"
        for i in range(60)) + "99\n"
    archive = tmp_path / "apt.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("apt.dat", text)
    monkeypatch.setattr(world_data, "_archive", lambda: archive)
    monkeypatch.setattr(world_data, "CHUNK", 500)
    index = world_data.airports()
    assert len(index) == 60
    with zipfile.ZipFile(archive) as z:
        pieces = world_data._index(z, "apt.dat")[1]
    assert len(pieces) > 10 and pieces[-1] == len(text)
    own = {code: list(itertools.takewhile(lambda line: line != "99", text[start:end].splitlines())) + ["99"]
           for code, (start, end) in index.items()}
    assert [world_data.apt_lines(code)[0] for code in index] == list(own.values())
    (cache.folder() / world_data._piece("apt.dat", pieces[3])).unlink()
    assert [world_data.apt_lines(code)[0] for code in index] == list(own.values())
