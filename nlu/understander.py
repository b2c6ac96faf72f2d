"""SpacyUnderstander: utterance + scene object names -> GroundedCommand | Cue | Request | NluError.

Construction only stores configuration; `setup()` loads the pipeline (about 0.5 s), so the
object can be built and passed around freely (see agent.core.ports). `understand` never raises for
anything a person can say: every failure is an NluError with the sentence the robot says.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence, cast

from agent.core.outcomes import REQUESTS, Cue, GroundedCommand, NluError, Outcome, Request
from agent.core.paths import templates_dir
from agent.core.relations import RelationRegistry, RelationSpec
from nlu import pipeline
from nlu.cues import CueSpotter
from nlu.clauses import Clauses
from nlu.grounding import (Lexicon, example_command, ground, ground_object, may_name_relation, relation_of_phrase,
                           says_relation, objects_named, split_run_together)
from nlu.kinds import COMMAND, CUE, FRAMED, KindTemplates, without_question_frame
from nlu.names import SceneNames, words_of
from nlu.mentions import Parsed, from_doc
from nlu.requests import RequestGrammar, RequestMatch
from nlu.acts import acting
from nlu.tasks import PRONOUNS, Said, TaskSplitter, tasks_of
from nlu.templates import Templates
from nlu.text import plain

logger = logging.getLogger(__name__)

_HYPHEN = re.compile(r"(?<=[^\W\d_])-(?=[^\W\d_])")
_SURROGATE = re.compile("[\ud800-\udfff]")

_NO_OBJECT = frozenset({"here", "there", "please", "now", "then", "thanks"})
MAX_UTTERANCE_CHARS = 500
"""Longer input is refused with a sentence (parsing cost grows with length; no command is this long)."""
MAX_OBJECTS = 64
"""As agent.core.formats.MAX_SCENE_OBJECTS: grounding cost grows with the number of names."""
SURE = 0.5
"""The kind classifier's least score for a kind to count: a request below it gets the ordinary reading
(which refuses unless the words make a command); a command the words make is asked back, not
carried out, if the classifier is this sure the utterance is a request or no instruction at all
("would you agree the fork is left of the knife?" whose question was not read): a misread is worse
than a question."""
WITHOUT_ARGUMENTS = frozenset({"greeting", "thanks", "help", "cancel", "yes", "no", "what_known", "undo",
                               "put_back", "goodbye"})
_ASKS_YOU = re.compile(r"\b(would|wud|wuld|wuold|woudl|wold|should|could|might|will)\s+(you|u|ya|yo)\b", re.IGNORECASE)
"""A frame that asks what the robot would do ("where would you put the cup?"), not where something is:
without a placement it is not understood, never answered with where the object is now."""
_KEPT_WHEN_ASKED = frozenset({"unknown_object", "unknown_relation", "target_is_reference", "missing_reference", "missing_target"})
"""NLU errors of a command read inside "where would you put ...?" that are said as they are ("I don't
know an object called 'kettle'"); any other failure is said as the question not understood."""


def _asked_where(kind: str, outcome: Outcome, text: str, scene: SceneNames, lexicon: Lexicon) -> Outcome:
    """The request a frame asks about the command its words make: one placement, never to be carried
    out; several tasks, or none, are not understood (nothing is moved either way)."""
    if isinstance(outcome, GroundedCommand) and not outcome.then:
        return Request(kind, relation=outcome.relation, target=outcome.target, references=outcome.references,
                       degree=outcome.degree)
    if isinstance(outcome, NluError) and outcome.error in _KEPT_WHEN_ASKED:
        return outcome
    return NluError("not_understood", lexicon.say("would_not_understood", text=text, example=example_command(scene)))


def screened(text: object, objects: Sequence[object]) -> tuple[str, list[str]] | tuple[str, dict[str, int]]:
    """The text entry point's guard: (text, names) the pipeline can take, or (error code, fields).

    Lone surrogates (text decoded with errors="surrogateescape", or "\\ud800" in JSON) become
    U+FFFD, as invalid bytes do, so they are understood as an unknown word, not a crash.
    """
    if not isinstance(text, str):
        text = ""
    if len(text) > MAX_UTTERANCE_CHARS:
        return "too_long", {"n": len(text), "limit": MAX_UTTERANCE_CHARS}
    if len(objects) > MAX_OBJECTS:
        return "too_many_objects", {"n": len(objects), "limit": MAX_OBJECTS}
    names = [_SURROGATE.sub("\ufffd", o) for o in objects if isinstance(o, str)]
    return _SURROGATE.sub("\ufffd", text), names


class SpacyUnderstander:
    """The Understander port, backed by the trained role NER, a relation ruler and grounding."""

    def __init__(self, relations: RelationRegistry | None = None, model_path: Path | None = None,
                 templates_dir: Path | None = None) -> None:
        self.relations = RelationRegistry(list(relations)) if relations is not None else RelationRegistry()
        """A copy: the understander learns of changes through set_relations, not by sharing."""
        self.model_path = model_path
        self.templates_dir = templates_dir
        self._nlp: Any = None
        self._kinds: Callable[[str], dict[str, float]] | None = None
        self._frames: tuple[re.Pattern[str], ...] = ()
        """The kind classifier (None: a model trained before it; the request patterns decide)."""
        self._templates: Templates | None = None
        self._lexicon: Lexicon | None = None
        self._scenes: dict[tuple[str, ...], SceneNames] = {}
        self._cues: CueSpotter | None = None
        self._requests: RequestGrammar | None = None
        self._clauses: Clauses | None = None
        self._tasks: TaskSplitter | None = None
        self._answers: dict[tuple[object, ...], Outcome] = {}
        """Outcomes of utterances seen before (people repeat themselves; a batch repeats lines)."""
        self._parses: dict[str, Parsed] = {}
        """The pipeline's reading of texts of the utterance being understood (a clause is read twice)."""

    def setup(self) -> None:
        """Load templates and the pipeline; idempotent."""
        if self._nlp is not None:
            return
        self._templates = Templates.load(self.templates_dir)
        self._cues = CueSpotter.from_patterns(self._templates.cue_patterns, self._templates.correction_patterns,
                                              self._templates.homophones, self._templates.fillers)
        self._requests = RequestGrammar.load((self.templates_dir or templates_dir()) / "requests.toml")
        self._tasks = TaskSplitter.build((self.templates_dir or templates_dir()) / "tasks.txt")
        self._nlp = pipeline.load(self.model_path)
        self._kinds = pipeline.kind_classifier(self._nlp)
        self._frames = tuple(re.compile(f, re.IGNORECASE)
                             for f in KindTemplates.load(self.templates_dir or templates_dir()).frames)
        self._build_lexicon()

    def set_relations(self, relations: Iterable[RelationSpec]) -> None:
        """The relations the robot knows now (the memory's, incl. those taught at run time)."""
        self.relations = RelationRegistry(list(relations))
        if self._nlp is not None:
            self._build_lexicon()

    def _build_lexicon(self) -> Lexicon:
        """The ruler, lexicon and clause splitter for the current relations (once per change, not per utterance)."""
        assert self._templates is not None
        self._lexicon = Lexicon.build(self._templates, self.relations)
        pipeline.set_relation_phrases(
            self._nlp, {rid: [" ".join(p) for p in ps] for rid, ps in self._lexicon.phrases.items()})
        words = {w for ks in self._lexicon.keywords.values() for w in ks}
        self._clauses = Clauses.build((self.templates_dir or templates_dir()) / "clauses.txt", words,
                                      [p for ps in self._lexicon.phrases.values() for p in ps])
        self._answers.clear()  # what an utterance means depends on the relations known
        self._parses.clear()  # the ruler's phrases changed
        return self._lexicon

    def _scene(self, objects: Sequence[str]) -> SceneNames:
        key = tuple(objects)
        scene = self._scenes.get(key)
        if scene is None:
            if len(self._scenes) > 64:
                self._scenes.clear()
            scene = self._scenes[key] = SceneNames.from_objects(key)
        return scene

    def parse(self, text: str) -> Parsed:
        """The mentions the pipeline recognises (for debugging and tests)."""
        self.setup()
        return from_doc(self._nlp(text))

    def _parsed(self, text: str) -> Parsed:
        """`parse`, remembered for the utterance being understood."""
        parsed = self._parses.get(text)
        if parsed is None:
            parsed = self._parses[text] = from_doc(self._nlp(text))
        return parsed

    def understand(self, text: str, objects: Sequence[str], context_target: str | None = None) -> Outcome:
        self.setup()
        lexicon = self._lexicon
        assert lexicon is not None
        checked = screened(text, objects)
        if isinstance(checked[1], dict):
            return NluError(checked[0], lexicon.say(checked[0], **checked[1]))
        text, names = checked
        if isinstance(context_target, str):
            context_target = _SURROGATE.sub("\ufffd", context_target)
        key = (text, tuple(names), context_target)
        known = self._answers.get(key)
        if known is not None:
            return known
        try:
            outcome = self._understand(text, self._scene(names), lexicon, context_target)
            outcome = acting(plain(text), outcome, self._request_code, WITHOUT_ARGUMENTS)
        finally:
            self._parses.clear()
        if len(self._answers) >= 4096:
            self._answers.clear()
        self._answers[key] = outcome
        return outcome

    def _understand(self, text: str, scene: SceneNames, lexicon: Lexicon, context_target: str | None) -> Outcome:
        assert self._clauses is not None and self._cues is not None and self._requests is not None
        text = plain(text)  # the entry point (screened) has bounded its length
        # The kind of the whole utterance first: "Yeah." is a request, "brilliant, thank you so much" too.
        scores = self._kinds(text) if self._kinds is not None else {}
        # "Where would you put ...?" (a frame of nlu.kinds.FRAMED): the classifier hears the command, or
        # where_is, inside it; any other request it hears stands ("how do you do?" is a greeting).
        framed = next((kind for kind in FRAMED if self._requests.frames(kind, text)), None)
        request = self._heard_request(text, scores, scene, lexicon, context_target)
        where_is = framed is not None and isinstance(request, Request) and request.request == "where_is"
        if request is not None and not where_is:
            return request
        if all(w in lexicon.fillers for w in words_of(text)):
            return NluError("empty_input", lexicon.say("empty_input", example=example_command(scene)))
        outcome = self._command_reading(text, scores, scene, lexicon, context_target)
        if framed is not None:
            if where_is and not isinstance(outcome, GroundedCommand) and not _ASKS_YOU.search(text):
                return cast(Request, request)  # "where'd (did) you put the cup?", "where would I find the salt?"
            return _asked_where(framed, outcome, text, scene, lexicon)
        heard = max(scores, key=lambda k: scores[k]) if scores else COMMAND
        if isinstance(outcome, GroundedCommand) and heard not in (COMMAND, CUE) and scores[heard] >= SURE:
            # The words make a command, but the classifier is sure the utterance is something else
            # ("would you agree the fork is left of the knife?" whose question was not read): ask, do not act.
            return NluError("not_understood", lexicon.say("not_understood_kind", text=text,
                                                          example=example_command(scene)))
        return outcome

    def _command_reading(self, text: str, scores: dict[str, float], scene: SceneNames, lexicon: Lexicon,
                         context_target: str | None) -> Outcome:
        """The utterance read as instructions: its clauses and tasks, each grounded (nlu.tasks)."""
        assert self._clauses is not None and self._cues is not None
        if scores and max(scores, key=lambda k: scores[k]) == COMMAND and scores[COMMAND] >= SURE:
            text = without_question_frame(text, self._frames)  # "why don't you put ...": an order, not a negation
        text = _HYPHEN.sub(" ", text)  # "right-hand" is said and matched as "right hand"
        assert self._tasks is not None
        clauses = self._clauses.split(self._clauses.corrected(text)) or [(text, False)]
        pieces = self._tasks.pieces(clauses, _Reader(self, lexicon))
        # Several sentences, tasks or a restart ("on second thought, ..."): nlu.tasks decides which
        # instructions are tasks of their own; "it" in a later one is the object of an earlier one.
        answers: list[Said] = []
        target, reference = context_target, None
        for piece in pieces:
            outcome, is_instruction = self._clause(piece.text, scene, lexicon, target, implied=target,
                                                   earlier=reference, whole=text)
            about = None
            if isinstance(outcome, GroundedCommand):
                target, reference = outcome.target, outcome.references[-1]
                about = target
            elif is_instruction:
                named = objects_named(self._parsed(piece.text), scene)
                about = named[0]
                target, reference = named[0] or target, named[1] or reference
            answers.append(Said(outcome, is_instruction, piece, about))
        outcome = tasks_of(answers, lambda ordinal, part, error: NluError(
            error.error, lexicon.say("in_task", ordinal=ordinal, text=part, message=error.message)))
        if isinstance(outcome, Cue):  # "no, put it here": the correction may stand before the split
            outcome = self._cues.spot(text) or outcome
        return outcome

    def _request_code(self, text: str) -> str | None:
        """The request `text` said alone makes by the patterns (nlu.acts asks it of a clause)."""
        assert self._requests is not None
        said = self._requests.match(text)
        return said.request if said is not None else None

    def _heard_request(self, text: str, scores: dict[str, float], scene: SceneNames, lexicon: Lexicon,
                       context_target: str | None) -> Outcome | None:
        """The request the kind classifier hears in `text` (sure of it), with its arguments; None if it
        hears another kind, or is unsure, or the arguments make no request after all."""
        assert self._requests is not None
        if not scores:  # a model without the kind classifier: the request patterns decide, as before
            said = self._requests.match(text)
            return self._request(said, scene, lexicon, context_target) if said is not None else None
        kind = max(scores, key=lambda k: scores[k])
        if kind not in REQUESTS or scores[kind] < SURE:
            return None
        if kind in WITHOUT_ARGUMENTS:
            # A cue phrase said ("um, here you go") stands unless the request's own wording is there too.
            if self._cues is not None and self._cues.spot(text) is not None \
                    and self._requests.arguments(kind, text) is None:
                return None
            return Request(kind)
        said = self._requests.arguments(kind, text)
        if said is not None:
            request = self._request(said, scene, lexicon, context_target)
            if request is not None or kind != "holds":
                return request
        return self._request_from_roles(kind, text, scene, lexicon, context_target)

    def _request_from_roles(self, kind: str, text: str, scene: SceneNames, lexicon: Lexicon,
                            context_target: str | None) -> Outcome | None:
        """A request's arguments read from the NER's roles where no pattern of it matched: the relation
        asked about or to forget, the placement asked about, the object looked for."""
        parsed = self._parsed(split_run_together(text, lexicon))
        if kind in ("what_means", "forget"):
            relations = [m for m in parsed.mentions if m.label == "RELATION"]
            # Only a phrasing the ruler marked exactly: "take back what I taught you" names no "back" (behind).
            relation = relations[0].relation_id if len(relations) == 1 else None
            if relation is not None:
                return Request(kind, relation=relation)
            return Request("forget") if kind == "forget" and not relations else None
        if kind == "holds":
            outcome = ground(parsed, scene, lexicon, context_target)
            if isinstance(outcome, GroundedCommand):
                return Request("holds", relation=outcome.relation, target=outcome.target,
                               references=outcome.references)
            return None
        if kind == "where_is":
            named = objects_named(parsed, scene)[0]
            return Request("where_is", target=named) if named is not None else None
        return None

    def _clause(self, text: str, scene: SceneNames, lexicon: Lexicon, context_target: str | None,
                implied: str | None = None, earlier: str | None = None,
                whole: str | None = None) -> tuple[Outcome, bool]:
        """One instruction's outcome, and whether it was an instruction (not a request, cue or small talk).
        `whole` is the utterance, whose kind was decided already."""
        assert self._requests is not None and self._cues is not None
        if text != whole:
            scores = self._kinds(text) if self._kinds is not None else {}
            request = self._heard_request(text, scores, scene, lexicon, context_target)
            if request is not None:
                return request, False
        parsed = self._parsed(split_run_together(text, lexicon))
        outcome = ground(parsed, scene, lexicon, context_target, implied, earlier)
        cue = self._cues.spot(text)
        # "Put it here" is a cue unless the words also make a command ("put the cup here, right of the
        # plate"), or one that went wrong but names a relation ("put it there, next to the plate").
        if cue is not None and not isinstance(outcome, GroundedCommand) and not says_relation(parsed, lexicon):
            return cue, False
        logger.debug("%r -> %s -> %s", text, parsed.mentions, outcome)
        return outcome, bool(parsed.mentions) and not _small_talk(outcome, lexicon)

    def _request(self, said: RequestMatch, scene: SceneNames, lexicon: Lexicon,
                 context_target: str | None) -> Outcome | None:
        """Ground a request's arguments; None if it is not a request after all ("is it done?")."""
        if said.request in ("what_means", "forget") and said.phrase is not None:
            relation = relation_of_phrase(said.phrase, lexicon)
            if relation is None and not (said.quoted or said.term or may_name_relation(said.phrase, lexicon)):
                return None  # not about a relation ("what is the meaning of life?"): the ordinary reading
            if relation is None:
                known = ", ".join(s.phrase for s in lexicon.specs.values())
                return NluError("unknown_relation", lexicon.say("unknown_relation", phrase=said.phrase, relations=known))
            return Request(said.request, relation=relation, count=said.number if said.request == "forget" else None)
        if said.request == "holds":
            outcome = ground(self._parsed(said.statement or ""), scene, lexicon, context_target)
            if isinstance(outcome, GroundedCommand):
                return Request("holds", relation=outcome.relation, target=outcome.target,
                               references=outcome.references)
            return None if outcome.error in ("not_understood", "empty_input") else outcome
        if said.request == "where_is":
            found = ground_object(said.object or "", scene, lexicon, context_target)
            return found if isinstance(found, NluError) else Request("where_is", target=found)
        if said.request == "new_relation" and said.like is not None:  # "'next to' is like 'close to'"
            like = relation_of_phrase(said.like, lexicon)
            if like is None:  # "the cup is like a mug": no relation named, so the ordinary reading
                return None
            return Request("new_relation", phrase=said.phrase, relation=like)
        if said.request == "new_relation":
            return Request("new_relation", phrase=said.phrase, reference_count=2 if said.two_references else None)
        if said.request == "forget":
            return Request("forget", count=said.number)
        return Request(said.request)


@dataclass(frozen=True)
class _Reader:
    """nlu.tasks.Reader: what the pipeline says about a stretch of the utterance being understood."""

    understander: SpacyUnderstander
    lexicon: Lexicon

    def _parsed(self, text: str) -> Parsed:
        return self.understander._parsed(split_run_together(text, self.lexicon))

    def mentions_in(self, text: str) -> list[tuple[str, int, int]] | None:
        parsed = self._parsed(text)
        if parsed.text != text:
            return None
        starts, at, low = [], 0, text.lower()
        for w in parsed.words:  # each word is a piece of the text, in order ("'s" read as "s")
            at = low.find(w, at)
            if at < 0:
                return None
            starts.append(at)
            at += len(w)
        ends = [a + len(w) for a, w in zip(starts, parsed.words)]
        return [(m.label, starts[m.start], ends[m.end - 1]) for m in parsed.mentions]

    def says_task(self, text: str) -> bool:
        # Not says_relation: that one skips "can" after a relation, for "can you".
        parsed = self._parsed(text)
        return any(m.label == "RELATION" and any(w.isalnum() and w not in _NO_OBJECT for w in parsed.words[m.end:])
                   for m in parsed.mentions)

    def names_target(self, text: str, pronoun: bool) -> bool:
        parsed = self._parsed(text)
        return any(m.label == "TARGET" and (pronoun or set(parsed.span(m)) - PRONOUNS) for m in parsed.mentions)


def _small_talk(outcome: Outcome, lexicon: Lexicon) -> bool:
    """An error that says the words were no instruction at all ("Sorry, I didn't understand ...")."""
    opening = lexicon.messages["not_understood"].split("{", 1)[0]
    return isinstance(outcome, NluError) and outcome.error in ("not_understood", "empty_input") \
        and outcome.message.startswith(opening)
