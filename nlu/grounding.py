"""Pure grounding: recognised mentions + the scene's object names -> GroundedCommand | NluError.

Object phrases are matched against the scene by nlu.names (substring matching at word level, with
plurals, aliases and typos); relation phrases against the registry's phrasings, keywords and
typo corrections. Objects the NER did not label but that are named in the sentence are still
found, by scanning for the scene's names, and given their role from where they stand relative to
the relation phrase. "it" means the caller's `context_target`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Sequence, cast

from agent.core.catalogue import CATALOGUE
from agent.core.outcomes import GroundedCommand, NluError
from agent.core.relations import RelationRegistry, RelationSpec
from nlu.mentions import Parsed
from nlu.names import (ARTICLES, DETERMINERS, PRONOUNS, SEPARATORS, Match, SceneNames, find_objects, is_word, word_distance,
                       words_of)
from nlu.templates import Templates

__all__ = ["Lexicon", "SceneNames", "example_command", "ground", "ground_object", "match_relation", "relation_of_phrase",
           "split_run_together", "objects_named", "words_of", "is_word"]


# --- relations ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Lexicon:
    """What grounding knows besides the scene: relations and their phrasings, and the words to skip."""

    specs: dict[str, RelationSpec]
    phrases: dict[str, tuple[tuple[str, ...], ...]]
    keywords: dict[str, tuple[str, ...]]
    adjectives: frozenset[str]
    skippable: frozenset[str]
    messages: dict[str, str]
    relation_vocabulary: frozenset[str] = field(default=frozenset())
    novel_relations: frozenset[tuple[str, ...]] = field(default=frozenset())
    """Relation-like phrases that are not relations (yet): "next to" is a relation, just not a known one."""
    verbs: frozenset[str] = field(default=frozenset())
    """Placing verbs: a sentence with one is a command even when nothing in it can be grounded."""
    fillers: frozenset[str] = field(default=frozenset())
    """Hesitations ("uh", "um"): an utterance of nothing else is empty."""
    homophones: dict[str, str] = field(default_factory=dict)
    """Speech-recogniser spellings of the word meant: "rite" -> right, "serial" -> cereal."""
    gap_phrases: frozenset[tuple[str, ...]] = field(default=frozenset())
    """"reduce the distance between" (+ target "and" reference)."""
    more_references: dict[str, str] = field(default_factory=dict)
    """The relation meant with more references than a relation takes: between -> among."""
    side_relations: frozenset[str] = field(default=frozenset())
    """Relations a side word names ("on its left"): they refine a vaguer relation's place."""
    surfaces: frozenset[str] = field(default=frozenset())
    """The support surface ("table", "counter"): a place, not an object, unless the scene has one."""
    refined_by_sides: frozenset[str] = field(default=frozenset())
    """Vaguer relations a side word about the same reference makes precise (close_to)."""
    gap_words: dict[str, str] = field(default_factory=dict)
    """Word -> the relation it gives a named gap: "smaller" -> closer, "bigger" -> farther."""
    gap_nouns: frozenset[str] = field(default=frozenset())
    """"gap", "distance", "space": "the gap between A and B"."""
    moved: dict[tuple[str, ...], str] = field(default_factory=dict)
    """Phrasing -> the relation it means after a verb of moving: "move it away from" is farther."""
    moving_verbs: frozenset[str] = field(default=frozenset())
    """Verbs that move an object from where it is ("move", "push", "slide"), unlike "put"."""
    object_words: frozenset[str] = field(default=frozenset())
    """Nouns that name objects (the catalogue's names and aliases, objects.txt): after a scene name
    such a noun makes another object ("the tea towel"); any other word does not ("the remote control")."""
    small: tuple[tuple[str, ...], ...] = ()
    """Degree words of a small change ("a bit", "slightly"): a dynamic relation's degree "small"."""
    comparative: dict[tuple[str, str], str] = field(default_factory=dict)
    """(comparative word, relation said) -> the relation meant: ("more", close_to) -> closer."""
    negated: dict[str, str] = field(default_factory=dict)
    """Relation -> the relation its negation means when nothing else is said: close_to -> far_from."""
    modifier_words: frozenset[str] = field(default=frozenset())
    """Words of modifiers.txt that are no relation word: never typo-corrected into one ("upright")."""

    @classmethod
    def build(cls, templates: Templates, registry: RelationRegistry) -> Lexicon:
        specs = {s.id: s for s in registry}
        phrases: dict[str, tuple[tuple[str, ...], ...]] = {}
        keywords: dict[str, tuple[str, ...]] = {}
        # A relation taught at run time takes its phrase over from the templates' ("next to" was close_to).
        taught = {words_of(s.phrase) for s in registry if s.id not in templates.relations}
        for s in registry:
            known = templates.relations.get(s.id)
            said = {words_of(p) for p in known.phrases + known.gap_phrases} - taught if known else set()
            said.add(words_of(s.phrase))
            phrases[s.id] = tuple(sorted((p for p in said if p), key=lambda p: (-len(p), p)))
            keywords[s.id] = known.keywords if known else ()
        skippable = {w for line in templates.verbs + templates.fillers + templates.polite_before
                     + templates.polite_after for w in words_of(line)} | templates.modifiers.words()
        vocabulary = {w for ps in phrases.values() for p in ps for w in p} | {w for ks in keywords.values() for w in ks}
        return cls(specs, phrases, keywords, frozenset(templates.adjectives), frozenset(skippable),
                   dict(templates.messages), frozenset(vocabulary),
                   frozenset(words_of(p) for p in templates.novel_relations),
                   frozenset(w for v in templates.verbs for w in words_of(v)),
                   frozenset(f for f in templates.fillers if " " not in f), dict(templates.homophones),
                   frozenset(words_of(p) for r in templates.relations.values() for p in r.gap_phrases),
                   {r.id: r.more_references for r in templates.relations.values() if r.more_references},
                   frozenset(rid for rid, _ in templates.sides), templates.surfaces,
                   frozenset(templates.refined_by_sides),
                   {w: r.id for r in templates.relations.values() for w in r.gap_words if r.id in specs},
                   frozenset(w for r in templates.relations.values() for w in r.gap_nouns),
                   {words_of(p): r.id for r in templates.relations.values() for p in r.moved if r.id in specs},
                   frozenset(w for r in templates.relations.values() for w in r.moving_verbs),
                   _object_words(templates), tuple(words_of(p) for p in templates.modifiers.small),
                   _comparatives(templates, specs),
                   {said: meant for said, meant in templates.modifiers.negated if said in specs and meant in specs},
                   templates.modifiers.all_words() - vocabulary)

    def say(self, key: str, **fields: object) -> str:
        return self.messages[key].format(**fields)

    @property
    def dynamic(self) -> frozenset[str]:
        """Relations said as comparatives (closer, farther): the ones a degree word gives a degree."""
        return frozenset(self.comparative.values())


