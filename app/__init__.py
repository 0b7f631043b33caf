"""aerotrace: aerodrome markings rendered as vector textures by reverse tracing.

Data flows one way (docs/architecture.md):
map file -> polylines with normals -> segment table -> domain grid -> GPU textures
-> fragment shader -> image.  ``aerotrace.reference`` runs the same steps in numpy.
"""

__version__ = "0.1.0"
