"""Gymnasium environment benchmarks.

* ``env_person_following_step`` -- steps/s of ``PersonFollowing-v0`` (the built-in scenario: the section
  2.5 rig, a random-walking target) on one core, IR only and with the 640x480 colour camera (and, for
  reference, at ``image_size=(320, 240)``), measured in the same run; a fixed gentle action, episodes restarted with the next seed when they end.
* ``env_highway_radar_overhead`` -- the time ``HighwayRadar-v0`` (highway-v0 with the ``RadarCamera``
  observation and an OS-CFAR) adds to highway-env's own step: the same scene, seeds and actions with
  highway-env's default ``Kinematics`` observation, the two stepped alternately in one run; the figure is the median of the per-step
  ratios (a shared machine's load comes and goes within seconds).
"""

from __future__ import annotations

import time

import numpy as np

TARGET_IR_STEPS_S = 500.0
TARGET_CAMERA_STEPS_S = 30.0
TARGET_OVERHEAD = 0.20


def _steps_per_s(env, steps: int, action) -> float:
    seed = 0
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(action)
        if term or trunc:
            seed += 1
            env.reset(seed=seed)
    return steps / (time.perf_counter() - t0)


def env_person_following_step(ir_steps: int = 600, camera_steps: int = 90) -> dict:
    """IR-only and 640x480-camera steps/s of PersonFollowing-v0 (see the module docstring)."""
    from sim.indoor.frames import opencv_threads
    from sim.envs.person_following import PersonFollowingEnv

    action = np.array([0.3, 0.1], np.float32)
    with opencv_threads(1):
        with_ir = PersonFollowingEnv()
        try:
            ir = _steps_per_s(with_ir, ir_steps, action)
        finally:
            with_ir.close()
        rates = []
        for size in (None, (320, 240)):
            with_cam = PersonFollowingEnv(image=True, image_size=size)
            try:
                rates.append(_steps_per_s(with_cam, camera_steps, action))
            finally:
                with_cam.close()
        cam, cam_small = rates
    return {
        "value": ir, "unit": "steps/s", "target": f">= {TARGET_IR_STEPS_S:g} (IR only), >= {TARGET_CAMERA_STEPS_S:g} "
                                                   "(640x480 camera)",
        "meets_target": bool(ir >= TARGET_IR_STEPS_S and cam >= TARGET_CAMERA_STEPS_S),
        "camera_steps_per_s": cam, "camera_320x240_steps_per_s": cam_small, "ratio": cam / ir,
        "note": f"IR only {ir:.0f} steps/s over {ir_steps} steps; with the 640x480 camera {cam:.1f} steps/s over "
                f"{camera_steps} steps (the ray caster, one render per step; {cam_small:.0f} steps/s at "
                f"image_size=(320, 240)); ratio = camera / IR-only",
    }


def _timed_step(env) -> tuple[float, bool]:
    t0 = time.perf_counter()
    _, _, term, trunc, _ = env.step(1)                      # IDLE
    return time.perf_counter() - t0, bool(term or trunc)


def env_highway_radar_overhead(episodes: int = 4, steps: int = 6) -> dict:
    """The RadarCamera observation's share of highway-v0's step time (see the module docstring)."""
    from algorithms.detection.cfar import CFARDetector
    from sim.envs.highway_radar import make_highway_radar, make_highway_plain

    radar = make_highway_radar(detector=lambda r: CFARDetector(method="os", **r.cfar_params()))
    plain = make_highway_plain()
    ratios, per_step = [], {"radar": [], "plain": []}
    try:
        for ep in range(episodes):
            envs = {"plain": plain, "radar": radar}
            for env in envs.values():
                env.reset(seed=ep)
            for k in range(steps):
                # step by step, alternating which goes first: both see the same load
                names = ("plain", "radar") if k % 2 == 0 else ("radar", "plain")
                took, done = {}, False
                for name in names:
                    took[name], end = _timed_step(envs[name])
                    done |= end
                    per_step[name].append(took[name])
                ratios.append(took["radar"] / took["plain"])
                if done:
                    break
    finally:
        radar.close()
        plain.close()
    ratio = float(np.median(ratios))
    overhead = ratio - 1.0
    return {
        "value": 100.0 * overhead, "unit": "% over highway-v0's step", "target": f"<= {100 * TARGET_OVERHEAD:g} %",
        "meets_target": bool(overhead <= TARGET_OVERHEAD), "ratio": ratio,
        "note": f"{len(ratios)} step pairs over {episodes} episodes, same seeds and actions, alternating; "
                f"highway-v0 {np.mean(per_step['plain']) * 1e3:.0f} ms/step with Kinematics, "
                f"{np.mean(per_step['radar']) * 1e3:.0f} ms/step with RadarCamera + OS-CFAR; "
                "ratio = median over the pairs of radar / plain step time",
    }


BENCHMARKS = {"env_person_following_step": env_person_following_step,
              "env_highway_radar_overhead": env_highway_radar_overhead}