def _object_words(templates: Templates) -> frozenset[str]:
    names = [e.name for e in CATALOGUE.values()] + [a for e in CATALOGUE.values() for a in e.aliases]
    return frozenset(w for name in names + list(templates.objects) for w in words_of(name)[-1:]
                     if w not in DETERMINERS and len(w) > 2)


def _comparatives(templates: Templates, specs: dict[str, RelationSpec]) -> dict[tuple[str, str], str]:
    """("more", "close_to") -> "closer" from modifiers.txt's comparative: lines (known relations only)."""
    return {(w, said): meant for w, said, meant in templates.modifiers.comparatives if said in specs and meant in specs}


def _contains(words: Sequence[str], phrase: Sequence[str]) -> bool:
    n = len(phrase)
    return any(tuple(words[i:i + n]) == tuple(phrase) for i in range(len(words) - n + 1))


def match_relation(words: Sequence[str], lex: Lexicon) -> str | None:
    """The relation id a phrase means: exact phrasing, then the longest phrasing it contains, then a
    keyword; each tried again after correcting typos against the relation words."""
    said = [w for w in words if is_word(w)]
    corrected = [c for w in said for c in ((w,) if w in lex.modifier_words else _correct(w, lex.relation_vocabulary))]
    for ws in (said, corrected):
        for rid, ps in lex.phrases.items():
            if tuple(ws) in ps:
                return rid
        best: tuple[int, str] | None = None
        for rid, ps in lex.phrases.items():
            for p in ps:
                if (best is None or len(p) > best[0]) and _contains(ws, p):
                    best = (len(p), rid)
        if best is not None:
            return best[1]
        if any(_contains(ws, p) for p in lex.novel_relations):
            return None  # "right next to" is "next to", not "right of"
        for w in ws:
            for rid, ks in lex.keywords.items():
                if w in ks:
                    return rid
    return None


_FUNCTION = frozenset({"of", "to", "from", "on", "the", "in", "side", "a", "an", "at", "hand"})


def relation_of_phrase(phrase: str, lex: Lexicon) -> str | None:
    """The relation a person names when talking about it ("left of", "'in front'", "far_from", "right")."""
    words = words_of(phrase)
    if "_".join(words) in lex.specs:
        return "_".join(words)
    found = match_relation(words, lex)
    if found is not None:
        return found
    content = {w for w in words if w not in _FUNCTION}
    said = [rid for rid, ps in lex.phrases.items() if any({w for w in p if w not in _FUNCTION} == content for p in ps)]
    return said[0] if content and len(said) == 1 else None


_NOT_RELATION_WORDS = frozenset({"a", "an", "the", "and"})
"""Words of the relation vocabulary that say nothing about a relation on their own ("a joke")."""


def may_name_relation(phrase: str, lex: Lexicon) -> bool:
    """Whether a phrase asked about without quotes ("what does X mean?") can be a relation's name.

    It can if it holds a relation word ("next to", "kitty-corner from") or a relation-like phrase
    the NLU knows ("diagonal to"); "the meaning of life" or "tell me about yourself" are no
    questions about a relation, and are not answered with the relations the robot knows.
    """
    words = words_of(phrase)
    if any(_contains(words, p) for p in lex.novel_relations):
        return True
    return any(w in lex.relation_vocabulary and w not in _NOT_RELATION_WORDS for w in words)


def ground_object(phrase: str, scene: SceneNames, lex: Lexicon, context_target: str | None = None) -> str | NluError:
    """The scene object a phrase on its own names ("the red cup", "it"), or the error to say."""
    words = words_of(lex.homophones.get(phrase, phrase))
    content = [w for w in words if w not in DETERMINERS]
    if content in (["it"], ["this"], ["that"], ["them"]) or not content and words:
        if context_target is not None and context_target in scene.names:
            return context_target
        return NluError("missing_target", lex.say("missing_target_pronoun", pronoun=words[-1], objects=_join(scene.names)))
    matches = find_objects(words, scene, fuzzy=True)
    if matches:
        return max(matches, key=lambda m: (m.end - m.start, -m.cost, m.start)).name
    said = " ".join(w for w in content if w not in lex.adjectives) or " ".join(content) or phrase
    if not scene.names:
        return NluError("unknown_object", lex.say("unknown_object_empty_scene", name=said))
    return NluError("unknown_object", lex.say("unknown_object", name=said, objects=_join(scene.names)))


def split_run_together(text: str, lex: Lexicon) -> str:
    """Relation words written together, split before the NER reads them: "otherside", "nextto"."""
    def split(m: re.Match[str]) -> str:
        w = m.group(0)
        low = w.lower()
        if low in lex.relation_vocabulary or low in lex.modifier_words or len(low) < 5:
            return w  # "upright" is no "up right"
        for i in range(2, len(low) - 1):
            if low[:i] in lex.relation_vocabulary and low[i:] in lex.relation_vocabulary:
                return f"{w[:i]} {w[i:]}"
        return w
    return _ALPHA.sub(split, text)


_ALPHA = re.compile(r"[^\W\d_]+")


