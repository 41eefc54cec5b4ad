"""Geometry shared by the methods: back-projection of depth images and the RANSAC ground plane
(:mod:`.ground_plane`)."""
