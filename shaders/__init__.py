"""GLSL sources of the reverse tracer, shipped with the package (see trace.glsl)."""