def _correct(word: str, vocabulary: frozenset[str]) -> tuple[str, ...]:
    """A relation word as meant: itself, its typo-corrected form, or a run-together pair ("infront")."""
    if word in vocabulary:
        return (word,)
    for i in range(1, len(word)):
        if word[:i] in vocabulary and word[i:] in vocabulary:
            return (word[:i], word[i:])
    return (_closest(word, vocabulary),)


@lru_cache(maxsize=16384)
def _closest(word: str, vocabulary: frozenset[str]) -> str:
    """The nearest known word within typo tolerance. On a tie a dropped or doubled letter beats a
    replaced one, being the commoner slip: "closr" -> closer, "closee" -> close."""
    best, best_key = word, None
    for v in vocabulary:
        d = word_distance(word, v)
        key = (d, len(v) == len(word), v)
        if d is not None and d > 0 and (best_key is None or key < best_key):
            best, best_key = v, key
    return best


# --- putting a command together --------------------------------------------------------------------


@dataclass(frozen=True)
class _Obj:
    """An object phrase: grounded (name), a pronoun, or unknown (neither). start/end are the words
    of the object's name itself when grounded, so the words around it can be read as the relation."""

    start: int
    end: int
    role: str | None
    name: str | None = None
    pronoun: str | None = None
    said: str = ""
    determined: bool = False
    """An unknown phrase after "the"/"a": surely meant as an object, so reported even if the rest fits."""

    @property
    def grounded(self) -> bool:
        return self.name is not None or self.pronoun is not None


def _parts(words: Sequence[str], start: int, end: int) -> list[tuple[int, int]]:
    """Split a (reference) phrase at "and", commas and determiners: "the fork the spoon and the knife"."""
    parts: list[tuple[int, int]] = []
    cur: int | None = None
    for i in range(start, end):
        w = words[i]
        if w in SEPARATORS or not is_word(w) or w in DETERMINERS:
            if cur is not None:
                parts.append((cur, i))
            cur = None
            continue
        if cur is None:
            cur = i
    if cur is not None:
        parts.append((cur, end))
    return parts


def _relation_like(said: Sequence[str], lex: Lexicon) -> bool:
    """Words that are (misspelt) relation words, which the NER took for an object: "the rigth of"."""
    return bool(said) and all(w in lex.relation_vocabulary or w not in lex.modifier_words
                              and _closest(w, lex.relation_vocabulary) != w for w in said)


def _object_phrase(words: Sequence[str], start: int, end: int, role: str, scene: SceneNames, lex: Lexicon) -> list[_Obj]:
    """Ground one TARGET/REFERENCE mention (possibly naming several objects)."""
    content = [i for i in range(start, end) if is_word(words[i]) and words[i] not in DETERMINERS]
    if len(content) == 1 and words[content[0]] in PRONOUNS:
        return [_Obj(content[0], content[0] + 1, role, pronoun=words[content[0]])]
    matches = [Match(m.name, m.start + start, m.end + start, m.cost, m.partial)
               for m in find_objects(words[start:end], scene, fuzzy=True)]
    if not matches:  # the NER may have cut a multi-word name short: look just around it
        lo, hi = max(0, start - 2), min(len(words), end + 2)
        matches = [Match(m.name, m.start + lo, m.end + lo, m.cost, m.partial) for m in find_objects(words[lo:hi], scene, fuzzy=True)
                   if m.start + lo < end and m.end + lo > start]
    out: list[_Obj] = []
    for a, b in _parts(words, start, end) or [(start, end)]:
        inside = [m for m in matches if m.start < b and m.end > a]
        if inside:
            m = max(inside, key=lambda m: (m.end - m.start, -m.cost, m.start))  # the head noun comes last
            # "the pizza box" with only a cereal box in the scene: a modifier that contradicts it.
            other = [words[i] for i in range(a, m.start) if is_word(words[i]) and words[i] not in DETERMINERS
                     and words[i] not in lex.adjectives and words[i] not in lex.skippable]
            # "the tea towel" with a tea in the scene: a noun after the name makes it another object.
            # Any other word after it is a modifier ("the mug squarely") or part of the name said in
            # full ("the remote control" for the remote).
            after = [w for w in words[m.end:b] if is_word(w) and w not in lex.skippable and w not in _CUE_WORDS
                     and w != "s" and w not in lex.gap_words and w not in lex.adjectives
                     and w in lex.object_words and not _relation_like([w], lex)]
            if (m.partial and other) or after:
                out.append(_Obj(a, b, role, said=" ".join(other + list(words[m.start:b])), determined=True))
                continue
            out.append(_Obj(m.start, m.end, role, name=m.name))
            continue
        said = [words[i] for i in range(a, b) if is_word(words[i])]
        nouns = [w for w in said if w not in lex.adjectives and w not in lex.skippable]
        if not nouns or _relation_like(nouns, lex):
            continue  # a verb, filler, bare adjective or relation word the NER mislabelled
        determined = a > 0 and words[a - 1] in ARTICLES
        out.append(_Obj(a, b, role, said=" ".join(nouns), determined=determined))
    return _merge_same(out)


def _merge_same(objs: list[_Obj]) -> list[_Obj]:
    """"the red cup" split by a stray separator must not become two cups."""
    out: list[_Obj] = []
    for o in objs:
        if out and o.name is not None and out[-1].name == o.name and out[-1].end >= o.start - 1:
            continue
        out.append(o)
    return out


def _join(items: Sequence[str]) -> str:
    return ", ".join(items)


def example_command(scene: SceneNames) -> str:
    a, b = (scene.names + ("cup", "plate"))[:2] if len(scene.names) != 1 else (scene.names[0], "plate")
    return f"put the {a} to the right of the {b}"


def _refs_text(refs: Sequence[str]) -> str:
    names = [f"the {r}" for r in refs]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def _content(words: Sequence[str], start: int, end: int) -> list[str]:
    return [w for w in words[start:end] if is_word(w) and w not in DETERMINERS and w not in SEPARATORS]


