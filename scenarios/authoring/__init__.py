"""Tools for scenario authors: look at a scenario before rendering it, and at a dataset after.

* :mod:`.preview` -- ``depthfusion preview SCENARIO.toml``: a top-down plan, per-camera visibility
  timelines (:mod:`.visibility`, from :mod:`.bodies`), the IR beam axes' ranges (:mod:`.ir_beams`) and
  warnings for likely mistakes (:mod:`.checks`), drawn by :mod:`.indoor_plan`;
  highway scenarios get a plan of lanes, vehicles and sensor coverage (:mod:`.highway_plan`).
* :mod:`.generate_highway` -- randomised highway scenario files (tuning and held-out splits) for the
  radar-vision experiment's held-out evaluation.
* :mod:`.view` -- ``depthfusion view DATASET``: an annotated video and a contact sheet of a dataset
  (:mod:`.view_data` reads it).
"""
