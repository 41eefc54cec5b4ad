"""Procedural occlusion scenarios for the x-z tracker: ordinary ``scenarios/xz``-style TOML files from a seed.

:func:`scenario_text` draws one scenario from a generator seed (deterministic:
the same seed gives the same text byte for byte), :func:`write_split` writes a
numbered split of them. Every scenario uses the shipped Kinect-on-a-table rig
(a camera ``camera_height_m`` above the floor, looking along +y) and the
target (id ``"target"``) walks across the view at depth ``y`` in
[2.4, 4.0] m. A layout is drawn from :data:`LAYOUTS`:

* ``walk`` -- nobody in the way (a person may walk behind the target);
* ``person_passes`` -- a person walks across in front of the target, timed to
  cover it in mid-scenario (partial -> full -> reappearance, Fig. 23);
* ``static`` -- a box or pillar between the camera and the target's path
  (short ones hide it partly, tall ones fully, Fig. 24);
* ``nested`` -- a person passes in front, and a second, nearer person passes
  in front of that one (Fig. 25);
* ``crossing`` -- a person crosses at a similar depth (0.4-0.7 m nearer, Fig. 20).

Each other person wears the target's shirt and trousers with probability
:data:`SAME_SHIRT_P` (a same-clothes distractor); the light dims (or brightens)
with probability :data:`LIGHTING_P`. Heights, widths, speeds, directions and
colours are random. A draw whose preview warnings (:func:`scenarios.authoring.checks.indoor_warnings`:
the target not fully in view in the first frame, a body through a wall, an
occluder or another body) are not empty is redrawn (up to :data:`MAX_TRIES`
times, each from the seed and the attempt number), so every written file loads
with :func:`scenarios.datasets.loader.load_scenario` and previews without a
warning. The description states the occlusion the preview's visibility
timeline measured, not the one intended.

Splits (disjoint generator-seed ranges, see :data:`SPLITS`): ``tune`` for
choosing parameters, ``heldout`` for the reported figures only.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

LAYOUTS = ("walk", "person_passes", "static", "nested", "crossing")
LAYOUT_P = (0.1, 0.3, 0.25, 0.15, 0.2)
"""Probabilities of the layouts (occlusion-heavy on purpose: that is what the tracker is about)."""
SAME_SHIRT_P = 0.25
"""Probability that another person is dressed exactly like the target."""
LIGHTING_P = 0.3
"""Probability of a sudden lighting change."""
DURATION_S = 4.0
"""Length of every generated scenario (s): 120 frames at 30 fps."""
FPS = 30.0
MAX_TRIES = 20
"""Redraws before a seed is given up (an ``InputError`` naming it)."""
SPLITS = {"tune": 100_000, "heldout": 200_000}
"""Split name -> first generator seed; scenario ``i`` of a split has seed ``first + i`` (ranges of 100 000)."""
HFOV_DEG = 70.6
SHIRTS = [(0.75, 0.15, 0.15), (0.2, 0.3, 0.75), (0.2, 0.55, 0.25), (0.85, 0.75, 0.2), (0.55, 0.25, 0.6),
          (0.9, 0.5, 0.15), (0.15, 0.6, 0.65), (0.85, 0.85, 0.85), (0.25, 0.25, 0.25), (0.6, 0.45, 0.3)]
PANTS = [(0.15, 0.15, 0.35), (0.2, 0.2, 0.2), (0.3, 0.25, 0.2), (0.35, 0.3, 0.25), (0.1, 0.1, 0.1),
         (0.4, 0.4, 0.45)]
BOX_COLORS = [(0.45, 0.35, 0.25), (0.6, 0.6, 0.62), (0.3, 0.35, 0.45), (0.7, 0.65, 0.5)]


def split_seeds(split: str, n: int, start: int = 0) -> list[int]:
    """The generator seeds of scenarios ``start .. start + n - 1`` of ``split`` (see :data:`SPLITS`)."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; have: {', '.join(SPLITS)}")
    if not (0 <= start and 0 <= n and start + n <= 100_000):
        raise ValueError("a split has at most 100000 scenarios")
    return [SPLITS[split] + start + i for i in range(n)]


def _rgb(c) -> str:
    return "[" + ", ".join(f"{float(v):.3f}" for v in c) + "]"


def _vec(v) -> str:
    return "[" + ", ".join(f"{float(x):.3f}" for x in v) + "]"


def _person(rng, pid: str, start, heading: float, speed: float, shirt, pants, t0: float = 0.0) -> dict:
    return {"id": pid, "height_m": float(rng.uniform(1.55, 1.95)), "shoulder_width_m": float(rng.uniform(0.4, 0.5)),
            "shirt": shirt, "pants": pants, "start": start, "heading": heading, "speed": speed, "t0": t0}


