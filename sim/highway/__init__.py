"""Highway traffic (highway-env), a forward camera and the radar range model (section 4).

* :mod:`sim.highway.vehicles` -- car / van / truck / bus classes with their own dimensions;
* :mod:`sim.highway.config`   -- the highway scenario TOML schema (pydantic);
* :mod:`sim.highway.traffic`  -- :class:`HighwayTraffic`, a road + vehicles stepped with
  highway-env's kinematics and IDM behaviour, emitting :class:`sensors.GroundTruth`;
* :mod:`sim.highway.camera`   -- projection of the 3-D boxes into the forward camera,
  visible fractions (occlusion), and a PyBullet TinyRenderer colour image;
* :mod:`sim.highway.source`   -- :class:`HighwaySource`, all of it as a :class:`sensors.Source`
  (GroundTruth + CameraFrame + RadarScan per frame, radar from :mod:`sim.physics.radar`).

Frames (all metres, right-handed, z up):

* **world**: x along the road (highway-env's x), y to the *left* (highway-env's y
  negated, since highway-env's y points right), heading about +z, 0 = +x;
* **rig** (the ego vehicle): origin at the ego's ground-contact centre, x right,
  y forward, z up (the project's rig convention);
* **camera optical**: OpenCV's x right, y down, z forward (``CameraSpec.extrinsics``).
"""
