"""The grid ceiling of "feasible and correct": which tasks a placement could solve, and with how much room."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.core.formats import read_demonstrations
from agent.core.ports import CandidateCheck, Reason
from agent.evaluation.ceiling import attainable, ceilings_by_area, correct_area, grid_ceiling

from .doubles import demo

TASK = demo(0).task
"""On the default 1 m x 0.7 m table, grid points every 1 cm from (-0.5, -0.35)."""
STEP = 0.01


class LeftOfTheLine:
    """Test double of the feasibility port: feasible where x < 0.295 (between two grid lines,
    so that no grid point sits on the edge), resting where it was put."""

    def check(self, task, positions):
        return CandidateCheck(np.asarray(positions, float), [Reason.OK if p[0] < 0.295 else Reason.OFF_TABLE
                                                             for p in positions])


def behind_the_centre(task, p):
    return p[1] > 0.005


def within(radius, task, p):
    """Within `radius` of the task's reference."""
    ref = task.scene.position(task.references[0])
    return math.hypot(p[0] - ref[0], p[1] - ref[1]) <= radius


def in_a_3_by_3_block(task, p):
    return 0.095 < p[0] < 0.125 and 0.095 < p[1] < 0.125


def at_one_point(task, p):
    return abs(p[0] - 0.1) < 1e-6 and abs(p[1] - 0.1) < 1e-6


def test_correct_area_counts_the_cells_both_the_checker_and_the_judge_accept():
    cells = 80 * 35  # x in -0.50 .. 0.29, y in 0.01 .. 0.35
    assert correct_area(TASK, LeftOfTheLine(), behind_the_centre, STEP) == pytest.approx(cells * STEP**2)


def test_correct_area_of_a_disc_is_its_area_within_the_grid_resolution():
    area = correct_area(TASK, LeftOfTheLine(), lambda task, p: within(0.1, task, p), STEP)
    assert area == pytest.approx(math.pi * 0.1**2, rel=0.03)


def test_one_correct_cell_makes_a_task_attainable_without_a_minimum_area():
    assert correct_area(TASK, LeftOfTheLine(), at_one_point, STEP) == pytest.approx(STEP**2)
    assert attainable(TASK, LeftOfTheLine(), at_one_point, STEP)
    assert not attainable(TASK, LeftOfTheLine(), at_one_point, STEP, min_area=4e-4)


def test_an_area_of_exactly_the_minimum_reaches_it():
    """9 cells of 1 cm² against 9 cm² written as the benchmark writes it (9 x 1e-4, a hair above
    9e-4 in floating point)."""
    nine_cm2 = 9 * 1e-4
    area = correct_area(TASK, LeftOfTheLine(), in_a_3_by_3_block, STEP)
    assert ceilings_by_area([area], [nine_cm2]) == [(nine_cm2, 1)]
    assert attainable(TASK, LeftOfTheLine(), in_a_3_by_3_block, STEP, min_area=nine_cm2)


def test_a_minimum_area_counts_each_task_by_its_own_room():
    """A 3 cm disc about each reference (28 cm²); the second reference stands on the line,
    which leaves its disc less than half."""
    tasks = [demo(0), demo(1, ref_x=0.3)]
    judge = lambda task, p: within(0.03, task, p)  # noqa: E731
    assert grid_ceiling(tasks, LeftOfTheLine(), judge, STEP) == {"right_of": (2, 2)}
    assert grid_ceiling(tasks, LeftOfTheLine(), judge, STEP, min_area=20e-4) == {"right_of": (1, 2)}
    assert grid_ceiling(tasks, LeftOfTheLine(), judge, STEP, min_area=40e-4) == {"right_of": (0, 2)}


def test_a_judge_that_accepts_nothing_leaves_no_task_attainable():
    assert correct_area(TASK, LeftOfTheLine(), lambda task, p: False, STEP) == 0.0
    assert not attainable(TASK, LeftOfTheLine(), lambda task, p: False, STEP)


def test_ceilings_by_area_count_tasks_at_each_threshold_and_zero_means_any_cell():
    areas = [0.0, 1e-4, 5e-4, 30e-4]
    assert ceilings_by_area(areas, [0.0, 1e-4, 4e-4, 25e-4, 1.0]) == [
        (0.0, 3), (1e-4, 3), (4e-4, 2), (25e-4, 1), (1.0, 0)]


@pytest.fixture(scope="module")
def sim_parts():
    parts = make_sim_parts()
    yield parts
    parts.close()


@pytest.mark.parametrize("task_id, room", [("right_of-000", True), ("between-000", False)])
def test_on_the_project_data_the_real_checker_and_judge_find_room_where_a_person_can_see_it(sim_parts, task_id, room):
    """right of 000 has open table beside its reference; in between 000 every spot the judge
    accepts is one the robot's feasibility check refuses (the grid scan of the evaluation says so)."""
    task = next(d.task for d in read_demonstrations(DEFAULT_DEMOS) if d.id == task_id)
    area = correct_area(task, sim_parts.checker, sim_parts.judge, STEP)
    assert (area > 0.0) is room
    assert attainable(task, sim_parts.checker, sim_parts.judge, STEP) is room
