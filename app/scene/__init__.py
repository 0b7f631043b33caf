"""The scene the GPU traces: the segment table, the domain grid, the camera."""
