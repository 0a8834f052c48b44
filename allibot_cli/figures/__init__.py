"""Matplotlib figures; import a submodule only where a figure is drawn (matplotlib is heavy)."""
