"""Engine-free synthetic scenes for fast tests and benchmarks: :mod:`.xz_scene` (box-shaped people in a numpy
RGB-D scene)."""
