"""The NLU in a worker process: NluWorker (the Understander port) and the child's main loop.

`spatial-teach chat` spends most of its start-up importing spaCy and loading the pipeline. In a
thread that work hardly overlaps the rest of start-up (the GIL), so chat runs the pipeline in a
child process instead, started first: the child loads spaCy while the parent builds the memory,
the dialogue and the world, on another core.

The child is `sys.executable -m nlu.worker` (no fork, so it works the same everywhere). Messages
are pickles, each prefixed by its length (4 bytes, big-endian): the parent writes requests to
the child's stdin, the child answers on its stdout (its own prints go to stderr). The child
first loads the pipeline and answers "ready" (or the exception that stopped it), then serves one
request at a time. It ignores SIGINT (Ctrl-C reaches the whole process group; the parent decides
what it means) and ends at the end of its stdin, so it ends when the parent closes it or dies.
"""

from __future__ import annotations

import logging
import os
import pickle
import struct
import subprocess
import sys
import queue
import threading
import traceback
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Iterable, Sequence

from agent.core.errors import RobotError

if TYPE_CHECKING:  # the parent starts the worker before it imports numpy & co
    from agent.core.outcomes import Outcome
    from agent.core.relations import RelationSpec

logger = logging.getLogger(__name__)

_HEADER = struct.Struct(">I")
_METHODS = ("set_relations", "understand")
"""What the parent may ask of the child's SpacyUnderstander."""


ANSWER_SECONDS = 30.0
"""The longest wait for one answer of a ready worker (a sentence takes well under a second):
past it the worker is taken as hung. $SPATIAL_TEACH_NLU_TIMEOUT overrides it (seconds)."""
START_SECONDS = 300.0
"""The longest wait for the worker to load its pipeline ($SPATIAL_TEACH_NLU_START_TIMEOUT)."""


def _seconds(variable: str, default: float) -> float:
    try:
        value = float(os.environ.get(variable, default))
    except ValueError:
        return default
    return value if 0 < value < 1e6 else default


class WorkerError(RobotError):
    """The worker process ended unexpectedly or stopped answering (and a restart did not help), or an
    exception from it could not be sent whole; the CLI says it in one line."""


class WorkerHung(WorkerError):
    """The worker did not answer within its bound."""


def send(stream: IO[bytes], message: object) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:  # an unbuffered stream may take part of it
        written = stream.write(view)
        view = view[written if written is not None else len(view):]
    stream.flush()


def receive(stream: IO[bytes]) -> Any:
    """The next message; EOFError at the end of the stream (also mid-message)."""
    return pickle.loads(receive_bytes(stream))


def receive_bytes(stream: IO[bytes]) -> bytes:
    """The next message, still pickled."""
    header = stream.read(_HEADER.size)
    if len(header) < _HEADER.size:
        raise EOFError
    (size,) = _HEADER.unpack(header)
    data = stream.read(size)
    if len(data) < size:
        raise EOFError
    return data


