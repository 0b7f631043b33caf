"""The flying camera's logic: no window needed."""

import math

import numpy as np
import pytest

from aerotrace import data
from aerotrace.flight import controls as flight
from aerotrace.camera import Camera
from aerotrace.flight.controls import Flight, Inputs


def level(height=3.0, heading=0.0):
    return Flight(position=(0.0, 0.0, height), heading=heading, pitch=0.0)


def test_speed_scales_with_height():
    for h in (3.0, 30.0, 3000.0):
        f = level(h).step(1.0, Inputs(forward=1))
        assert f.position[0] == pytest.approx(h)       # one height per second at speed x1
    fast = level(10.0).step(1.0, Inputs(forward=1, fast=True))
    assert fast.position[0] == pytest.approx(10.0 * flight.FAST)
    slower = level(10.0).step(0.0, Inputs(scroll=-2))
    assert slower.speed == pytest.approx(flight.SCROLL_STEP ** -2)


def test_never_below_the_plane():
    f = level(1.0)
    for _ in range(50):
        f = f.step(0.5, Inputs(up=-1))
    assert f.height == flight.MIN_HEIGHT
    dive = Flight(position=(0, 0, 2.0), heading=0, pitch=-80).step(10.0, Inputs(forward=1))
    assert dive.height == flight.MIN_HEIGHT


def test_strafe_and_climb_directions():
    f = level(10.0, heading=90.0)        # facing north
    right = f.step(1.0, Inputs(right=1))
    assert right.position[0] == pytest.approx(10.0) and abs(right.position[1]) < 1e-9
    up = f.step(1.0, Inputs(up=1))
    assert up.height == pytest.approx(20.0)


def test_mouse_look_and_pitch_clamp():
    f = level().step(0.0, Inputs(look_dx=100, look_dy=-100))
    assert f.heading == pytest.approx(360 - 100 * flight.MOUSE_DEGREES)
    assert f.pitch == pytest.approx(100 * flight.MOUSE_DEGREES)
    assert level().step(0.0, Inputs(look_dy=-10_000)).pitch == flight.MAX_PITCH


def test_key_table_feeds_axes_and_help():
    assert flight.axes_from_keys({"W", "D"}) == {"forward": 1.0, "right": 1.0, "up": 0.0}
    assert flight.axes_from_keys({"W", "S", "Q"}) == {"forward": 0.0, "right": 0.0, "up": -1.0}
    text = "\n".join(flight.help_lines())
    for key, *_ in flight.MOVE_KEYS + flight.ACTION_KEYS:
        assert key in text


def test_camera_round_trip():
    cam = Camera(eye=(10.0, -5.0, 40.0), look_at=(60.0, 45.0, 0.0), fov=50.0)
    f = Flight.from_camera(cam)
    back = f.camera()
    d1 = np.subtract(cam.look_at, cam.eye)
    d2 = np.subtract(back.look_at, back.eye)
    assert np.allclose(d1 / np.linalg.norm(d1), d2 / np.linalg.norm(d2))
    assert back.eye == cam.eye and back.fov == 50.0
    assert f.heading == pytest.approx(45.0) and f.pitch == pytest.approx(-math.degrees(math.atan2(40, 50 * 2 ** 0.5)))


def test_flight_path_round_trip_and_interpolation(tmp_path):
    from aerotrace.flight.flightpath import FlightPath
    p = FlightPath()
    p.record(0.0, Flight(position=(0, 0, 10), heading=350, pitch=0))
    p.record(2.0, Flight(position=(20, 0, 10), heading=10, pitch=-10))
    mid = p.at(1.0)
    assert mid.position == (10.0, 0.0, 10.0) and mid.heading == pytest.approx(0.0) and mid.pitch == -5.0
    path = tmp_path / "p.json"
    path.write_text(p.to_json())
    assert FlightPath.load(path).samples == p.samples


def test_bundled_path_is_the_builders():
    from aerotrace.flight.flightpath import FlightPath, approach_and_taxi
    shipped = FlightPath.load(data.path("approach-taxi.path.json"))
    fresh = approach_and_taxi()
    assert len(shipped.samples) == len(fresh.samples)
    assert np.allclose([s[1] for s in shipped.samples], [s[1] for s in fresh.samples], atol=1e-3)
    assert min(s[1][2] for s in shipped.samples) >= flight.MIN_HEIGHT


@pytest.mark.parametrize("text, words", [
    ("{}", "not a flight path"),
    ('{"format": "aerotrace-path/1", "samples": []}', "at least one sample"),
    ('{"format": "aerotrace-path/1", "samples": [{"t": 0, "eye": [0, 0, -1], "heading": 0, "pitch": 0}]}',
     "above the plane"),
    ('{"format": "aerotrace-path/1", "samples": [{"t": 1, "eye": [0, 0, 1], "heading": 0, "pitch": 0},'
     '{"t": 0, "eye": [0, 0, 1], "heading": 0, "pitch": 0}]}', "must not decrease"),
])
def test_bad_paths(tmp_path, text, words):
    from aerotrace.errors import UserError
    from aerotrace.flight.flightpath import FlightPath
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(UserError, match=words):
        FlightPath.load(path)


def test_dynamic_resolution_holds_the_budget_and_refines_at_rest():
    from aerotrace.flight import resolution
    r = resolution.Resolution(target_fps=30.0)
    budget = 1000.0 / 30.0
    scale = 1.0
    for _ in range(20):                     # a frame costs 4x the budget at full resolution
        ms = 4 * budget * scale ** 2
        scale = r.next(ms, scale, moving=True)
    assert 0.4 <= scale <= 0.5              # sqrt(0.9 / 4) = 0.47, in steps of 1/16
    assert scale % resolution.STEP == 0
    assert r.next(4 * budget * scale ** 2, scale, moving=False) == 1.0     # at rest: the full picture
    for _ in range(50):                     # a frame far over budget even at the smallest scale
        scale = r.next(50 * budget, scale, moving=True)
    assert scale == resolution.MIN_SCALE
    for _ in range(50):                     # a cheap frame: back to full resolution
        scale = r.next(0.1 * budget, scale, moving=True)
    assert scale == 1.0
    assert resolution.traced_size((1280, 720), 0.5) == (640, 360)
    assert resolution.traced_size((3, 3), 0.25) == (1, 1)


def test_forward_from_a_viewpoint_moves_on_and_turns():
    from aerotrace.camera import Camera
    from aerotrace.flight.flightpath import forward_from
    path = forward_from(Camera(eye=(0.0, 0.0, 10.0), look_at=(100.0, 0.0, 0.0)), seconds=2.0)
    start, end = path.at(0.0), path.at(2.0)
    assert path.duration == 2.0 and end.position[0] > start.position[0] + 10.0
    assert abs(((end.heading - start.heading + 180) % 360 - 180) - 4.0) < 1e-6
