"""What leaves the renderer: colour conversion, PNG files and video, written only when complete."""
