"""Small hand-made scenes and demonstrations for the model and memory tests."""

from __future__ import annotations

from agent.core.world import Demonstration, Scene, SceneObject, Task


def box(name: str, x: float, y: float, size: tuple[float, float, float] = (0.08, 0.08, 0.10)) -> SceneObject:
    """A box standing on the table at (x, y)."""
    return SceneObject(name, "box", size, (x, y, size[2] / 2))


def table_scene(cup: tuple[float, float] = (0.10, -0.10), plate: tuple[float, float] = (-0.15, 0.10),
                milk: tuple[float, float] = (0.30, 0.20)) -> Scene:
    """A cup, a plate (24 x 24 x 2 cm) and a milk carton."""
    return Scene((
        box("cup", *cup),
        box("plate", *plate, size=(0.24, 0.24, 0.02)),
        box("milk", *milk, size=(0.07, 0.07, 0.20)),
    ))


def task(relation: str, scene: Scene | None = None, target: str = "cup", references: tuple[str, ...] = ("plate",)) -> Task:
    return Task(scene or table_scene(), relation, target, references)


def demo(relation: str, final_xy: tuple[float, float], id: str = "d1", scene: Scene | None = None,
         target: str = "cup", references: tuple[str, ...] = ("plate",)) -> Demonstration:
    """The person moved `target` to final_xy, standing on the table."""
    scene = scene or table_scene()
    z = scene.get(target).size[2] / 2
    return Demonstration(id, relation, target, references, scene, {target: ((final_xy[0], final_xy[1], z), (0.0, 0.0, 0.0, 1.0))})


def taught_memory(path, demos: list[Demonstration] | None = None):
    """A memory file at `path` holding `demos` (default: two right_of and one behind)."""
    from agent.memory.long_term import LongTermMemory

    with LongTermMemory(path) as m:
        for d in demos if demos is not None else [demo("right_of", (0.05, 0.10), "right_of-001"),
                                                  demo("right_of", (0.07, 0.12), "right_of-002"),
                                                  demo("behind", (-0.15, 0.30), "behind-001")]:
            m.add_demonstration(d)
    return path