def _find_objects_in_sentence(parsed: Parsed, scene: SceneNames, lex: Lexicon) -> list[_Obj]:
    """Object phrases the NER labelled, then the scene names and pronouns it did not label."""
    words = parsed.words
    covered = [False] * len(words)
    objs: list[_Obj] = []
    in_relation = [False] * len(words)
    for m in parsed.mentions:
        for i in range(m.start, m.end):
            covered[i] = True
            in_relation[i] = m.label == "RELATION"
        if m.label in ("TARGET", "REFERENCE"):
            objs += _object_phrase(words, m.start, m.end, m.label, scene, lex)
    for f in find_objects(words, scene, fuzzy=False):
        span = range(f.start, f.end)
        single_common = f.end - f.start == 1 and words[f.start] in lex.skippable \
            and not (f.start > 0 and words[f.start - 1] in ARTICLES)  # "can you ...", but "the can"
        # A relation mention may have swallowed the reference ("to the cup"), never a relation word.
        free = all(not covered[i] or (in_relation[i] and words[i] not in lex.relation_vocabulary) for i in span)
        if free and not single_common:
            objs.append(_Obj(f.start, f.end, None, name=f.name))
    for i, w in enumerate(words):
        if w == "it" and not covered[i]:
            objs.append(_Obj(i, i + 1, None, pronoun=w))
    return sorted(objs, key=lambda o: o.start)


@dataclass(frozen=True)
class _Said:
    """One relation phrase of the utterance, with the objects that follow it (its references)."""

    rid: str | None
    start: int
    end: int
    words: str
    negated: bool
    objects: tuple[_Obj, ...]
    possessive: bool = False
    """Said after its reference: "the plate's left side"."""
    base: str | None = None
    """The relation of the phrase itself, before the verb of moving made it another ("away from")."""


@dataclass(frozen=True)
class _Choice:
    """The relation the utterance asserts, and what the other relation phrases leave out."""

    rid: str | None
    at: int
    """Word index where it is said (where its possessor starts: "the plate's left side")."""
    said: str
    excluded: tuple[_Obj, ...] = ()
    """Objects of negated phrases and support surfaces: they fill no role."""
    gap: bool = False
    """"reduce the distance between the fork and the knife": the first object is the target."""
    rivals: tuple[_Said, ...] = ()
    """Two different asserted relations: the person must say which."""


_NEGATORS = frozenset({"not", "n't", "nt", "never", "rather", "instead", "nor", "nowhere", "except"})
_CLAUSE_EDGES = frozenset({",", "but", ";", "-", "and", ".", ":"})


def _phrases_said(parsed: Parsed, objs: Sequence[_Obj], lex: Lexicon) -> list[_Said]:
    """Every RELATION mention with its relation, whether it is negated, and the objects after it."""
    words = parsed.words
    named = [o for o in objs if o.name is not None]
    # A scene object the NER called a relation ("the laptop") is the object, not a phrase.
    mentions = sorted((m for m in parsed.mentions if m.label == "RELATION" and not (
        m.relation_id is None and any(m.start <= o.start and o.end <= m.end for o in named)
        and match_relation(parsed.span(m), lex) is None)), key=lambda m: m.start)
    out: list[_Said] = []
    previous_end = 0
    for k, m in enumerate(mentions):
        rid = m.relation_id if m.relation_id in lex.specs else match_relation(parsed.span(m), lex)
        base = rid
        rid = _after_moving(parsed.span(m), words, rid, lex)
        rid = _compared(words, m.start, m.end, _said_from(objs, m.start, previous_end), rid, lex)
        start = m.start
        # "the plate's left side": the possessor before "'s" is the reference.
        owner = [o for o in objs if o.end == m.start - 1 and words[m.start - 1] == "s" and o.role != "TARGET"]
        negated = _negated(words, start, previous_end)
        nxt = mentions[k + 1].start if k + 1 < len(mentions) else len(words)
        if owner:
            start, objects = owner[0].start, tuple(owner)
        else:
            objects = tuple(o for o in objs if m.end <= o.start < nxt and o.role != "TARGET")
        out.append(_Said(rid, start, m.end, " ".join(_content(words, m.start, m.end)), negated, objects, bool(owner),
                         base))
        if rid is not None:  # "not anywhere" labelled alone still negates the phrase after it
            previous_end = m.end
    # "on the plate's left side": "on" only introduces the possessor, the side word is the relation.
    owned = {o for p in out if p.possessive for o in p.objects}
    return [p for p in out if p.possessive or not p.objects or not set(p.objects) <= owned]


def _after_moving(phrase: Sequence[str], words: Sequence[str], rid: str | None, lex: Lexicon) -> str | None:
    """The relation a phrasing means given the sentence's verb: "move the orange away from the apple"
    is farther (the first verb moves it from where it is), "put the juice away from the tea" far_from."""
    said = [w for w in phrase if is_word(w)]
    if not any(_contains(said, p) for p in lex.moved):
        return rid
    longest = max((p for ps in lex.phrases.values() for p in ps if _contains(said, p)), key=len, default=())
    moved = lex.moved.get(longest)  # "far away from" is itself a phrasing: it keeps its relation
    verb = next((w for w in words if w in lex.verbs or w in lex.moving_verbs), None)
    return moved if moved is not None and verb in lex.moving_verbs else rid


def _said_from(objs: Sequence[_Obj], start: int, previous_end: int) -> int:
    """Where the words said about a relation phrase begin: after the object or phrase before it,
    at most four words back ("the cup *a bit more* near the bowl")."""
    ends = [o.end for o in objs if o.end <= start]
    return max([previous_end, start - 4] + ends[-1:])


def _compared(words: Sequence[str], start: int, end: int, lo: int, rid: str | None, lex: Lexicon) -> str | None:
    """A comparative made of "more"/"less" and a relation phrase: "more near" and "less far from"
    are closer, "more away from" and "less close to" farther. A phrasing that holds the word
    itself ("make less space between", "more distant from") keeps its own relation."""
    if rid is None:
        return None
    inside = [w for w in words[start:end] if is_word(w)]
    whole = tuple(w for w in inside if w not in DETERMINERS)
    said = list(words[lo:start]) + ([] if any(whole in ps for ps in lex.phrases.values()) else inside)
    for w in reversed(said):
        meant = lex.comparative.get((w, rid))
        if meant is not None:
            return meant
    return rid


