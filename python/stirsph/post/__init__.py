"""Post-processing: figures drawn from plain arrays (:mod:`stirsph.post.figures`) and the pin's
wall layer of a weld (:mod:`stirsph.post.wall_layer`)."""

from .figures import line_figure, mixing_figure, save_png, temperature_figure

__all__ = ["line_figure", "mixing_figure", "save_png", "temperature_figure"]
