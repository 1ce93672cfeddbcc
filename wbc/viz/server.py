"""A meshcat server reachable from this machine only.

meshcat's stock server (``python -m meshcat.servers.zmqserver``) binds its ZMQ socket to
127.0.0.1 but starts its web server with tornado's ``Application.listen(port)`` and no address,
which listens on every network interface: anyone on the network could open the viewer.
:class:`LoopbackBridge` is meshcat's ``ZMQWebSocketBridge`` whose web application refuses to
listen anywhere but 127.0.0.1; everything else (routes, ports 6000+ for ZMQ and 7000+ for the
web server, the protocol) is the stock server's, plus one command, ``viewers``, that answers how
many browsers are connected.

Run it as ``python -m wbc.viz.server``: it prints ``zmq_url=...`` and ``web_url=...`` like the stock
server and serves until interrupted. :func:`start_server` runs it as a subprocess and returns a
:class:`MeshcatServer`; connect to it with ``meshcat.Visualizer(zmq_url=server.zmq_url)``.
"""

from __future__ import annotations

import argparse
import atexit
import os
import selectors
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import IO, Any

import tornado.ioloop
import tornado.web
from meshcat.servers import zmqserver

LOOPBACK = "127.0.0.1"
"""The only address the server listens on."""

VIEWERS = b"viewers"
"""The command that asks the server how many browsers have its viewer open."""

_PARENT_POLL_MS = 500
"""How often (ms) a server started with ``--exit-with-parent`` checks that its parent lives."""


class _LoopbackApplication(tornado.web.Application):
    """A tornado application whose ``listen`` binds 127.0.0.1 whatever address it is given."""

    def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
        """Listen on ``LOOPBACK:port``; any other explicit ``address`` raises ``ValueError``."""
        if address not in (None, LOOPBACK):
            raise ValueError(f"this meshcat server only listens on {LOOPBACK}, not {address!r}")
        return super().listen(port, LOOPBACK, **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's ZMQ/websocket bridge with both the ZMQ socket and the web server on 127.0.0.1.

    Ports are chosen like the stock server's (the first free one from 6000 for ZMQ, from 7000 for
    HTTP). There is no TLS, no ngrok tunnel and no user-chosen ZMQ address.
    """

    def __init__(self) -> None:
        super().__init__(zmq_url=None, host=LOOPBACK)

    def handle_zmq(self, frames: list[bytes]) -> None:
        """The stock commands, and ``viewers``: how many browsers have the viewer open (answered at
        once, unlike the stock ``wait``, which holds the socket until one connects)."""
        if frames and frames[0] == VIEWERS:
            self.zmq_socket.send(str(len(self.websocket_pool)).encode())
            return
        super().handle_zmq(frames)

    def make_app(self) -> tornado.web.Application:
        """The stock server's two routes (viewer files, websocket) in a loopback-only application."""
        return _LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    zmqserver.StaticFileHandlerNoCache,
                    {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                ),
                (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
            ]
        )


class MeshcatServer:
    """A running :class:`LoopbackBridge` subprocess.

    ``zmq_url`` is what ``meshcat.Visualizer(zmq_url=...)`` connects to, ``web_url`` what a browser
    opens. ``close()`` (or leaving a ``with`` block) ends the process; it is also ended when this
    interpreter exits, and the server ends itself if this interpreter dies without cleaning up.
    """

    def __init__(self, process: subprocess.Popen[bytes], zmq_url: str, web_url: str, log: IO[bytes]):
        self.process = process
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._log = log
        atexit.register(self.close)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return self.process.pid

    @property
    def running(self) -> bool:
        """Whether the server process is still alive."""
        return self.process.poll() is None

    def close(self, timeout: float = 5.0) -> None:
        """End the server: SIGTERM, then SIGKILL after ``timeout`` s. Idempotent."""
        atexit.unregister(self.close)
        if self.running:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()
        self._log.close()

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"MeshcatServer(pid={self.pid}, {state}, zmq_url={self.zmq_url!r}, web_url={self.web_url!r})"


def start_server(timeout: float = 10.0) -> MeshcatServer:
    """Start ``python -m wbc.viz.server`` as a subprocess and wait (at most ``timeout`` s) for its URLs.

    Raises ``RuntimeError`` with the server's error output if it exits or stays silent instead.
    """
    # The package root goes on PYTHONPATH so that the child finds ``wbc`` even when it is not installed.
    package_root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
    # stderr goes to a file, not a pipe nobody reads (the server logs every browser connection there).
    log = tempfile.TemporaryFile()
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", "wbc.viz.server", "--exit-with-parent"],
        stdout=subprocess.PIPE,
        bufsize=0,  # unbuffered, so that waiting on the pipe sees every line that is not read yet
        stderr=log,
        env=env,
        start_new_session=True,  # a Ctrl-C meant for this interpreter does not kill the viewer
    )
    try:
        urls = _read_urls(process.stdout, timeout)
    except BaseException as error:
        process.kill()
        process.wait()
        process.stdout.close()
        log.seek(0)
        errors = log.read().decode(errors="replace").strip() or "no error output"
        log.close()
        if not isinstance(error, (TimeoutError, EOFError)):
            raise
        raise RuntimeError(f"the meshcat server did not start ({error}): {errors}") from error
    return MeshcatServer(process, urls["zmq_url"], urls["web_url"], log)


def _read_urls(stdout: IO[bytes], timeout: float) -> dict[str, str]:
    """Read the ``zmq_url=`` and ``web_url=`` lines the server prints, within ``timeout`` s."""
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(stdout, selectors.EVENT_READ)
        while len(urls) < 2:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                raise TimeoutError(f"no URLs within {timeout} s")
            line = stdout.readline().decode().strip()
            if not line:
                raise EOFError("the server exited")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
    return urls


def _exit_when_orphaned(parent: int) -> None:
    """Stop the IO loop once this process's parent (pid ``parent``) is gone."""
    if os.getppid() != parent:
        tornado.ioloop.IOLoop.current().stop()


def main(argv: list[str] | None = None) -> None:
    """Serve until interrupted, printing ``zmq_url=...`` and ``web_url=...`` first."""
    parser = argparse.ArgumentParser(
        prog="python -m wbc.viz.server",
        description=f"A meshcat server (ZMQ commands and the web viewer) on {LOOPBACK} only.",
    )
    parser.add_argument(
        "--exit-with-parent", action="store_true", help="stop when the process that started it ends"
    )
    args = parser.parse_args(argv)
    bridge = LoopbackBridge()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    if args.exit_with_parent:
        parent = os.getppid()
        tornado.ioloop.PeriodicCallback(lambda: _exit_when_orphaned(parent), _PARENT_POLL_MS).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