class NluWorker:
    """The Understander port, answered by a SpacyUnderstander in a child process.

    `start()` launches the child and returns at once; `setup()` waits until its pipeline is
    loaded (starting it if need be), so an NluWorker is ready when `setup()` returns. Calls are
    one at a time (a lock guards the pipes). `close()` ends the child; so does the parent's exit.
    """

    def __init__(self, model_path: Path | None = None, templates_dir: Path | None = None) -> None:
        self.model_path = model_path
        self.templates_dir = templates_dir
        self._process: subprocess.Popen[bytes] | None = None
        self._replies: queue.SimpleQueue[tuple[bool, Any] | None] = queue.SimpleQueue()
        """Whole answers, read by a thread, so that Ctrl-C while waiting cannot cut one in half (None: EOF)."""
        self._ready = False
        self._closed = False
        self._owed = 0
        """Replies to calls the parent stopped waiting for (Ctrl-C): dropped before the next call's."""
        self._lock = threading.Lock()
        self._relations: list[RelationSpec] | None = None
        """The relations last set: a restarted worker is told them again before it answers."""
        self.restarts = 0

    def start(self) -> None:
        """Launch the child (idempotent); it loads the pipeline while the caller goes on."""
        if self._closed:
            raise WorkerError("the language worker has been closed")
        if self._process is not None:
            return
        command = [sys.executable, "-m", "nlu.worker"]
        if self.model_path is not None:
            command += ["--model", str(self.model_path)]
        if self.templates_dir is not None:
            command += ["--templates", str(self.templates_dir)]
        command += ["--log-level", str(logging.getLogger().getEffectiveLevel())]
        # The child imports this very nlu package, wherever the parent found it.
        root = str(Path(__file__).resolve().parent.parent)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p))
        self._process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, bufsize=0)
        self._replies = queue.SimpleQueue()
        threading.Thread(target=self._read, args=(self._process.stdout, self._replies), daemon=True,
                         name=f"nlu-worker-{self._process.pid}").start()
        logger.debug("nlu worker %d started", self._process.pid)

    @staticmethod
    def _read(stream: IO[bytes], replies: queue.SimpleQueue[tuple[bool, Any] | None]) -> None:
        try:
            while True:
                data = receive_bytes(stream)
                try:
                    replies.put(pickle.loads(data))
                except Exception as e:  # e.g. an exception class this process cannot import: still an answer
                    replies.put((False, WorkerError(f"an answer of the language worker could not be read: {e!r}")))
        except (EOFError, OSError, ValueError):  # the child ended, or close() closed the stream
            replies.put(None)

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    def setup(self) -> None:
        """Start the child if need be and wait until it can answer; its setup's exception is raised here."""
        if self._ready:
            return
        self.start()
        with self._lock:
            if not self._ready:
                self._reply(_seconds("SPATIAL_TEACH_NLU_START_TIMEOUT", START_SECONDS))
                self._ready = True

    def set_relations(self, relations: Iterable[RelationSpec]) -> None:
        self._relations = list(relations)
        self._call("set_relations", self._relations)

    def understand(self, text: str, objects: Sequence[str], context_target: str | None = None) -> Outcome:
        return self._call("understand", text, list(objects), context_target)

    def close(self) -> None:
        """End the child: the end of its stdin tells it to exit; it is killed if it does not."""
        process, self._process = self._process, None
        ready, self._ready, self._closed = self._ready, False, True
        if process is None:
            return
        assert process.stdin is not None and process.stdout is not None
        try:
            process.stdin.close()
        except OSError:  # it has gone already
            pass
        if not ready:  # still loading (start-up interrupted): nothing to finish
            process.kill()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()  # the reader thread sees it and ends

    def __enter__(self) -> NluWorker:
        self.setup()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    MAX_RESTARTS = 3
    """Restarts in one session; each failed call is retried once on a fresh worker."""

    def _call(self, method: str, *args: object) -> Any:
        """The worker's answer; a dead or hung worker is said in one line, restarted and asked again, once."""
        try:
            return self._call_once(method, *args)
        except WorkerError as e:
            if self._closed or self.restarts >= self.MAX_RESTARTS or not isinstance(e, (WorkerHung, WorkerEnded)):
                raise
            logger.warning("%s; restarting it", e)
        try:
            self._restart()
            return self._call_once(method, *args)
        except WorkerError as e:
            raise WorkerError(f"{e}, again after a restart; the chat ends here (every lesson acknowledged so far "
                              "is kept)") from None

    def _restart(self) -> None:
        """A fresh child in place of the dead or hung one, ready and told the relations."""
        process, self._process, self._ready, self._owed = self._process, None, False, 0
        self.restarts += 1
        if process is not None:
            process.kill()  # SIGKILL also ends a stopped (SIGSTOP) process
            process.wait()
            for stream in (process.stdin, process.stdout):
                try:
                    if stream is not None:
                        stream.close()
                except OSError:
                    pass
        self.setup()
        if self._relations is not None:
            self._call_once("set_relations", self._relations)

    def _call_once(self, method: str, *args: object) -> Any:
        self.setup()
        with self._lock:
            process = self._process
            assert process is not None and process.stdin is not None
            timeout = _seconds("SPATIAL_TEACH_NLU_TIMEOUT", ANSWER_SECONDS)
            while self._owed:
                self._next(timeout)
                self._owed -= 1
            try:
                send(process.stdin, (method, args))
            except OSError as e:
                raise self._ended() from e
            except BaseException:  # interrupted mid-message: the stream can no longer be trusted
                self.close()
                raise
            self._owed += 1
            ok, value = self._next(timeout)  # Ctrl-C while waiting leaves the reply owed
            self._owed -= 1
        if not ok:
            raise value
        return value

    def _reply(self, timeout: float | None = None) -> Any:
        """The child's next answer; an exception it sent is raised."""
        ok, value = self._next(timeout)
        if not ok:
            raise value
        return value

    def _next(self, timeout: float | None = None) -> tuple[bool, Any]:
        """(ok, result or exception): the child's next answer, whole; WorkerHung after `timeout` seconds."""
        try:
            reply = self._replies.get(timeout=timeout)
        except queue.Empty:
            raise WorkerHung(f"the language worker process (pid {self.pid}) did not answer within {timeout:g} s") from None
        if reply is None:
            self._replies.put(None)  # every later call learns it too
            raise self._ended()
        return reply

    def _ended(self) -> WorkerError:
        code = self._process.wait() if self._process is not None else None
        return WorkerEnded(f"the language worker process ended unexpectedly (exit code {code})")