def _clothes(rng, target_shirt):
    """A shirt unlike the target's and random trousers."""
    others = [s for s in SHIRTS if np.abs(np.subtract(s, target_shirt)).sum() > 0.3]
    return others[rng.integers(len(others))], PANTS[rng.integers(len(PANTS))]


def _passer(rng, pid: str, y: float, x_hit: float, t_hit: float, speed: float, direction: int, clothes) -> dict:
    """A person at depth ``y`` walking in ``direction`` (+1: +x) who is at ``x_hit`` at time ``t_hit``."""
    x0 = x_hit - direction * speed * t_hit
    return _person(rng, pid, (x0, y), 0.0 if direction > 0 else 180.0, speed, *clothes)


def draw(seed: int, attempt: int = 0) -> dict:
    """Draw ``attempt`` of generator ``seed`` as a plain dict (see the module docstring): ``layout``,
    ``camera_height`` (m), ``people`` (the target first; ``start`` (x, y) m, ``heading`` deg, ``speed`` m/s,
    colours 0..1), ``occluders``, ``lighting`` (None or ``t`` s, ``gain``, ``color``, ``ramp`` s)."""
    rng = np.random.default_rng([int(seed), int(attempt)])
    cam_h = float(rng.uniform(0.9, 1.15))
    yt = float(rng.uniform(2.4, 4.0))
    half_view = yt * math.tan(math.radians(HFOV_DEG / 2))
    # the whole path inside the view, the body's edge 0.2 m inside it at both ends
    speed = float(rng.uniform(0.3, min(0.8, 2 * (half_view - 0.45) / DURATION_S)))
    d = int(rng.choice([-1, 1]))
    path = speed * DURATION_S
    margin = min(0.35, max(0.0, half_view - 0.45 - path / 2))
    x0 = -d * path / 2 + float(rng.uniform(-margin, margin))
    shirt, pants = SHIRTS[rng.integers(len(SHIRTS))], PANTS[rng.integers(len(PANTS))]
    people = [_person(rng, "target", (x0, yt), 0.0 if d > 0 else 180.0, speed, shirt, pants)]
    layout = str(rng.choice(LAYOUTS, p=LAYOUT_P))
    x_at = lambda t: x0 + d * speed * t  # the target's x (m) at time t (s)

    def clothes():
        return (shirt, pants) if rng.random() < SAME_SHIRT_P else _clothes(rng, shirt)

    occluders = []
    t_hit = float(rng.uniform(1.4, 2.6))
    if layout in ("person_passes", "nested"):
        yo = float(rng.uniform(1.3, yt - 0.8))
        people.append(_passer(rng, "occluder", yo, x_at(t_hit) * yo / yt, t_hit, float(rng.uniform(0.5, 1.0)),
                              int(rng.choice([-1, 1])), clothes()))
        if layout == "nested":
            y2 = float(rng.uniform(0.9, yo - 0.35)) if yo > 1.3 else 0.9
            t2 = t_hit + float(rng.uniform(-0.3, 0.3))
            o = people[-1]
            xo = o["start"][0] + (1 if o["heading"] == 0.0 else -1) * o["speed"] * t2
            people.append(_passer(rng, "occluder2", y2, xo * y2 / yo, t2, float(rng.uniform(0.5, 1.0)),
                                  int(rng.choice([-1, 1])), clothes()))
    elif layout == "crossing":
        yc = yt - float(rng.uniform(0.4, 0.7))
        people.append(_passer(rng, "occluder", yc, x_at(t_hit) * yc / yt, t_hit, float(rng.uniform(0.4, 0.9)), -d,
                              clothes()))
    elif layout == "static":
        yo = float(rng.uniform(1.4, yt - 0.7))
        tall = rng.random() < 0.6
        occluders.append({"kind": "box" if rng.random() < 0.75 else "pillar", "id": "obstacle",
                          "position": (x_at(t_hit) * yo / yt, yo),
                          "size": (float(rng.uniform(0.5, 0.9)), float(rng.uniform(0.3, 0.5)),
                                   float(rng.uniform(1.6, 2.1) if tall else rng.uniform(0.9, 1.3))),
                          "radius": float(rng.uniform(0.2, 0.35)), "color": BOX_COLORS[rng.integers(len(BOX_COLORS))]})
    if layout == "walk" and rng.random() < 0.5:     # a person behind the target: a distractor, never an occluder
        yb = min(yt + float(rng.uniform(0.6, 1.0)), 5.0)
        people.append(_passer(rng, "passer", yb, x_at(t_hit) * yb / yt, t_hit, float(rng.uniform(0.4, 0.9)),
                              int(rng.choice([-1, 1])), clothes()))
    lighting = None
    if rng.random() < LIGHTING_P:
        lighting = {"t": float(rng.uniform(1.0, 3.0)), "gain": float(rng.choice([rng.uniform(0.35, 0.7),
                                                                                  rng.uniform(1.2, 1.5)])),
                    "color": (1.0, float(rng.uniform(0.75, 1.0)), float(rng.uniform(0.6, 1.0))),
                    "ramp": float(rng.choice([0.0, rng.uniform(0.2, 1.0)]))}
    return {"layout": layout, "camera_height": cam_h, "people": people, "occluders": occluders, "lighting": lighting}


