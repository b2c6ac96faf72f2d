"""`spatial-teach view FILE.rrd`: serve a recording in rerun's web viewer on localhost.

For a headless robot computer or server: open the printed URL in a browser (through an SSH
tunnel of the two ports if need be). The server keeps running, and the URL keeps working,
when the browser is closed; Ctrl-C stops it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from app.commands._options import add_viewer_arguments, program
from agent.core.errors import RobotError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE.rrd", help="a recording (spatial-teach chat/demo/run write them to logs/)")
    add_viewer_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from app.viewer import WebViewer, check_recording, stop_on_sigterm

    path = Path(args.file)
    check_recording(path)
    stop_on_sigterm()
    viewer = WebViewer(path, web_port=args.web_port, grpc_port=args.grpc_port, rerun=program("rerun"))
    viewer.start()
    print(f"Serving {path} in rerun's web viewer: {viewer.url}", flush=True)
    print("(Ctrl-C stops it; closing the browser does not.)", file=sys.stderr, flush=True)
    try:
        code = viewer.wait()
    except KeyboardInterrupt:
        code = 0
    finally:
        viewer.close()
    if code not in (0, -2, -15):
        raise RobotError(f"rerun stopped serving (exit code {code})")
    return 0
