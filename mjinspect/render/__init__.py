"""Renderers: terminal (rich), Markdown (jinja2 templates), JSON. None of them imports mujoco."""
