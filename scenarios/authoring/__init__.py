"""Tools for scenario authors: look at a scenario before rendering it, and at a dataset after.

* :mod:`.preview` -- ``depthfusion preview SCENARIO.toml``: a top-down plan, per-camera visibility
  timelines (:mod:`.visibility`, from :mod:`.bodies`) and warnings for likely mistakes (:mod:`.checks`);
  highway scenarios get a plan of lanes, vehicles and sensor coverage (:mod:`.highway_plan`).
* :mod:`.view` -- ``depthfusion view DATASET``: an annotated video and a contact sheet of a dataset.
"""
