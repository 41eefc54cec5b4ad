"""The preview's body outlines are where PyBullet puts the rendered body's links."""

from __future__ import annotations

import numpy as np

from scenarios.authoring.bodies import body_parts_local
from sim.indoor import config


def test_limb_outlines_match_the_rendered_links():
    from sim._pybullet import p
    from sim.indoor.humans import JOINTS, Human, gait_angles

    cid = p.connect(p.DIRECT)
    try:
        person = config.Person(id="x", trajectory={"kind": "stationary", "position_m": [0.0, 0.0], "heading_deg": 0.0})
        h = Human(person, cid)
        for dist in (0.3, 0.7, 1.1):  # three phases of a stride, at 1.2 m/s
            ang = gait_angles(np.array([dist]), np.array([1.2]), person.height_m)[0]
            p.resetJointStatesMultiDof(h.body, JOINTS, [[float(a)] for a in ang], physicsClientId=cid)
            parts = body_parts_local(person, np.array([dist]), np.array([1.2]))
            # parts: torso, head, neck, then per side (left, right) arm, thigh, shin
            ours = {"l_arm": parts[3], "l_thigh": parts[4], "l_shin": parts[5],
                    "r_arm": parts[6], "r_thigh": parts[7], "r_shin": parts[8]}
            boxes = [p.getAABB(h.body, i, physicsClientId=cid) for i in range(8)]
            for name, pts in ours.items():
                lo, hi = pts[0].min(axis=0), pts[0].max(axis=0)
                # the rendered link whose box is nearest ours (PyBullet numbers the links depth first)
                err = min(max(np.abs(np.array(b[0]) - lo).max(), np.abs(np.array(b[1]) - hi).max()) for b in boxes)
                assert err < 0.03, (dist, name, err)
    finally:
        p.disconnect(physicsClientId=cid)
