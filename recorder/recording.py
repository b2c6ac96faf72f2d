"""The session recorder: every step of a dialogue in one rerun .rrd file (the only module importing rerun).

Entity layout (what the blueprint arranges; docs/recording.md shows it):

    /world                     3D scene, right-handed, z up (formats.md world frame)
    /world/table               the table top (static unless its size changes)
    /world/objects/<name>      each object as a box, cylinder or sphere, labelled with its name
    /world/arm/links, /bones   the arm's link frames as small boxes and the chain between them
    /world/plan/candidates     every sampled candidate: feasible ones coloured by density,
                               rejected ones grey (a shade per reason), each labelled with its verdict:
                               the reason, "ok", or "ok but untypical" (outside the model's
                               acceptance, PlanView.accepted: the test it places and answers by)
    /world/plan/chosen         the chosen resting position, and /pin: a pin above it carrying the
                               plan's label (high enough not to sit on the target's own label)
    /world/plan/distribution   points drawn from the relation's model around the references
    /world/plan/references     the references' bounding box, the model's frame anchor
    /camera/image              the camera's picture of the table at each dialogue step
    /dialogue/person, /robot   what was said (/dialogue/world: what the person did by hand)
    /steps/state, /nlu, /plan  the state machine's transitions, each grounding result, each plan's tally
    /model/<relation>/summary  the model in a person's units (cm, degrees, demonstrations), a table
    /model/<relation>/cm/*     mean distance (or gap) and height, centimetres, over time
    /model/<relation>/deg/*    mean direction and angular spread, degrees, over time
    /model/<relation>/demonstrations   how many demonstrations the model has
    /steps/demo_end            the watch for a demonstration's end without a cue (issue 26): when it started, its decision
    /watch/moved_cm, /resting_s, /carried   that watch's samples: the target's distance from its start,
                               how long everything has rested, whether a hand carries something ("watch_time")
    /session/config            the configuration and version (static text document)
    /audio/person, /robot      heard utterances and spoken replies as WAV assets, with transcripts

The recorder is an adapter of agent.core.ports.Recorder: plans and models arrive as views
(PlanView, ModelView) the dialogue computed, worded as the robot words them (agent.dialogue.meta);
it draws them as given and computes nothing about the task or the model.

Timelines: "step" (dialogue step, set by the session) and "sim_time" (simulation seconds);
"watch_time" is the tracker's clock (sim seconds headless, wall seconds in the GUI).
Logging is cheap by design: few entities, objects re-logged only when they moved, JPEG images.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Iterable, Literal, Mapping, cast

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from agent import __version__
from agent.core.audio import wav_bytes
from agent.core.outputs import claim_stream
from agent.core.outcomes import NluError, Outcome, outcome_to_dict
from agent.core.ports import LinkPose, ModelView, PlanView, Reason
from agent.core.world import Scene, SceneObject

APPLICATION_ID = "spatial-teach"

REASON_GREYS: dict[str, tuple[int, int, int]] = {
    # Rejected candidates are grey, so the feasible ones' density colours stand out; a faint
    # tint per reason still tells them apart (each point's label names the reason).
    Reason.COLLISION.value: (150, 120, 120),
    Reason.OFF_TABLE.value: (105, 105, 105),
    Reason.UNREACHABLE.value: (135, 125, 150),
    Reason.UNSTABLE.value: (175, 170, 150),
}
CHOSEN_COLOR = (40, 220, 90)
TABLE_COLOR = (150, 120, 90)
ARM_COLOR = (90, 110, 140)
PIN_HEIGHT = 0.32
"""Metres: the plan's pin reaches this far above the chosen position; its label sits half-way up."""
# A short viridis-like ramp for densities: low (dark blue) -> high (yellow).
_RAMP = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float)
# The 3D view's starting eye: above, behind and a little right of the robot (robot at -y,
# looking along +y), so the robot's right is the screen's right, as in the camera image and
# the pybullet window.
EYE_POSITION = (0.45, -1.05, 0.95)
EYE_TARGET = (0.0, 0.02, 0.05)


