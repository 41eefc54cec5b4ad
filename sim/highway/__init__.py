"""Highway traffic (highway-env), a forward camera and the radar range model (section 4).

* :mod:`sim.highway.vehicles` -- car / van / truck / bus classes with their own dimensions;
* :mod:`sim.highway.config`   -- the highway scenario TOML schema (pydantic);
* :mod:`sim.highway.traffic`  -- :class:`HighwayTraffic`, a road + vehicles stepped with
  highway-env's kinematics and IDM behaviour, emitting :class:`sensors.GroundTruth`;
* :mod:`sim.highway.camera`   -- projection of the 3-D boxes into the forward camera,
  visible fractions (occlusion), and a colour image of a PyBullet scene (ray cast; TinyRenderer as the
  reference, ``params.renderer``);
* :mod:`sim.highway.ego`      -- :class:`EgoSensors`, the rig's camera and radar model (from
  :mod:`sim.physics.radar`) and what the radar sees of each vehicle;
* :mod:`sim.highway.source`   -- :class:`HighwaySource`, all of it as a :class:`sensors.Source`
  (GroundTruth + CameraFrame + RadarScan per frame);
* :mod:`sim.highway.scenes`   -- :class:`SceneSimulator`, single scenes of several scene types for the
  radar-vision experiment (vehicles in the beam, their true ranges, scans, optional images);
* :mod:`sim.highway.detection_rule` -- when a vehicle in the image counts as a detection (visible,
  inside the image, large enough);
* :mod:`sim.highway.truth_detector` -- :class:`TruthBoxDetector`, a simulated vision detector (truth
  boxes with noise, misses and false alarms).

A radar detector (CFAR) is never built here: the caller passes one in.

Frames (all metres, right-handed, z up):

* **world**: x along the road (highway-env's x), y to the *left* (highway-env's y
  negated, since highway-env's y points right), heading about +z, 0 = +x;
* **rig** (the ego vehicle): origin at the ego's ground-contact centre, x right,
  y forward, z up (the project's rig convention);
* **camera optical**: OpenCV's x right, y down, z forward (``CameraSpec.extrinsics``).
"""
