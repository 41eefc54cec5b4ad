"""The particle-filter core and its parts: :mod:`.particle_filter` (predict, weight, resample, estimate),
:mod:`.base` (the motion-model and likelihood protocols), :mod:`.resampling`, :mod:`.motion` and
:mod:`.likelihoods`. Every tracker of the project is this core plus one motion model and one likelihood."""
