"""Cage validation behind hcvis.Cage: polygons, surfaces, and the box sweep both use."""
