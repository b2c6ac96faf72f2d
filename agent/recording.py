"""The session recorder: every step of a dialogue in one rerun .rrd file (the only module importing rerun).

Entity layout (what the blueprint arranges):

    /world                     3D scene, right-handed, z up (formats.md world frame)
    /world/table               the table top (static unless its size changes)
    /world/objects/<name>      each object as a box, cylinder or sphere, labelled with its name
    /world/arm/links, /bones   the arm's link frames as small boxes and the chain between them
    /world/plan/candidates     every sampled candidate: feasible ones coloured by density,
                               rejected ones by reason, each labelled with its verdict
    /world/plan/chosen         the chosen resting position
    /world/plan/distribution   points drawn from the relation's model around the references
    /world/plan/references     the references' bounding box, the model's frame anchor
    /camera/image              a small camera image of the scene at each dialogue step
    /dialogue/person, /robot   utterances (/dialogue/world: what the person did by hand)
    /dialogue/state, /nlu      state changes; each grounding result
    /model/<relation>/<param>  the model's parameters after each update, as time series
    /session/config            the configuration and version (static text document)
    /audio/person, /robot      heard utterances and spoken replies as WAV assets, with transcripts

Timelines: "step" (dialogue step, set by the session) and "sim_time" (simulation seconds).
Logging is cheap by design: few entities, objects re-logged only when they moved, JPEG images.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from agent import __version__
from agent.core.audio import wav_bytes
from agent.core.outcomes import NluError, Outcome, outcome_to_dict
from agent.core.ports import LinkPose, Reason
from agent.core.world import Scene, SceneObject, Task, references_aabb

APPLICATION_ID = "spatial-teach"

REASON_COLORS: dict[str, tuple[int, int, int]] = {
    Reason.COLLISION.value: (230, 50, 50),
    Reason.OFF_TABLE.value: (240, 140, 40),
    Reason.UNREACHABLE.value: (190, 60, 200),
    Reason.UNSTABLE.value: (140, 90, 50),
}
CHOSEN_COLOR = (40, 220, 90)
TABLE_COLOR = (150, 120, 90)
ARM_COLOR = (90, 110, 140)
# A short viridis-like ramp for densities: low (dark blue) -> high (yellow).
_RAMP = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float)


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


def _rgb(color: tuple[float, float, float] | None) -> tuple[int, int, int]:
    if color is None:
        return (180, 180, 180)
    return tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in color)  # type: ignore[return-value]


def blueprint() -> rrb.Blueprint:
    """The layout the file opens in: scene on the left; dialogue, camera and model plots on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/world", name="Scene"),
            rrb.Vertical(
                rrb.TextLogView(origin="/dialogue", name="Dialogue"),
                rrb.Horizontal(
                    rrb.Spatial2DView(origin="/camera", name="Camera"),
                    rrb.TimeSeriesView(origin="/model", name="Model parameters"),
                ),
                rrb.TextDocumentView(origin="/session", name="Session"),
                row_shares=[3, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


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
        image_quality: int = 75,
        distribution_points: int = 300,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.image_quality = image_quality
        self.distribution_points = distribution_points
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id or self.path.stem)
        self.rec.save(str(self.path))
        self.rec.send_recording_name(f"spatial-teach {self.path.stem}")
        self.rec.send_blueprint(blueprint())
        self._objects: dict[str, SceneObject] = {}
        self._table: tuple[float, float] | None = None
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
        self.rec.log("/dialogue/state", rr.TextLog(f"{source} -> {dest} ({trigger})", level=rr.TextLogLevel.DEBUG))

    def log_utterance(self, speaker: str, text: str) -> None:
        self.rec.log(f"/dialogue/{entity_name(speaker)}", rr.TextLog(f"{speaker}: {text}", level=rr.TextLogLevel.INFO))

    def log_outcome(self, outcome: Outcome) -> None:
        level = rr.TextLogLevel.WARN if isinstance(outcome, NluError) else rr.TextLogLevel.INFO
        self.rec.log("/dialogue/nlu", rr.TextLog(json.dumps(outcome_to_dict(outcome)), level=level))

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

    def log_plan(self, task: Task, plan: Any, model: Any | None) -> None:
        """All candidates with their verdicts, the chosen one, and the model drawn around the references."""
        candidates = np.asarray(getattr(plan, "candidates", np.zeros((0, 3))), float).reshape(-1, 3)
        if len(candidates) == 0:
            self.rec.log("/world/plan", rr.Clear(recursive=True))
        else:
            scores = np.asarray(plan.scores, float)
            reasons = [getattr(r, "value", str(r)) for r in plan.reasons]
            feasible = np.array([r == Reason.OK.value for r in reasons], bool)
            colors = density_colors(np.where(feasible, scores, np.nan))
            for i, r in enumerate(reasons):
                if not feasible[i]:
                    colors[i] = REASON_COLORS.get(r, (120, 120, 120))
            labels = [f"ok, log p = {s:.1f}" if f else r for r, s, f in zip(reasons, scores, feasible)]
            self.rec.log("/world/plan/candidates", rr.Points3D(candidates, colors=colors, labels=labels, radii=0.006,
                                                               show_labels=False))
            if plan.position is not None:
                self.rec.log("/world/plan/chosen", rr.Points3D([plan.position], colors=[CHOSEN_COLOR], radii=0.018,
                                                               labels=[f"{task.target} -> {task.relation}"]))
            else:
                self.rec.log("/world/plan/chosen", rr.Clear(recursive=False))
        lo, hi = references_aabb(task.scene, task.references)
        self.rec.log("/world/plan/references", rr.Boxes3D(centers=[(lo + hi) / 2], half_sizes=[(hi - lo) / 2 + 0.002],
                                                          colors=[(255, 255, 255)], labels=[" + ".join(task.references)],
                                                          fill_mode="majorwireframe"))
        if model is not None and self.distribution_points > 0:
            rng = np.random.default_rng(0)  # the drawing is an illustration; keep it identical across runs
            points = np.asarray(model.propose(task, self.distribution_points, rng), float).reshape(-1, 3)
            dens = np.asarray(model.log_density(task, points), float)
            self.rec.log("/world/plan/distribution", rr.Points3D(points, colors=density_colors(dens), radii=0.003))
        else:
            self.rec.log("/world/plan/distribution", rr.Clear(recursive=False))

    # --- model and camera ----------------------------------------------------------------------

    def log_model(self, relation: str, params: dict[str, float]) -> None:
        for name, value in params.items():
            v = float(value)
            if np.isfinite(v):
                self.rec.log(f"/model/{entity_name(relation)}/{entity_name(name)}", rr.Scalars(v))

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
    common = dict(centers=[obj.position], quaternions=[rr.Quaternion(xyzw=obj.orientation)],
                  colors=[_rgb(obj.color)], labels=[obj.name], fill_mode="solid")
    if obj.shape == "cylinder":
        return rr.Cylinders3D(lengths=[size[2]], radii=[size[0] / 2], **common)
    if obj.shape == "sphere":
        return rr.Ellipsoids3D(half_sizes=[size / 2], **common)
    return rr.Boxes3D(half_sizes=[size / 2], **common)
