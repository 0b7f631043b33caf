"""aerotrace: aerodrome markings rendered as vector textures by reverse tracing.

Data flows one way (docs/architecture.md):
map file -> polylines with normals -> segment table -> domain grid -> GPU textures
-> fragment shader -> image.  ``aerotrace.method.reference`` runs the same steps in numpy.

The API (``aerotrace.api``)::

    import aerotrace
    scene = aerotrace.load()                  # the bundled aerodrome
    image = aerotrace.render(scene, aerotrace.Camera(eye=(-2300, 1500, 40), look_at=(-1500, 1500, 0)))
"""

from aerotrace.api import Error, Renderer, load, render
from aerotrace.scene.camera import Camera

__version__ = "0.1.0"
__all__ = ["Camera", "Error", "Renderer", "load", "render"]