class WorkerEnded(WorkerError):
    """The worker process is gone (killed, crashed)."""


def _exception(error: BaseException) -> BaseException:
    """`error` if it survives pickling, else a WorkerError carrying its type, message and traceback."""
    text = "".join(traceback.format_exception(error))
    try:
        pickle.loads(pickle.dumps(error))
    except Exception:
        return WorkerError(f"{type(error).__name__} in the language worker: {error}\n{text}")
    if hasattr(error, "add_note"):
        error.add_note(f"(raised in the language worker process)\n{text}")
    return error


def _without_spacy_cli() -> None:
    """Let `import spacy` skip spaCy's command line, which this process never uses.

    spacy/__init__.py imports `spacy.cli.info` only to re-export `spacy.info`, and with it the
    whole of `spacy.cli` (typer, weasel, every command; a YAML file is read): about 0.3 s of
    CPU, a sixth of the worker's start-up. Here `spacy.cli` is a package whose __init__ does not
    run (any other submodule still imports) and `spacy.info` does nothing. Only the worker
    process does this; spaCy in any other process is untouched.
    """
    import importlib.util
    import types

    if "spacy" in sys.modules:
        return
    spec = importlib.util.find_spec("spacy")
    if spec is None or spec.origin is None:
        return  # no spaCy: the import below says so
    cli = types.ModuleType("spacy.cli", "spaCy's command line, not loaded in the language worker")
    cli.__path__ = [str(Path(spec.origin).parent / "cli")]
    info = types.ModuleType("spacy.cli.info")
    info.info = lambda *args, **kwargs: None  # type: ignore[attr-defined]  # a stand-in module, its function set by hand
    sys.modules.update({"spacy.cli": cli, "spacy.cli.info": info})


def main(argv: Sequence[str] | None = None) -> int:
    """The child: load the pipeline, say it is ready, then answer requests until stdin ends."""
    import argparse
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parser = argparse.ArgumentParser(prog="python -m nlu.worker", description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path)
    parser.add_argument("--templates", type=Path)
    parser.add_argument("--log-level", type=int, default=logging.WARNING)
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, format="nlu worker: %(name)s: %(message)s")
    requests = sys.stdin.buffer
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # a stray print must not corrupt the answers
    sys.stdout = sys.stderr
    try:
        _without_spacy_cli()
        from nlu.understander import SpacyUnderstander

        understander = SpacyUnderstander(model_path=args.model, templates_dir=args.templates)
        understander.setup()
    except Exception as e:
        send(answers, (False, _exception(e)))
        return 1
    try:
        send(answers, (True, None))
        while True:
            try:
                method, call_args = receive(requests)
            except EOFError:
                return 0
            try:
                if method not in _METHODS:
                    raise ValueError(f"the language worker has no method {method!r}")
                answer = (True, getattr(understander, method)(*call_args))
            except Exception as e:
                answer = (False, _exception(e))
            send(answers, answer)
    except BrokenPipeError:  # the parent has gone
        return 0


if __name__ == "__main__":
    code = main()
    sys.stderr.flush()
    os._exit(code)  # no interpreter teardown (~0.4 s with spaCy loaded): the parent may be waiting for it
