"""Writing files safely: atomic replacement (a file appears complete or not at all), no
temporary left behind on errors or SIGTERM, the user's umask, and an exclusive lock on an output
folder so that two runs cannot interleave their files."""
from __future__ import annotations

import errno
import os
import secrets
import signal
import threading
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no folder locks
    fcntl = None

_live: set = set()          # temporary files that exist right now
_live_lock = threading.Lock()
_term_installed = False


def _on_sigterm(signum, frame):
    """Remove the temporaries, then die of SIGTERM as the default action would."""
    for tmp in list(_live):
        try:
            os.unlink(tmp)
        except OSError:
            pass
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.kill(os.getpid(), signal.SIGTERM)


def _guard_sigterm(on: bool) -> None:
    """While a temporary exists, SIGTERM first removes it. Only where the default action (die)
    applies: a handler the application installed is left alone; and only around writes, so that
    SIGTERM still ends a long C++ call at once. Handlers can only be set in the main thread."""
    global _term_installed
    if threading.current_thread() is not threading.main_thread():
        return
    try:
        if on and not _term_installed and signal.getsignal(signal.SIGTERM) == signal.SIG_DFL:
            signal.signal(signal.SIGTERM, _on_sigterm)
            _term_installed = True
        elif not on and _term_installed and not _live:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            _term_installed = False
    except (ValueError, OSError):  # pragma: no cover - e.g. an embedded interpreter
        pass


class atomic:
    """Context manager yielding a temporary path next to ``path``, renamed onto it on success
    and removed on failure (and on SIGTERM)."""

    def __init__(self, path):
        self.path = Path(path)

    def __enter__(self) -> str:
        if self.path.is_dir():
            raise ValueError(f"path {str(self.path)!r} is a directory, not a file name")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except FileExistsError:  # a file where a folder of the path should be
            raise NotADirectoryError(errno.ENOTDIR, "a file stands where a folder of this path "
                                     "should be", str(self.path)) from None
        except OSError as e:
            raise self._named(e) from None
        _guard_sigterm(True)
        while True:
            tmp = str(self.path.parent / f".{self.path.name}.{secrets.token_hex(6)}.tmp")
            try:  # O_EXCL with mode 0666: the kernel applies the user's umask (mkstemp: 0600)
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                continue
            except OSError as e:
                _guard_sigterm(False)
                raise self._named(e) from None
            break
        os.close(fd)
        with _live_lock:
            _live.add(tmp)
        self.tmp = tmp
        return tmp

    def _named(self, e: OSError) -> OSError:
        """The same error, naming the user's path instead of the temporary (a read-only folder,
        a full disk): what the user asked for, not a file they never heard of."""
        if e.errno is None:
            return e
        return type(e)(e.errno, e.strerror, str(self.path))

    def __exit__(self, exc_type, exc, tb):
        try:
            if exc_type is None:
                os.replace(self.tmp, self.path)
        except OSError as e:
            raise self._named(e) from None
        finally:
            try:
                os.unlink(self.tmp)
            except FileNotFoundError:
                pass
            with _live_lock:
                _live.discard(self.tmp)
            _guard_sigterm(False)
        if exc_type is not None and issubclass(exc_type, OSError) and \
                getattr(exc, "filename", None) in (None, self.tmp) and exc.errno is not None:
            raise self._named(exc) from None
        return False


class folder_lock:
    """An exclusive, non-blocking lock on an output folder (flock on the folder itself, so no
    lock file is left behind; released by the kernel if the process dies). A second holder gets
    a ValueError naming the folder."""

    def __init__(self, folder, what: str = "out"):
        self.folder = Path(folder)
        self.what = what
        self.fd = None

    def __enter__(self):
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ValueError(f"{self.what} folder {str(self.folder)!r} cannot be created: "
                             f"{e.strerror or e}") from None
        if fcntl is None:  # pragma: no cover
            return self
        self.fd = os.open(self.folder, os.O_RDONLY)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            os.close(self.fd)
            self.fd = None
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise ValueError(f"{self.what} folder {str(self.folder)!r} is in use by another "
                                 "granpack run: wait for it or choose another folder") from None
            raise
        return self

    def __exit__(self, exc_type, exc, tb):
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None
        return False
