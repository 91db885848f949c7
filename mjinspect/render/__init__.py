"""Renderers: terminal (rich), Markdown (jinja2 templates), JSON, the one-line ``explain`` of an
observation index, pictures and GLB scenes. The report renderers never import mujoco; the picture
writers do, and ``explain`` reads MuJoCo's field catalogue from
``mjinspect.introspect.observation``."""
