"""The grid ceiling of "feasible and correct": which tasks a placement could solve, and with how much room."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agent.commands.evaluate import DEFAULT_DEMOS, make_sim_parts
from agent.core.formats import read_demonstrations
from agent.evaluation.ceiling import attainable, ceilings_by_area, correct_area, grid_ceiling

from .doubles import WallChecker, demo

TASK = demo(0).task
"""On the default 1 m x 0.7 m table; the wall checker refuses x > 0.3."""
STEP = 0.01


def behind_the_centre(task, p):
    return p[1] > 0.0


def within_3_cm_of_the_centre(task, p):
    return math.hypot(p[0], p[1]) <= 0.03


def at_one_point(task, p):
    return abs(p[0] - 0.1) < 1e-6 and abs(p[1] - 0.1) < 1e-6


def test_correct_area_is_the_table_both_the_checker_and_the_judge_accept():
    expected = (0.3 + 0.5) * 0.35  # x in [-0.5, 0.3], y in (0, 0.35]
    area = correct_area(TASK, WallChecker(), behind_the_centre, STEP)
    assert area == pytest.approx(expected, abs=STEP * (0.8 + 0.35))


def test_correct_area_of_a_disc_is_its_area_to_a_cell():
    area = correct_area(TASK, WallChecker(), within_3_cm_of_the_centre, STEP)
    assert area == pytest.approx(math.pi * 0.03**2, abs=8 * STEP**2)


def test_one_correct_cell_makes_a_task_attainable_without_a_minimum_area():
    assert correct_area(TASK, WallChecker(), at_one_point, STEP) == pytest.approx(STEP**2)
    assert attainable(TASK, WallChecker(), at_one_point, STEP)
    assert not attainable(TASK, WallChecker(), at_one_point, STEP, min_area=4e-4)


def test_a_minimum_area_counts_only_the_tasks_with_that_much_room():
    tasks = [demo(i) for i in range(2)]
    assert grid_ceiling(tasks, WallChecker(), within_3_cm_of_the_centre, STEP, min_area=20e-4) == {"right_of": (2, 2)}
    assert grid_ceiling(tasks, WallChecker(), within_3_cm_of_the_centre, STEP, min_area=40e-4) == {"right_of": (0, 2)}


def test_a_judge_that_accepts_nothing_leaves_no_task_attainable():
    assert correct_area(TASK, WallChecker(), lambda task, p: False, STEP) == 0.0
    assert not attainable(TASK, WallChecker(), lambda task, p: False, STEP)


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
    assert np.isfinite(area)
