"""Output files written under a temporary name beside their target, which
they replace only once complete: a fault mid-way (an exception in the
``with`` block) leaves no partial file, and nothing the user has is touched
before the new file is whole."""

import os
import tempfile
from pathlib import Path


class StagedFile:
    """Base of the writers: subclasses write to ``self.part`` and implement
    ``_finish`` (write what remains, close) and ``_drop`` (close only)."""

    def __init__(self, path, suffix):
        self.path = Path(path)
        fd, self.part = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=suffix, dir=self.path.parent)
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.part, 0o666 & ~umask)      # as an ordinary new file; mkstemp makes it private

    def close(self):
        self._finish()
        os.replace(self.part, self.path)

    def abandon(self):
        self._drop()
        os.unlink(self.part)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        if kind is None:
            self.close()
        else:
            self.abandon()
