"""``bevtarget app``: start the web app (Streamlit) on this computer only (127.0.0.1)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import typer

from bevtarget.cli.common import user_errors
from bevtarget.errors import InputError

HOST = "127.0.0.1"


def main_script() -> Path:
    """The Streamlit script of the app (installed with the package)."""
    return Path(__file__).resolve().parent.parent / "app" / "main.py"


def streamlit_command(port: int, host: str = HOST) -> list[str]:
    """The ``streamlit run`` command line: localhost only, headless, upload limit, no telemetry."""
    from bevtarget.app.uploads import MAX_UPLOAD_MB

    return [
        sys.executable, "-m", "streamlit", "run", str(main_script()),
        "--server.address", host, "--server.port", str(port), "--server.headless", "true",
        "--server.maxUploadSize", str(MAX_UPLOAD_MB), "--server.fileWatcherType", "none",
        "--server.runOnSave", "false", "--browser.gatherUsageStats", "false",
        "--global.developmentMode", "false", "--client.toolbarMode", "minimal", "--logger.level", "warning",
    ]


def _check_port(port: int, host: str = HOST) -> None:
    if not 1 <= port <= 65535:
        raise InputError([f"--port: {port} is not a port number (1-65535)"])
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server does: TIME_WAIT is no conflict
        try:
            s.bind((host, port))
        except OSError:
            raise InputError([f"--port: {port} is already in use on {host}; give another one, e.g. --port {port + 1}"]
                             ) from None


def wait_until_ready(url: str, proc: subprocess.Popen[bytes], timeout_s: float = 90.0) -> bool:
    """Poll the server's health endpoint until it answers (False if the process ends or time runs out)."""
    t_end = time.monotonic() + timeout_s
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            return False
        try:
            with urllib.request.urlopen(url + "/_stcore/health", timeout=2) as r:  # noqa: S310 - our own localhost
                if r.status == 200:
                    return True
        except OSError:
            pass
        time.sleep(0.3)
    return False


def register(app: typer.Typer) -> None:
    @app.command("app")
    @user_errors
    def app_command(
        port: int = typer.Option(8501, "--port", help="Port on 127.0.0.1 to serve the app on"),
        db: Path | None = typer.Option(None, "--db", help="Architecture database file (.duckdb); default "
                                       "$BEVTARGET_HOME/architectures.duckdb. Built from the app if missing."),
    ) -> None:
        """Start the web app on this computer (http://127.0.0.1:PORT) and print its address; Ctrl-C stops it."""
        from bevtarget.app.services import DB_ENV, check_db_path

        env = os.environ.copy()
        if db is not None:
            env[DB_ENV] = str(check_db_path(str(db)))
        _check_port(port)
        url = f"http://{HOST}:{port}"
        cmd = streamlit_command(port)
        typer.echo(f"bevtarget app: starting on {url} (this computer only; Ctrl-C to stop)")
        sys.stdout.flush()
        proc = subprocess.Popen(cmd, env=env)

        def _stop(signum: int, frame: object) -> None:
            raise KeyboardInterrupt

        old = signal.signal(signal.SIGTERM, _stop) if threading.current_thread() is threading.main_thread() else None
        try:
            if wait_until_ready(url, proc):
                typer.echo(f"bevtarget app: ready, open {url} in a browser")
                sys.stdout.flush()
            rc = proc.wait()
        except KeyboardInterrupt:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
            rc = 0
        finally:
            if old is not None:
                signal.signal(signal.SIGTERM, old)
        if rc:
            raise InputError([f"the app server stopped with exit status {rc}"])