def density_colors(scores: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours for (N,) log densities, normalised over the finite ones."""
    s = np.asarray(scores, float)
    finite = np.isfinite(s)
    out = np.zeros((len(s), 3), np.uint8)
    if not finite.any():
        return out
    lo, hi = s[finite].min(), s[finite].max()
    t = np.where(finite, (s - lo) / (hi - lo) if hi > lo else 1.0, 0.0)
    x = t * (len(_RAMP) - 1)
    i = np.clip(np.floor(x).astype(int), 0, len(_RAMP) - 2)
    f = (x - i)[:, None]
    out[:] = np.round(_RAMP[i] * (1 - f) + _RAMP[i + 1] * f).astype(np.uint8)
    return out


def entity_name(name: str) -> str:
    """An entity path part for an object name ("cereal box" -> "cereal_box")."""
    return re.sub(r"[^A-Za-z0-9_\-]+", "_", name).strip("_") or "object"


def model_summary_markdown(model: ModelView) -> str:
    """The model panel's table: the rows the domain worded (agent.dialogue.meta), as markdown."""
    head = f"## {model.relation}\n\n" + (f"{model.where}\n\n" if model.where else "")
    return head + "| | |\n|---|---|\n" + "\n".join(f"| {k} | {v} |" for k, v in model.rows) + "\n"


def _rgb(color: tuple[float, float, float] | None) -> tuple[int, int, int]:
    if color is None:
        return (180, 180, 180)
    return cast("tuple[int, int, int]", tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in color))


def _model_view(relation: str) -> rrb.Container:
    base = f"/model/{entity_name(relation)}"
    hidden = rrb.PlotLegend(visible=False)
    return rrb.Vertical(
        rrb.TextDocumentView(origin=f"{base}/summary", name=f"{relation}"),
        rrb.Horizontal(
            rrb.TimeSeriesView(origin=f"{base}/cm", name=f"{relation}: distance, height (cm)", plot_legend=hidden),
            rrb.TimeSeriesView(origin=f"{base}/deg", name=f"{relation}: direction, spread (°)", plot_legend=hidden),
        ),
        row_shares=[1, 1],
        name=relation,
    )


def _text_columns(*, entity: bool, level: bool) -> rrb.TextLogColumns:
    """The dialogue step, then (optionally) the entity and level, then the text: room for the text."""
    kinds: list[tuple[Literal["EntityPath", "LogLevel", "Body"], bool]] = [
        ("EntityPath", entity), ("LogLevel", level), ("Body", True)]
    return rrb.TextLogColumns(timeline_columns=[rrb.encodings.TimelineColumn("step")],
                              text_log_columns=[rrb.encodings.TextLogColumn(k, visible=v) for k, v in kinds])


def blueprint(relations: list[str] | None = None, active: str | None = None) -> rrb.Blueprint:
    """The layout the file opens in: the scene and camera on the left; dialogue, model and steps on the right.

    The model area has one tab per relation taught in the session (the latest one shown).
    """
    relations = relations or []
    if relations:
        tabs = [_model_view(r) for r in relations]
        index = relations.index(active) if active in relations else len(relations) - 1
        model: rrb.Container | rrb.View = rrb.Tabs(*tabs, active_tab=index, name="Model")
    else:
        model = rrb.TextDocumentView(origin="/model", name="Model (nothing learned yet)")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="Scene",
                                  eye_controls=rrb.EyeControls3D(position=EYE_POSITION, look_target=EYE_TARGET,
                                                                 eye_up=(0.0, 0.0, 1.0))),
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="/camera", name="Camera"),
                    rrb.Tabs(
                        rrb.TextLogView(origin="/steps", name="Steps (state machine, NLU, plans)",
                                        columns=_text_columns(entity=True, level=False)),
                        rrb.TextDocumentView(origin="/session", name="Session"),
                    ),
                    column_shares=[1, 1],
                ),
                row_shares=[3, 2],
            ),
            rrb.Vertical(
                rrb.TextLogView(origin="/dialogue", name="Dialogue", columns=_text_columns(entity=False, level=False),
                                format_options=rrb.TextLogFormat(monospace_body=False)),
                model,
                row_shares=[2, 3],
            ),
            column_shares=[3, 2],
        ),
        # Opened on the step timeline, following the data: a finished file shows its end.
        rrb.TimePanel(timeline="step", play_state="following", state="collapsed"),
        collapse_panels=True,
    )


