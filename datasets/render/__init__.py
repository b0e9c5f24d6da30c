"""Renderers: depth in metres and a per-pixel part id for posed part meshes."""
