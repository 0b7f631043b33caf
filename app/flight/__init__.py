"""Flying over the map without a window: the flight model and its keys,
flight paths, the resolution controller, the viewpoints and what the
display shows; shared by the window, the page and the benchmark."""