_SERIES = (("cm", ("radius", "height")), ("deg", ("direction", "angular_spread")))
"""The model's plots: /model/<relation>/cm/radius (the distance or gap), /cm/height, /deg/direction, /deg/angular_spread."""


class RerunRecorder:
    """A Recorder (agent.core.ports) writing one .rrd file through its own RecordingStream.

    The file is opened on construction (there is nothing to configure later) and closed,
    with its footer, by `close()`; a session should always close it.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        config: Mapping[str, Any] | None = None,
        recording_id: str | None = None,
        stream_to: str | None = None,
        image_quality: int = 75,
        protect: Iterable[str | Path] = (),
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Through the output door: never over `protect` (the memory) or another kind of file, never
        # through a link, and locked until close() so a second session cannot write into it too.
        self._claim = claim_stream(self.path, "rrd", protect)
        self.image_quality = image_quality
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or self.path.stem)
        if stream_to:  # also to a rerun server (chat --serve, app.viewer.WebViewer.grpc_url)
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(stream_to))
        else:
            self.rec.save(str(self.path))
        self.rec.send_recording_name(f"spatial-teach {self.path.stem}")
        self.rec.send_blueprint(blueprint())
        self._objects: dict[str, SceneObject] = {}
        self._table: tuple[float, float] | None = None
        self._relations: list[str] = []
        """Relations with a model panel, in the order they first appeared."""
        self._closed = False
        self.rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        settings = {"version": __version__, "config": dict(config or {})}
        self.rec.send_property("spatial_teach", rr.AnyValues(version=__version__, config=json.dumps(settings["config"], default=str)))
        doc = f"# spatial-teach {__version__}\n\n```json\n{json.dumps(settings, indent=2, default=str)}\n```\n"
        self.rec.log("/session/config", rr.TextDocument(doc, media_type=rr.MediaType.MARKDOWN), static=True)
        self.set_step(0)

    # --- timelines ---------------------------------------------------------------------------

    def set_step(self, step: int) -> None:
        self.rec.set_time("step", sequence=int(step))

    def set_sim_time(self, seconds: float) -> None:
        self.rec.set_time("sim_time", duration=float(seconds))

    # --- dialogue ------------------------------------------------------------------------------

    def log_state(self, source: str, dest: str, trigger: str) -> None:
        self.rec.log("/steps/state", rr.TextLog(f"{source} -> {dest} ({trigger})", level=rr.TextLogLevel.DEBUG))

    def log_utterance(self, speaker: str, text: str) -> None:
        self.rec.log(f"/dialogue/{entity_name(speaker)}", rr.TextLog(f"{speaker}: {text}", level=rr.TextLogLevel.INFO))

    def log_outcome(self, outcome: Outcome) -> None:
        level = rr.TextLogLevel.WARN if isinstance(outcome, NluError) else rr.TextLogLevel.INFO
        self.rec.log("/steps/nlu", rr.TextLog(json.dumps(outcome_to_dict(outcome)), level=level))

    def log_demo_watch(self, t: float, moved: float, resting: float, carried: bool) -> None:
        self.rec.set_time("watch_time", duration=float(t))
        self.rec.log("/watch/moved_cm", rr.Scalars(100.0 * float(moved)))
        self.rec.log("/watch/resting_s", rr.Scalars(float(resting)))
        self.rec.log("/watch/carried", rr.Scalars(1.0 if carried else 0.0))

    def log_demo_end(self, t: float, text: str) -> None:
        self.rec.set_time("watch_time", duration=float(t))
        self.rec.log("/steps/demo_end", rr.TextLog(text, level=rr.TextLogLevel.INFO))

    # --- scene ---------------------------------------------------------------------------------

    def log_scene(self, scene: Scene, arm: list[LinkPose] | None = None, sim_time: float | None = None) -> None:
        """Objects that changed since the last call (and the arm), so a turn costs few log calls."""
        if sim_time is not None:
            self.set_sim_time(sim_time)
        if self._table != scene.table_size:
            sx, sy = scene.table_size
            self.rec.log("/world/table", rr.Boxes3D(centers=[[0.0, 0.0, -0.01]], half_sizes=[[sx / 2, sy / 2, 0.01]],
                                                    colors=[TABLE_COLOR], fill_mode="solid"))
            self._table = scene.table_size
        for obj in scene:
            if _changed(self._objects.get(obj.name), obj):
                self.rec.log(f"/world/objects/{entity_name(obj.name)}", _shape(obj))
                self._objects[obj.name] = obj
        for gone in [n for n in self._objects if n not in scene]:
            self.rec.log(f"/world/objects/{entity_name(gone)}", rr.Clear(recursive=False))
            del self._objects[gone]
        if arm:
            self.log_arm(arm)

    def log_arm(self, arm: list[LinkPose]) -> None:
        pos = np.array([link.position for link in arm], float)
        self.rec.log("/world/arm/links", rr.Boxes3D(
            centers=pos, half_sizes=np.full((len(arm), 3), 0.02), quaternions=np.array([link.orientation for link in arm], float),
            colors=[ARM_COLOR], labels=[link.name for link in arm], show_labels=False, fill_mode="solid"))
        self.rec.log("/world/arm/bones", rr.LineStrips3D([pos], colors=[ARM_COLOR], radii=0.012))

    # --- planning ------------------------------------------------------------------------------

    def log_plan(self, plan: PlanView) -> None:
        """All candidates with their verdicts, the chosen one, and the model drawn around the references."""
        what = f"{plan.target} {plan.relation}" + (f" (model borrowed from {plan.borrowed})" if plan.borrowed else "") \
            + (" (asked where it would go: said, not done)" if plan.hypothetical else "")
        if len(plan.candidates) == 0:
            self.rec.log("/world/plan", rr.Clear(recursive=True))
            self.rec.log("/steps/plan", rr.TextLog(f"plan {what}: {plan.status}, no candidates", level=rr.TextLogLevel.INFO))
        else:
            reasons = [r.value for r in plan.reasons]
            feasible = np.array([r is Reason.OK for r in plan.reasons], bool)
            colors = density_colors(np.where(feasible, plan.scores, np.nan))
            for i, r in enumerate(reasons):
                if not feasible[i]:
                    colors[i] = REASON_GREYS.get(r, (120, 120, 120))
            accepted = plan.accepted if len(plan.accepted) == len(reasons) else feasible
            labels = [(f"ok, log p = {s:.1f}" if a else f"ok but untypical, log p = {s:.1f}") if f else r
                      for r, s, f, a in zip(reasons, plan.scores, feasible, accepted)]
            self.rec.log("/world/plan/candidates", rr.Points3D(plan.candidates, colors=colors, labels=labels, radii=0.006,
                                                               show_labels=False))
            tally = ", ".join(f"{reasons.count(r)} {r.replace('_', ' ')}" for r in dict.fromkeys(reasons))
            if feasible.any():  # the model's own test, the one it places by and answers "is it ...?" by
                tally += f" ({int(np.count_nonzero(accepted & feasible))} of the ok ones typical)"
            self.rec.log("/steps/plan", rr.TextLog(f"plan {what}: {plan.status}; {len(reasons)} candidates: {tally}",
                                                   level=rr.TextLogLevel.INFO))
            if plan.chosen is not None:
                pos = plan.chosen
                self.rec.log("/world/plan/chosen", rr.Points3D([pos], colors=[CHOSEN_COLOR], radii=0.018))
                # The label rides on a pin above the spot: a label on the spot itself would sit on
                # the target's own label once it is placed there.
                top = pos + [0.0, 0.0, PIN_HEIGHT]
                self.rec.log("/world/plan/pin", rr.Arrows3D(
                    origins=[top], vectors=[pos - top + [0.0, 0.0, 0.02]], colors=[CHOSEN_COLOR], radii=0.004,
                    labels=[f"plan: {plan.target} {plan.relation.replace('_', ' ')} {' + '.join(plan.references)}"]))
            else:
                self.rec.log("/world/plan/chosen", rr.Clear(recursive=False))
                self.rec.log("/world/plan/pin", rr.Clear(recursive=False))
        lo, hi = plan.references_box
        # Unlabelled: the references carry their own labels, and the pin names them.
        self.rec.log("/world/plan/references", rr.Boxes3D(centers=[(lo + hi) / 2], half_sizes=[(hi - lo) / 2 + 0.002],
                                                          colors=[(255, 255, 255)], fill_mode="majorwireframe"))
        if len(plan.distribution):
            self.rec.log("/world/plan/distribution", rr.Points3D(plan.distribution, colors=density_colors(plan.densities),
                                                                 radii=0.003))
        else:
            self.rec.log("/world/plan/distribution", rr.Clear(recursive=False))

    # --- model and camera ----------------------------------------------------------------------

    def log_model(self, model: ModelView) -> None:
        """The relation's model in a person's units, as given: a table and two plots (cm, degrees)."""
        base = f"/model/{entity_name(model.relation)}"
        if model.relation not in self._relations:
            self._relations.append(model.relation)
            for sub, names in _SERIES:
                for name in names:
                    label = [name.replace("_", " ")]  # points as well as lines: one demonstration is one point
                    self.rec.log(f"{base}/{sub}/{name}", rr.SeriesLines(names=label), rr.SeriesPoints(names=label, marker_sizes=[4.0]),
                                 static=True)
            self.rec.send_blueprint(blueprint(self._relations, model.relation))
        self.rec.log(f"{base}/summary", rr.TextDocument(model_summary_markdown(model), media_type=rr.MediaType.MARKDOWN))
        values = {"radius": model.distance_cm, "height": model.height_cm, "direction": model.direction_deg,
                  "angular_spread": model.angular_spread_deg}
        for sub, names in _SERIES:
            for name in names:
                value = values[name]
                if value is not None:
                    self.rec.log(f"{base}/{sub}/{name}", rr.Scalars(value))
        self.rec.log(f"{base}/demonstrations", rr.Scalars(float(model.demonstrations)))

    def log_image(self, image: np.ndarray) -> None:
        img = np.asarray(image)
        if img.ndim == 3 and img.shape[2] == 4:
            img = img[:, :, :3]
        self.rec.log("/camera/image", rr.Image(np.ascontiguousarray(img, dtype=np.uint8)).compress(jpeg_quality=self.image_quality))

    # --- audio (issue 13) ---------------------------------------------------------------------

    def log_audio(self, speaker: str, text: str, pcm: np.ndarray) -> None:
        """A heard utterance or a spoken reply as a WAV asset at /audio/<speaker>, with its transcript.

        rerun 0.41's AssetAudio stores the file as-is; the viewer plays it in an audio view.
        """
        path = f"/audio/{entity_name(speaker)}"
        self.rec.log(path, rr.AssetAudio(contents=wav_bytes(pcm), media_type="audio/wav"),
                     rr.TextLog(f"{speaker}: {text}", level=rr.TextLogLevel.INFO))

    # --- lifetime ------------------------------------------------------------------------------

    def flush(self) -> None:
        self.rec.flush()

    def close(self) -> None:
        """Flush and write the footer; afterwards the file is complete (`rerun rrd verify` passes)."""
        if not self._closed:
            self.rec.disconnect()
            self._closed = True
            self._claim.release()

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


POSE_TOLERANCE = 5e-4
"""Metres (and quaternion components): physics jitter below this is not worth a log call."""


def _changed(old: SceneObject | None, new: SceneObject) -> bool:
    if old is None or (old.shape, old.size, old.color) != (new.shape, new.size, new.color):
        return True
    return bool(np.abs(np.subtract(old.position, new.position)).max() > POSE_TOLERANCE
                or np.abs(np.subtract(old.orientation, new.orientation)).max() > POSE_TOLERANCE)


def _shape(obj: SceneObject) -> Any:
    """The rerun archetype of one object: a box, an upright cylinder or a sphere, with its name."""
    size = np.asarray(obj.size, float)
    common: dict[str, Any] = dict(centers=[obj.position], quaternions=[rr.Quaternion(xyzw=obj.orientation)],
                                  colors=[_rgb(obj.color)], labels=[obj.name], fill_mode="solid")
    if obj.shape == "cylinder":
        return rr.Cylinders3D(lengths=[size[2]], radii=[size[0] / 2], **common)
    if obj.shape == "sphere":
        return rr.Ellipsoids3D(half_sizes=[size / 2], **common)
    return rr.Boxes3D(half_sizes=[size / 2], **common)