def _toml(name: str, seed: int, draw: dict, description: str) -> str:
    """The TOML text of a drawn scenario (the schema of ``scenarios/xz/*.toml``)."""
    L = [f"# {name}: generated by scenarios.authoring.generate_xz (seed {seed}, layout {draw['layout']}); "
         'the person with id "target" is the one to track.',
         "[scenario]", f'name = "{name}"', f'description = "{description}"', f"duration_s = {DURATION_S}",
         f"seed = {seed % 100_000}", "", "[rig]", 'name = "kinect-table"', "[[rig.camera]]", 'name = "kinect"',
         'kind = "rgbd"', f"position_m = [0.0, 0.0, {draw['camera_height']:.3f}]", "width = 512", "height = 424",
         f"hfov_deg = {HFOV_DEG}", "vfov_deg = 60.0", "min_range_m = 0.5", "max_range_m = 4.5",
         "[rig.camera.params]", f"fps = {FPS}"]
    if draw["lighting"]:
        lt = draw["lighting"]
        L += ["[[rig.camera.params.lighting]]", f"t_s = {lt['t']:.3f}", f"gain = {lt['gain']:.3f}",
              f"color = {_rgb(lt['color'])}", f"ramp_s = {lt['ramp']:.3f}"]
    L += ["", "[room]", "x_min_m = -3.5", "x_max_m = 3.5", "y_min_m = -1.0", "y_max_m = 5.5"]
    for o in draw["occluders"]:
        L += ["", "[[occluder]]", f'id = "{o["id"]}"', f'kind = "{o["kind"]}"', f"position_m = {_vec(o['position'])}"]
        L += [f"size_m = {_vec(o['size'])}"] if o["kind"] == "box" else [
            f"radius_m = {o['radius']:.3f}", f"size_m = {_vec((1.0, 1.0, o['size'][2]))}"]
        L += [f"color = {_rgb(o['color'])}"]
    for p in draw["people"]:
        L += ["", "[[person]]", f'id = "{p["id"]}"', f"height_m = {p['height_m']:.3f}",
              f"shoulder_width_m = {p['shoulder_width_m']:.3f}", f"shirt_color = {_rgb(p['shirt'])}",
              f"pants_color = {_rgb(p['pants'])}", "[person.trajectory]", 'kind = "straight"',
              f"start_m = {_vec(p['start'])}", f"heading_deg = {p['heading']:.1f}", f"speed_mps = {p['speed']:.3f}"]
    return "\n".join(L) + "\n"


def _describe(layout: str, full_s: float, partial_s: float, same: bool, lighting: bool) -> str:
    """A description that says what the visibility timeline measured (so the preview's checks agree)."""
    what = {"walk": "the target walks across the view", "person_passes": "a person walks across in front of the target",
            "static": "the target walks past a static obstacle", "nested": "two people pass in front, one behind the other",
            "crossing": "a person crosses at a similar depth"}[layout]
    if full_s > 0:
        occ = f"the target is fully hidden for {full_s:.2f} s"
    elif partial_s > 0:
        occ = f"the target is partially occluded for {partial_s:.2f} s"
    else:
        occ = "no occlusion of the target"
    extra = ("; another person wears the same clothes" if same else "") + ("; the light changes" if lighting else "")
    return f"Generated: {what}; {occ}{extra}"


def _check(text: str, where: str):
    """``(warnings, full seconds, partial seconds)`` of a scenario text, by the preview's own checks."""
    import tomllib

    from scenarios.authoring.bodies import person_track
    from scenarios.authoring.checks import indoor_warnings
    from scenarios.authoring.visibility import camera_times, visibility_timeline
    from scenarios.authoring.preview import TRACK_HZ
    from sensors.validation import validate
    from sim.indoor.config import IndoorScenario
    from sim.indoor.frames import frame_times

    sc = validate(IndoorScenario, tomllib.loads(text), where)
    rig = sc.rig
    cam = rig.camera[0]
    tl = visibility_timeline(sc, rig, cam, [person_track(p, camera_times(sc, cam)) for p in sc.person],
                             sc.scenario.seed)
    tracks = [person_track(p, frame_times(sc.scenario.duration_s, TRACK_HZ), with_parts=False) for p in sc.person]
    dur = lambda iv: float(sum(b - a for a, b in iv))
    return indoor_warnings(sc, tracks, [tl]), dur(tl.intervals("target", "full")), dur(tl.intervals("target", "partial"))


