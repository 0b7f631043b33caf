"""The map: the map file read and checked, its polylines with their normals, simplified."""
