"""What leaves the renderer: PNG files and video, written only when complete."""
