"""The NLU's outcomes as formats.md writes them: further fields only when they are said."""

from agent.core.outcomes import GroundedCommand, outcome_to_dict


def test_a_plain_command_has_no_degree_and_no_further_tasks():
    assert outcome_to_dict(GroundedCommand("cup", "left_of", ("plate",))) == {
        "kind": "command", "target": "cup", "relation": "left_of", "references": ["plate"]}


def test_a_command_with_further_tasks_lists_them_in_order_under_then():
    fork = GroundedCommand("fork", "closer", ("plate",), degree="small")
    out = outcome_to_dict(GroundedCommand("cup", "left_of", ("plate",), then=(fork,)))
    assert out["then"] == [{"target": "fork", "relation": "closer", "references": ["plate"], "degree": "small"}]


def test_tasks_are_the_first_command_then_each_further_one():
    fork = GroundedCommand("fork", "behind", ("plate",))
    command = GroundedCommand("cup", "left_of", ("plate",), then=(fork,))
    assert [t.target for t in command.tasks] == ["cup", "fork"]
    assert all(t.then == () for t in command.tasks)
