"""`accmocap serve`: the API under /api and the web app at /, with a decode worker inside."""

from __future__ import annotations

import argparse
import logging
import socket
import sys
from pathlib import Path

HELP = "run the server: the API under /api, the web app at /, and a decode worker"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on")
    parser.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    parser.add_argument(
        "--data",
        type=Path,
        default=None,
        help="folder for the database (SQLite) and the files (default ./data, or "
        "ACCMOCAP_DATA_DIR); set DATABASE_URL for PostgreSQL",
    )
    parser.add_argument(
        "--no-worker",
        action="store_true",
        help="do not decode in this process (run `accmocap worker` processes instead)",
    )
    parser.add_argument(
        "--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"]
    )


def _check_port(host: str, port: int) -> None:
    from accmocap.errors import UserError

    if not 0 < port < 65536:
        raise UserError(f"--port {port} is not a TCP port (1..65535)")
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host, port))
    except OSError as exc:
        raise UserError(
            f"cannot listen on {host}:{port} ({exc.strerror}): stop the other server there, "
            "or choose another --port / --host"
        ) from exc


def check_data_dir(data_dir: Path) -> None:
    """The data folder exists (made if need be) and takes a file; else one sentence, before the
    app starts and fails on it with a traceback."""
    import tempfile

    from accmocap.errors import UserError

    try:
        data_dir.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=data_dir):
            pass
    except OSError as exc:
        raise UserError(
            f"cannot use {data_dir} as the data folder ({exc.strerror or exc}): choose another "
            "with --data (`make run DATA=...`) or ACCMOCAP_DATA_DIR"
        ) from exc


def run(args: argparse.Namespace) -> int:
    # the command line imports no numpy or scipy before this (cli.py): the API process stays
    # lean, and the in-process worker loads the decoder on its first job
    _check_port(args.host, args.port)
    import uvicorn

    from accmocap.api.app import create_app
    from accmocap.settings import Settings

    overrides: dict = {}
    if args.data is not None:
        overrides["data_dir"] = args.data
    if args.no_worker:
        overrides["in_process_worker"] = False
    settings = Settings(**overrides)
    check_data_dir(settings.data_dir)
    logging.basicConfig(level=args.log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    from accmocap.api.limits import guarded_h11

    app = create_app(settings)
    uvicorn.run(
        app,
        host=args.host,
        port=args.port,
        log_level=args.log_level,
        timeout_graceful_shutdown=10,
        # bounded by design (issue 11): request headers within header_timeout_s (slowloris),
        # idle keep-alive connections closed, at most limit_concurrency connections + tasks
        # (then 503), headers of at most 64 KiB
        http=guarded_h11(settings.header_timeout_s),
        timeout_keep_alive=int(settings.keepalive_timeout_s),
        limit_concurrency=settings.limit_concurrency,
        h11_max_incomplete_event_size=64 * 1024,
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    from accmocap.errors import UserError

    parser = argparse.ArgumentParser(prog="accmocap serve", description=HELP)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except UserError as exc:
        print(f"accmocap serve: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
