"""Outputs staged beside their target and swapped in only once complete.

A file is written under a short temporary name in the target's folder
(``.aerotrace-*.part…``: a legal name of 255 bytes leaves no room for a
longer one) and moved to the target when whole: over what stands there
only where the user allowed it (``replace``, the commands' ``--force``,
keeping the replaced file's mode and owner), and never over a file that
appeared there while the work ran; a folder (a web site)
is built beside the old one and exchanged with it in one rename.  A fault
or an interrupt mid-way leaves what was there before and no temporary
file; a fault of the output path is a ``UserError`` that names the path and
the reason (the command line's one line, exit status 2).
"""

import contextlib
import ctypes
import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path

from aerotrace import stopping
from aerotrace.errors import UserError

PREFIX = ".aerotrace-"


def output_error(path, exc):
    """An OSError met writing `path` as the user's one line."""
    reason = exc.strerror or str(exc)
    if exc.errno == errno.EFBIG:
        reason = "the file grew past the size this process may write (disk or limit full)"
    return UserError(f"{path}: cannot write: {reason}")


@contextlib.contextmanager
def writing(path):
    """OSErrors inside the block become the output's UserError."""
    try:
        yield
    except OSError as exc:
        raise output_error(path, exc) from None


def check_target(path, probe=True):
    """A file output's target: it may exist as a file (or a link, which is
    replaced, never followed), not as a folder; its folder must exist and
    take a new file (tried with probe, so that a read-only or full folder, a
    name too long or a folder the user may not enter is told before any
    work; StagedFile's own temporary file is that trial)."""
    path = Path(path)
    with writing(path):
        if path.is_dir() and not path.is_symlink():
            raise UserError(f"{path}: is a folder")
        if not path.parent.is_dir():
            raise UserError(f"{path.parent}: no such folder")
        if len(os.fsencode(path.name)) > _name_max(path.parent):
            raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG))
        if probe:
            fd, trial = tempfile.mkstemp(prefix=PREFIX, suffix=".probe", dir=path.parent)
            os.close(fd)
            os.unlink(trial)
    return path


def _name_max(folder):
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


class StagedFile:
    """A file written to ``self.part`` and moved to ``path`` on close: over
    a file there only with ``replace`` (place).  Writers that open the file
    themselves take ``part`` by name (its suffix ends in the target's, so a
    format is known by it); subclasses that keep it open implement
    ``_finish`` (write what remains, close) and ``_drop`` (close only)."""

    def __init__(self, path, suffix=None, replace=False):
        self.path = check_target(path, probe=False)
        self.replace = replace
        suffix = ".part" + (self.path.suffix if suffix is None else suffix)
        with writing(self.path):
            fd, self.part = tempfile.mkstemp(prefix=PREFIX, suffix=suffix, dir=self.path.parent)
            os.close(fd)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.part, 0o666 & ~umask)      # as an ordinary new file; mkstemp makes it private

    def _finish(self):
        pass

    def _drop(self):
        pass

    def close(self):
        try:
            with writing(self.path):
                self._finish()
                stopping.check()         # a stop whose exception was lost: the output is not finished
                place(self.part, self.path, self.replace)
        except BaseException:
            self._remove()
            raise

    def abandon(self):
        try:
            self._drop()
        except OSError:
            pass
        finally:
            self._remove()

    def _remove(self):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.part)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        if kind is None:
            self.close()
            return False
        self.abandon()
        if issubclass(kind, OSError) and value.filename in (None, self.part):
            raise output_error(self.path, value) from None
        return False


def write_bytes(path, data, replace=False):
    """A whole file's bytes, staged."""
    with StagedFile(path, replace=replace) as staged, open(staged.part, "wb") as f:
        f.write(data)


def write_text(path, text, replace=False):
    write_bytes(path, text.encode("utf-8"), replace)


def place(part, path, replace):
    """Move the finished file `part` to `path`.  With replace, over what
    stands there, the new file taking a replaced file's mode and (where this
    process may give it) owner, so that a private output stays private;
    without, only where nothing stands, checked in the same step as the
    move (a file that appeared meanwhile is the user's, and stays)."""
    if replace:
        with contextlib.suppress(FileNotFoundError):
            old = os.lstat(path)
            if stat.S_ISREG(old.st_mode):
                os.chmod(part, stat.S_IMODE(old.st_mode))
                with contextlib.suppress(PermissionError):
                    os.chown(part, old.st_uid, old.st_gid)
        os.replace(part, path)
        return
    try:
        if not _renameat2(part, path, _RENAME_NOREPLACE):
            os.link(part, path)          # fails where anything stands, as the rename would
            os.unlink(part)
    except FileExistsError:
        raise UserError(f"{path} appeared while it was being written and was kept; pass --force to "
                        f"overwrite it") from None


class StagedFolder:
    """A folder built in ``self.part`` beside ``path`` and exchanged with
    it on close: readers see the old folder or the new, never a mixture.
    What stood at ``path`` (a folder, or a link: the link goes, its target
    stays) is removed after the exchange."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise UserError(f"{self.path.parent}: no such folder")
        with writing(self.path):
            self.part = Path(tempfile.mkdtemp(prefix=PREFIX, suffix=".part", dir=self.path.parent))
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.part, 0o777 & ~umask)

    def close(self):
        try:
            with writing(self.path):
                stopping.check()
                if os.path.lexists(self.path):
                    _exchange(self.part, self.path)
                    _remove(self.part)             # now what stood at path
                else:
                    os.rename(self.part, self.path)
        except BaseException:
            self.abandon()
            raise

    def abandon(self):
        _remove(self.part)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, trace):
        if kind is None:
            self.close()
        else:
            self.abandon()
            if issubclass(kind, OSError):
                raise output_error(self.path, value) from None
            if type(value) is UserError and str(self.part) in str(value):
                # a writer's message about a file in the part: named where it was to be
                raise UserError(str(value).replace(str(self.part), str(self.path))) from None
        return False


def _remove(path):
    """A folder and what it holds, or a link alone."""
    if os.path.islink(path) or not os.path.isdir(path):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
    else:
        shutil.rmtree(path, ignore_errors=True)


_RENAME_NOREPLACE = 1    # linux/fs.h
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _renameat2(a, b, flags):
    """Linux renameat2: True where it moved a to b, False where the system
    or file system has no such call (the caller does the same another way)."""
    renameat2 = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), flags) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _exchange(a, b):
    """Swap two names in one step (RENAME_EXCHANGE); where the system or
    file system has none, two renames in a row."""
    if _renameat2(a, b, _RENAME_EXCHANGE):
        return
    aside = Path(tempfile.mkdtemp(prefix=PREFIX, suffix=".old", dir=Path(b).parent))
    os.rmdir(aside)
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)