def _degree(parsed: Parsed, choice: _Choice, objs: Sequence[_Obj], lex: Lexicon) -> str | None:
    """ "small" for a dynamic relation said with a small-degree word ("a bit closer", "slightly
    farther", "a touch less far"); static relations and plain comparatives have none."""
    if choice.rid not in lex.dynamic or choice.at < 0:
        return None
    words = parsed.words
    end = next((m.end for m in parsed.mentions if m.label == "RELATION" and m.start <= choice.at < m.end),
               min(len(words), choice.at + 4))
    # ... anywhere in its clause but in an object's name: "just slightly nudge the cup nearer the
    # bowl", "towards the salt a little".
    edges = _CLAUSE_EDGES - {"and"}
    start = max([0] + [i + 1 for i in range(0, choice.at) if words[i] in edges])
    stop = next((i for i in range(end, len(words)) if words[i] in edges), len(words))
    named = [(o.start, o.end) for o in objs]  # a grounded object's span is its name alone
    said = tuple(w for i, w in enumerate(words[start:stop], start)
                 if start <= i < stop and not any(a <= i < b for a, b in named))
    return "small" if any(_contains(said, p) for p in lex.small) else None


def _negated(words: Sequence[str], start: int, since: int = 0) -> bool:
    """A negator in the same clause, before the phrase: "not on the plate", ", not next to it"."""
    lo = max([since] + [i + 1 for i in range(since, start) if words[i] in _CLAUSE_EDGES])
    if lo >= 2 and words[lo - 1] == "but" and words[lo - 2] in _ANYWHERE:
        return True  # "anywhere but near the bowl"
    return any(w in _NEGATORS for w in words[lo:start])


_ANYWHERE = frozenset({"anywhere", "everywhere", "somewhere", "anyplace"})


def _or_between(words: Sequence[str], p: _Said, q: _Said) -> bool:
    """Two relation phrases offered as a choice: "or" between them (before q's objects)."""
    return "or" in words[p.start:q.start]


def _offered_before(words: Sequence[str], p: _Said, lex: Lexicon) -> _Said | None:
    """A relation the NER left unlabelled just before "or" and `p`: "either to the left or to the right of"."""
    at = [i for i in range(max(0, p.start - 2), p.start + 1) if i < len(words) and words[i] == "or"]
    if not at:
        return None
    lo = max(0, at[0] - 4)
    rid = match_relation(words[lo:at[0]], lex)
    return _Said(rid, lo, at[0], " ".join(words[lo:at[0]]), False, ()) if rid and rid != p.rid else None


def _refined(placed: Sequence[_Said], lex: Lexicon) -> _Said | None:
    """A side word and a vaguer relation said about one reference, in either order: the side word."""
    if len(placed) != 2:
        return None
    a, b = placed
    vague, side = (a, b) if a.rid in lex.refined_by_sides else (b, a)
    if vague.rid not in lex.refined_by_sides or side.rid not in lex.side_relations:
        return None
    same = {o.name for o in side.objects} & {o.name for o in vague.objects} - {None}
    pronoun = all(o.pronoun for o in (b.objects or ()))
    return side if same or pronoun else None


def _named_gap(words: Sequence[str], lex: Lexicon) -> tuple[str, int] | None:
    """(closer | farther, index of "between") when the gap itself is named and a word says its way."""
    for i, w in enumerate(words):
        if w == "between" and lex.gap_nouns & set(words[max(0, i - 2):i]):
            ways = {lex.gap_words[x] for x in words if x in lex.gap_words}
            if len(ways) == 1:
                return ways.pop(), i
    return None


def _on_surface(words: Sequence[str], p: _Said, lex: Lexicon) -> bool:
    """The phrase is said about the support surface: the first word after it that is no
    determiner or adjective is a surface word ("on *the counter*")."""
    after = next((w for w in words[p.end:] if is_word(w) and w not in DETERMINERS and w not in lex.adjectives), "")
    return after in lex.surfaces


def _is_surface(o: _Obj, lex: Lexicon) -> bool:
    return o.name is None and o.pronoun is None and bool(o.said) and o.said.split()[-1] in lex.surfaces


