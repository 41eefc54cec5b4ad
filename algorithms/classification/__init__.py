"""Classifiers of the dissertation's methods: :mod:`.ir_direction`, section 2.3 motion direction from an IR array."""
