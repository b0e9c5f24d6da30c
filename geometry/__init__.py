"""Shared geometry, used by every other package: rigid transforms, the pinhole camera, joint
motion, and points against posed boxes. Imports nothing of ours."""