def _relation(parsed: Parsed, objs: Sequence[_Obj], lex: Lexicon) -> _Choice:
    """The asserted relation: negated phrases are dropped, a side word refines a vaguer phrase
    ("beside the plate, on its left"), and two different relations are a question back."""
    words = parsed.words
    said = _phrases_said(parsed, objs, lex)
    if not any(p.rid is not None and not p.negated for p in said):
        # Only a negated phrase: "not close to the bowl" is far from it, "not far from" close to it
        # (`negated:` of commands/<relation>.txt); any other negated relation is asked back.
        said = [replace(p, rid=lex.negated[p.rid], negated=False) if p.negated and p.rid in lex.negated else p
                for p in said]
    # "move the mug away from the kettle, not near it": the negation says the place, far from it.
    said = [replace(p, rid=p.base) if p.base is not None and p.base != p.rid and not p.negated and any(
        q.negated and lex.negated.get(q.rid or "") == p.base for q in said) else p for p in said]
    excluded = {o for o in objs if _is_surface(o, lex)}
    excluded |= {o for p in said if p.rid is not None and p.negated for o in p.objects}
    # "on the counter, over there, behind the cup": a phrase about the support surface places nothing.
    kept = [p for p in said if p.rid is not None and not p.negated and not (not p.objects and _on_surface(words, p, lex))]
    placed = [p for p in kept if any(o not in excluded and o.grounded for o in p.objects)]
    sides = [p for p in kept if p not in placed and p.rid in lex.side_relations]
    # "left or right of the plate", "on the plate or beside it": the person offers a choice.
    offered = [(p, q) for p, q in zip(kept, kept[1:]) if p.rid != q.rid and _or_between(words, p, q)]
    offered += [(o, p) for p in kept for o in [_offered_before(words, p, lex)] if o is not None]
    if offered:
        p, q = offered[0]
        shared = q.objects if not p.objects else p.objects
        return _Choice(p.rid, p.start, p.words, tuple(excluded),
                       rivals=(_Said(p.rid, p.start, p.end, p.words, False, p.objects or shared),
                               _Said(q.rid, q.start, q.end, q.words, False, q.objects or shared)))
    gap = _named_gap(words, lex)
    if gap is not None:  # "make the gap between the cup and the kettle bigger"
        return _Choice(gap[0], gap[1], "", tuple(excluded), gap=True)
    if placed:
        first = placed[0]
        if sides and first.rid in lex.refined_by_sides:  # "next to the plate, on its left" -> left_of
            return _Choice(sides[0].rid, first.start, sides[0].words, tuple(excluded))
        refined = _refined(placed, lex)
        if refined is not None:  # "left of the tea, right beside it" -> left_of
            return _Choice(refined.rid, placed[0].start, refined.words, tuple(excluded))
        rivals = tuple(p for p in placed if p.rid != first.rid)
        return _Choice(first.rid, first.start, first.words, tuple(excluded),
                       tuple(words_of(first.words)) in lex.gap_phrases, (first,) + rivals if rivals else ())
    if kept:
        return _Choice(kept[0].rid, kept[0].start, kept[0].words, tuple(excluded),
                       tuple(words_of(kept[0].words)) in lex.gap_phrases)
    # The NER may have split a misspelt phrase ("the rigth of") or missed it: read the words between
    # consecutive objects, which is where a relation phrase stands.
    anchors = [o for o in objs if o.grounded]
    gaps = [(a.end, b.start) for a, b in zip(anchors, anchors[1:]) if b.start > a.end]
    for lo, hi in gaps:
        if any(w in _NEGATORS for w in words[lo:hi]):
            continue  # "the cup not left of the plate" asserts no relation
        rid = match_relation(words[lo:hi], lex)
        if rid is not None:
            return _Choice(rid, lo, " ".join(_content(words, lo, hi)), tuple(excluded))
    # What to call the unknown phrase: a new relation the NER labelled, else the words between objects.
    relations = [m for m in parsed.mentions if m.label == "RELATION"]
    labelled = [tuple(_content(words, m.start, m.end)) for m in relations if not _negated(words, m.start)]
    gap_words = [[w for w in _content(words, lo, hi) if w not in _CUE_WORDS] for lo, hi in gaps
                 if not any(w in _NEGATORS for w in words[lo:hi])]
    phrase = next((" ".join(p) for p in labelled if p in lex.novel_relations), "") \
        or next((" ".join(g) for g in gap_words if g), "") or next((" ".join(p) for p in labelled if p), "")
    return _Choice(None, relations[0].start if relations else -1, phrase, tuple(excluded))


_CUE_WORDS = frozenset({"here", "there", "over"})


def says_relation(parsed: Parsed, lex: Lexicon) -> bool:
    """Does the utterance name a relation, known or new ("next to")? Cue words do not count:
    "put it right here" names none."""
    for m in parsed.mentions:
        said = tuple(_content(parsed.words, m.start, m.end))
        after = [w for w in parsed.words[m.end:] if is_word(w) and w not in lex.skippable
                 and w not in DETERMINERS and w not in {"here", "there"}]
        if m.label != "RELATION" or not said or {"here", "there"} & set(said) or not after \
                or _negated(parsed.words, m.start):
            continue  # "put it back here": no reference follows, so no relation is named; "not right"
        if said in lex.novel_relations or m.relation_id in lex.specs or match_relation(said, lex) is not None:
            return True
    return False


def ground(parsed: Parsed, scene: SceneNames, lex: Lexicon, context_target: str | None = None,
           implied_target: str | None = None, earlier_reference: str | None = None) -> GroundedCommand | NluError:
    """Turn recognised mentions into a command, or the error a person should hear about first.

    `implied_target` is the object of an earlier clause of the same utterance, meant when this one
    names none ("put it behind, no, in front of the plate", "Closer to the bowl, please."), and
    `earlier_reference` what a reference "it" means there ("on the left of the bowl - no wait - on
    the right of it").
    """
    parsed = Parsed(parsed.text, spoken(parsed.words, lex), parsed.mentions)
    words = parsed.words
    objects_text = _join(scene.names)
    if not any(is_word(w) for w in words):
        return NluError("empty_input", lex.say("empty_input", example=example_command(scene)))
    objs = _find_objects_in_sentence(parsed, scene, lex)
    choice = _relation(parsed, objs, lex)
    # Objects of a negated phrase ("not on the plate") and the support surface fill no role; a
    # pronoun after a negated phrase means its object ("not on the plate but next to it").
    antecedent = next((o.name for o in reversed(choice.excluded) if o.name), None) or earlier_reference
    objs = [o for o in objs if o not in choice.excluded]
    unknown = [o for o in objs if not o.grounded]
    grounded = [o for o in objs if o.grounded]
    # Nothing to ground, no placing verb, no relation phrase: small talk, not a command.
    said_relation = choice.rid is not None or any(
        m.label == "RELATION" and tuple(_content(words, m.start, m.end)) in lex.novel_relations
        for m in parsed.mentions)
    if not any(o.name for o in objs) and not said_relation and not lex.verbs & set(words):
        return NluError("not_understood", lex.say("not_understood", text=_quote(parsed.text),
                                                  example=example_command(scene)))

    def unknown_object(o: _Obj) -> NluError:
        if not scene.names:
            return NluError("unknown_object", lex.say("unknown_object_empty_scene", name=o.said))
        return NluError("unknown_object", lex.say("unknown_object", name=o.said, objects=objects_text))

    hard = [o for o in unknown if o.determined and not _aside(o, parsed, grounded, choice, lex)]
    if hard:
        return unknown_object(hard[0])
    if choice.rivals:
        return _two_relations(choice.rivals, grounded, lex, context_target)
    outcome = _command(parsed, grounded, choice, scene, lex, context_target, antecedent, implied_target)
    if isinstance(outcome, GroundedCommand) and outcome.relation in lex.dynamic:
        outcome = replace(outcome, degree=_degree(parsed, choice, objs, lex))
    # An unknown word without an article may be a filler the NER mislabelled ("so yeah put ..."):
    # it only matters if the command does not work out without it, and is part of the relation
    # phrase if it stands in it ("put the can diagonal to the book").
    phrase_words = set(choice.said.split())
    unknown = [o for o in unknown if not (choice.rid is None and set(o.said.split()) <= phrase_words)]
    pronoun_target = any(o.pronoun and o.start < choice.at for o in grounded)  # "that's wrong, put it ..."
    explains = _UNKNOWN_MAY_EXPLAIN - ({"missing_target"} if pronoun_target else set())
    if unknown and isinstance(outcome, NluError) and outcome.error in explains:
        return unknown_object(unknown[0])
    return outcome


