"""The composition root for sessions: builds the real adapters and hands them to a Session.

The pybullet world, the spaCy NLU, the rerun recorder and the SQLite memory are imported only
here (and in app/cli.py, app/commands/*), and only when a session is opened, so that the
dialogue and the session stay adapter-free and `spatial-teach --help` stays fast.
"""

from __future__ import annotations

import logging
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from agent import __version__
from agent.core.ports import NullRecorder, Person, Recorder, Transcriber, Understander
from app.session import Session, SessionOptions, default_recording_path, stream_execution, world_action

if TYPE_CHECKING:
    from nlu.worker import NluWorker

logger = logging.getLogger(__name__)


def open_session(
    options: SessionOptions,
    *,
    on_say: Callable[[str], None] | None = None,
    understander: Understander | None = None,
    worker: NluWorker | None = None,
    clock: str = "sim",
) -> Session:
    """Build a session on the real adapters. Pass `understander` to share one loaded NLU pipeline
    (it stays yours), or `worker`, one started earlier with start_worker() (the session takes it over).

    Otherwise the NLU runs in a worker process (nlu.worker) started first, so that spaCy loads on
    another core while the memory, the dialogue and the world are built; the session owns it.

    `clock` (with options.no_cue): the tracker's, "sim" (deterministic: time passes as the world
    steps) or "wall" (a thread samples in real time: the GUI, a chat at a terminal).
    """
    if understander is not None and worker is not None:
        raise ValueError("open_session takes an understander or a worker, not both")
    closers: list[Callable[[], None]] = []
    if understander is None:
        worker = worker or start_worker()
        understander = worker
        closers.append(worker.close)
    try:
        from agent.core.paths import default_memory_path
        from agent.dialogue.manager import DialogueConfig, DialogueManager
        from agent.memory.long_term import LongTermMemory
        from agent.dialogue.replies import responses
        from agent.model.learning import learner_config
        from sim import PybulletWorld, SimConfig, load_scene

        responses()  # the robot's sentences are checked before anything can be stored
        scene = load_scene(options.scene)
        memory_path = Path(options.memory) if options.memory else default_memory_path()
        if not options.memory:
            memory_path.parent.mkdir(parents=True, exist_ok=True)  # the default folder; a given one must exist
        memory = LongTermMemory(memory_path, config=learner_config(options.learner), transfer=options.transfer)
        closers.append(memory.close)
        # The arm's meshes are for the eye: no window and no recording, no meshes (0.5 s).
        world = PybulletWorld(SimConfig(gui=options.gui, arm_visuals=not options.no_record and bool(options.image_size)))
        world.setup()
        closers.append(world.shutdown)
        world.reset(scene)
        if worker is not None:
            worker.setup()  # ready to answer: the worker has loaded its pipeline
        # The pipeline must know this memory's relations, including those taught at run time.
        understander.set_relations(memory.relations)
        recorder: Recorder = NullRecorder()
        path: Path | None = None
        if not options.no_record:
            from recorder.recording import RerunRecorder

            from agent.core.outputs import OutputInUse

            for attempt in range(1 if options.record else 5):  # the default name: another session may take it first
                path = Path(options.record) if options.record else default_recording_path()
                config = asdict(options) | {"memory": str(memory_path), "recording": str(path)}
                try:
                    recorder = RerunRecorder(path, config=config, stream_to=options.stream_to, protect=[memory_path])
                    break
                except OutputInUse:
                    if options.record or attempt == 4:
                        raise
            stream_execution(world, recorder, options.execution_frames)
        person = _simulated_person()
        dialogue = DialogueManager(
            understander=understander, world=world, memory=memory, recorder=recorder,
            rng=np.random.default_rng([options.seed, 0]), config=DialogueConfig(candidates=options.candidates, confirmations=options.confirmations),
            on_say=on_say,
        )
        watch, tracker = None, None
        if options.no_cue:
            from app.watch import DemoWatch
            from sim.tracker import PoseTracker

            watch = DemoWatch(recorder, waiting=dialogue.watching)
            tracker = PoseTracker(world, watch.feed, clock=clock, wanted=lambda: watch.armed)
        session = Session(dialogue, world, person, recorder, np.random.default_rng([options.seed, 1]),
                          options.image_size, closers=closers, recording_path=path, hands=world, watch=watch,
                          clock=tracker)
        if tracker is not None:
            tracker.start()
    except BaseException:
        for close in reversed(closers):
            close()
        raise
    logger.debug("session: spatial-teach %s, scene %s, memory %s, recording %s", __version__, options.scene,
                 memory_path, path)
    return session


def start_worker() -> NluWorker:
    """The NLU worker process, started now (it returns at once); open_session waits until it is ready."""
    from nlu.worker import NluWorker

    worker = NluWorker()
    worker.start()
    return worker


def _simulated_person() -> Person | None:
    try:
        from sim.person import SimulatedPerson
    except ImportError:  # the simulated person is optional for typed chats
        logger.warning("no simulated person available: /demo is disabled")
        return None
    return SimulatedPerson()


class SessionDriver:
    """Runs scripts on real sessions (app.script.ScriptSession), and can restart on the same memory."""

    def __init__(self, options: SessionOptions, *, understander: Understander | None = None,
                 asr: str = "pocketsphinx") -> None:
        self.options = options
        # The driver owns the worker it starts, so that /restart can reuse it.
        self._worker = start_worker() if understander is None else None
        try:
            self.session = open_session(options, understander=understander or self._worker)
        except BaseException:
            if self._worker is not None:
                self._worker.close()
            raise
        self.understander = self.session.dialogue.understander
        self.asr = asr
        self._transcriber: Transcriber | None = None

    def say(self, text: str) -> list[str]:
        return self.session.say(text)

    def hear(self, recording: Path) -> tuple[str, list[str]]:
        """A script's `~ FILE.wav`: transcribe the whole file as one utterance and say it as heard."""
        from voice import open_transcriber, read_wav

        from agent.core.ports import tell_scene

        if self._transcriber is None:
            self._transcriber = open_transcriber(self.asr)
        tell_scene(self._transcriber, self.session.world.observe().names)  # the recogniser knows the table
        heard = self._transcriber.transcribe(read_wav(recording))
        return heard.text, (self.session.say(heard.text, heard=heard) if heard.text else [])

    def act(self, line: str) -> tuple[list[str], list[str]]:
        """The action's lines, and the robot's replies to a demonstration it saw end meanwhile (issue 26)."""
        if line.split()[0] == "/restart":
            self.session.close()
            self.session = open_session(replace(self.options, record=None, no_record=True),
                                        understander=self.understander)
            return [], []
        seen = len(self.session.ends)
        lines = world_action(self.session, line)
        return lines, [reply for _, _, replies in self.session.ends[seen:] for reply in replies]

    def state(self) -> str:
        return self.session.dialogue.state

    def position(self, name: str) -> np.ndarray:
        return self.session.world.observe().position(name)

    def demonstrations(self, relation: str) -> int:
        entry = self.session.dialogue.memory.entry(relation)
        if entry is None:
            raise KeyError(relation)  # a misspelt id must not pass as "0 demonstrations"
        return entry.n_demonstrations

    def grounded(self) -> tuple[str, str | None]:
        return self.session.dialogue.last_grounding()

    def ended(self) -> bool:
        return self.session.dialogue.ended

    def close(self) -> None:
        try:
            self.session.close()
        finally:
            if self._worker is not None:
                self._worker.close()
