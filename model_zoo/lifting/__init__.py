"""Imitation from Videos, stages 1-2: robust 2D keypoint tracking and STGNet 2D -> 3D lifting (README.md)."""