def accepted_draw(seed: int) -> tuple[dict, list[str], float, float]:
    """``(draw, [], full s, partial s)`` of the first draw of generator ``seed`` that passes the preview's physical
    checks (see :func:`scenario_text`); an ``InputError`` if none does within :data:`MAX_TRIES`."""
    from sensors.errors import InputError

    last = []
    for attempt in range(MAX_TRIES):
        drawn = draw(seed, attempt)
        warnings, full_s, partial_s = _check(_toml(f"gen{seed}", seed, drawn, ""), f"gen{seed}")
        # the occlusion warnings compare with the description, written afterwards: only the physical ones here
        last = [w for w in warnings if "description" not in w]
        if not last:
            return drawn, last, full_s, partial_s
    raise InputError(f"generator seed {seed}", "scenario", f"no valid draw in {MAX_TRIES} tries: {last[0]}")


def scenario_text(seed: int, name: str | None = None) -> str:
    """The scenario file text drawn from generator ``seed`` (see the module docstring); ``name`` defaults to
    ``gen<seed>``. An ``InputError`` if no draw within :data:`MAX_TRIES` passes the preview's checks."""
    from sensors.errors import InputError

    name = name or f"gen{seed}"
    drawn, _, full_s, partial_s = accepted_draw(seed)
    same = any(p["shirt"] == drawn["people"][0]["shirt"] for p in drawn["people"][1:])
    text = _toml(name, seed, drawn, _describe(drawn["layout"], full_s, partial_s, same, bool(drawn["lighting"])))
    final, _, _ = _check(text, name)
    if final:   # the measured description must satisfy the preview's occlusion check too
        raise InputError(f"generator seed {seed}", "scenario.description", final[0])
    return text


def synthetic_scene(drawn: dict, n_frames: int, rng=None):
    """A drawn scenario rendered by the tiny numpy scene of :mod:`sim.synthetic.xz_scene` (boxes for people and
    obstacles, no limbs; for fast tests): ``(frames, per-frame {object id: ImageTruth})``."""
    from sim.synthetic.xz_scene import SynthPerson, render_scene

    col = lambda c: tuple(int(round(255 * v)) for v in c)
    people = [SynthPerson(p["id"], x0=p["start"][0], z0=p["start"][1],
                          vx=p["speed"] if p["heading"] == 0.0 else -p["speed"], width_m=p["shoulder_width_m"],
                          height_m=p["height_m"], shirt=col(p["shirt"]), trousers=col(p["pants"]))
              for p in drawn["people"]]
    people += [SynthPerson(o["id"], x0=o["position"][0], z0=o["position"][1],
                           width_m=o["size"][0] if o["kind"] == "box" else 2 * o["radius"], height_m=o["size"][2],
                           shirt=col(o["color"]), trousers=col(o["color"])) for o in drawn["occluders"]]
    lt = drawn["lighting"]
    light = (lambda i: lt["gain"] if i / FPS >= lt["t"] else 1.0) if lt else None
    frames, truth = render_scene(people, n_frames, fps=FPS, rng=rng, camera_height_m=drawn["camera_height"],
                                 wall_z_m=5.4, light_scale=light)
    return frames, [{g.object_id: g.image for g in t} for t in truth]


def write_split(split: str, n: int, out_dir: str | Path, start: int = 0) -> list[Path]:
    """Write scenarios ``start .. start + n - 1`` of ``split`` as ``<out_dir>/<split>_<seed>.toml`` (unchanged files
    are not rewritten); their paths, in order."""
    from sensors.atomic import atomic_write_text

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for s in split_seeds(split, n, start):
        p = out / f"{split}_{s}.toml"
        text = scenario_text(s, p.stem)
        if not p.exists() or p.read_text() != text:
            atomic_write_text(p, text)
        paths.append(p)
    return paths


def main(argv=None) -> int:
    """``python -m scenarios.authoring.generate_xz SPLIT N OUT_DIR``: write a split's first N scenarios."""
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("split", choices=list(SPLITS))
    ap.add_argument("n", type=int)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--start", type=int, default=0)
    a = ap.parse_args(argv)
    for p in write_split(a.split, a.n, a.out_dir, a.start):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
