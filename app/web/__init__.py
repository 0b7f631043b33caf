"""The web viewer: the page (index.html, viewer.js: WebGL2, no build step)
and the export of a scene as a static site for it, and its server (site)."""
