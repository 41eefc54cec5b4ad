"""Sensor physics without an engine, in pure numpy: :mod:`.sharp_ir` (the Sharp GP2Y0A710K0F readout: beam, spot
centroid, Eq. 1 voltage, noise, ADC), :mod:`.radar` (the 76.5 GHz pulse-compression range profile),
:mod:`.kinect_noise` (Kinect v2 depth and colour noise), :mod:`.lighting` (lighting schedules) and
:mod:`.platform_jitter` (the vibration of a moving robot platform). Every simulated sensor reading of the project
goes through these, whatever produced the geometry."""