_PREPOSITIONS = frozenset({"to", "of"})


def spoken(words: Sequence[str], lex: Lexicon) -> tuple[str, ...]:
    """The words meant where a speech recogniser wrote a homophone: "rite" -> right, "serial" ->
    cereal. One meaning a preposition ("two"/"too" -> to) only before a determiner or a relation
    word ("two the left of", "closer too the bowl"), so "the two cups" and "too far" stay as said."""
    out = []
    for i, w in enumerate(words):
        meant = lex.homophones.get(w, w)
        if meant in _PREPOSITIONS and meant != w:
            nxt = words[i + 1] if i + 1 < len(words) else ""
            meant = meant if nxt in DETERMINERS or nxt in lex.relation_vocabulary and nxt not in _PREPOSITIONS else w
        out.append(meant)
    return tuple(out)


def _is_verb(word: str, lex: Lexicon) -> bool:
    """A placing verb, also as said in "-ing" ("putting", "placing", "setting")."""
    if word in lex.verbs:
        return True
    stem = word[:-3] if word.endswith("ing") else ""
    return bool(stem) and (stem in lex.verbs or stem + "e" in lex.verbs or stem[:-1] in lex.verbs)


def _aside(o: _Obj, parsed: Parsed, grounded: Sequence[_Obj], choice: _Choice, lex: Lexicon) -> bool:
    """An unknown noun phrase that stands outside the command: in a preamble before the verb, when
    the object to move and its relation are said after the verb ("would you be *a star* and put the
    cup behind ...", "on *the count* of three, put the bowl behind ..."), or in a phrase after the
    references that starts with other words and names no relation ("..., facing *the same way*")."""
    words = parsed.words
    relations = [m.start for m in parsed.mentions if m.label == "RELATION"]
    verb = next((i for i, w in enumerate(words) if _is_verb(w, lex) and i > o.end), None)
    if verb is not None and any(g.name and g.start > verb for g in grounded) and any(r > verb for r in relations):
        return True
    before = [g for g in grounded if g.name and choice.at >= 0 and choice.at < g.end <= o.start]
    if not before:
        return False
    between = [w for w in words[before[-1].end:o.start] if is_word(w) and w not in DETERMINERS]
    if lex.surfaces & set(between):
        return True  # a place said after the command: "... on the worktop by the window"
    return bool(between) and not any(w in SEPARATORS for w in between) \
        and not any(before[-1].end <= r < o.start for r in relations)


def objects_named(parsed: Parsed, scene: SceneNames) -> tuple[str | None, str | None]:
    """(the object the NER labelled as the one to move, the last reference), each if named."""
    named: dict[str, str | None] = {"TARGET": None, "REFERENCE": None}
    for m in parsed.mentions:
        if m.label in named:
            found = find_objects(parsed.span(m), scene, fuzzy=True)
            if found and (m.label == "REFERENCE" or named["TARGET"] is None):
                named[m.label] = found[-1].name
    return named["TARGET"], named["REFERENCE"]


def _two_relations(rivals: Sequence[_Said], objs: Sequence[_Obj], lex: Lexicon, context_target: str | None) -> NluError:
    """"Should I put the cup left of the plate or behind the bowl?": never a silently chosen one."""
    target = next((o.name for o in objs if o.role == "TARGET" and o.name), None) or context_target or "object"

    named = [o.name for r in rivals for o in r.objects if o.name and o.name != target]

    def said(p: _Said) -> str:  # "on the plate or beside it": "it" is the plate
        names = [o.name or (named[0] if named else context_target) or "it" for o in p.objects if o.name != target]
        return f"{lex.specs[p.rid].phrase} {_refs_text(names)}" if names and p.rid else lex.specs[p.rid or ""].phrase

    return NluError("ambiguous_relation", lex.say("ambiguous_relation", target=target, first=said(rivals[0]),
                                                  second=said(rivals[1])))


_UNKNOWN_MAY_EXPLAIN = frozenset({"missing_target", "missing_reference", "not_understood"})
"""Errors an unrecognised word may be the cause of: it may be the object that seems missing."""


