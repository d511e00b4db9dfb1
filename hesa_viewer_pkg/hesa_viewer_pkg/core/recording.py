"""
Open a HESA recording to a file (``--save``), a local web viewer (``--serve``) or ``--spawn``.

``--serve`` runs the ``rerun`` executable of the installed SDK as a child process with
``--serve-web --bind 127.0.0.1``: it hosts the web viewer over HTTP and the gRPC proxy the
recording streams into, both on localhost only. (The SDK's in-process ``rr.serve_grpc`` and
``rr.serve_web_viewer`` bind 0.0.0.0 in 0.41, i.e. every interface, and offer no bind
address.) ``--save`` writes to ``FILE.rrd.part`` and renames it to ``FILE.rrd`` when the
recording is closed, so a crash never leaves a half-written file under the final name.
"""

from dataclasses import dataclass, field
import os
from pathlib import Path
import shutil
import socket
import subprocess
import sys
import time
from typing import List, Optional
import uuid

import rerun as rr

from .processes import stop_process_group
from .views import APPLICATION_ID, blueprint, log_styles

DEFAULT_GRPC_PORT = 9876
DEFAULT_WEB_PORT = 9090


class ViewerError(RuntimeError):
    """The viewer or the recording file cannot be set up; the message says why."""


def headless():
    """Return True when no display is available (then ``hesa view`` serves by default)."""
    return not (os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY'))


def rerun_executable():
    """Return the path of the SDK's ``rerun`` executable (beside this Python), or None."""
    here = Path(sys.executable).parent / 'rerun'
    if here.exists():
        return str(here)
    return shutil.which('rerun')


def free_port():
    """Return a TCP port free on localhost now."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def wait_for_port(port, timeout_s=20.0, proc=None):
    """Wait until 127.0.0.1:port accepts a TCP connection; False on timeout or child exit."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if proc is not None and proc.poll() is not None:
            return False
        try:
            with socket.create_connection(('127.0.0.1', port), timeout=0.5):
                return True
        except OSError:
            time.sleep(0.1)
    return False


@dataclass
class Recording:
    """An open recording stream and what it is connected to; close() finishes it."""

    stream: rr.RecordingStream
    save_path: Optional[Path] = None
    part_path: Optional[Path] = None
    web_url: str = ''
    grpc_url: str = ''
    server: Optional[subprocess.Popen] = None
    notes: List[str] = field(default_factory=list)
    closed: bool = False

    def close(self, keep_server=False, discard=False):
        """
        Flush and disconnect; rename the saved file into place; stop the server child.

        ``discard``: nothing worth keeping was logged (every input was refused), so the
        partial file is removed and whatever was at ``save_path`` stays as it was.
        """
        if self.closed:
            return
        self.closed = True
        try:
            self.stream.flush(timeout_sec=30.0)
        except TypeError:  # older signature
            self.stream.flush()
        self.stream.disconnect()
        if self.part_path is not None and self.part_path.exists():
            if discard:
                self.part_path.unlink()
                self.save_path = None
            else:
                os.replace(self.part_path, self.save_path)
        if self.server is not None and not keep_server:
            stop_server(self.server)
            self.server = None


def start_server(grpc_port=None, web_port=None, memory_limit='25%'):
    """
    Start ``rerun --serve-web`` on localhost; return (process, web URL, gRPC URL).

    The web page is ``http://127.0.0.1:<web_port>/?url=rerun+http://127.0.0.1:<grpc>/proxy``.
    """
    exe = rerun_executable()
    if exe is None:
        raise ViewerError('the rerun executable of rerun-sdk was not found beside %s'
                          % sys.executable)
    grpc_port = grpc_port or DEFAULT_GRPC_PORT
    web_port = web_port or DEFAULT_WEB_PORT
    for port in (grpc_port, web_port):
        with socket.socket() as s:
            try:
                s.bind(('127.0.0.1', port))
            except OSError:
                raise ViewerError('port %d on localhost is in use (choose another with '
                                  '--grpc-port/--web-port)' % port) from None
    env = dict(os.environ, RERUN_ANALYTICS='false')
    proc = subprocess.Popen(
        [exe, '--serve-web', '--bind', '127.0.0.1', '--port', str(grpc_port),
         '--web-viewer-port', str(web_port), '--server-memory-limit', memory_limit],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True, env=env)
    if not (wait_for_port(grpc_port, proc=proc) and wait_for_port(web_port, proc=proc)):
        stop_server(proc)
        raise ViewerError('rerun --serve-web did not start on localhost:%d/%d'
                          % (grpc_port, web_port))
    grpc_url = 'rerun+http://127.0.0.1:%d/proxy' % grpc_port
    web_url = 'http://127.0.0.1:%d/?url=%s' % (web_port, grpc_url.replace(
        '+', '%2B').replace(':', '%3A').replace('/', '%2F'))
    return proc, web_url, grpc_url


def stop_server(proc, grace_s=5.0):
    """
    Stop a server child started by :func:`start_server` and the viewer binary under it.

    ``rerun`` beside the Python is the SDK's entry-point script, which runs the real
    ``rerun_cli/rerun`` binary as its own child: terminating the script alone left that binary
    serving, orphaned. The child runs in its own session, so its whole process group is
    ended (:func:`processes.stop_process_group`).
    """
    stop_process_group(proc, grace_s=grace_s)


def check_save_path(save):
    """
    Return ``save`` resolved if a recording can be saved there, else raise ViewerError.

    Its folder must exist and be writable, and ``save`` must not be a folder. Commands that
    work long before they record (``hesa sweep --rerun``) call this first.
    """
    path = Path(save).resolve()
    if not path.parent.is_dir():
        raise ViewerError('cannot save to %s: folder %s does not exist' % (save, path.parent))
    if path.is_dir():
        raise ViewerError('cannot save to %s: it is a folder' % save)
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise ViewerError('cannot save to %s: folder %s is not writable' % (save, path.parent))
    return path


def open_recording(save=None, serve=False, spawn=False, grpc_port=None, web_port=None,
                   recording_id=None, application_id=APPLICATION_ID):
    """
    Open a recording stream to any of: a file, a local web viewer, a native viewer.

    With none of them, the recording is kept in memory (``stream.memory_recording()`` is
    not set up here; tests pass ``save``). The blueprint and the static styles are sent first.
    """
    rec = rr.RecordingStream(application_id, recording_id=recording_id or str(uuid.uuid4()))
    out = Recording(stream=rec)
    sinks = []
    if save is not None:
        out.save_path = check_save_path(save)
        out.part_path = out.save_path.with_name(out.save_path.name + '.part')
        if out.part_path.exists():
            # an earlier writer of this path died (a respawned viewer reopens it): keep what
            # it wrote aside instead of truncating it
            aside = out.part_path.with_name(
                '%s.interrupted-%d' % (out.save_path.name, time.time_ns()))
            os.replace(out.part_path, aside)
            out.notes.append('an earlier writer of %s was interrupted; its recording is kept '
                             'as %s' % (out.save_path, aside))
        sinks.append(rr.FileSink(str(out.part_path)))
    if serve:
        out.server, out.web_url, out.grpc_url = start_server(grpc_port, web_port)
        sinks.append(rr.GrpcSink(out.grpc_url))
    if spawn:
        exe = rerun_executable()
        if exe is None:
            raise ViewerError('no native viewer: the rerun executable was not found')
        if headless():
            out.notes.append('no display: the native viewer may fail to open')
        port = grpc_port or free_port()
        subprocess.Popen([exe, '--port', str(port)], stdin=subprocess.DEVNULL,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
        if not wait_for_port(port):
            raise ViewerError('the native viewer did not start (no display?); use --serve')
        sinks.append(rr.GrpcSink('rerun+http://127.0.0.1:%d/proxy' % port))
    if sinks:
        rec.set_sinks(*sinks, default_blueprint=blueprint())
    log_styles(rec)
    return out
