"""Geometry shared by the methods: back-projection of depth images and the RANSAC ground plane
(:mod:`.ground_plane`); IR range readings projected into a colour camera's image, Eqs. 8-11 of section 2.5
(:mod:`.ir_projection`)."""