def _command(parsed: Parsed, objs: list[_Obj], choice: _Choice, scene: SceneNames,
             lex: Lexicon, context_target: str | None, antecedent: str | None = None,
             implied_target: str | None = None) -> GroundedCommand | NluError:
    objects_text = _join(scene.names)
    rid, r_at, said = choice.rid, choice.at, choice.said
    if rid is None:
        if said:
            known = _join([s.phrase for s in lex.specs.values()])
            return NluError("unknown_relation", lex.say("unknown_relation", phrase=said, relations=known))
        if not objs:
            return NluError("not_understood", lex.say("not_understood", text=_quote(parsed.text),
                                                      example=example_command(scene)))
        first = next((o.name for o in objs if o.name), None) or context_target or "object"
        return NluError("not_understood", lex.say("unknown_relation_no_phrase", target=first,
                                                  example=example_command(scene)))
    spec = lex.specs[rid]
    phrase = spec.phrase

    # Roles: trust the NER's labels, and place what it did not label by where it stands.
    targets = [o for o in objs if o.role == "TARGET"]
    refs = [o for o in objs if o.role == "REFERENCE"]
    loose = [o for o in objs if o.role is None]
    relation_first = all(o.start > r_at for o in objs)
    before = [o for o in refs + loose if o.end <= r_at and not relation_first]
    if targets or len(before) > 1:  # "put the salt and (the) pepper behind the plate": two targets
        targets = sorted(targets + [o for o in before if o.name], key=lambda o: o.start)
    elif before:  # "stack the cup onto the plate": the NER called the cup a reference
        targets = before
    if not targets and choice.gap:
        after = sorted((o for o in refs + loose if o.start >= r_at), key=lambda o: o.start)
        targets = after[:1]  # "reduce the distance between the fork and the knife": the fork moves
    if not targets:
        if loose and loose[-1].start > r_at and len(refs) + len(loose) > spec.min_references:
            targets = [loose[-1]]  # "between the fork and the spoon, put the plate"
    if relation_first and len(targets) > 1:
        # "Between the fork and the spoon, put the plate": the object after the verb is the one to
        # move, those between the relation and the verb are its references, whatever the NER said.
        verb = next((i for i in range(max(r_at, 0), len(parsed.words)) if parsed.words[i] in lex.verbs), None)
        moved = [o for o in targets if verb is not None and o.start > verb]
        if moved and len(moved) < len(targets):
            refs, targets = refs + [o for o in targets if o not in moved], moved
    refs = sorted([o for o in refs + loose if o not in targets and o.start >= r_at], key=lambda o: o.start)
    if len(targets) > 1 and not choice.gap and any(o.start < r_at for o in targets):
        # The NER called a reference a target: the object to move stands before the relation.
        refs = sorted(refs + [o for o in targets if o.start >= r_at], key=lambda o: o.start)
        targets = [o for o in targets if o.start < r_at]
    elif not refs and len(targets) > 1:
        refs = [o for o in targets if o.start >= r_at]
        targets = [o for o in targets if o.start < r_at] or targets[:1]

    named = list(dict.fromkeys(o.name for o in targets if o.name))
    if len(named) > 1:
        return NluError("not_understood", lex.say("one_target", targets=" or the ".join(named)))
    target = next((o for o in targets if o.name), None)
    pronoun = next((o for o in targets if o.pronoun), None)
    if target is not None:
        target_name = cast(str, target.name)  # picked for having a name
    elif pronoun is not None and context_target is not None and context_target in scene.names:
        target_name = context_target
    elif pronoun is not None:
        return NluError("missing_target", lex.say("missing_target_pronoun", pronoun=pronoun.pronoun,
                                                  objects=objects_text))
    elif implied_target is not None and implied_target in scene.names:
        target_name = implied_target
    else:
        return NluError("missing_target", lex.say("missing_target", objects=objects_text))

    ref_names: list[str] = []
    for o in refs:
        if o.name is not None:
            ref_names.append(o.name)
        elif ref_names:
            continue  # "next to the bowl, behind it": the reference named just before
        elif antecedent is not None:
            ref_names.append(antecedent)  # "not on the plate but next to it"
        elif context_target is not None and context_target in scene.names:
            ref_names.append(context_target)  # "put the cup next to it": the previous target
    if not ref_names and not refs and choice.excluded and antecedent is not None:
        ref_names.append(antecedent)  # "not next to the kettle but well away": away from the kettle
    ref_names = list(dict.fromkeys(ref_names))
    if not spec.accepts(len(ref_names)) and len(ref_names) > spec.min_references:
        # "behind the teapot with the handle pointing at the kettle": the later object is in an aside
        ref_names = _before_aside(parsed.words, [o for o in refs if o.name], ref_names, lex)
    if target_name in ref_names:
        if len(ref_names) == 1 or not spec.accepts(len(ref_names) - 1):
            return NluError("target_is_reference", lex.say("target_is_reference", target=target_name, phrase=phrase))
        ref_names.remove(target_name)
    if len(ref_names) < spec.min_references:
        if not ref_names:
            return NluError("missing_reference", lex.say("missing_reference", target=target_name, phrase=phrase))
        return NluError("missing_reference", lex.say("missing_reference_count", phrase=phrase, target=target_name,
                                                     needed=_number(spec.min_references), named=_named(ref_names)))
    group = lex.more_references.get(rid)
    if not spec.accepts(len(ref_names)) and group in lex.specs and lex.specs[group].accepts(len(ref_names)):
        rid, spec = group, lex.specs[group]  # "between the fork, the knife and the spoon" -> among
    if not spec.accepts(len(ref_names)):
        return NluError("not_understood", lex.say("too_many_references", phrase=phrase, n=len(ref_names),
                                                  references=_refs_text(ref_names)))
    return GroundedCommand(target_name, rid, tuple(ref_names))


def _before_aside(words: Sequence[str], refs: Sequence[_Obj], names: list[str], lex: Lexicon) -> list[str]:
    """The references said before the first one that follows other words than separators and
    determiners (a trailing phrase: "with the handle pointing at the kettle"), or all of them."""
    for k in range(1, len(refs)):
        between = [w for w in words[refs[k - 1].end:refs[k].start] if is_word(w) and w not in DETERMINERS]
        if any(w not in SEPARATORS and w not in lex.relation_vocabulary for w in between):
            kept = list(dict.fromkeys(o.name for o in refs[:k] if o.name))
            return kept if kept else names
    return names


def _quote(text: str, limit: int = 60) -> str:
    """The utterance as the robot repeats it back: trimmed, and cut short if long."""
    t = " ".join(text.split())
    return t if len(t) <= limit else t[:limit - 3].rstrip() + "..."


def _number(n: int) -> str:
    return {1: "one", 2: "two", 3: "three"}.get(n, str(n))


def _named(refs: Sequence[str]) -> str:
    return "only " + _refs_text(refs) if refs else "none"
